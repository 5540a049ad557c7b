"""Question schedulers: which question to ask on a belief, or none; and the registry of them by name."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from estimation.queries import QuerySet
from planning.decisions import Decision, Scheduler
from planning.errors import ModelError
from planning.voi import ExactVOI, Predict, VOIResult

if TYPE_CHECKING:
    from estimation.motion import MotionModel
    from planning.amdp import AMDPPolicy
    from planning.capture_planning import PlanSettings
    from planning.context import SearchContext
    from planning.voimodel import CNNVOI


@dataclass(frozen=True, eq=False)
class ExactVOIScheduler:
    """Asks the question whose best open-loop sequence of `depth` questions has the highest net value.

    The net value of a sequence is its VOI minus the costs of its questions; nothing is asked when no
    sequence has a positive net value (with zero costs: when every VOI is zero). `cost` is one value for
    every question or one per question, in nats.
    """

    queries: QuerySet
    predict: Predict | None = None
    depth: int = 1
    cost: float | Sequence[float] = 0.0
    max_chunk_mb: float = 256.0
    kernel: Callable[[np.ndarray], VOIResult] | None = None  # another exact kernel (the batched one)
    costs: np.ndarray = field(init=False, repr=False)
    voi: Callable[[np.ndarray], VOIResult] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        costs = np.broadcast_to(np.asarray(self.cost, dtype=np.float64), (len(self.queries),)).copy()
        if not np.all(np.isfinite(costs)) or costs.min() < 0.0:
            raise ValueError("question costs must be finite and non-negative")
        costs.flags.writeable = False
        object.__setattr__(self, "costs", costs)
        voi = self.kernel or ExactVOI(self.queries, self.predict, self.depth, max_chunk_mb=self.max_chunk_mb)
        object.__setattr__(self, "voi", voi)

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def evaluate(self, belief: np.ndarray) -> VOIResult:
        """The exact VOI of every question and question sequence on this belief."""
        return self.voi(belief)

    def select(self, belief: np.ndarray) -> Decision | None:
        result = self.voi(belief)
        net = result.sequences.copy()
        for axis in range(net.ndim):
            net -= self.costs.reshape((-1,) + (1,) * (net.ndim - axis - 1))
        best = np.unravel_index(
            int(np.argmax(np.where(np.isnan(net), -np.inf, net))), net.shape
        )  # NaN: pruned
        if not net[best] > 0.0:
            return None
        index = int(best[0])
        return Decision(
            query=self.queries[index],
            index=index,
            voi=float(result.sequences[best]),
            sequence=tuple(int(i) for i in best),
            scores=result.per_question,
        )


class RandomScheduler:
    """Asks a uniformly random question every time, drawn from the generator it is given."""

    def __init__(self, queries: QuerySet, rng: np.random.Generator) -> None:
        self.queries = queries
        self.rng = rng

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def select(self, belief: np.ndarray) -> Decision | None:
        index = int(self.rng.integers(len(self.queries)))
        return Decision(query=self.queries[index], index=index, sequence=(index,))


@dataclass(frozen=True)
class NoneScheduler:
    """Never asks: the camera-only baseline."""

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        return None


@dataclass(frozen=True)
class OracleReference:
    """Not a question scheduler but the limit of every one: it never asks, and the episode sets the
    cop's belief to the robber's true cell at every step (`reveals_truth`), so the camera, the
    driving and the capture rule alone decide how soon a cop that knew everything catches it."""

    reveals_truth: bool = True

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        return None


@dataclass(frozen=True, eq=False)
class SchedulerInputs:
    """What a scheduler factory may use; learned schedulers add their own fields (with defaults)."""

    queries: QuerySet
    predict: Predict | None = None
    rng: np.random.Generator | None = None
    depth: int = 1
    cost: float | tuple[float, ...] = 0.0
    scene: str = ""  # the scene a learned scheduler must have been trained for
    model: str | None = None  # the learned scheduler's checkpoint file
    search: SearchContext | None = None  # the cop's side of the search, for schedulers that plan for it
    plan: PlanSettings | None = None  # the plan scheduler's settings; None: its defaults


BATCHED_FROM = 17  # questions: larger sets use the batched kernel; the paper's 16 keep planning.voi's


def exact_kernel(
    queries: QuerySet, predict: Predict, motion: MotionModel, steps: int, depth: int
) -> Callable[[np.ndarray], VOIResult]:
    """The exact VOI of every question of `queries` at `depth`, `steps` motion steps between two
    questions: planning.voi's kernel for the paper's 16 (every 16-question figure as measured), the
    batched one for more (each first question's score exact: it prunes only within a first
    question, `prune='per_question'`)."""
    if len(queries) < BATCHED_FROM:
        return ExactVOI(queries, predict, depth)
    from planning.voi_batched import BatchedVOI  # torch: on demand

    return BatchedVOI.for_motion(queries, motion, steps, depth, prune="per_question")


def _exact(inputs: SchedulerInputs) -> Scheduler:
    """planning.voi's kernel for up to 16 questions (every 16-question figure as measured); the batched,
    pruned one for more (the same values to float32 rounding), when the search's motion model is at
    hand and one cost applies to every question (the pruning bounds VOI, not VOI less unequal costs)."""
    kernel = None
    uniform = np.ndim(inputs.cost) == 0 or len(set(np.ravel(inputs.cost).tolist())) <= 1
    if len(inputs.queries) >= BATCHED_FROM and inputs.search is not None and uniform:
        from planning.voi_batched import BatchedVOI  # torch: on demand

        search = inputs.search
        kernel = BatchedVOI.for_motion(inputs.queries, search.motion, search.question_period, inputs.depth)
    return ExactVOIScheduler(inputs.queries, inputs.predict, inputs.depth, inputs.cost, kernel=kernel)


def _random(inputs: SchedulerInputs) -> Scheduler:
    if inputs.rng is None:
        raise ValueError("the random scheduler needs a generator (SchedulerInputs.rng)")
    return RandomScheduler(inputs.queries, inputs.rng)


def _none(inputs: SchedulerInputs) -> Scheduler:
    return NoneScheduler()


@dataclass(eq=False)
class CNNScheduler:
    """Asks the question the network scores highest. With the reward or regression formulation the
    score is an estimated VOI, so nothing is asked when no question's estimate exceeds `cost`; the
    policy formulation gives preferences only and always asks."""

    queries: QuerySet
    estimator: CNNVOI
    cost: float = 0.0

    def reset(self, rng: np.random.Generator) -> None:
        pass

    # the cop's side of the search: a network trained on decision VOI reads the cop's reach from it
    search: SearchContext | None = None

    def select(self, belief: np.ndarray) -> Decision | None:
        if self.search is None:
            scores = self.estimator.scores(belief)
        else:
            reach = self.search.chooser.reach(self.search.cop_pose()[:2])
            scores = self.estimator.scores(belief, reach)
        index = int(np.argmax(scores))
        policy = self.estimator.model.config.formulation == "policy"
        if not policy and not scores[index] > self.cost:
            return None
        voi = math.nan if policy else float(scores[index])
        unit = "s" if self.estimator.model.config.labels == "decision" else "nats"  # seconds saved, or nats
        return Decision(
            query=self.queries[index], index=index, voi=voi, sequence=(index,), scores=scores, voi_unit=unit
        )


def _search_of(inputs: SchedulerInputs, who: str) -> SearchContext:
    """The search a scheduler reads the cop's side of; ValueError where there is no cop."""
    if inputs.search is None:
        raise ValueError(f"{who}: it needs a search scenario with a cop")
    return inputs.search


def _oracle(inputs: SchedulerInputs) -> Scheduler:
    _search_of(inputs, "the oracle is a reference cop")
    return OracleReference()


def _cnn(inputs: SchedulerInputs, labels: str = "entropy") -> Scheduler:
    """The deep VOI estimator: `labels` 'entropy' (the paper's, `cnn`, at the horizon's depth) or
    'decision' (`cnn-decision`: trained on decision VOI, it reads the cop's reach as well)."""
    from planning.voimodel import CNNVOI, load_checkpoint  # torch: on demand

    name = "cnn" if labels == "entropy" else "cnn-decision"
    search = None if labels == "entropy" else _search_of(inputs, f"the {name} scheduler")
    if inputs.model is None:
        raise ModelError(f"the {name} scheduler needs a model file (SchedulerInputs.model)")
    if not isinstance(inputs.cost, float | int):
        raise ValueError(f"the {name} scheduler takes one question cost for every question")
    model = load_checkpoint(inputs.model)
    if model.config.labels != labels:
        other = "cnn-decision" if model.config.labels == "decision" else "cnn"
        raise ModelError(
            f"the model {inputs.model} was trained on {model.config.labels} VOI: "
            f"it is the {other} scheduler's, not the {name} scheduler's"
        )
    grid_shape = (int(inputs.queries.p_yes.shape[1]), int(inputs.queries.p_yes.shape[2]))
    depth = inputs.depth if labels == "entropy" else model.config.depth  # decision VOI has no horizon
    model.check_fits(inputs.scene, grid_shape, tuple(inputs.queries.texts), depth)
    if model.config.formulation == "policy" and float(inputs.cost) > 0.0:
        raise ModelError(
            f"the model {inputs.model} is a policy network: it has no VOI to weigh a question cost against"
        )
    return CNNScheduler(inputs.queries, CNNVOI(model), float(inputs.cost), search)


@dataclass(eq=False)
class AMDPScheduler:
    """Asks the camera (question) the AMDP's stationary policy gives the belief's feature state (the
    paper's MAP cell and entropy bin, or the stronger AMDP's masses on the cameras' patches)."""

    queries: QuerySet
    policy: AMDPPolicy

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        index = self.policy.action(belief)
        return Decision(query=self.queries[index], index=index, sequence=(index,))


def _amdp(inputs: SchedulerInputs) -> Scheduler:
    from planning.amdp import PolicyError, load_policy

    if inputs.model is None:
        raise ModelError("the amdp scheduler needs a policy file (SchedulerInputs.model)")
    n_cells = int(inputs.queries.p_yes.shape[1] * inputs.queries.p_yes.shape[2])
    try:
        policy = load_policy(inputs.model, n_cells, len(inputs.queries), inputs.queries.subject_maps())
    except PolicyError as err:
        raise ModelError(str(err)) from None
    made_for = policy.metadata.get("scene")
    if inputs.scene and made_for != inputs.scene:
        raise ModelError(
            f"the AMDP policy {inputs.model} was made for scene {made_for!r}, not {inputs.scene!r}"
        )
    return AMDPScheduler(inputs.queries, policy)


def _most_mass(inputs: SchedulerInputs) -> Scheduler:
    from planning.baselines import MostMassScheduler

    return MostMassScheduler(inputs.queries)


def _uncertain(inputs: SchedulerInputs) -> Scheduler:
    from planning.baselines import UncertainScheduler

    return UncertainScheduler(inputs.queries)


def _likely_room(inputs: SchedulerInputs) -> Scheduler:
    from planning.baselines import LikelyRoomScheduler

    return LikelyRoomScheduler(inputs.queries)


def _decision(inputs: SchedulerInputs, utility: str = "tour") -> Scheduler:
    from planning.decision_voi import DecisionVOIScheduler

    search = _search_of(inputs, "the decision scheduler values a question by the cop's next move")
    if not isinstance(inputs.cost, float | int):
        raise ValueError("the decision scheduler takes one question cost for every question")
    return DecisionVOIScheduler(inputs.queries, search, float(inputs.cost), utility)


def _plan(inputs: SchedulerInputs) -> Scheduler:
    from planning.capture_planning import PlanScheduler

    search = _search_of(inputs, "the plan scheduler plans the cop's moves")
    return PlanScheduler(inputs.queries, search, inputs.plan)


SchedulerFactory = Callable[[SchedulerInputs], Scheduler]

# The schedulers whose choice depends on the look-ahead depth T (--horizon); the others ignore it.
HORIZON_SCHEDULERS = frozenset({"exact", "cnn"})


def scheduler_label(name: str, depth: int) -> str:
    """'cnn (T=3)' for a scheduler that looks T questions ahead, else just its name."""
    return f"{name} (T={depth})" if name in HORIZON_SCHEDULERS else name


SCHEDULERS: dict[str, SchedulerFactory] = {
    "exact": _exact,
    "random": _random,
    "none": _none,
    "oracle": _oracle,
    "cnn": _cnn,
    "cnn-decision": functools.partial(_cnn, labels="decision"),
    "amdp": _amdp,
    "most-mass": _most_mass,
    "uncertain": _uncertain,
    "likely-room": _likely_room,
    "decision": _decision,
    "decision-goal": functools.partial(_decision, utility="goal"),
    "plan": _plan,
}


NETWORK_SCHEDULERS = ("cnn", "cnn-decision")  # schedulers that score questions with a trained network


def make_scheduler(name: str, inputs: SchedulerInputs) -> Scheduler:
    """The scheduler registered under `name`, built from `inputs`."""
    try:
        factory = SCHEDULERS[name]
    except KeyError:
        raise ValueError(f"unknown scheduler {name!r}; known: {', '.join(sorted(SCHEDULERS))}") from None
    return factory(inputs)
