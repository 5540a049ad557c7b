"""The guard's reliability as a latent variable beside the robber's cell: the exact joint filter.

The filter's human model says P(yes | x) = m(x) for a question (its `Query.p_yes`). A guard who is
not the model is one of K hypotheses (c_k, d_k) about how far their answers follow it:

    P_k(yes | x) = clip(1/2 + c_k (m(x) - 1/2) + d_k, 0, 1),

c = 1 the model itself, c = 0 a coin, c < 0 a guard who answers against the model (c = -1: the
model's answer turned round), c > 1 a guard more certain than the model; the shift d_k > 0 a guard
who says yes more readily than the model (d_k < 0: no). The shift leaves the balanced accuracy
1/2 + c_k (h - f) / 2 as it is (h, f the model's hit and false alarm rates) wherever nothing clips:
a guard who says yes too readily is as reliable as one who errs both ways alike, but the filter
must know which of them it hears to weigh a yes and a no rightly. The state is the joint
posterior b(k, x) over (hypothesis, cell), exact under these hypotheses: the reliability does not
move, so the motion model predicts each b(k, .) alone; the camera's likelihood multiplies every
b(k, .) alike; an answer multiplies b(k, .) by P_k(answer | x). Evidence that contradicts an
answer (the camera not seeing the robber where it said) so moves weight to the hypotheses that
doubted it, and the marginal b(x) = sum_k b(k, x) weighs later answers by the learned trust.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from estimation.belief import OUTLIER_PROBABILITY, BeliefSummary, normalise
from estimation.grid import Grid
from estimation.motion import MotionModel
from estimation.semantic import HumanErrorModel

# The hypotheses' levels c_k and prior weights: most weight on the model (the default guard is the
# model, and it captures the robber in about 5 answers, too few to learn from), the rest spread
# from a guard against the model (the liar) through a coin to one more certain than the model.
LEVELS = (-1.1, -0.5, 0.0, 0.5, 1.0, 1.1)
PRIOR = (0.05, 0.05, 0.1, 0.1, 0.6, 0.1)

# Eight hypotheses with shifts, measured against the six above and not adopted (docs/guards.md): a
# guard who always answers wrong and one always right (c = -1.18 / 1.18, clipped), and a guard half
# as sure as the model split three ways, leaning to yes, to no, or neither. Reliability(**WITH_SHIFTS).
WITH_SHIFTS = {
    "levels": (-1.18, -0.5, 0.0, 0.5, 0.5, 0.5, 1.0, 1.18),
    "shifts": (0.0, 0.0, 0.0, 0.0, 0.2, -0.2, 0.0, 0.0),
    "prior": (0.05, 0.05, 0.1, 0.04, 0.03, 0.03, 0.6, 0.1),
}


@dataclass(frozen=True)
class Reliability:
    """The hypotheses about the guard (see the module docstring): levels c_k, shifts d_k (None: no
    shift) and prior weights."""

    levels: tuple[float, ...] = LEVELS
    prior: tuple[float, ...] = PRIOR
    shifts: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        levels, prior = np.asarray(self.levels, float), np.asarray(self.prior, float)
        if levels.ndim != 1 or levels.size < 1 or levels.shape != prior.shape:
            raise ValueError("reliability hypotheses need one prior weight per level")
        if self.shifts is None:
            object.__setattr__(self, "shifts", (0.0,) * levels.size)
        shifts = np.asarray(self.shifts, float)
        if shifts.shape != levels.shape:
            raise ValueError("reliability hypotheses need one shift per level (shifts=None: none)")
        if not (
            np.all(np.isfinite(levels))
            and np.all(np.isfinite(shifts))
            and np.all(np.isfinite(prior))
            and prior.min() >= 0.0
        ):
            raise ValueError("reliability levels and shifts must be finite and their weights non-negative")
        if np.abs(shifts).max() >= 0.5:
            raise ValueError("a reliability shift must lie inside (-0.5, 0.5)")
        if not prior.sum() > 0.0:
            raise ValueError("reliability prior weights must not all be zero")

    @property
    def weights(self) -> np.ndarray:
        prior = np.asarray(self.prior, float)
        return prior / prior.sum()

    def p_yes(self, model_p_yes: np.ndarray) -> np.ndarray:
        """(K, ...) P_k(yes | x) from the filter's model m(x) (...)."""
        m = np.asarray(model_p_yes, dtype=np.float64)
        c = np.asarray(self.levels, dtype=np.float64).reshape((-1,) + (1,) * m.ndim)
        d = np.asarray(self.shifts, dtype=np.float64).reshape((-1,) + (1,) * m.ndim)
        return np.clip(0.5 + c * (m - 0.5) + d, 0.0, 1.0)

    def likelihood(self, model_p_yes: np.ndarray, answer: bool) -> np.ndarray:
        """(K, ...) P_k(answer | x)."""
        yes = self.p_yes(model_p_yes)
        return yes if answer else 1.0 - yes

    def accuracies(self, human: HumanErrorModel) -> np.ndarray:
        """(K,) the probability that an answer is right under each hypothesis, for a filter whose
        model is `human`: (P_k(yes | holds) + P_k(no | does not hold)) / 2, the same balanced
        accuracy that documents a guard profile (1: always right, 1/2: a coin, 0: always wrong)."""
        hit = self.p_yes(np.asarray(human.hit_rate))
        false_alarm = self.p_yes(np.asarray(human.false_alarm_rate))
        return 0.5 * (hit + 1.0 - false_alarm)

    def log_likelihoods(self, model_p_yes: np.ndarray, answers: np.ndarray, floor: float = 0.0) -> np.ndarray:
        """(K,) sum_i log P_k(answer_i | x_i) of answers heard where the robber's cell was known (m(x_i)
        in `model_p_yes`, (n,)), each P_k kept within [floor, 1 - floor] (0: an impossible answer is
        -inf)."""
        m = np.asarray(model_p_yes, dtype=np.float64).reshape(-1)
        yes = np.asarray(answers, dtype=bool).reshape(-1)
        if m.shape != yes.shape:
            raise ValueError("one answer per model probability")
        p = np.clip(self.p_yes(m), floor, 1.0 - floor)  # (K, n)
        return np.log(np.where(yes[None], p, 1.0 - p)).sum(axis=1)

    def posterior(self, model_p_yes: np.ndarray, answers: np.ndarray) -> np.ndarray:
        """(K,) the hypotheses' weights after answers heard where the robber's cell was known: the
        prior times prod_i P_k(answer_i | x_i), with m(x_i) (`model_p_yes`, (n,)) the model's
        P(yes) of each question at the robber's cell when it was asked. What the answers alone can
        teach about the guard, the bound on what the joint filter, which must also infer the cells,
        learns from them."""
        with np.errstate(divide="ignore"):
            log_w = np.log(self.weights) + self.log_likelihoods(model_p_yes, answers)
        if not np.isfinite(log_w.max()):
            raise ValueError("no hypothesis can give these answers")
        w = np.exp(log_w - log_w.max())
        return w / w.sum()


def fitted_accuracy(human: HumanErrorModel, model_p_yes: np.ndarray, answers: np.ndarray) -> float:
    """The guard as the filter's model can describe it: the accuracy (Reliability.accuracies) of the
    level c, on a grid of 401 from always wrong to always right (c = -/+ 1 / (h - f)), whose
    P_c(yes | x) = 1/2 + c (m(x) - 1/2) (clipped) gives these answers, heard at the robber's known
    cells, the highest likelihood. For a guard who answers as the model with other rates (careful,
    careless, coin, liar) it is near that guard's accuracy (other rates are a level and a small
    shift); for one who does not (says yes too readily, draws the rooms differently) it is the
    nearest the one-level family comes."""
    reach = 1.0 / (human.hit_rate - human.false_alarm_rate)
    levels = np.linspace(-reach, reach, 401)
    fine = Reliability(levels=tuple(levels), prior=(1.0,) * levels.size)
    if np.size(model_p_yes) == 0:
        raise ValueError("one answer per model probability, and at least one")
    log_lik = fine.log_likelihoods(model_p_yes, answers, floor=1e-9)
    return float(fine.accuracies(human)[int(np.argmax(log_lik))])


def joint_update(
    joint: np.ndarray, likelihood: np.ndarray, outlier: float = OUTLIER_PROBABILITY
) -> np.ndarray:
    """Bayes' rule on the joint (K, rows, cols) with a likelihood of the same shape (or one
    (rows, cols) shared by every hypothesis): scaled to a maximum of one over the whole joint and
    mixed with the outlier probability as estimation.belief.update does, then normalised over
    (hypothesis, cell) together, so the hypotheses' weights move with the evidence."""
    lik = np.asarray(likelihood, dtype=np.float64)
    if not np.all(np.isfinite(lik)) or np.any(lik < 0.0):
        raise ValueError("a likelihood must be finite and non-negative")
    peak = float(lik.max())
    scaled = (1.0 - outlier) * lik / peak + outlier if peak > 0.0 else np.ones_like(lik)
    post = joint * scaled
    total = float(post.sum())
    return post / total if total > 0.0 else joint.copy()


@dataclass(frozen=True, eq=False)
class TrustBelief(BeliefSummary):
    """The filter's state with the guard's reliability: the joint (K, rows, cols), the marginal `p`
    over cells and `previous`, the marginal before the last update. Immutable, with the interface of
    estimation.belief.Belief (predict, update) and `hear` for an answer of the guard."""

    grid: Grid
    motion: MotionModel
    reliability: Reliability
    joint: np.ndarray
    previous: np.ndarray
    p: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        k = len(self.reliability.levels)
        joint = np.array(self.joint, dtype=np.float64)
        if joint.shape != (k, *self.grid.shape):
            raise ValueError(f"the joint must have shape {(k, *self.grid.shape)}, got {joint.shape}")
        joint.flags.writeable = False
        p = joint.sum(axis=0)
        p.flags.writeable = False
        previous = np.array(self.previous, dtype=np.float64)
        previous.flags.writeable = False
        object.__setattr__(self, "joint", joint)
        object.__setattr__(self, "p", p)
        object.__setattr__(self, "previous", previous)

    @classmethod
    def start(
        cls,
        grid: Grid,
        motion: MotionModel,
        p: np.ndarray | None = None,
        reliability: Reliability | None = None,
    ) -> TrustBelief:
        """The prior: the reliability's prior weights times the cell prior (uniform when None)."""
        reliability = reliability or Reliability()
        p0 = normalise(grid.feasible if p is None else p, grid.feasible)
        return cls(grid, motion, reliability, reliability.weights[:, None, None] * p0[None], p0)

    def predict(self, steps: int = 1) -> TrustBelief:
        predicted = self.motion.predict(self.joint, steps)
        return TrustBelief(self.grid, self.motion, self.reliability, predicted, predicted.sum(axis=0))

    def update(self, likelihood: np.ndarray | None) -> TrustBelief:
        """Fuse a measurement that does not depend on the guard (the camera); None: no measurement."""
        if likelihood is None:
            return self
        return TrustBelief(
            self.grid, self.motion, self.reliability, joint_update(self.joint, likelihood), self.p
        )

    def hear(self, model_p_yes: np.ndarray, answer: bool) -> TrustBelief:
        """Fuse the guard's answer to a question whose model likelihood of yes is `model_p_yes`."""
        lik = self.reliability.likelihood(model_p_yes, answer)
        return TrustBelief(self.grid, self.motion, self.reliability, joint_update(self.joint, lik), self.p)

    @property
    def weights(self) -> np.ndarray:
        """(K,) the posterior probability of each hypothesis."""
        return self.joint.sum(axis=(1, 2))

    def reliability_mean(self, human: HumanErrorModel) -> float:
        """The posterior mean probability that the guard's answer is right (see Reliability.accuracies)."""
        return float(self.weights @ self.reliability.accuracies(human))

    def answer_p_yes(self, model_p_yes: np.ndarray) -> np.ndarray:
        """(n, rows, cols) P(yes | x) of each question (model likelihoods (n, rows, cols)) with the
        hypothesis marginalised under the posterior at x: sum_k b(k, x) P_k(yes | x) / b(x). With it,
        belief * p_yes is exactly the joint's marginal after a yes (what a VOI on cells needs); cells
        without mass take the posterior weights."""
        m = np.asarray(model_p_yes, dtype=np.float64)
        w = self.weights
        mass = self.p
        safe = np.where(mass > 0.0, mass, 1.0)
        local = np.where(mass[None] > 0.0, self.joint / safe[None], w[:, None, None])  # P(k | x)
        levels = np.asarray(self.reliability.levels, dtype=np.float64)
        shifts = np.asarray(self.reliability.shifts, dtype=np.float64)
        if float(np.max(np.abs(levels) * np.abs(m - 0.5).max() + np.abs(shifts))) <= 0.5:  # none clips
            mean_level = np.tensordot(levels, local, axes=1)  # (rows, cols): E[c | x]
            p_yes = 0.5 + mean_level[None] * (m - 0.5)
            if np.any(shifts):  # E[d | x]; none in the default hypotheses
                p_yes += np.tensordot(shifts, local, axes=1)[None]
            return np.clip(p_yes, 0.0, 1.0)
        out = np.zeros(m.shape)
        for k, yes in enumerate(self.reliability.p_yes(m)):
            out += local[k][None] * yes
        return np.clip(out, 0.0, 1.0)
