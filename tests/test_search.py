"""Belief-driven goals: travel distances, goal scores, pursuit stand-off and looks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation.camera import CameraSensor
from estimation.grid import Grid
from estimation.motion import LOCAL_SPREAD, motion_model
from planning.motion.goals import GoalChooser, SearchSettings
from planning.motion.paths import PathPlanner


@pytest.fixture(scope="module")
def chooser(grid: Grid) -> GoalChooser:
    motion = motion_model(grid, LOCAL_SPREAD)
    camera = CameraSensor.of(grid)
    return GoalChooser(grid, PathPlanner(grid), lambda b: motion.predict(b, 3), camera.visibility)


def blob(grid: Grid, centre: tuple[float, float], sigma: float = 0.3) -> np.ndarray:
    d = grid.centres() - np.asarray(centre)
    b = np.exp(-0.5 * (d**2).sum(-1) / sigma**2) * grid.feasible
    return b / b.sum()


def test_travel_distance_goes_round_walls(chooser: GoalChooser, grid: Grid) -> None:
    hall, kitchen = (-4.5, 0.5), (-4.5, 2.3)  # 1.8 m apart across the kitchen wall (y = 1.4)
    d = chooser.planner.distances_from(hall)
    row, col = grid.cell_of(kitchen)
    assert d[grid.cell_of(hall)] == 0.0
    assert d[row, col] > 5.0  # through a doorway, not through the wall
    back = chooser.planner.distances_from(kitchen)[grid.cell_of(hall)]
    assert back == pytest.approx(d[row, col])
    assert np.all(np.isinf(d[~grid.feasible]))


def test_goal_goes_where_the_mass_is(chooser: GoalChooser, grid: Grid) -> None:
    goal = chooser.choose(blob(grid, (2.0, -2.3)), cop_xy=(-5.0, 0.0))
    assert math.dist(goal.point, (2.0, -2.3)) < 0.3
    assert grid.is_feasible(goal.point)


def test_equal_mass_nearer_goal_wins(chooser: GoalChooser, grid: Grid) -> None:
    belief = 0.5 * blob(grid, (-8.0, 0.0)) + 0.5 * blob(grid, (2.0, 0.0))
    goal = chooser.choose(belief, cop_xy=(1.0, 0.0))
    assert math.dist(goal.point, (2.0, 0.0)) < 0.3


def test_mass_behind_a_wall_draws_the_cop_round_to_it(chooser: GoalChooser, grid: Grid) -> None:
    # Mass in the dining room against its closed wall with the study (x = -7); the cop in the study.
    belief = blob(grid, (-7.5, -2.2))
    goal = chooser.choose(belief, cop_xy=(-6.0, -2.2))
    assert grid.layout is not None
    assert grid.layout.room_of(goal.point) == "Dining Room"


def test_goals_keep_clear_of_walls(chooser: GoalChooser, grid: Grid) -> None:
    belief = blob(grid, (-6.8, -1.25), sigma=0.1)  # a corner of the study
    goal = chooser.choose(belief, cop_xy=(-4.0, -2.5))
    assert chooser.planner.clearance_at(np.asarray(goal.point)) >= SearchSettings().goal_clearance - 1e-9


def test_current_goal_is_kept_unless_much_better_one_appears(chooser: GoalChooser, grid: Grid) -> None:
    cop = (-3.0, 0.2)
    near, far = (-1.0, 0.2), (-5.0, 0.2)  # equally far from the cop
    even = 0.5 * blob(grid, near) + 0.5 * blob(grid, far)
    held = chooser.choose(even, cop, current=grid.centre_of(*grid.cell_of(far)))
    assert math.dist(held.point, far) < 0.1  # about equal worth: no switch
    lopsided = 0.8 * blob(grid, near) + 0.2 * blob(grid, far)
    switched = chooser.choose(lopsided, cop, current=grid.centre_of(*grid.cell_of(far)))
    assert math.dist(switched.point, near) < 0.3


def test_pursuit_stops_short_of_the_robber(chooser: GoalChooser) -> None:
    goal = chooser.pursuit((0.0, 0.0), (2.0, 0.0))
    assert goal.pursuit
    assert goal.point == pytest.approx((2.0 - SearchSettings().standoff, 0.0))


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, -2.5])
def test_look_turns_toward_the_mass(chooser: GoalChooser, grid: Grid, heading: float) -> None:
    cop = (-3.0, 0.2, 1.0)
    target = (cop[0] + 1.5 * math.cos(heading), cop[1] + 0.9 * math.sin(heading))
    look = chooser.look_heading(blob(grid, target, sigma=0.2), cop)
    expected = math.atan2(target[1] - cop[1], target[0] - cop[0])
    assert abs(math.remainder(look - expected, 2 * math.pi)) <= math.radians(57.0) / 2


def test_look_ignores_mass_it_cannot_see(chooser: GoalChooser, grid: Grid) -> None:
    # From the hallway: most mass right behind the kitchen wall (north), less in view to the west.
    cop = (-4.5, 0.6, 0.0)
    belief = 0.7 * blob(grid, (-4.5, 2.0), sigma=0.2) + 0.3 * blob(grid, (-6.5, 0.6), sigma=0.2)
    look = chooser.look_heading(belief, cop)
    assert abs(math.remainder(look - math.pi, 2 * math.pi)) <= math.radians(57.0) / 2
