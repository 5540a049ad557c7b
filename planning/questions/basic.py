"""The two simplest question schedulers: a uniformly random question (`random`) and none (`none`, the lone
robot)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimation.queries import QuerySet
from planning.questions.interface import Decision, Scheduler, SchedulerInputs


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


def make_random(inputs: SchedulerInputs) -> Scheduler:
    if inputs.rng is None:
        raise ValueError("the random scheduler needs a generator (SchedulerInputs.rng)")
    return RandomScheduler(inputs.queries, inputs.rng)


def make_none(inputs: SchedulerInputs) -> Scheduler:
    return NoneScheduler()
