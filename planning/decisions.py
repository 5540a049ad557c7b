"""A scheduler's answer (`Decision`) and the interface every question scheduler has (`Scheduler`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from estimation.queries import Query


@dataclass(frozen=True, eq=False)
class Decision:
    """The question to ask: the query, its index in the set and its VOI (NaN if not computed), in
    `voi_unit`: 'nats' (entropy VOI) or 's' (the decision VOI: seconds of search saved).

    `sequence` is the planned open-loop question sequence that starts with it (just `(index,)` at
    depth 1); `scores` holds the VOI of every question where the scheduler computed them. `goal`,
    from a scheduler that plans the cop's moves too, is where the cop drives next (world x, y).
    """

    query: Query
    index: int
    voi: float = math.nan
    sequence: tuple[int, ...] = ()
    scores: np.ndarray | None = field(default=None, repr=False)
    goal: tuple[float, float] | None = None
    voi_unit: str = "nats"


@runtime_checkable
class Scheduler(Protocol):
    """Chooses the next question on a belief (rows, cols); None means 'not worth asking'.

    `reset(rng)` starts a new episode with the scheduler's own generator (a scheduler without
    randomness ignores it); it must not rebuild anything costly."""

    def select(self, belief: np.ndarray) -> Decision | None: ...

    def reset(self, rng: np.random.Generator) -> None: ...
