"""Decision VOI two questions deep: what a question asked now is worth when another will be asked a
question period later (expectimax over both answers, the cop's tour re-planned on each).

The depth-1 decision VOI (planning/voi/decision.py) values a question as if it were the last: the
seconds its answer saves the cop's tour, J(b) - sum_a J(b L_a). Here the cop follows the tour of
the posterior u = b L_a (unnormalised, mass P(a)) for one period T of n_q steps: the mass its stops
see before T is found when they see it; at T the cop stands somewhere along its tour, the rest of
the belief has moved n_q steps (the motion model), and the best second question is asked there:

    C(u) = sum_{stops done by T} t_k m_k + T |r| + min(J_p(r'), min_q' sum_a' J_p(r' L_a')),

r the mass no finished stop saw, r' it predicted over the period, p the cop's position at T. The
value of asking q now is C(b) - sum_a C(b L_a): the seconds saved against asking nothing now and the
best question next period. Only the `candidates` best questions by depth-1 value are looked ahead;
the others keep their depth-1 value, scaled onto the look-ahead's by the candidates' best ratio, so
they rank below every candidate worth more.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from estimation.queries import QuerySet
from planning.questions.context import SearchContext
from planning.questions.interface import Decision, Scheduler, SchedulerInputs
from planning.voi.decision import seconds_decision
from planning.voi.tour import HoldsTour, SearchTour, tour_costs, tour_plan, tour_values


@dataclass(frozen=True)
class LookaheadSettings:
    """How much is looked ahead."""

    candidates: int = 12  # first questions looked ahead (the best by depth-1 decision VOI)
    second: int = 24  # second questions considered (the best by depth-1 decision VOI now)

    def __post_init__(self) -> None:
        if self.candidates < 1 or self.second < 1:
            raise ValueError("the look-ahead needs at least one first and one second question")


class Lookahead:
    """The two-question value of every question on a belief for the cop where it stands now."""

    def __init__(
        self, queries: QuerySet, tour: SearchTour, settings: LookaheadSettings | None = None
    ) -> None:
        self.queries = queries
        self.tour = tour
        self.context = tour.context
        self.settings = settings or LookaheadSettings()

    @property
    def period_s(self) -> float:
        return self.context.question_period * self.context.step_s

    def position_at(
        self, cop_xy: tuple[float, float], stops: tuple[int, ...], clock: float
    ) -> tuple[float, float]:
        """Where the cop stands `clock` s into its tour of `stops` (travel at the cop's speed along
        planned paths, a look round at each stop)."""
        ctx, look = self.context, self.tour.settings.look_s
        t, here = 0.0, cop_xy
        for stop in stops:
            there = (float(self.tour.points[stop][0]), float(self.tour.points[stop][1]))
            path = ctx.planner.plan(here, there)
            if path is None:
                return here
            lengths = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
            leg_s = float(lengths[-1]) / ctx.cop_speed
            if t + leg_s >= clock:
                s = (clock - t) * ctx.cop_speed
                return float(np.interp(s, lengths, path[:, 0])), float(np.interp(s, lengths, path[:, 1]))
            t += leg_s + look
            here = there
            if t >= clock:
                return here
        return here

    def branch_cost(self, u: np.ndarray, cop_xy: tuple[float, float], second: np.ndarray) -> float:
        """C(u) of the module docstring: expected seconds to find (times mass) of an unnormalised
        posterior when the cop tours it for a period and then asks the best of the `second`
        questions (indices)."""
        mass = float(u.sum())
        if mass <= 0.0:
            return 0.0
        tour, period = self.tour, self.period_s
        plan = tour_plan(tour, tour.spread(u[None])[0], cop_xy)
        cost, seen = 0.0, np.zeros(u.size, dtype=bool)
        for stop, clock, found in zip(plan.stops, plan.clock, plan.found, strict=True):
            if clock > period:
                break
            cost += clock * found
            seen |= tour.seen[stop] > 0.0
        rest = u * ~seen.reshape(u.shape)
        left = float(rest.sum())
        if left <= 0.0:
            return cost
        position = self.position_at(cop_xy, plan.stops, period)
        moved = self.context.motion.predict(rest / left, self.context.question_period) * left
        j_now, saved = tour_costs(moved, self.queries.p_yes[second], tour, position)
        return cost + period * left + j_now - max(float(saved.max()), 0.0)

    def values(self, belief: np.ndarray, cop_xy: tuple[float, float] | None = None) -> np.ndarray:
        """(n_queries,) seconds saved by asking each question now (see the module docstring), for
        the cop at `cop_xy` (default: where it stands now)."""
        b = np.asarray(belief, dtype=np.float64)
        if cop_xy is None:
            x, y, _ = self.context.cop_pose()
            cop_xy = (x, y)
        first = tour_values(b, self.queries.p_yes, self.tour, cop_xy)
        order = np.argsort(-first, kind="stable")
        chosen, second = order[: self.settings.candidates], order[: self.settings.second]
        base = self.branch_cost(b, cop_xy, second)
        deep = np.array(
            [
                base
                - self.branch_cost(b * p, cop_xy, second)
                - self.branch_cost(b * (1.0 - p), cop_xy, second)
                for p in self.queries.p_yes[chosen]
            ]
        )
        top = float(first[chosen].max())
        scale = float(deep.max()) / top if top > 0.0 and deep.max() > 0.0 else 1.0
        values = np.minimum(first * scale, deep.min() - 1e-6) if len(first) > len(chosen) else first.copy()
        values[chosen] = deep
        return values


@dataclass(eq=False)
class LookaheadScheduler(HoldsTour):
    """Asks the question of highest two-question value; with a `cost` (s) nothing unless some
    question's value exceeds it."""

    queries: QuerySet
    context: SearchContext
    cost: float = 0.0
    settings: LookaheadSettings = field(default_factory=LookaheadSettings)
    last_values: np.ndarray | None = field(default=None, repr=False)
    tour: SearchTour | None = field(default=None, repr=False)
    _last_key: tuple | None = field(default=None, repr=False)

    def reset(self, rng: np.random.Generator) -> None:
        """A new episode; the first one builds the tour (about 1 s), before the episode's clock runs."""
        self.last_values, self._last_key = None, None
        self._tour()

    def values(self, belief: np.ndarray) -> np.ndarray:
        """The two-question value of every question where the cop stands now; the last belief's are
        kept, so that a caller that reads them (the dataset's labels) and then asks for the decision
        on the same belief pays once."""
        pose = tuple(self.context.cop_pose())
        kept = self._last_key
        if kept is None or kept[0] is not belief or kept[1] != pose or self.last_values is None:
            self.last_values = Lookahead(self.queries, self._tour(), self.settings).values(belief)
            self._last_key = (belief, pose)  # the array itself: held, so never mistaken for another
        return self.last_values

    def select(self, belief: np.ndarray) -> Decision | None:
        return seconds_decision(self.values(belief), belief, self.queries, self.cost)


def make_lookahead(inputs: SchedulerInputs) -> Scheduler:
    search = inputs.search_of("the lookahead scheduler values a question by the cop's next moves")
    settings = inputs.options if isinstance(inputs.options, LookaheadSettings) else LookaheadSettings()
    return LookaheadScheduler(inputs.queries, search, inputs.single_cost("the lookahead scheduler"), settings)
