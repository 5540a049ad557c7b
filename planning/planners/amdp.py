"""The augmented MDP (AMDP) baseline of the grid world (Lore et al. 2016, section 5.2; Roy et al. 2005;
Thrun et al., Probabilistic Robotics, chapter 16): an MDP over belief features learned from simulation,
solved by value iteration, whose stationary policy picks the camera to query.

The paper's AMDP (`BeliefFeatures`, reward "entropy-bins"): features of a belief are its MAP cell and
its entropy in `entropy_bins` equal bins on [0, ln cells] (270 cells x 100 bins = 27,000 feature
states for the paper's 15 x 18 grid); a move to a lower-entropy bin earns `gain / H'^2` (H' the next
state's entropy), any other move costs `penalty / H'^2`; discount 0.1.

The stronger AMDP (`MassFeatures`, reward "entropy-decrease"): features are the belief mass on each
question's subject (a camera's patch), each in a few bins; the reward of a step is the entropy
decrease it brought, H(b) - H(b'), averaged over the simulated steps of each (state, camera).

Either way the MDP's transitions are counts of (state, camera, next state) from simulated steps.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
import scipy.sparse as sp

from estimation.belief import entropy
from world.files import NPZ_READ_ERRORS, input_fault

POLICY_FORMAT = "deepvoi-amdp-policy"
POLICY_VERSION = 1
REWARDS = ("entropy-bins", "entropy-decrease")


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

    def nearest_learned(self, learned: np.ndarray) -> np.ndarray:
        """An unseen state takes the nearest seen entropy bin of the same MAP cell (the lower bin of
        two as near); a cell never seen, -1."""
        known = np.asarray(learned, dtype=bool).reshape(self.n_cells, self.entropy_bins)
        bins = np.arange(self.entropy_bins)
        out = np.full((self.n_cells, self.entropy_bins), -1, dtype=np.int64)
        for cell in range(self.n_cells):
            have = np.flatnonzero(known[cell])
            if len(have):
                nearest = have[np.abs(bins[:, None] - have[None, :]).argmin(axis=1)]
                out[cell] = cell * self.entropy_bins + nearest
        return out.ravel()

    def describe(self) -> dict:
        return {"kind": "map-entropy", "n_cells": self.n_cells, "entropy_bins": self.entropy_bins}


@dataclass(frozen=True, eq=False)
class MassFeatures:
    """Belief -> the bins of its mass on each question's subject: `maps` (n, rows, cols) are the
    questions' subject maps in [0, 1] (`QuerySet.subject_maps`: a camera's patch lit), `edges` the
    inner bin edges of a mass; state = sum_j bin_j * n_bins**j over the questions j."""

    maps: np.ndarray
    edges: tuple[float, ...] = (0.02, 0.08, 0.2, 0.4, 0.7)

    def __post_init__(self) -> None:
        maps = np.asarray(self.maps, dtype=np.float64)
        if maps.ndim != 3 or len(maps) < 1 or maps.min() < 0.0 or maps.max() > 1.0:
            raise ValueError("subject maps must be a (questions, rows, cols) array in [0, 1]")
        edges = tuple(float(e) for e in self.edges)
        if not edges or any(b <= a for a, b in itertools.pairwise(edges)) or not 0 < edges[0]:
            raise ValueError(f"mass bin edges must rise strictly from above 0, got {self.edges}")
        maps = maps.copy()
        maps.flags.writeable = False
        object.__setattr__(self, "maps", maps)
        object.__setattr__(self, "edges", edges)

    @property
    def n_bins(self) -> int:
        return len(self.edges) + 1

    @property
    def n_questions(self) -> int:
        return int(self.maps.shape[0])

    @property
    def n_cells(self) -> int:
        return int(self.maps.shape[1] * self.maps.shape[2])

    @property
    def n_states(self) -> int:
        return self.n_bins**self.n_questions

    def masses(self, beliefs: np.ndarray) -> np.ndarray:
        """(B, rows, cols) or (rows, cols) beliefs -> the mass on each subject, (B, n) or (n,)."""
        b = np.asarray(beliefs, dtype=np.float64)
        flat = self.maps.reshape(self.n_questions, -1)
        return (b.reshape(-1, self.n_cells) @ flat.T).reshape(*b.shape[:-2], self.n_questions)

    def bins(self, beliefs: np.ndarray) -> np.ndarray:
        """The bin of each subject's mass: bin k holds masses in [edges[k-1], edges[k])."""
        return np.searchsorted(np.asarray(self.edges), self.masses(beliefs), side="right")

    def states(self, beliefs: np.ndarray) -> np.ndarray:
        radix = self.n_bins ** np.arange(self.n_questions)
        return (self.bins(beliefs) * radix).sum(axis=-1).astype(np.int64)

    def state(self, belief: np.ndarray) -> int:
        return int(self.states(belief))

    def nearest_learned(self, learned: np.ndarray) -> np.ndarray:
        """An unseen state takes the seen state nearest in bins (the sum of the bin differences)."""
        from scipy.spatial import cKDTree

        seen = np.flatnonzero(learned)
        if len(seen) == 0:
            return np.full(self.n_states, -1, dtype=np.int64)
        every = np.arange(self.n_states)
        digits = np.stack([(every // self.n_bins**j) % self.n_bins for j in range(self.n_questions)], 1)
        _, nearest = cKDTree(digits[seen]).query(digits, k=1, p=1)
        return seen[np.asarray(nearest, dtype=np.int64)]

    def describe(self) -> dict:
        return {"kind": "subject-mass", "edges": list(self.edges)}


@dataclass(frozen=True)
class AMDPSettings:
    """The hand-tuned parts: rewards, discount and the value iteration's stopping rule."""

    gain: float = 1.0  # reward scale of a move to lower entropy: gain / H'^2
    penalty: float = 1.0  # cost scale of any other move: penalty / H'^2
    discount: float = 0.1  # the paper's, 'to encourage earlier transitions to low-entropy states'
    tolerance: float = 1e-10
    max_iterations: int = 10_000
    reward: str = "entropy-bins"  # the paper's; "entropy-decrease": H(b) - H(b') of the steps

    def __post_init__(self) -> None:
        if not (self.gain > 0 and self.penalty >= 0 and 0 <= self.discount < 1 and self.tolerance > 0):
            raise ValueError(f"need gain > 0, penalty >= 0, 0 <= discount < 1, tolerance > 0, got {self}")
        if self.reward not in REWARDS:
            raise ValueError(f"unknown AMDP reward {self.reward!r}; known: {', '.join(REWARDS)}")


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
    s was seen in simulation; an unseen state takes the action of the seen state its features name
    nearest (`Features.nearest_learned`), else the action most often chosen over the seen states."""

    features: BeliefFeatures | MassFeatures
    actions: np.ndarray
    learned: np.ndarray
    metadata: dict

    def action(self, belief: np.ndarray) -> int:
        return int(self.actions[self.features.state(belief)])

    def write(self, stream: BinaryIO) -> None:
        meta = {"format": POLICY_FORMAT, "version": POLICY_VERSION, "features": self.features.describe()}
        meta |= self.metadata
        maps = self.features.maps if isinstance(self.features, MassFeatures) else np.zeros((0, 0, 0))
        np.savez_compressed(
            stream,
            actions=self.actions.astype(np.int16),
            learned=self.learned,
            maps=maps.astype(np.float32),
            metadata=np.array(json.dumps(meta)),
        )


def expected_rewards(
    counts: list[sp.csr_matrix],
    transitions: list[sp.csr_matrix],
    features: BeliefFeatures | MassFeatures,
    settings: AMDPSettings,
    steps: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
) -> np.ndarray:
    """R(s, a), (actions, states): the paper's bin rewards under the learned transitions, or the mean
    entropy decrease of the simulated steps from s with a (`steps`: states, actions, decreases)."""
    n_actions = len(counts)
    rewards = np.zeros((n_actions, features.n_states))
    if settings.reward == "entropy-bins":
        if not isinstance(features, BeliefFeatures):
            raise ValueError("the paper's entropy-bin rewards need the MAP-cell and entropy-bin features")
        for a, (c, p) in enumerate(zip(counts, transitions, strict=True)):
            rewards[a] = np.asarray(p.multiply(reward_matrix(c, features, settings)).sum(axis=1)).ravel()
        return rewards
    if steps is None:
        raise ValueError("entropy-decrease rewards need each simulated step's entropy decrease")
    from_state, action, gain = (np.asarray(x) for x in steps)
    if not (from_state.shape == action.shape == gain.shape) or not np.all(np.isfinite(gain)):
        raise ValueError("each simulated step needs one finite entropy decrease")
    totals = np.zeros_like(rewards)
    visits = np.zeros_like(rewards)
    np.add.at(totals, (action, from_state), gain)
    np.add.at(visits, (action, from_state), 1.0)
    return np.divide(totals, visits, out=np.zeros_like(totals), where=visits > 0)


def solve(
    states: np.ndarray,
    actions: np.ndarray,
    next_states: np.ndarray,
    features: BeliefFeatures | MassFeatures,
    n_actions: int,
    settings: AMDPSettings | None = None,
    metadata: dict | None = None,
    decrease: np.ndarray | None = None,
) -> AMDPPolicy:
    """Learn the MDP from simulated steps (s, a, s'), solve it by value iteration, and fill the states
    simulation never reached. `decrease` (one per step, H(b) - H(b')) is what the entropy-decrease
    reward averages."""
    settings = settings or AMDPSettings()
    counts = transition_counts(states, actions, next_states, features.n_states, n_actions)
    transitions, known = [], np.zeros((n_actions, features.n_states), dtype=bool)
    for a, c in enumerate(counts):
        totals = np.asarray(c.sum(axis=1)).ravel()
        known[a] = totals > 0
        inverse = sp.diags(np.divide(1.0, totals, out=np.zeros_like(totals), where=totals > 0))
        transitions.append((inverse @ c).tocsr())
    steps = None if decrease is None else (np.asarray(states), np.asarray(actions), np.asarray(decrease))
    rewards = expected_rewards(counts, transitions, features, settings, steps)
    _, q, iterations = value_iteration(transitions, rewards, known, settings)
    learned = np.asarray(known.any(axis=0), dtype=bool)
    policy = np.where(learned, q.argmax(axis=0), -1)
    policy = fill_unlearned(policy, learned, features)
    info = {
        "settings": asdict(settings),
        "transitions": len(states),
        "learned_states": int(learned.sum()),
        "iterations": iterations,
    } | (metadata or {})
    return AMDPPolicy(features, policy.astype(np.int64), learned, info)


def fill_unlearned(
    policy: np.ndarray, learned: np.ndarray, features: BeliefFeatures | MassFeatures
) -> np.ndarray:
    """Each unseen state's action: that of the seen state its features name, else the most chosen."""
    seen = policy[learned]
    fallback = int(np.bincount(seen).argmax()) if len(seen) else 0
    source = features.nearest_learned(learned)
    return np.where(learned, policy, np.where(source >= 0, policy[np.maximum(source, 0)], fallback))


def load_policy(path: Path | str, n_cells: int, n_actions: int, maps: np.ndarray | None = None) -> AMDPPolicy:
    """Read a policy file of either kind; PolicyError (one line) for anything that is not a whole one
    for this grid (and, for a subject-mass policy, for these questions' subject `maps` when given)."""
    path = Path(path)
    fault = input_fault(path)
    if fault is not None:
        raise PolicyError(f"AMDP policy file {path} {fault}")
    try:
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["metadata"])) if "metadata" in data.files else None
            whole = isinstance(meta, dict) and meta.get("format") == POLICY_FORMAT
            if not whole or meta.get("version") != POLICY_VERSION:  # type: ignore[union-attr]
                raise PolicyError(f"{path} is not a {POLICY_FORMAT} file of version {POLICY_VERSION}")
            actions = np.asarray(data["actions"], dtype=np.int64)
            learned = np.asarray(data["learned"], dtype=bool)
            stored = np.asarray(data["maps"], dtype=np.float64) if "maps" in data.files else None
    except PolicyError:
        raise
    except NPZ_READ_ERRORS as err:
        raise PolicyError(
            f"cannot read AMDP policy file {path}: {' '.join(str(err).split())[:160]}"
        ) from None
    assert isinstance(meta, dict)
    features = _features_of(path, meta.get("features"), stored)
    if features.n_cells != n_cells or len(actions) != features.n_states or len(learned) != features.n_states:
        raise PolicyError(f"AMDP policy {path} was made for {features.n_cells} cells, not {n_cells}")
    if isinstance(features, MassFeatures):
        if features.n_questions != n_actions:
            made = features.n_questions
            raise PolicyError(f"AMDP policy {path} was made for {made} cameras, not {n_actions}")
        fits = maps is None or (features.maps.size == np.size(maps) and np.allclose(
            features.maps.reshape(np.shape(maps)), maps, atol=1e-6))  # fmt: skip
        if not fits:
            raise PolicyError(f"AMDP policy {path} was made for other cameras' patches")
    if len(actions) and (actions.min() < 0 or actions.max() >= n_actions):
        raise PolicyError(f"AMDP policy {path} names actions outside the {n_actions} cameras")
    extra = {k: v for k, v in meta.items() if k not in ("format", "version", "features")}
    return AMDPPolicy(features, actions, learned, extra)


def _features_of(path: Path, described: object, maps: np.ndarray | None) -> BeliefFeatures | MassFeatures:
    """The features a policy file describes (a file from before the stronger AMDP names no kind)."""
    try:
        if not isinstance(described, dict):
            raise TypeError("no features")
        kind = described.get("kind", "map-entropy")
        if kind == "map-entropy":
            return BeliefFeatures(int(described["n_cells"]), int(described["entropy_bins"]))
        if kind == "subject-mass" and maps is not None and maps.size:
            return MassFeatures(maps, tuple(described["edges"]))
        raise TypeError(f"features of kind {kind!r}")
    except (TypeError, ValueError, KeyError) as err:
        raise PolicyError(f"{path} is not a whole AMDP policy: {' '.join(str(err).split())[:120]}") from None
