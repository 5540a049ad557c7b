"""References: cops that read the truth, to bound what question policies can do; never question policies.

- `oracle`: the cop's belief is the robber's true cell at every step and the cop drives to
  intercept it (planning/motion/intercept.py); it asks nothing. The lower bound of every row.
- `all-questions`: the guard answers every question of the set every period.
- `clairvoyant`: one question a period, the one whose truthful answer (yes where the guard's
  P(yes) at the robber's true cell exceeds 1/2) puts the most belief within `radius` of the robber;
  the same guard answers it, errors and all.

Their rules are fixed: they are where the table stands against, not policies to tune.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from estimation.queries import QuerySet
from planning.questions.interface import Decision, Scheduler, SchedulerInputs
from world.geometry import Pose

CLAIRVOYANT_RADIUS = 1.5  # m around the robber's true position


@dataclass(frozen=True)
class OracleReference:
    """Not a question scheduler but the limit of every one: it never asks, and the episode sets the
    cop's belief to the robber's true cell at every step (`reveals_truth`) and gives the cop that
    intercepts it (`intercepts`), so the camera, the driving and the capture rule alone decide how
    soon a cop that knew everything catches it."""

    reveals_truth: bool = True
    intercepts: bool = True

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        return None


@dataclass(frozen=True, eq=False)
class AllQuestions:
    """Every question of the set, every period: one decision that asks them all (`Decision.also`)."""

    queries: QuerySet

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        rest = tuple(range(1, len(self.queries)))
        return Decision(query=self.queries[0], index=0, sequence=(0,), also=rest)


@dataclass(eq=False)
class Clairvoyant:
    """The question whose truthful answer at the robber's true position `truth()` leaves the most
    belief within `radius` m of it (ties: the first in the set)."""

    queries: QuerySet
    truth: Callable[[], Pose]
    centres: np.ndarray  # (rows, cols, 2) the grid's cell centres
    radius: float = CLAIRVOYANT_RADIUS

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def near_truth(self) -> np.ndarray:
        """(rows, cols) True for the cells within `radius` of the robber."""
        x, y, _ = self.truth()
        return np.hypot(self.centres[..., 0] - x, self.centres[..., 1] - y) <= self.radius

    def truth_cell(self) -> tuple[int, int]:
        """The cell whose centre is nearest the robber."""
        x, y, _ = self.truth()
        d = np.hypot(self.centres[..., 0] - x, self.centres[..., 1] - y)
        row, col = np.unravel_index(int(np.argmin(d)), d.shape)
        return int(row), int(col)

    def masses(self, belief: np.ndarray) -> np.ndarray:
        """(n_queries,) the posterior mass within `radius` of the robber after each question's truthful
        answer."""
        b = np.asarray(belief, dtype=np.float64)
        p_yes = self.queries.p_yes
        row, col = self.truth_cell()
        likelihood = np.where((p_yes[:, row, col] > 0.5)[:, None, None], p_yes, 1.0 - p_yes)
        posterior = b[None] * likelihood
        total = posterior.sum(axis=(1, 2))
        near = (posterior * self.near_truth()[None]).sum(axis=(1, 2))
        return np.where(total > 0.0, near / np.where(total > 0.0, total, 1.0), 0.0)

    def select(self, belief: np.ndarray) -> Decision | None:
        masses = self.masses(belief)
        index = int(np.argmax(masses))
        return Decision(
            query=self.queries[index], index=index, voi=math.nan, sequence=(index,), scores=masses
        )


def _truth(inputs: SchedulerInputs, who: str) -> Callable[[], Pose]:
    inputs.search_of(who)
    if inputs.truth is None:
        raise ValueError(f"{who}: it reads the robber's true pose (SchedulerInputs.truth)")
    return inputs.truth


def make_oracle(inputs: SchedulerInputs) -> Scheduler:
    inputs.search_of("the oracle is a reference cop")
    return OracleReference()


def make_all_questions(inputs: SchedulerInputs) -> Scheduler:
    inputs.search_of("all-questions is a reference cop")
    return AllQuestions(inputs.queries)


def make_clairvoyant(inputs: SchedulerInputs) -> Scheduler:
    truth = _truth(inputs, "the clairvoyant is a reference cop")
    search = inputs.search_of("the clairvoyant is a reference cop")
    return Clairvoyant(inputs.queries, truth, search.grid.centres())
