"""The search as a problem for the belief planner: the cop's next goal and question, for the capture."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from estimation.camera import CameraSensor
from estimation.motion import MotionModel
from planning.planners.pomcp import MCTSSettings, Outcome

RESERVE_S = 0.03  # s of a decision's budget kept back from the search (with 0.015: p95 4 ms over)
# A decision step is a second of simulated time and the default search 0.5 s: a minute a decision makes
# a 400-step run take hours. A simulation costs about half a millisecond (900 to 1,450 fill the default
# budget), so 100,000 are most of a minute a decision, and the tree keeps a node for each.
MAX_BUDGET_S = 60.0
MAX_SIMULATIONS = 100_000
State = tuple[int, int, int]  # the robber's cell, the cop's cell (row-major indices), the depth


@dataclass(frozen=True)
class PlanSettings:
    """The `plan` scheduler's settings. A decision runs Monte-Carlo tree search for `budget_s`
    seconds of wall time or `simulations` simulations, whichever ends first (None: no such limit;
    set only `simulations` for a deterministic search: one seed, one run). The tree is `horizon`
    question periods deep; an action is one of `goals` candidate goals (the best cells of the cop's
    own goal scores, at least `goal_separation` m apart, and the goal planned last) with one of the
    `questions` questions whose answers are most uncertain (P(yes) nearest 1/2), and at the root
    also the cop's own choice on the posterior (no goal named). The search's best action is taken
    only if its value beats the default action's (the most uncertain question, the cop's own
    goal) by more than `margin` decision steps and by `confidence` standard errors of the
    difference: the values of a few hundred simulations are noisy, and the best of 24 noisy means
    is biased upward.
    `exploration` is the UCB1 constant in decision steps; at the horizon the rest of the search is
    valued at `leaf_weight` times the steps the cop needs to drive to the robber."""

    budget_s: float | None = 0.5
    simulations: int | None = None
    horizon: int = 3
    goals: int = 5
    questions: int = 4
    goal_separation: float = 1.5  # m
    exploration: float = 10.0  # decision steps
    leaf_weight: float = 1.5
    margin: float = 5.0  # decision steps the best action must gain over the default (seeds 100-119)
    confidence: float = 2.0  # ... and standard errors of that gain

    def __post_init__(self) -> None:
        try:
            self.mcts()  # the search's own checks: a budget or a count, both positive, and the depth
        except ValueError as err:
            raise ValueError(f"plan scheduler: {err}") from None
        if self.budget_s is not None and self.budget_s > MAX_BUDGET_S:
            raise ValueError(
                f"plan scheduler: the time budget must be at most {MAX_BUDGET_S:g} s a decision (a decision "
                f"step is 1 s of simulated time; a minute each makes a run of hours), got {self.budget_s:g}"
            )
        if self.simulations is not None and self.simulations > MAX_SIMULATIONS:
            raise ValueError(
                f"plan scheduler: at most {MAX_SIMULATIONS:,} simulations a decision (about half a "
                f"millisecond each, and a tree node kept for each), got {self.simulations}"
            )
        if self.goals < 1 or self.questions < 1:
            raise ValueError(
                f"need at least one goal and one question, got {self.goals} and {self.questions}"
            )
        if not (math.isfinite(self.goal_separation) and self.goal_separation >= 0.0):
            raise ValueError(f"the goal separation must be non-negative, got {self.goal_separation}")
        if not (math.isfinite(self.confidence) and self.confidence >= 0.0):
            raise ValueError(f"the confidence must be a non-negative number, got {self.confidence}")
        if not (math.isfinite(self.margin) and self.margin >= 0.0):
            raise ValueError(f"the margin must be a non-negative number of steps, got {self.margin}")
        if not (math.isfinite(self.leaf_weight) and self.leaf_weight >= 0.0):
            raise ValueError(f"the leaf weight must be a non-negative number, got {self.leaf_weight}")

    def mcts(self) -> MCTSSettings:
        return MCTSSettings(
            simulations=self.simulations,
            budget_s=self.budget_s,
            depth=self.horizon,
            exploration=self.exploration,
        )


class TransitionSampler:
    """Draws the robber's next cell from the motion model's transition column with one uniform number:
    the column-stochastic matrix laid out as one increasing array of cumulative sums, column j's
    over (j, j + 1], so a draw is a single binary search."""

    def __init__(self, motion: MotionModel) -> None:
        t = motion.transition.tocsc()
        t.sort_indices()
        counts = np.diff(t.indptr)
        cells = np.repeat(np.arange(t.shape[1]), counts)
        totals = np.bincount(cells, weights=t.data, minlength=t.shape[1])
        running = np.cumsum(t.data / totals[cells])
        before = np.concatenate([[0.0], running])[t.indptr[:-1]]  # the running sum before each column
        within = running - before[cells]
        within[t.indptr[1:][counts > 0] - 1] = 1.0  # exactly 1 at each column's end
        self.cumulative = cells + within
        self.targets = t.indices.astype(np.int64)
        self.indptr = t.indptr

    def probabilities(self, cell: int) -> tuple[np.ndarray, np.ndarray]:
        """The cells a draw from `cell` can give and the probability of each (its interval's width)."""
        lo, hi = self.indptr[cell], self.indptr[cell + 1]
        return self.targets[lo:hi], np.diff(np.concatenate([[float(cell)], self.cumulative[lo:hi]]))

    def next(self, cell: int, u: float) -> int:
        """The next cell from `cell` for a uniform draw `u` in [0, 1)."""
        position = int(np.searchsorted(self.cumulative, cell + u, side="right"))
        # cell + u can round up to cell + 1 (u within 1e-12 of 1): stay in the column
        return int(self.targets[min(position, int(self.indptr[cell + 1]) - 1)])


@dataclass(frozen=True, eq=False)
class CameraAbstraction:
    """The cop camera as the planner models it, from the cop's cell centre: the robber is seen when
    its cell centre lies within `sight_range` m, in line of sight (no cell of the camera's occupancy
    map on the segment, sampled every half cell) and inside the horizontal field of view about the
    cop's heading (any heading when the cop stands at its goal: it looks round there). Detection
    noise and false alarms are left out."""

    camera: CameraSensor
    sight_range: float
    half_fov: float
    centres: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "centres", self.camera.grid.centres().reshape(-1, 2))

    @classmethod
    def of(cls, camera: CameraSensor) -> CameraAbstraction:
        return cls(camera, camera.model.max_range, camera.model.geometry.hfov / 2.0)

    def distance_seen(self, cop: tuple[float, float], heading: float | None, robber: int) -> float:
        """The distance (m) at which the robber in cell `robber` is seen from `cop`, or inf."""
        rx, ry = self.centres[robber]
        dx, dy = float(rx) - cop[0], float(ry) - cop[1]
        d2 = dx * dx + dy * dy
        if d2 > self.sight_range * self.sight_range:
            return math.inf
        if heading is not None and d2 > 1e-12:
            off = math.remainder(math.atan2(dy, dx) - heading, 2.0 * math.pi)
            if abs(off) > self.half_fov:
                return math.inf
        return math.sqrt(d2) if self.clear(cop, (float(rx), float(ry))) else math.inf

    def clear(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """No occupied cell on the segment a-b (end cell included: an occupied target is hidden)."""
        grid = self.camera.grid
        res = grid.resolution
        n = max(1, math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * res)))
        t = np.arange(1, n + 1) / n
        cols = np.floor((a[0] + t * (b[0] - a[0]) - grid.origin[0]) / res).astype(np.intp)
        rows = np.floor((a[1] + t * (b[1] - a[1]) - grid.origin[1]) / res).astype(np.intp)
        inside = (rows >= 0) & (rows < grid.rows) & (cols >= 0) & (cols < grid.cols)
        if not inside.all():
            return False
        return not bool(self.camera.blocked[rows, cols].any())


@dataclass(frozen=True)
class Leg:
    """One question period of the cop driving toward a goal: its cell centre and heading after each
    decision step (heading None once it stands at the goal, looking round) and its cell at the end."""

    points: tuple[tuple[float, float], ...]
    headings: tuple[float | None, ...]
    end: int


class CopPaths:
    """The cop's motion as the planner models it: along the shortest-path tree toward a goal (the
    path planner's graph, cell to cell), `step_m` m per decision step, the remainder of a step
    carried to the next; legs are cached by (start cell, goal, steps)."""

    def __init__(
        self, centres: np.ndarray, toward: list[np.ndarray], goal_cells: list[int], step_m: float
    ) -> None:
        self.centres = centres
        self.toward = toward
        self.goal_cells = goal_cells
        self.step_m = step_m
        self._legs: dict[tuple[int, int, int], Leg] = {}

    def leg(self, start: int, goal: int, steps: int) -> Leg:
        """`steps` decision steps from cell `start` toward target `goal` (an index into the targets)."""
        key = (start, goal, steps)
        leg = self._legs.get(key)
        if leg is None:
            leg = self._legs[key] = self._drive(start, goal, steps)
        return leg

    def _drive(self, start: int, goal: int, steps: int) -> Leg:
        toward, target = self.toward[goal], self.goal_cells[goal]
        cell, carry = start, 0.0
        points, headings = [], []
        for _ in range(steps):
            x0, y0 = self.centres[cell]
            budget = carry + self.step_m
            while cell != target:
                nxt = int(toward[cell])
                if nxt < 0:
                    break
                length = float(np.hypot(*(self.centres[nxt] - self.centres[cell])))
                if length > budget:
                    break
                cell, budget = nxt, budget - length
            carry = budget if cell != target and int(toward[cell]) >= 0 else 0.0
            x1, y1 = self.centres[cell]
            points.append((float(x1), float(y1)))
            moved = (x1 - x0) ** 2 + (y1 - y0) ** 2 > 1e-12
            headings.append(float(math.atan2(y1 - y0, x1 - x0)) if moved else None)
        return Leg(tuple(points), tuple(headings), cell)


def candidate_goals(scores: np.ndarray, centres: np.ndarray, k: int, separation: float) -> list[int]:
    """Up to `k` cells (row-major) of highest score, each at least `separation` m from those before
    it; only cells of positive score."""
    s = np.asarray(scores, dtype=np.float64).ravel().copy()
    chosen: list[int] = []
    while len(chosen) < k:
        best = int(np.argmax(s))
        if not s[best] > 0.0:
            break
        chosen.append(best)
        near = np.hypot(*(centres - centres[best]).T) < separation
        s[near] = 0.0
        s[best] = 0.0
    return chosen


class CaptureProblem:
    """One decision of the search as a generative model for POMCP.

    State: (robber cell, cop cell, depth). An action is a goal and a question. The question (one of
    `questions`) is answered from the robber's cell by P(yes | cell) of the QuerySet (the human's
    error model included); then for each of the period's `steps` decision steps the robber moves
    by the motion model and the cop drives one step of its leg toward the goal; a robber the camera
    abstraction sees at distance d ends the problem at that step plus the steps the cop needs to
    close from d to the capture range. Reward: -1 per decision step until the capture; the
    observation is the answer.

    Goals are indices into the cop's path targets: below the root one of the fixed `candidates`;
    at the root also the cop's own choice after the answer (`own[question, answer]`: where its
    goal chooser sends it on the posterior, which is what the cop does when the decision names no
    goal). At the last depth only the goal is chosen (no later decision could use the answer). At
    the horizon a state is worth -`leaf_weight` x (steps to drive to the robber), the distance
    through the best hub (d(cop, hub) + d(hub, robber); hubs: the targets and the cop's start)."""

    def __init__(
        self,
        belief: np.ndarray,
        cop_cell: int,
        paths: CopPaths,
        candidates: list[int],
        own: np.ndarray,
        hub_distances: np.ndarray,
        p_yes: np.ndarray,
        questions: list[int],
        sampler: TransitionSampler,
        camera: CameraAbstraction,
        steps: int,
        horizon: int,
        capture_range: float,
        leaf_weight: float,
    ) -> None:
        self.cumulative = np.cumsum(np.asarray(belief, dtype=np.float64).ravel())
        self.cop_cell = cop_cell
        self.paths = paths
        self.candidates = candidates
        self.own = own  # (questions, 2): path target of the cop's own goal after a no (0) or yes (1)
        self.hubs = hub_distances  # (hubs, cells): path distance (m) of every cell to each hub
        self.p_yes = p_yes  # (queries, cells)
        self.questions = questions
        self.sampler = sampler
        self.camera = camera
        self.steps = steps
        self.horizon = horizon
        self.capture_range = capture_range
        self.leaf_weight = leaf_weight

    @property
    def root_goals(self) -> int:
        """Goal options at the root: the candidates, then the cop's own choice (the last)."""
        return len(self.candidates) + 1

    def sample_state(self, rng: np.random.Generator) -> State:
        u = rng.random() * self.cumulative[-1]
        cell = int(np.searchsorted(self.cumulative, u, side="right"))
        return min(cell, len(self.cumulative) - 1), self.cop_cell, 0

    def n_actions(self, depth: int) -> int:
        if depth == 0:
            return self.root_goals * len(self.questions)
        if depth >= self.horizon - 1:
            return len(self.candidates)
        return len(self.candidates) * len(self.questions)

    def action(self, action: int, depth: int) -> tuple[int, int]:
        """(goal option, question) of an action index at `depth`, as indices into the root's goal
        options (`root_goals - 1`: the cop's own) or the candidates, and into `questions`."""
        if depth == 0:
            question, goal = divmod(action, self.root_goals)
            return goal, question
        if depth >= self.horizon - 1:
            return action, 0
        question, goal = divmod(action, len(self.candidates))
        return goal, question

    def step(self, state: State, action: int, rng: np.random.Generator) -> Outcome[State]:
        robber, cop, depth = state
        goal, question = self.action(action, depth)
        answer = bool(rng.random() < self.p_yes[self.questions[question], robber])
        if depth == 0 and goal == len(self.candidates):
            target = int(self.own[question, int(answer)])
        else:
            target = self.candidates[goal]
        leg = self.paths.leg(cop, target, self.steps)
        draws = rng.random(self.steps)
        for i in range(self.steps):
            robber = self.sampler.next(robber, float(draws[i]))
            seen = self.camera.distance_seen(leg.points[i], leg.headings[i], robber)
            if seen < math.inf:
                closing = math.ceil(max(0.0, seen - self.capture_range - 1e-9) / self.paths.step_m)
                return Outcome((robber, leg.end, depth + 1), answer, -float(i + 1 + closing), terminal=True)
        return Outcome((robber, leg.end, depth + 1), answer, -float(self.steps))

    def estimate(self, state: State) -> float:
        robber, cop, _ = state
        distance = float(np.min(self.hubs[:, cop] + self.hubs[:, robber]))
        return -self.leaf_weight * distance / self.paths.step_m
