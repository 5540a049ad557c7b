"""The decision-theoretic value of a question: how much its answer improves what the cop does.

Two utilities of the cop's decision, both under its own goal chooser re-planned on each answer:

- `tour` (the `decision` scheduler): the expected time to find the robber along the cop's sequence
  of goals (planning/voi/tour.py); a question is worth the expected seconds its answer saves,
  J(b) - sum_a P(a) J(b_a).
- `goal` (the `decision-goal` scheduler): the score of the next goal alone, below.

The paper values a question by the entropy it removes from the whole belief; a question that sharpens
the belief where it changes nothing the cop does is worth nothing to the search. For the next goal
alone: the cop's goal chooser scores a goal g on a belief b as U(g; b) = sum_x b(x) w(g, x) (spread
mass worth seeing from g, discounted by the travel to it: planning/motion/goals.py), and the cop drives
to the best goal.
The value of asking q is the expected gain of choosing the goal after hearing the answer rather than
before:

    DVOI(q) = sum_a P(a) max_g U(g; b_a) - max_g U(g; b) = sum_a max_g U(g; b * L_a) - max_g U(g; b),

the second form because U is linear in the belief and P(a) b_a = b * L_a (unnormalised), with
L_yes = p_yes(q) and L_no = 1 - p_yes(q). It is never negative (the max of a sum is at most the sum
of the maxes) and zero exactly when no answer would move the cop's choice. By linearity one spread of
b * p_yes(q) per question gives both answers: spread(b * L_no) = spread(b) - spread(b * L_yes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from estimation.queries import QuerySet
from planning.questions.baselines import uncertain_scores
from planning.questions.context import SearchContext
from planning.questions.interface import Decision, Scheduler, SchedulerInputs
from planning.voi.tour import HoldsTour, SearchTour, tour_values

# Where every question leaves the cop's choice unchanged (all values zero), the ranking falls back
# to the most uncertain answer; the tie-break is scaled far below any value that moves a goal.
TIE_BREAK = 1e-9


def decision_values(belief: np.ndarray, queries: QuerySet, context: SearchContext) -> np.ndarray:
    """(n_queries,) DVOI of every question on `belief` for the cop where it stands now (units of the
    goal chooser's score: belief mass worth seeing, discounted by travel)."""
    b = np.asarray(belief, dtype=np.float64)
    x, y, _ = context.cop_pose()
    reach = context.chooser.reach((x, y))
    spread = context.chooser.spread
    seen = np.asarray(spread(b), dtype=np.float64)
    seen_yes = np.asarray(spread(b[None] * queries.p_yes), dtype=np.float64)
    base = float((seen * reach).max())
    yes = (seen_yes * reach).max(axis=(1, 2))
    no = ((seen[None] - seen_yes) * reach).max(axis=(1, 2))
    return np.maximum(yes + no - base, 0.0)  # >= 0 in exact arithmetic; clip rounding below zero


UTILITIES = ("tour", "goal")


@dataclass(eq=False)
class DecisionVOIScheduler(HoldsTour):
    """Asks the question of highest decision VOI under `utility` (see the module docstring), ties
    broken by the most uncertain answer. With a `cost` (in the utility's units: seconds for `tour`,
    the chooser's score for `goal`) nothing is asked unless some question's value exceeds it; with
    none it always asks."""

    queries: QuerySet
    context: SearchContext
    cost: float = 0.0
    utility: str = "tour"
    last_values: np.ndarray | None = field(default=None, repr=False)
    tour: SearchTour | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.utility not in UTILITIES:
            raise ValueError(f"unknown decision utility {self.utility!r}; known: {', '.join(UTILITIES)}")

    def reset(self, rng: np.random.Generator) -> None:
        """A new episode; the first one builds the tour (about 1 s), before the episode's clock runs."""
        self.last_values = None
        if self.utility == "tour":
            self._tour()

    def values(self, belief: np.ndarray) -> np.ndarray:
        """(n_queries,) the decision VOI of every question on this belief."""
        if self.utility == "tour":
            return np.maximum(tour_values(belief, self.queries.p_yes, self._tour()), 0.0)
        return decision_values(belief, self.queries, self.context)

    def select(self, belief: np.ndarray) -> Decision | None:
        values = self.values(belief)
        self.last_values = values
        return seconds_decision(values, belief, self.queries, self.cost)


def seconds_decision(
    values: np.ndarray, belief: np.ndarray, queries: QuerySet, cost: float
) -> Decision | None:
    """The question of highest value in seconds saved, ties broken by the most uncertain answer; with
    a `cost`, none unless some value exceeds it."""
    if cost > 0.0 and not values.max() > cost:
        return None
    index = int(np.argmax(values + TIE_BREAK * uncertain_scores(belief, queries)))
    voi = float(values[index]) if values[index] > 0.0 else math.nan
    return Decision(
        query=queries[index], index=index, voi=voi, sequence=(index,), scores=values, voi_unit="s"
    )


def make_tour(inputs: SchedulerInputs, utility: str = "tour") -> Scheduler:
    """The `decision` scheduler (the tour's seconds saved); `make_goal`: `decision-goal`."""
    search = inputs.search_of("the decision scheduler values a question by the cop's next move")
    return DecisionVOIScheduler(inputs.queries, search, inputs.single_cost("the decision scheduler"), utility)


def make_goal(inputs: SchedulerInputs) -> Scheduler:
    return make_tour(inputs, utility="goal")
