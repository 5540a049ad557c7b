"""The exact entropy VOI as a question scheduler (`exact`): the question whose best open-loop sequence of
T questions removes the most entropy, less its costs."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from estimation.queries import QuerySet
from planning.questions.interface import Decision, Predict, Scheduler, SchedulerInputs
from planning.voi.exact import ExactVOI, VOIResult

if TYPE_CHECKING:
    from estimation.motion import MotionModel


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
    stop: Callable[[], bool] | None = None  # the run was asked to stop: the VOI is given up (Stopped)
    costs: np.ndarray = field(init=False, repr=False)
    voi: Callable[[np.ndarray], VOIResult] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        costs = np.broadcast_to(np.asarray(self.cost, dtype=np.float64), (len(self.queries),)).copy()
        if not np.all(np.isfinite(costs)) or costs.min() < 0.0:
            raise ValueError("question costs must be finite and non-negative")
        costs.flags.writeable = False
        object.__setattr__(self, "costs", costs)
        voi = self.kernel or ExactVOI(
            self.queries, self.predict, self.depth, max_chunk_mb=self.max_chunk_mb, stop=self.stop
        )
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


BATCHED_FROM = 17  # questions: larger sets use the batched kernel; the paper's 16 keep planning.voi.exact's


def exact_kernel(
    queries: QuerySet, predict: Predict, motion: MotionModel, steps: int, depth: int
) -> Callable[[np.ndarray], VOIResult]:
    """The exact VOI of every question of `queries` at `depth`, `steps` motion steps between two
    questions: planning.voi.exact's kernel for the paper's 16 (every 16-question figure as measured), the
    batched one for more (each first question's score exact: it prunes only within a first
    question, `prune='per_question'`)."""
    if len(queries) < BATCHED_FROM:
        return ExactVOI(queries, predict, depth)
    from planning.voi.batched import BatchedVOI  # torch: on demand

    return BatchedVOI.for_motion(queries, motion, steps, depth, prune="per_question")


def make_exact(inputs: SchedulerInputs) -> Scheduler:
    """planning.voi.exact's kernel for up to 16 questions (every 16-question figure as measured); the batched,
    pruned one for more (the same values to float32 rounding), when the search's motion model is at
    hand and one cost applies to every question (the pruning bounds VOI, not VOI less unequal costs)."""
    kernel = None
    uniform = np.ndim(inputs.cost) == 0 or len(set(np.ravel(inputs.cost).tolist())) <= 1
    if len(inputs.queries) >= BATCHED_FROM and inputs.search is not None and uniform:
        from planning.voi.batched import BatchedVOI  # torch: on demand

        search = inputs.search
        kernel = BatchedVOI.for_motion(
            inputs.queries, search.motion, search.question_period, inputs.depth, stop=inputs.stop
        )
    return ExactVOIScheduler(
        inputs.queries, inputs.predict, inputs.depth, inputs.cost, kernel=kernel, stop=inputs.stop
    )
