"""`--scheduler plan`: the cop's next goal and question chosen together by POMCP on the capture problem."""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from estimation.queries import QuerySet
from planning.planners.pomcp import POMCP, SearchResult
from planning.problems.capture import (
    RESERVE_S,
    CameraAbstraction,
    CaptureProblem,
    CopPaths,
    PlanSettings,
    TransitionSampler,
    candidate_goals,
)
from planning.questions.baselines import uncertain_scores
from planning.questions.context import SearchContext
from planning.questions.interface import Decision, Scheduler, SchedulerInputs


class PlanScheduler:
    """`--scheduler plan`: chooses the cop's next goal and the next question together by POMCP on
    `CaptureProblem` (planning/planners/pomcp.py), seeded from the scheduler's own generator.

    The decision names no goal when the chosen action is the cop's own choice after the answer:
    the cop's goal chooser then acts on the posterior, as with any other scheduler. `stop` (the run
    was asked to stop) ends a search early: the decision is made on the simulations run."""

    def __init__(
        self,
        queries: QuerySet,
        context: SearchContext,
        settings: PlanSettings | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> None:
        self.queries = queries
        self.context = context
        self.settings = settings or PlanSettings()
        self.solver = POMCP(self.settings.mcts())
        grid = context.grid
        self.centres = grid.centres().reshape(-1, 2)
        self.p_yes = np.asarray(queries.p_yes, dtype=np.float64).reshape(len(queries), -1)
        self.sampler = TransitionSampler(context.motion)
        self.camera = CameraAbstraction.of(context.camera)
        self.rng = np.random.default_rng(0)
        self.stop = stop
        self.goal: tuple[float, float] | None = None  # the goal planned last, a candidate while unreached
        self.last: SearchResult | None = None
        self.decision_s: list[float] = []  # wall time of each decision of the episode
        self.overrides = 0  # decisions of the episode where the search's best replaced the default

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.goal, self.last = None, None
        self.decision_s, self.overrides = [], 0

    def _cell(self, point: tuple[float, float]) -> int:
        r, c = self.context.planner.nearest_feasible_cell(point)
        return r * self.context.grid.cols + c

    def _own_goals(self, belief: np.ndarray, questions: list[int], cop_xy: tuple[float, float]) -> np.ndarray:
        """(questions, 2) cells: the cop's own goal after a no (0) and a yes (1) to each question,
        its chooser on the posterior (the scores are linear in the belief's spread: one batch)."""
        flat = belief.ravel()
        likelihoods = np.stack([1.0 - self.p_yes[questions], self.p_yes[questions]], axis=1)
        posteriors = flat * likelihoods  # (questions, 2, cells)
        totals = posteriors.sum(axis=-1, keepdims=True)
        posteriors = np.where(totals > 0.0, posteriors / np.where(totals > 0.0, totals, 1.0), flat)
        scores = self.context.chooser.scores(posteriors.reshape(-1, *belief.shape), cop_xy)
        return np.argmax(scores.reshape(len(questions), 2, -1), axis=-1)

    def select(self, belief: np.ndarray) -> Decision | None:
        start = time.perf_counter()
        ctx, s = self.context, self.settings
        pose = ctx.cop_pose()
        cop_xy = (float(pose[0]), float(pose[1]))
        b = np.asarray(belief, dtype=np.float64)
        questions = [
            int(q) for q in np.argsort(-uncertain_scores(b, self.queries), kind="stable")[: s.questions]
        ]
        own_cells = self._own_goals(b, questions, cop_xy)
        fixed = candidate_goals(ctx.chooser.scores(b, cop_xy), self.centres, s.goals, s.goal_separation)
        if self.goal is not None and math.dist(self.goal, cop_xy) > ctx.capture_range / 2:
            fixed.append(self._cell(self.goal))
        cop_cell = self._cell(cop_xy)
        targets = list(dict.fromkeys(fixed + [int(c) for c in own_cells.ravel()])) or [cop_cell]
        index = {cell: i for i, cell in enumerate(targets)}
        candidates = [index[c] for c in dict.fromkeys(fixed)] or [0]
        own = np.vectorize(index.__getitem__)(own_cells) if own_cells.size else own_cells
        trees = [ctx.planner.tree_to(tuple(self.centres[g])) for g in targets]
        hubs = np.stack([t[0].ravel() for t in trees] + [ctx.planner.distances_from(cop_xy).ravel()])
        hubs = np.where(np.isfinite(hubs), hubs, 1e4)
        paths = CopPaths(self.centres, [t[1] for t in trees], targets, ctx.cop_speed * ctx.step_s)
        problem = CaptureProblem(
            b,
            cop_cell,
            paths,
            candidates,
            own,
            hubs,
            self.p_yes,
            questions,
            self.sampler,
            self.camera,
            ctx.question_period,
            s.horizon,
            ctx.capture_range,
            s.leaf_weight,
        )
        # The search gets what is left of the budget less a reserve for what follows it.
        budget = None if s.budget_s is None else s.budget_s - (time.perf_counter() - start) - RESERVE_S
        result = self.solver.search(problem, self.rng, budget_s=budget, stop=self.stop)
        action = self._choice(problem, result)
        self.overrides += action != problem.root_goals - 1
        goal, question = problem.action(action, 0)
        index_q = questions[question]
        if goal == len(candidates):
            self.goal = None
        else:
            point = self.centres[targets[candidates[goal]]]
            self.goal = (float(point[0]), float(point[1]))
        self.last = result
        self.decision_s.append(time.perf_counter() - start)
        return Decision(query=self.queries[index_q], index=index_q, sequence=(index_q,), goal=self.goal)

    def _choice(self, problem: CaptureProblem, result: SearchResult) -> int:
        """The search's best root action if its mean return beats the default action's (the most
        uncertain question, the cop's own goal) by more than `margin` steps and `confidence`
        standard errors of the difference, else the default."""
        values = np.where(result.visits > 0, result.values, -np.inf)
        best = int(np.argmax(values))
        default = problem.root_goals - 1  # question 0 (the most uncertain), the cop's own goal
        gain = values[best] - values[default]
        error = math.hypot(result.errors[best], result.errors[default])
        s = self.settings
        return best if gain > s.margin and gain > s.confidence * error else default


def make_plan(inputs: SchedulerInputs) -> Scheduler:
    search = inputs.search_of("the plan scheduler plans the cop's moves")
    if inputs.options is not None and not isinstance(inputs.options, PlanSettings):
        raise ValueError("the plan scheduler's options are PlanSettings")
    return PlanScheduler(inputs.queries, search, inputs.options, inputs.stop)
