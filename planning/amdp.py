"""The augmented MDP (AMDP) baseline of the grid world (Lore et al. 2016, section 5.2; Roy et al. 2005;
Thrun et al., Probabilistic Robotics, chapter 16): an MDP over belief features learned from simulation,
solved by value iteration, whose stationary policy picks the camera to query.

Features of a belief: its MAP cell and its entropy in `entropy_bins` equal bins on [0, ln cells]
(270 cells x 100 bins = 27,000 feature states for the paper's 15 x 18 grid). The MDP's transitions
are counts of (state, camera, next state) from simulated steps. Rewards are the paper's hand-tuned
ones: a move to a lower-entropy bin earns `gain / H'^2` (H' the next state's entropy), any other move
costs `penalty / H'^2`; discount 0.1.
"""

from __future__ import annotations

import json
import math
import zipfile
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
import scipy.sparse as sp

from estimation.belief import entropy
from world.files import is_file

POLICY_FORMAT = "deepvoi-amdp-policy"
POLICY_VERSION = 1


class PolicyError(ValueError):
    """An AMDP policy file that cannot be read or does not fit the scene."""


@dataclass(frozen=True)
class BeliefFeatures:
    """Belief -> feature state: MAP cell index * entropy_bins + entropy bin."""

    n_cells: int
    entropy_bins: int = 100

    def __post_init__(self) -> None:
        if self.n_cells < 2 or self.entropy_bins < 1:
            raise ValueError(f"need at least 2 cells and 1 entropy bin, got {self}")

    @property
    def max_entropy(self) -> float:
        return math.log(self.n_cells)

    @property
    def n_states(self) -> int:
        return self.n_cells * self.entropy_bins

    def entropy_bin(self, h: np.ndarray | float) -> np.ndarray:
        scaled = np.floor(np.asarray(h, dtype=np.float64) / self.max_entropy * self.entropy_bins)
        return np.clip(scaled, 0, self.entropy_bins - 1).astype(np.int64)

    def states(self, beliefs: np.ndarray) -> np.ndarray:
        """(B, rows, cols) or (rows, cols) beliefs -> feature state indices (B,) or a scalar array."""
        b = np.asarray(beliefs, dtype=np.float64)
        flat = b.reshape(-1, self.n_cells) if b.ndim == 3 else b.reshape(1, self.n_cells)
        cells = flat.argmax(axis=1)
        bins = self.entropy_bin(entropy(flat.reshape(len(flat), 1, self.n_cells)))
        out = cells * self.entropy_bins + bins
        return out if b.ndim == 3 else out[0]

    def state(self, belief: np.ndarray) -> int:
        return int(self.states(belief))

    def bin_entropy(self) -> np.ndarray:
        """The entropy (nats) at the centre of each bin, (entropy_bins,)."""
        return (np.arange(self.entropy_bins) + 0.5) / self.entropy_bins * self.max_entropy


@dataclass(frozen=True)
class AMDPSettings:
    """The hand-tuned parts: rewards, discount and the value iteration's stopping rule."""

    gain: float = 1.0  # reward scale of a move to lower entropy: gain / H'^2
    penalty: float = 1.0  # cost scale of any other move: penalty / H'^2
    discount: float = 0.1  # the paper's, 'to encourage earlier transitions to low-entropy states'
    tolerance: float = 1e-10
    max_iterations: int = 10_000

    def __post_init__(self) -> None:
        if not (self.gain > 0 and self.penalty >= 0 and 0 <= self.discount < 1 and self.tolerance > 0):
            raise ValueError(f"need gain > 0, penalty >= 0, 0 <= discount < 1, tolerance > 0, got {self}")


def transition_counts(
    states: np.ndarray, actions: np.ndarray, next_states: np.ndarray, n_states: int, n_actions: int
) -> list[sp.csr_matrix]:
    """Per action a, C_a[s, s'] = the number of simulated steps from s to s' with a."""
    s, a, t = (np.asarray(x, dtype=np.int64) for x in (states, actions, next_states))
    if not (s.shape == a.shape == t.shape) or s.ndim != 1:
        raise ValueError("states, actions and next states must be matching 1-D arrays")
    if len(s) and (min(s.min(), t.min()) < 0 or max(s.max(), t.max()) >= n_states):
        raise ValueError("feature states out of range")
    if len(a) and (a.min() < 0 or a.max() >= n_actions):
        raise ValueError("actions out of range")
    ones = np.ones(len(s))
    return [
        sp.csr_matrix((ones[a == k], (s[a == k], t[a == k])), shape=(n_states, n_states))
        for k in range(n_actions)
    ]


def reward_matrix(counts: sp.csr_matrix, features: BeliefFeatures, settings: AMDPSettings) -> sp.csr_matrix:
    """r(s, s') on the observed transitions of one action (same sparsity as `counts`)."""
    coo = counts.tocoo()
    h = features.bin_entropy()
    h_from = h[coo.row % features.entropy_bins]
    h_to = h[coo.col % features.entropy_bins]
    scale = 1.0 / h_to**2
    r = np.where(h_to < h_from, settings.gain * scale, -settings.penalty * scale)
    return sp.csr_matrix((r, (coo.row, coo.col)), shape=counts.shape)


def value_iteration(
    transitions: list[sp.csr_matrix], rewards: np.ndarray, known: np.ndarray, settings: AMDPSettings
) -> tuple[np.ndarray, np.ndarray, int]:
    """Q(s, a) = R(s, a) + discount * sum_s' P_a(s, s') V(s'), V(s) = max over known actions of Q(s, a)
    (0 for a state with no known action), iterated until V changes by less than the tolerance.
    `transitions[a]` is row-stochastic on the rows where `known[a]`; rewards (A, S); returns V, Q and
    the number of iterations. Unknown (s, a) pairs get Q = -inf."""
    n_actions, n_states = rewards.shape
    value = np.zeros(n_states)
    q = np.full((n_actions, n_states), -np.inf)
    for iteration in range(1, settings.max_iterations + 1):
        for a, p in enumerate(transitions):
            q[a] = np.where(known[a], rewards[a] + settings.discount * (p @ value), -np.inf)
        best = q.max(axis=0)
        new = np.where(np.isfinite(best), best, 0.0)
        change = float(np.abs(new - value).max())
        value = new
        if change < settings.tolerance:
            return value, q, iteration
    return value, q, settings.max_iterations


@dataclass(frozen=True, eq=False)
class AMDPPolicy:
    """The stationary policy: `actions[s]` is the camera for feature state s. `learned[s]` says whether
    s was seen in simulation; an unseen state takes the action of the nearest seen entropy bin of the
    same MAP cell, else the action most often chosen over the seen states."""

    features: BeliefFeatures
    actions: np.ndarray
    learned: np.ndarray
    metadata: dict

    def action(self, belief: np.ndarray) -> int:
        return int(self.actions[self.features.state(belief)])

    def write(self, stream: BinaryIO) -> None:
        meta = {"format": POLICY_FORMAT, "version": POLICY_VERSION, "features": asdict(self.features)}
        meta |= self.metadata
        np.savez_compressed(
            stream,
            actions=self.actions.astype(np.int16),
            learned=self.learned,
            metadata=np.array(json.dumps(meta)),
        )


def solve(
    states: np.ndarray,
    actions: np.ndarray,
    next_states: np.ndarray,
    features: BeliefFeatures,
    n_actions: int,
    settings: AMDPSettings | None = None,
    metadata: dict | None = None,
) -> AMDPPolicy:
    """Learn the MDP from simulated steps (s, a, s'), solve it by value iteration, and fill the states
    simulation never reached."""
    settings = settings or AMDPSettings()
    counts = transition_counts(states, actions, next_states, features.n_states, n_actions)
    transitions, rewards, known = (
        [],
        np.zeros((n_actions, features.n_states)),
        np.zeros((n_actions, features.n_states), dtype=bool),
    )
    for a, c in enumerate(counts):
        totals = np.asarray(c.sum(axis=1)).ravel()
        known[a] = totals > 0
        inverse = sp.diags(np.divide(1.0, totals, out=np.zeros_like(totals), where=totals > 0))
        p = (inverse @ c).tocsr()
        transitions.append(p)
        rewards[a] = np.asarray(p.multiply(reward_matrix(c, features, settings)).sum(axis=1)).ravel()
    _, q, iterations = value_iteration(transitions, rewards, known, settings)
    learned = np.asarray(known.any(axis=0), dtype=bool)
    policy = np.where(learned, q.argmax(axis=0), -1)
    policy = _fill_unlearned(policy, learned, features)
    info = {
        "settings": asdict(settings),
        "transitions": len(states),
        "learned_states": int(learned.sum()),
        "iterations": iterations,
    } | (metadata or {})
    return AMDPPolicy(features, policy.astype(np.int64), learned, info)


def _fill_unlearned(policy: np.ndarray, learned: np.ndarray, features: BeliefFeatures) -> np.ndarray:
    out = policy.copy()
    seen = policy[learned]
    fallback = int(np.bincount(seen).argmax()) if len(seen) else 0
    grid = out.reshape(features.n_cells, features.entropy_bins)
    known = learned.reshape(features.n_cells, features.entropy_bins)
    bins = np.arange(features.entropy_bins)
    for cell in range(features.n_cells):
        have = np.flatnonzero(known[cell])
        if len(have) == 0:
            grid[cell] = fallback
            continue
        nearest = have[np.abs(bins[:, None] - have[None, :]).argmin(axis=1)]
        grid[cell] = grid[cell, nearest]
    return out


def load_policy(path: Path | str, n_cells: int, n_actions: int) -> AMDPPolicy:
    """Read a policy file; PolicyError (one line) for anything that is not a whole one for this grid."""
    path = Path(path)
    if not is_file(path):
        raise PolicyError(f"AMDP policy file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["metadata"]))
            actions = np.asarray(data["actions"], dtype=np.int64)
            learned = np.asarray(data["learned"], dtype=bool)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as err:
        raise PolicyError(
            f"cannot read AMDP policy file {path}: {' '.join(str(err).split())[:160]}"
        ) from None
    if meta.get("format") != POLICY_FORMAT or meta.get("version") != POLICY_VERSION:
        raise PolicyError(f"{path} is not a {POLICY_FORMAT} file of version {POLICY_VERSION}")
    features = BeliefFeatures(**meta["features"])
    if features.n_cells != n_cells or len(actions) != features.n_states or len(learned) != features.n_states:
        raise PolicyError(f"AMDP policy {path} was made for {features.n_cells} cells, not {n_cells}")
    if actions.min() < 0 or actions.max() >= n_actions:
        raise PolicyError(f"AMDP policy {path} names actions outside the {n_actions} cameras")
    extra = {k: v for k, v in meta.items() if k not in ("format", "version", "features")}
    return AMDPPolicy(features, actions, learned, extra)
