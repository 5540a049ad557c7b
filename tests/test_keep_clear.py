"""No collisions in long runs: touches of the two robots count, the robber gives way to a cop in its
path, and the cop keeps clear of a robber its short-range sensor finds, also after the capture."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from estimation.grid import Grid
from planning.motion.cop import CopSettings
from planning.motion.paths import PathPlanner
from planning.motion.robber import RandomGoalRobber, RobberSettings
from sim.environments.episode import run_episode
from sim.environments.settings import EpisodeSettings
from world.scenes import Scene
from world.simulation import World


def test_a_touch_of_the_two_robots_is_a_collision_of_the_cop(scene: Scene) -> None:
    with World(scene) as world:
        world.reset(cop_pose=(0.0, 0.0, 0.0), robber_pose=(0.8, 0.0, 0.0))  # a robber that stands still
        reports = [world.step((0.3, 0.0)) for _ in range(4)]
    assert sum(r.robot_contacts for r in reports) > 10  # pushing for many substeps ...
    assert sum(r.robot_collisions for r in reports) == 1  # ... is one new touch
    assert sum(r.cop_touches for r in reports) == 1 and sum(r.cop_collisions for r in reports) == 0


def _robber_meets_a_standing_cop(scene: Scene, grid: Grid, gives_way: bool) -> int:
    """Substeps of contact while a robber drives its first path with the cop standing on it."""
    planner = PathPlanner(grid)
    start = (-4.0, -0.5, 0.0)
    with World(scene) as world:
        probe = RandomGoalRobber(grid, np.random.default_rng(5), planner=planner)
        probe.reset(start)
        assert probe.path is not None and probe.path.length > 2.5
        spot = probe.path.point_at(1.5)  # where the cop stands: on the robber's path
        heading = float(probe.path.heading_at(np.array([1.5]))[0])
        robber = RandomGoalRobber(
            grid,
            np.random.default_rng(5),
            planner=planner,
            cop=(lambda: world.cop_pose()[:2]) if gives_way else None,
        )
        world.robber = robber
        world.reset(cop_pose=(float(spot[0]), float(spot[1]), heading + math.pi / 2), robber_pose=start)
        assert robber.goal == probe.goal  # the same first path
        return sum(world.step((0.0, 0.0)).robot_contacts for _ in range(12))


def test_the_robber_gives_way_to_a_cop_in_its_path(scene: Scene, grid: Grid) -> None:
    assert _robber_meets_a_standing_cop(scene, grid, gives_way=False) > 0  # it would push the cop
    assert _robber_meets_a_standing_cop(scene, grid, gives_way=True) == 0


@pytest.mark.slow
def test_after_the_capture_the_cop_keeps_clear_of_the_robber() -> None:
    # Seed 7 is captured at step 13; the cop then follows the robber it sees and the robber drives
    # on: without the two rules (the cop keeping clear, the robber giving way) they touch dozens of
    # times (56) within 30 steps.
    settings = EpisodeSettings(steps=30, scheduler="cnn", voi_depth=3, continue_after_capture=True)
    result = run_episode("fleming", 7, settings)
    assert result.captured and result.capture_step is not None and result.capture_step < 20
    assert result.collisions == 0
    careless = replace(settings, cop=CopSettings(keep_clear=0.0), robber=RobberSettings(give_way=0.0))
    assert run_episode("fleming", 7, careless).collisions > 10
