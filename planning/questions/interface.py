"""A scheduler's answer (`Decision`), the interface every question scheduler has (`Scheduler`), and what a
scheduler's factory is given to build one (`SchedulerInputs`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from estimation.queries import Query, QuerySet
from planning.questions.context import SearchContext
from world.geometry import Pose

Predict = Callable[[np.ndarray], np.ndarray]
"""Motion prediction between two questions: (B, rows, cols) -> (B, rows, cols), linear, mass-preserving."""


@dataclass(frozen=True, eq=False)
class Decision:
    """The question to ask: the query, its index in the set and its VOI (NaN if not computed), in
    `voi_unit`: 'nats' (entropy VOI) or 's' (the decision VOI: seconds of search saved).

    `sequence` is the planned open-loop question sequence that starts with it (just `(index,)` at
    depth 1); `scores` holds the VOI of every question where the scheduler computed them. `goal`,
    from a scheduler that plans the cop's moves too, is where the cop drives next (world x, y).
    `also` are more questions asked at the same step (the `all-questions` reference asks them all).
    """

    query: Query
    index: int
    voi: float = math.nan
    sequence: tuple[int, ...] = ()
    scores: np.ndarray | None = field(default=None, repr=False)
    goal: tuple[float, float] | None = None
    voi_unit: str = "nats"
    also: tuple[int, ...] = ()


@runtime_checkable
class Scheduler(Protocol):
    """Chooses the next question on a belief (rows, cols); None means 'not worth asking'.

    `reset(rng)` starts a new episode with the scheduler's own generator (a scheduler without
    randomness ignores it); it must not rebuild anything costly."""

    def select(self, belief: np.ndarray) -> Decision | None: ...

    def reset(self, rng: np.random.Generator) -> None: ...


@dataclass(frozen=True, eq=False)
class SchedulerInputs:
    """What a scheduler factory may use. `search` is given in a scenario with a cop (the search
    episode), `truth` (the robber's pose now) only to a reference that its registry entry says reads
    the truth; `options` are a scheduler's own settings (the plan scheduler's `PlanSettings`).
    `stop` says whether the run was asked to stop (a stop signal): a long computation inside one
    decision polls it, a search then ends with what it has and an exact VOI gives up (`Stopped`)."""

    queries: QuerySet
    predict: Predict | None = None
    rng: np.random.Generator | None = None
    depth: int = 1
    cost: float | tuple[float, ...] = 0.0
    scene: str = ""  # the scene a learned scheduler must have been trained for
    model: str | None = None  # the learned scheduler's checkpoint file
    search: SearchContext | None = None  # the cop's side of the search, for schedulers that plan for it
    options: object | None = None  # the scheduler's own settings; None: its defaults
    truth: Callable[[], Pose] | None = None  # the robber's pose now: for references only
    stop: Callable[[], bool] | None = None  # True once the run is asked to stop
    # another registered scheduler by name, built from these same inputs (the registry sets it), for a
    # scheduler that hands its decisions over to another (the opening book to its base rule)
    build: Callable[[str], Scheduler] | None = None

    def search_of(self, who: str) -> SearchContext:
        """The search a scheduler reads the cop's side of; ValueError where there is no cop."""
        if self.search is None:
            raise ValueError(f"{who}: it needs a search scenario with a cop")
        return self.search

    def single_cost(self, who: str) -> float:
        """The one question cost of a scheduler that takes one for every question; ValueError else."""
        if not isinstance(self.cost, float | int):
            raise ValueError(f"{who} takes one question cost for every question")
        return float(self.cost)


SchedulerFactory = Callable[[SchedulerInputs], Scheduler]
