"""Path planner, MPC and navigator: clearance, limits, safe fallbacks, collision-free drives to every room."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation.grid import Grid
from planning.motion.mpc import MPC, MPCSettings
from planning.motion.navigation import Navigator
from planning.motion.paths import PathPlanner, Polyline, path_length
from world.simulation import World

ROOMS = ("Study", "Library", "Kitchen", "Billiard Room", "Dining Room", "Hallway")


@pytest.fixture(scope="module")
def planner(grid: Grid) -> PathPlanner:
    return PathPlanner(grid)


def _room_goal(grid: Grid, room: str, rng: np.random.Generator) -> tuple[float, float]:
    cells = np.argwhere(grid.room_mask(room))
    row, col = cells[rng.integers(len(cells))]
    return grid.centre_of(int(row), int(col))


def _samples(path: np.ndarray, step: float = 0.02) -> np.ndarray:
    line = Polyline(path)
    return line.point_at(np.linspace(0.0, line.length, max(2, int(line.length / step))))


@pytest.mark.parametrize("room", ROOMS)
def test_paths_stay_feasible_and_keep_clear(grid: Grid, planner: PathPlanner, room: str) -> None:
    rng = np.random.default_rng(10 + ROOMS.index(room))
    for _ in range(5):
        goal = _room_goal(grid, room, rng)
        path = planner.plan((0.0, 0.0), goal)
        assert path is not None
        assert tuple(path[0]) == (0.0, 0.0) and tuple(path[-1]) == pytest.approx(goal)
        points = _samples(path)
        assert all(grid.is_feasible(p) for p in points)
        # Away from the goal's own neighbourhood the path keeps at least 0.1 m beyond the inflation.
        far = np.linalg.norm(points - np.asarray(goal), axis=1) > 0.5
        near_start = np.linalg.norm(points, axis=1) < 0.5
        middle = points[far & ~near_start]
        assert len(middle) == 0 or planner.clearance_at(middle).min() >= 0.1 - 1e-9
        # Shortcut: few waypoints, not much longer than the straight line where that is free.
        assert len(path) <= 8
        assert path_length(path) >= math.dist((0.0, 0.0), goal) - 1e-9


def test_unreachable_goal_gives_none() -> None:
    feasible = np.ones((20, 30), bool)
    feasible[:, 15] = False  # a wall across the whole grid
    grid = Grid(origin=(0.0, 0.0), resolution=0.1, shape=(20, 30), feasible=feasible)
    planner = PathPlanner(grid)
    assert planner.plan((0.5, 1.0), (2.5, 1.0)) is None
    assert planner.plan((0.5, 1.0), (1.2, 1.5)) is not None
    navigator = Navigator(grid, planner=planner)
    assert navigator.set_goal((2.5, 1.0), (0.5, 1.0, 0.0)) is False
    assert navigator.command((0.5, 1.0, 0.0)) == (0.0, 0.0)


def test_infeasible_goal_moves_to_the_nearest_feasible_cell(grid: Grid, planner: PathPlanner) -> None:
    path = planner.plan((0.0, 0.0), (-5.5, -2.0))  # the middle of the desk
    assert path is not None
    assert grid.is_feasible(path[-1])
    assert math.dist(path[-1], (-5.5, -2.0)) < 0.8


def _line_reference(mpc: MPC, start: float, speed: float) -> np.ndarray:
    n, dt = mpc.settings.intervals, mpc.settings.dt
    s = start + speed * dt * np.arange(n + 1)
    return np.column_stack([s, np.zeros(n + 1), np.zeros(n + 1)])


def test_mpc_horizon_limits_and_tracking() -> None:
    mpc = MPC()
    s = mpc.settings
    assert s.intervals * s.dt >= 2.0
    assert s.v_max <= 0.5 and -s.v_min <= 0.5 and s.w_max <= 2.0
    state = np.array([0.0, 0.3, 0.6])  # off the line, pointing away from it
    times = []
    for _ in range(80):
        sol = mpc.solve(state, _line_reference(mpc, state[0], 0.4))
        times.append(sol.solve_ms)
        v, w = sol.command
        assert abs(v) <= 0.5 + 1e-9 and abs(w) <= 2.0 + 1e-9
        assert sol.states.shape == (s.intervals + 1, 3) and sol.controls.shape == (s.intervals, 2)
        state = state + s.dt * np.array([v * math.cos(state[2]), v * math.sin(state[2]), w])
    assert abs(state[1]) < 0.05 and abs(state[2]) < 0.1
    assert np.median(times) < 20.0  # generous: the benchmark measures it


def test_mpc_failed_solves_fall_back_without_raising() -> None:
    mpc = MPC(MPCSettings(sqp_max_iter=1, ipopt_max_iter=1))
    state = np.array([0.0, 0.0, 0.0])
    good = MPC().solve(state, _line_reference(mpc, 0.0, 0.4))
    assert good.success
    bad = np.full((mpc.settings.intervals + 1, 3), np.nan)
    sol = mpc.solve(state, bad)
    assert sol.solver == "fallback" and not sol.success
    assert sol.command == (0.0, 0.0)  # nothing to fall back on yet: stop
    assert mpc.failures["sqpmethod"] >= 1 and mpc.failures["ipopt"] >= 1
    mpc = MPC()
    mpc.solve(state, _line_reference(mpc, 0.0, 0.4))
    sol = mpc.solve(state, bad)
    assert sol.solver == "fallback"
    assert np.all(np.isfinite(sol.controls)) and sol.command[0] > 0.0  # the rest of the last plan
    with pytest.raises(ValueError, match="reference must have shape"):
        mpc.solve(state, np.zeros((3, 3)))


@pytest.mark.slow
@pytest.mark.parametrize("room", ROOMS)
def test_cop_drives_from_the_hallway_to_each_room_without_collision(scene, grid: Grid, room: str) -> None:  # type: ignore[no-untyped-def]
    world = World(scene, seed=1)
    world.reset(cop_pose=(0.0, 0.0, math.pi / 2), robber_pose=(3.75, -0.6, 0.0))
    navigator = Navigator(grid)
    rng = np.random.default_rng(ROOMS.index(room))
    for _ in range(2):  # two goals in the room, the second from where the first ended
        goal = _room_goal(grid, room, rng)
        assert navigator.set_goal(goal, world.cop_pose())
        contacts = 0
        for _ in range(90):
            contacts += world.step(navigator.command).cop_contacts
            if navigator.reached:
                break
        assert navigator.reached, (room, goal, world.cop_pose())
        assert contacts == 0
        assert math.dist(world.cop_pose()[:2], goal) <= navigator.settings.goal_tolerance


def test_navigator_replans_when_put_off_its_path(scene, grid: Grid) -> None:  # type: ignore[no-untyped-def]
    world = World(scene, seed=2)
    world.reset(cop_pose=(0.0, 0.0, math.pi), robber_pose=(3.75, -0.6, 0.0))
    navigator = Navigator(grid)
    navigator.set_goal((-8.0, 0.2), world.cop_pose())
    for _ in range(3):
        world.step(navigator.command)
    # Somebody carries the cop into the kitchen: the navigator notices and plans again.
    world.reset(cop_pose=(-3.0, 2.5, 0.0), robber_pose=(3.75, -0.6, 0.0))
    contacts = 0
    for _ in range(60):
        contacts += world.step(navigator.command).cop_contacts
        if navigator.reached:
            break
    assert navigator.replans >= 1
    assert navigator.reached and contacts == 0
