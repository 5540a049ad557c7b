"""Expected time to find the robber along the cop's own sequence of goals, for many beliefs at once.

The cop's goal chooser drives to the goal of highest score (mass worth seeing there, discounted by
the travel to it), looks round, and chooses again on what is left. `SearchTour` plays that rule
forward on a fixed lattice of candidate goals: at each stop the mass the camera sees from there (all
round, with occlusion) is found, the rest carries on to the next stop. The expected time to find is

    J(b) = sum_k t_k m_k + (t_K + tail_s) m_rest,

t_k the arrival time at stop k (travel at the cop's speed plus a look round per stop), m_k the mass
first seen there and m_rest what no stop of the tour sees. J is homogeneous of degree one in the
belief and the tour's choices do not depend on its scale, so an unnormalised posterior b * L_a gives
P(a) J(b_a) directly. The robber's motion is folded in once, by the chooser's own spread of the belief.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from planning.questions.context import SearchContext


@dataclass(frozen=True)
class TourSettings:
    """The lattice of candidate goals and the tour played on it."""

    spacing: float = 1.0  # m between candidate goals
    headings: int = 6  # camera headings whose views make up a look round
    stops: int = 6  # stops of the tour
    look_s: float = 2.0  # s spent looking round at each stop
    tail_s: float = 30.0  # s after the last stop charged to mass no stop sees

    def __post_init__(self) -> None:
        if not self.spacing > 0.0 or self.headings < 1 or self.stops < 1:
            raise ValueError("a tour needs a positive spacing, at least one heading and one stop")
        if not (self.look_s >= 0.0 and self.tail_s >= 0.0):
            raise ValueError("look and tail times must be non-negative")


class SearchTour:
    """Candidate goals with what the camera sees from each and the travel between them, built once."""

    def __init__(self, context: SearchContext, settings: TourSettings | None = None) -> None:
        self.context = context
        self.settings = s = settings or TourSettings()
        grid, chooser = context.grid, context.chooser
        step = max(1, round(s.spacing / grid.resolution))
        lattice = np.zeros(grid.shape, dtype=bool)
        lattice[step // 2 :: step, step // 2 :: step] = True
        rows, cols = np.nonzero(lattice & chooser.goal_cells)
        self.points = np.array([grid.centre_of(int(r), int(c)) for r, c in zip(rows, cols, strict=True)])
        headings = np.linspace(-np.pi, np.pi, s.headings, endpoint=False)
        seen = np.zeros((len(self.points), grid.size), dtype=np.float32)
        for i, (x, y) in enumerate(self.points):
            view = np.zeros(grid.shape, dtype=bool)
            for h in headings:
                view |= context.camera.visibility((float(x), float(y), float(h)))
            seen[i] = view.ravel()
        self.seen = seen  # (C, cells): 1 where the look round from candidate c sees the cell
        # A sparse product: no BLAS threads (a dense one with two threads on a busy two-core machine
        # ran 150 times slower than one thread).
        self._seen_sparse = sparse.csr_array(seen)
        self.between = np.array(
            [context.planner.distances_from((float(x), float(y)))[rows, cols] for x, y in self.points]
        )  # (C, C) path lengths, inf where unreachable
        self._cells = (rows, cols)

    def spread(self, beliefs: np.ndarray) -> np.ndarray:
        """The chooser's spread of each belief (B, rows, cols): the robber's motion folded in."""
        return np.asarray(self.context.chooser.spread(np.asarray(beliefs, dtype=np.float64)))

    def expected_time(self, beliefs: np.ndarray, cop_xy: tuple[float, float] | None = None) -> np.ndarray:
        """(B,) J of each (unnormalised) belief (B, rows, cols) for the cop at `cop_xy` (default:
        where it stands now), in seconds times mass."""
        return self.expected_time_of_spread(self.spread(beliefs), cop_xy)

    def expected_time_of_spread(
        self, spread: np.ndarray, cop_xy: tuple[float, float] | None = None
    ) -> np.ndarray:
        """`expected_time` of beliefs already spread (`spread`)."""
        s, context = self.settings, self.context
        x, y = context.cop_pose()[:2] if cop_xy is None else cop_xy
        scale = context.chooser.settings.travel_scale
        left = np.asarray(spread, dtype=np.float32).reshape(len(spread), -1)
        total = left.sum(axis=1)
        travel = np.broadcast_to(
            context.planner.distances_from((x, y))[self._cells], (len(left), len(self.points))
        )
        clock = np.zeros(len(left))
        cost = np.zeros(len(left))
        found = np.zeros(len(left))
        batch = np.arange(len(left))
        for _ in range(s.stops):
            mass = (self._seen_sparse @ left.T).T  # (B, C): what a look round from each candidate finds
            score = mass * np.exp(-travel / scale)
            stop = np.argmax(score, axis=1)
            gained = mass[batch, stop].astype(np.float64)
            leg = travel[batch, stop]
            clock = clock + np.where(np.isfinite(leg), leg, 0.0) / context.cop_speed + s.look_s
            cost += clock * gained
            found += gained
            left = left * (1.0 - self.seen[stop])
            travel = self.between[stop]
        return cost + (clock + s.tail_s) * np.maximum(total - found, 0.0)


class HoldsTour:
    """For a scheduler that values questions on the cop's tour: the tour of its search context, built
    on first use (about 1 s) and kept for the episodes after."""

    context: SearchContext
    tour: SearchTour | None

    def _tour(self) -> SearchTour:
        if self.tour is None:
            self.tour = SearchTour(self.context)
        return self.tour


@dataclass(frozen=True)
class TourPlan:
    """The tour one belief gets: its stops (candidate indices), the clock at each (arrival plus the
    look round, s), and the mass first seen at each."""

    stops: tuple[int, ...]
    clock: tuple[float, ...]
    found: tuple[float, ...]


def tour_plan(tour: SearchTour, spread: np.ndarray, cop_xy: tuple[float, float]) -> TourPlan:
    """The tour `expected_time_of_spread` plays on one spread belief (rows, cols), stop by stop: the
    same greedy rule, so sum(clock * found) + (clock[-1] + tail) * rest is its J."""
    s, context = tour.settings, tour.context
    scale = context.chooser.settings.travel_scale
    left = np.asarray(spread, dtype=np.float32).reshape(1, -1)
    travel = context.planner.distances_from(cop_xy)[tour._cells]
    clock, stops, clocks, found = 0.0, [], [], []
    for _ in range(s.stops):
        mass = (tour._seen_sparse @ left.T).T[0]
        stop = int(np.argmax(mass * np.exp(-travel / scale)))
        leg = travel[stop]
        clock += (leg if np.isfinite(leg) else 0.0) / context.cop_speed + s.look_s
        stops.append(stop)
        clocks.append(clock)
        found.append(float(mass[stop]))
        left = left * (1.0 - tour.seen[stop])
        travel = tour.between[stop]
    return TourPlan(tuple(stops), tuple(clocks), tuple(found))


def tour_values(
    belief: np.ndarray,
    queries_p_yes: np.ndarray,
    tour: SearchTour,
    cop_xy: tuple[float, float] | None = None,
) -> np.ndarray:
    """(n_queries,) expected seconds-to-find saved by asking each question: J(b) - sum_a J(b * L_a),
    for the cop at `cop_xy` (default: where it stands now)."""
    return tour_costs(belief, queries_p_yes, tour, cop_xy)[1]


def tour_costs(
    belief: np.ndarray,
    queries_p_yes: np.ndarray,
    tour: SearchTour,
    cop_xy: tuple[float, float] | None = None,
) -> tuple[float, np.ndarray]:
    """J(b) and `tour_values`, from one spread and one set of travel distances."""
    b = np.asarray(belief, dtype=np.float64)
    # The spread is linear: spread(b * L_no) = spread(b) - spread(b * L_yes), one spread per question.
    seen = tour.spread(np.concatenate([b[None], b[None] * queries_p_yes]))
    j = tour.expected_time_of_spread(np.concatenate([seen, np.maximum(seen[:1] - seen[1:], 0.0)]), cop_xy)
    n = len(queries_p_yes)
    return float(j[0]), j[0] - j[1 : n + 1] - j[n + 1 :]
