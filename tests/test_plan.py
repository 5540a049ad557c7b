"""The plan scheduler: POMCP against the tiger problem solved by exhaustive expectimax, and the search
problem's models (the robber's moves, the guard's answers, the camera and the cop) against hand cases."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from estimation.camera import CameraSensor
from estimation.grid import Grid
from estimation.motion import RandomWalk, motion_model
from planning.motion.paths import PathPlanner
from planning.planners.pomcp import POMCP, MCTSSettings, Outcome
from planning.problems.capture import (
    CameraAbstraction,
    CaptureProblem,
    CopPaths,
    PlanSettings,
    TransitionSampler,
    candidate_goals,
)
from planning.questions.interface import SchedulerInputs
from planning.registry import make_scheduler

ROOT = Path(__file__).resolve().parent.parent

# --- the tiger problem (Kaelbling, Littman and Cassandra 1998) ---------------------------------------
LISTEN, OPEN_LEFT, OPEN_RIGHT = 0, 1, 2
ACCURACY = 0.85  # P(hearing the tiger behind the door it is behind)


def tiger_reward(left: bool, action: int) -> float:
    if action == LISTEN:
        return -1.0
    return -100.0 if (action == OPEN_LEFT) == left else 10.0


class Tiger:
    """The tiger behind the left door with probability `p_left`; opening a door ends the problem."""

    def __init__(self, p_left: float) -> None:
        self.p_left = p_left

    def sample_state(self, rng: np.random.Generator) -> bool:
        return bool(rng.random() < self.p_left)

    def n_actions(self, depth: int) -> int:
        return 3

    def step(self, state: bool, action: int, rng: np.random.Generator) -> Outcome[bool]:
        if action != LISTEN:
            return Outcome(state, None, tiger_reward(state, action), terminal=True)
        heard_left = state if rng.random() < ACCURACY else not state
        return Outcome(state, heard_left, -1.0)

    def estimate(self, state: bool) -> float:
        return 0.0


def expectimax(p_left: float, depth: int) -> list[float]:
    """Q of each action with `depth` decisions left, by a plain loop over beliefs and observations."""
    if depth == 0:
        return [0.0, 0.0, 0.0]
    values = []
    for action in (LISTEN, OPEN_LEFT, OPEN_RIGHT):
        q = p_left * tiger_reward(True, action) + (1 - p_left) * tiger_reward(False, action)
        if action == LISTEN:
            for heard_left in (True, False):
                like_left = ACCURACY if heard_left else 1 - ACCURACY
                p_obs = p_left * like_left + (1 - p_left) * (1 - like_left)
                q += p_obs * max(expectimax(p_left * like_left / p_obs, depth - 1))
        values.append(q)
    return values


@pytest.mark.parametrize(
    ("p_left", "depth"),
    [(0.5, 3), (0.8, 2), (0.95, 1), (0.95, 2), (0.99, 3)],
    ids=lambda v: str(v),
)
def test_pomcp_finds_the_optimal_first_action_of_the_tiger(p_left: float, depth: int) -> None:
    oracle = expectimax(p_left, depth)
    best = int(np.argmax(oracle))
    assert sorted(oracle)[-1] - sorted(oracle)[-2] > 0.6  # the cases are told apart by a clear margin
    # UCB1's constant: about half the rewards' range (110)
    settings = MCTSSettings(simulations=5000, budget_s=None, depth=depth, exploration=50.0)
    result = POMCP(settings).search(Tiger(p_left), np.random.default_rng(7))
    assert result.action == best
    assert result.simulations == 5000 and result.visits.sum() == 5000
    assert result.visits[best] == result.visits.max()
    # a running mean of returns of real action sequences: never above the optimum (but for noise)
    assert result.values[best] <= oracle[best] + 0.5


class Coin:
    """One action, one decision: the reward is 1 with probability 0.3, else 0."""

    def sample_state(self, rng: np.random.Generator) -> int:
        return 0

    def n_actions(self, depth: int) -> int:
        return 1

    def step(self, state: int, action: int, rng: np.random.Generator) -> Outcome[int]:
        return Outcome(state, None, float(rng.random() < 0.3), terminal=True)

    def estimate(self, state: int) -> float:
        return 0.0


def test_the_root_means_and_standard_errors_match_a_plain_loop() -> None:
    result = POMCP(MCTSSettings(simulations=400, budget_s=None, depth=1)).search(
        Coin(), np.random.default_rng(2)
    )
    rng = np.random.default_rng(2)
    rewards = np.array([float(rng.random() < 0.3) for _ in range(400)])
    assert result.values[0] == pytest.approx(rewards.mean())
    assert result.errors[0] == pytest.approx(rewards.std(ddof=1) / math.sqrt(400))


def test_pomcp_with_a_seed_and_a_count_is_reproducible() -> None:
    settings = MCTSSettings(simulations=500, budget_s=None, depth=3, exploration=30.0)
    a = POMCP(settings).search(Tiger(0.7), np.random.default_rng(3))
    b = POMCP(settings).search(Tiger(0.7), np.random.default_rng(3))
    c = POMCP(settings).search(Tiger(0.7), np.random.default_rng(4))
    assert np.array_equal(a.values, b.values) and np.array_equal(a.visits, b.visits)
    assert not np.array_equal(a.values, c.values)


def test_a_time_budget_stops_the_search() -> None:
    """The search runs until one more simulation of the mean length would overrun the budget: it takes
    the budget, less at most a (microseconds-long) Tiger simulation, and stops there (the upper bound
    leaves room for a loaded machine)."""
    budget = 0.05
    settings = MCTSSettings(simulations=None, budget_s=budget, depth=3)
    started = time.perf_counter()
    result = POMCP(settings).search(Tiger(0.5), np.random.default_rng(0))
    elapsed = time.perf_counter() - started
    assert result.simulations > 1 and int(result.visits.sum()) == result.simulations
    assert budget - 2 * elapsed / result.simulations <= elapsed < budget + 0.25


@pytest.mark.parametrize(
    "bad",
    [
        {"budget_s": 0.0},
        {"budget_s": -1.0},
        {"budget_s": math.nan},
        {"budget_s": math.inf},
        {"simulations": 0},
        {"simulations": None, "budget_s": None},
        {"horizon": 0},
        {"goals": 0},
        {"exploration": math.nan},
        {"confidence": -1.0},
        {"margin": math.inf},
    ],
    ids=str,
)
def test_nonsense_plan_settings_are_refused(bad: dict) -> None:
    with pytest.raises(ValueError, match=r"plan|goal|separation|margin|weight|confidence"):
        PlanSettings(**bad)


# --- the search problem's models -------------------------------------------------------------------
@pytest.fixture(scope="module")
def camera(grid: Grid) -> CameraSensor:
    return CameraSensor.of(grid)


def test_the_sampler_draws_the_motion_models_columns(grid: Grid) -> None:
    motion = motion_model(grid)
    sampler = TransitionSampler(motion)
    column = motion.transition.tocsc()
    rng = np.random.default_rng(0)
    for cell in rng.choice(np.flatnonzero(grid.feasible.ravel()), 25, replace=False):
        targets, widths = sampler.probabilities(int(cell))
        expected = column[:, int(cell)].toarray().ravel()
        got = np.zeros_like(expected)
        for target, width in zip(targets, widths, strict=True):  # a plain loop over the intervals
            got[target] += width
        np.testing.assert_allclose(got, expected, atol=1e-12)
        edges = np.concatenate([[0.0], np.cumsum(widths)])
        for k, target in enumerate(targets):  # a draw inside each interval gives its cell
            assert sampler.next(int(cell), float(0.5 * (edges[k] + edges[k + 1]))) == target
        assert sampler.next(int(cell), 0.0) == targets[0]
        assert sampler.next(int(cell), np.nextafter(1.0, 0.0)) == targets[-1]


def open_cell(grid: Grid, camera: CameraSensor, clearance: float = 1.2) -> int:
    """A cell with nothing that blocks the camera within `clearance` m."""
    planner_clear = PathPlanner(grid).clearance
    free = np.argwhere((planner_clear > clearance) & ~camera.blocked)
    r, c = free[len(free) // 2]
    return int(r * grid.cols + c)


def test_the_camera_abstraction_on_hand_cases(grid: Grid, camera: CameraSensor) -> None:
    eye = CameraAbstraction.of(camera)
    cop = open_cell(grid, camera)
    cx, cy = (float(v) for v in eye.centres[cop])
    ahead = cop + 5  # 0.5 m along +x
    assert eye.distance_seen((cx, cy), 0.0, ahead) == pytest.approx(0.5)
    assert eye.distance_seen((cx, cy), math.pi, ahead) == math.inf  # behind the cop
    assert eye.distance_seen((cx, cy), None, ahead) == pytest.approx(0.5)  # looking round
    far = np.argmax(np.hypot(*(eye.centres - eye.centres[cop]).T))
    assert eye.distance_seen((cx, cy), None, int(far)) == math.inf  # beyond the range
    # Through a wall: two cells 0.6 m apart on either side of a blocked cell, with clear ends.
    blocked = np.argwhere(camera.blocked[3:-3, 3:-3]) + 3
    for r, c in blocked:
        a, b = (r, c - 3), (r, c + 3)
        if not camera.blocked[a] and not camera.blocked[b]:
            break
    pa = tuple(float(v) for v in grid.centre_of(*a))
    assert eye.distance_seen(pa, None, int(b[0] * grid.cols + b[1])) == math.inf
    assert not eye.clear(pa, grid.centre_of(*b))


def farthest_feasible(grid: Grid, cell: int) -> int:
    """The feasible cell farthest from `cell` (straight-line distance)."""
    centres = grid.centres().reshape(-1, 2)
    distance = np.where(grid.feasible.ravel(), np.hypot(*(centres - centres[cell]).T), -1.0)
    return int(np.argmax(distance))


def still_problem(
    grid: Grid, camera: CameraSensor, robber: int, cop: int, p_yes: np.ndarray
) -> CaptureProblem:
    """The search problem with a robber that never moves and the cop's one goal its own cell."""
    planner = PathPlanner(grid)
    centres = grid.centres().reshape(-1, 2)
    distance, toward = planner.tree_to(tuple(centres[cop]))
    paths = CopPaths(centres, [toward], [cop], 0.45)
    belief = np.zeros(grid.size)
    belief[robber] = 1.0
    return CaptureProblem(
        belief.reshape(grid.shape),
        cop,
        paths,
        candidates=[0],
        own=np.zeros((1, 2), dtype=np.int64),
        hub_distances=distance.ravel()[None, :],
        p_yes=p_yes,
        questions=[0],
        sampler=TransitionSampler(motion_model(grid, RandomWalk(stay=1.0))),
        camera=CameraAbstraction.of(camera),
        steps=5,
        horizon=2,
        capture_range=1.0,
        leaf_weight=1.5,
    )


def test_a_seen_robber_ends_the_period_with_the_steps_to_close(grid: Grid, camera: CameraSensor) -> None:
    cop = open_cell(grid, camera)
    p_yes = np.full((1, grid.size), 0.5)
    rng = np.random.default_rng(0)
    near = still_problem(grid, camera, cop + 8, cop, p_yes)  # 0.8 m: within the capture range
    outcome = near.step(near.sample_state(rng), 0, rng)
    assert outcome.terminal and outcome.reward == -1.0
    seen = still_problem(grid, camera, cop + 10 * grid.cols, cop, p_yes)  # 1.0 m up: just within
    assert seen.step(seen.sample_state(rng), 0, rng).reward == -1.0
    wide = still_problem(grid, camera, cop + 11, cop, p_yes)  # 1.1 m: seen, one step to close
    assert wide.step(wide.sample_state(rng), 0, rng).reward == -2.0
    far = farthest_feasible(grid, cop)
    unseen = still_problem(grid, camera, far, cop, p_yes)
    outcome = unseen.step(unseen.sample_state(rng), 0, rng)
    assert not outcome.terminal and outcome.reward == -5.0 and outcome.state == (far, cop, 1)
    # At the horizon: 1.5 x the steps to drive to the robber (the path distance / 0.45 m a step).
    distance = PathPlanner(grid).distances_from(tuple(grid.centres().reshape(-1, 2)[cop])).ravel()[far]
    assert unseen.estimate(outcome.state) == pytest.approx(-1.5 * distance / 0.45)


def test_the_answers_follow_p_yes_at_the_robbers_cell(grid: Grid, camera: CameraSensor) -> None:
    cop = open_cell(grid, camera)
    far = farthest_feasible(grid, cop)
    p_yes = np.full((1, grid.size), 0.5)
    p_yes[0, far] = 0.3
    problem = still_problem(grid, camera, far, cop, p_yes)
    rng = np.random.default_rng(1)
    n = 4000
    yes = sum(bool(problem.step(problem.sample_state(rng), 0, rng).observation) for _ in range(n))
    assert abs(yes / n - 0.3) < 4 * math.sqrt(0.3 * 0.7 / n)


def test_the_cop_drives_its_path_at_its_speed(grid: Grid, camera: CameraSensor) -> None:
    planner = PathPlanner(grid)
    centres = grid.centres().reshape(-1, 2)
    start = open_cell(grid, camera)
    goal = start + 40  # 4 m along +x, in the open
    _, toward = planner.tree_to(tuple(centres[goal]))
    paths = CopPaths(centres, [toward], [goal], 0.45)
    leg = paths.leg(start, 0, 12)
    travelled = np.cumsum(np.hypot(*np.diff(np.vstack([centres[start], leg.points]), axis=0).T))
    steps = np.arange(1, 13)
    assert np.all(travelled <= 0.45 * steps + 1e-9)
    assert np.all((travelled >= np.minimum(0.45 * steps - 0.15, 4.0 - 1e-9)) | (leg.end == goal))
    assert leg.end == goal and leg.points[-1] == tuple(centres[goal])
    assert leg.headings[0] == pytest.approx(0.0) and leg.headings[-1] is None  # then it looks round
    assert paths.leg(start, 0, 12) is leg  # cached


def test_candidate_goals_are_the_best_cells_kept_apart(grid: Grid) -> None:
    centres = grid.centres().reshape(-1, 2)
    scores = np.zeros(grid.size)
    scores[[100, 101, 5000, 9000]] = [4.0, 3.9, 2.0, 1.0]
    assert candidate_goals(scores, centres, 5, 1.0) == [100, 5000, 9000]  # 101 is 0.1 m from 100
    assert candidate_goals(scores, centres, 2, 0.0) == [100, 101]


# --- the scheduler in the episode and on the command line ------------------------------------------
def test_plan_needs_the_search(grid: Grid) -> None:
    from estimation.queries import Query, QuerySet

    queries = QuerySet.of([Query("q", np.full(grid.shape, 0.5))])
    with pytest.raises(ValueError, match=r"plan scheduler plans the cop.s moves: it needs a search scenario"):
        make_scheduler("plan", SchedulerInputs(queries=queries))


@pytest.mark.slow
def test_a_seed_reproduces_a_planned_episode() -> None:
    from sim.environments.episode import Episode
    from sim.environments.settings import EpisodeSettings

    plan = PlanSettings(budget_s=None, simulations=60)
    runs = []
    with Episode("fleming", EpisodeSettings(steps=16, scheduler="plan", plan=plan)) as env:
        for seed in (5, 5, 6):
            result = env.run(seed)
            decisions = len(env.scheduler.decision_s)  # type: ignore[attr-defined]
            runs.append((result.capture_step, [(q.question, q.answer) for q in result.questions], decisions))
            assert decisions == len(result.questions) > 0
    assert runs[0] == runs[1]
    assert runs[0][1] != runs[2][1] or runs[0][0] != runs[2][0]


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sim.run", *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


@pytest.mark.slow
def test_the_command_runs_the_planner_and_writes_metrics(tmp_path: Path) -> None:
    metrics = tmp_path / "plan.json"
    result = run_cli(
        "--scheduler", "plan", "--steps", "20", "--plan-simulations", "50", "--metrics", str(metrics)
    )
    assert result.returncode == 0, result.stderr
    data = json.loads(metrics.read_text())
    assert data["scheduler"] == "plan"
    assert data["captured"] or data["steps"] == 20
    assert len(data["questions"]) == math.ceil(len(data["entropy"]) / 5)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--plan-budget", "0"], "time budget"),
        (["--plan-budget", "-2"], "time budget"),
        (["--plan-budget", "nan"], "time budget"),
        (["--plan-simulations", "0"], "at least one simulation"),
        (["--plan-budget", "soon"], "--plan-budget"),
    ],
    ids=lambda v: " ".join(v) if isinstance(v, list) else v,
)
def test_bad_planner_options_exit_2_with_one_line(args: list[str], expected: str) -> None:
    result = run_cli("--scheduler", "plan", "--steps", "2", *args)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("python -m sim.run: error: ") and expected in lines[0]
    assert "Traceback" not in result.stderr and result.stdout == ""
