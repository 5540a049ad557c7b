"""Cheap question baselines: each scores every question from the belief alone, in microseconds.

They are what a learned or planned scheduler must beat to earn its cost:

- `most-mass`: the question whose subject holds the most belief mass, E_b[s(x)] largest, s the
  question's subject map (`QuerySet.subject_maps`: a camera's patch, a room's semantic probability).
  Where every question shares its answer rates (Fleming's 16, one person's error model), P(yes) is the
  same rising function of that mass for every question, and the scores are E_b[P(yes | x)] itself.
- `uncertain`: the question whose answer is most uncertain, E_b[P(yes | x)] nearest 1/2 (for a
  binary answer with a fixed error model this is close to the most informative single question).
- `likely-room`: ask about the room with the most belief mass, then about the landmark with the most
  mass, in turn, skipping a subject of that kind already asked about in the current round (a round
  ends when every subject of the kind has been asked, or when no question of the kind is left).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from estimation.queries import QuerySet
from planning.questions.interface import Decision, Scheduler, SchedulerInputs

ROOM_RELATIONS = ("inside",)  # the questions about a room; every other relation is a landmark's


def p_yes_under(belief: np.ndarray, queries: QuerySet) -> np.ndarray:
    """(n_queries,) P(answer yes) under the belief: sum over cells of b(x) P(yes | x)."""
    b = np.asarray(belief, dtype=np.float64)
    return np.tensordot(queries.p_yes, b, axes=([1, 2], [0, 1]))


def most_mass_scores(belief: np.ndarray, queries: QuerySet) -> np.ndarray:
    """Higher for a question whose subject holds more belief mass (see the module docstring): the
    mass itself, or P(yes) where every question shares its answer rates (the same order, the very
    numbers the Fleming figures were measured with)."""
    low, high = queries.answer_rates()
    if np.all(low == low[0]) and np.all(high == high[0]) and high[0] > low[0]:
        return p_yes_under(belief, queries)
    b = np.asarray(belief, dtype=np.float64)
    return np.tensordot(queries.subject_maps(), b, axes=([1, 2], [0, 1]))


def uncertain_scores(belief: np.ndarray, queries: QuerySet) -> np.ndarray:
    """Higher for a question whose answer is less certain: -|P(yes) - 1/2|."""
    return -np.abs(p_yes_under(belief, queries) - 0.5)


def _decision(queries: QuerySet, index: int, scores: np.ndarray) -> Decision:
    return Decision(query=queries[index], index=index, sequence=(index,), scores=scores)


@dataclass(eq=False)
class MostMassScheduler:
    """Asks the question whose subject holds the most belief mass."""

    queries: QuerySet

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        scores = most_mass_scores(belief, self.queries)
        return _decision(self.queries, int(np.argmax(scores)), scores)


@dataclass(eq=False)
class UncertainScheduler:
    """Asks the question whose answer is most uncertain under the belief (P(yes) nearest 1/2)."""

    queries: QuerySet

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def select(self, belief: np.ndarray) -> Decision | None:
        scores = uncertain_scores(belief, self.queries)
        return _decision(self.queries, int(np.argmax(scores)), scores)


@dataclass(eq=False)
class LikelyRoomScheduler:
    """Room, then landmark, in turn: each time the subject of that kind with the most belief mass
    not yet asked about in this round (see the module docstring). A question set with one kind only
    (the grid world's cameras) asks the most massive subject not yet asked about in the round."""

    queries: QuerySet
    _kinds: tuple[np.ndarray, ...] = field(init=False, repr=False)
    _asked: set[int] = field(init=False, repr=False, default_factory=set)
    _turn: int = field(init=False, repr=False, default=0)

    def __post_init__(self) -> None:
        rooms = np.array([q.relation in ROOM_RELATIONS for q in self.queries])
        kinds = [np.flatnonzero(rooms), np.flatnonzero(~rooms)]
        self._kinds = tuple(k for k in kinds if k.size)

    def reset(self, rng: np.random.Generator) -> None:
        self._asked = set()
        self._turn = 0

    def select(self, belief: np.ndarray) -> Decision | None:
        kind = self._kinds[self._turn % len(self._kinds)]
        self._turn += 1
        open_ = [int(i) for i in kind if int(i) not in self._asked]
        if not open_:  # the round of this kind is over: start another
            self._asked -= {int(i) for i in kind}
            open_ = [int(i) for i in kind]
        scores = most_mass_scores(belief, self.queries)
        index = max(open_, key=lambda i: scores[i])
        self._asked.add(index)
        return _decision(self.queries, index, scores)


def make_most_mass(inputs: SchedulerInputs) -> Scheduler:
    return MostMassScheduler(inputs.queries)


def make_uncertain(inputs: SchedulerInputs) -> Scheduler:
    return UncertainScheduler(inputs.queries)


def make_likely_room(inputs: SchedulerInputs) -> Scheduler:
    return LikelyRoomScheduler(inputs.queries)
