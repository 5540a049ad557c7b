"""Scenario checks of the World in real MuJoCo: motion through actuators, renders, robber, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation.grid import Grid
from planning.motion.navigation import Navigator
from planning.motion.robber import RandomGoalRobber
from world import names
from world.physics import Pose
from world.scenes import load_scene
from world.simulation import World


class Cruise:
    """A robber driver that drives straight on at a fixed speed."""

    def __init__(self, speed: float = 0.3) -> None:
        self.speed = speed

    def reset(self, start: Pose) -> None:
        pass

    def command(self, pose: Pose, time: float) -> tuple[float, float]:
        return self.speed, 0.0


def _room_spot(grid: Grid, room: str) -> tuple[float, float]:
    """The feasible cell centre nearest to the middle of a room, with room to move."""
    assert grid.layout is not None
    centre = np.asarray(grid.layout.room(room).footprint.center)
    cells = np.argwhere(grid.room_mask(room))
    points = grid.centres()[cells[:, 0], cells[:, 1]]
    return tuple(points[np.argmin(np.linalg.norm(points - centre, axis=1))])  # type: ignore[return-value]


def test_step_advances_one_decision_step_through_the_actuators(scene) -> None:  # type: ignore[no-untyped-def]
    world = World(scene, seed=0)
    world.reset(cop_pose=(-4.0, 0.2, 0.0), robber_pose=(3.0, 0.2, 0.0))
    for k in range(1, 4):
        report = world.step((0.5, 0.0))
        assert report.time == pytest.approx(k * 1.0)
        assert report.cop_contacts == 0
    x, y, yaw = world.cop_pose()
    # Velocity servos, not teleporting: a little under 0.5 m/s after the spin-up, straight on.
    assert 1.4 < x + 4.0 <= 1.5 + 1e-6
    assert abs(y - 0.2) < 1e-3 and abs(yaw) < 1e-3
    assert world.robber_pose()[:2] == pytest.approx((3.0, 0.2))
    world.step(lambda pose: (0.0, 1.0))  # a controller, called at the control rate
    assert world.cop_pose()[2] == pytest.approx(1.0, abs=0.05)


def test_speed_limits_hold_in_the_physics(scene) -> None:  # type: ignore[no-untyped-def]
    world = World(scene, Cruise(speed=5.0), seed=0)
    world.reset(cop_pose=(-6.0, 0.2, 0.0), robber_pose=(-3.0, 0.2, 0.0))
    world.step((5.0, 0.0))
    assert world.cop_pose()[0] + 6.0 <= 0.5 + 1e-6
    assert world.robber_pose()[0] + 3.0 <= 0.3 + 1e-6


def test_walls_stop_the_robots_and_contacts_are_counted(scene) -> None:  # type: ignore[no-untyped-def]
    world = World(scene, seed=0)
    world.reset(cop_pose=(-5.0, 0.6, math.pi / 2), robber_pose=(3.0, 0.2, 0.0))  # wall at y = 1.4
    total = sum(world.step((0.5, 0.0)).cop_collisions for _ in range(4))
    assert total >= 1
    assert world.last_report.cop_contacts > 0
    assert world.cop_pose()[1] < 1.4 - 0.0762 - 0.16


def test_random_starts_are_feasible_seeded_and_away_from_the_cop(scene, grid) -> None:  # type: ignore[no-untyped-def]
    a, b = World(scene, seed=7), World(scene, seed=7)
    for _ in range(50):
        a.reset()
        b.reset()
        assert a.robber_pose() == b.robber_pose()
        assert grid.is_feasible(a.robber_pose())
        assert math.dist(a.robber_pose()[:2], a.cop_pose()[:2]) >= 1.0


@pytest.mark.parametrize(
    "camera", [c.name for c in load_scene("fleming").layout.cameras] + [names.COP_CAMERA]
)
def test_each_camera_renders_and_sees_a_robot_move(scene, grid, camera: str) -> None:  # type: ignore[no-untyped-def]
    world = World(scene, Cruise(speed=0.3), seed=0)
    spec = next((c for c in scene.layout.cameras if c.name == camera), None)
    if camera == names.COP_CAMERA:  # the robber crosses the cop's view 1 m ahead
        world.reset(cop_pose=(-4.0, 0.2, 0.0), robber_pose=(-3.0, -0.2, math.pi / 2))
    else:
        room = spec.room or "Hallway"
        x, y = _room_spot(grid, room)
        world.reset(cop_pose=(3.5, -0.6, 0.0), robber_pose=(x - 0.15, y, 0.0))
    with world:
        before = world.render(camera, 160, 120)
        world.step((0.0, 0.0))
        after = world.render(camera, 160, 120)
    assert before.shape == (120, 160, 3) and before.dtype == np.uint8
    assert before.std() > 5.0, "blank frame"
    changed = np.abs(before.astype(int) - after.astype(int)).max(axis=2) > 30
    assert changed.sum() >= 10, "the robot moved in view but the frame did not change"


def test_unknown_camera_lists_the_cameras(scene) -> None:  # type: ignore[no-untyped-def]
    world = World(scene, seed=0)
    with pytest.raises(ValueError, match=r"unknown camera 'roof'; cameras: .*cop_camera"):
        world.render("roof")


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 3, 5, 10])
def test_robber_never_touches_a_wall_in_2000_seconds(scene, grid, seed: int) -> None:  # type: ignore[no-untyped-def]
    # The seeds on which the robber grazed walls when it set off while still 0.5-1 rad off its path
    # (first touches at 192, 1889, 1736 and 1408 s); seeds 0, 2, 4 and 11 never touched one even then.
    robber = RandomGoalRobber(grid, np.random.default_rng(seed))
    world = World(scene, robber, seed=seed)
    world.reset(cop_pose=(3.7, 3.4, 0.0))  # the cop parked in the billiard room's corner
    contacts = 0
    for _ in range(2000):
        contacts += world.step((0.0, 0.0)).robber_contacts
        assert grid.is_feasible(world.robber_pose()), world.robber_pose()
    assert contacts == 0
    assert world.time == pytest.approx(2000.0)
    assert robber.goals_reached >= 40


def test_robber_faces_its_path_before_setting_off(grid) -> None:  # type: ignore[no-untyped-def]
    robber = RandomGoalRobber(grid, np.random.default_rng(0))
    x, y = _room_spot(grid, "Hallway")
    robber.reset((x, y, 0.0))
    assert robber.path is not None
    heading = math.atan2(*(robber.path.point_at(0.35) - robber.path.points[0])[::-1])
    # 0.4 rad off (under turn_in_place): a pure-pursuit arc would swing ~7 cm off the path.
    for offset, turning in ((0.4, True), (0.2, True), (0.05, False), (0.2, False)):
        v, w = robber.command((x, y, heading - offset), 0.0)
        assert (v == 0.0) == turning, (offset, v, w)
        assert w > 0.0
    v, w = robber.command((x, y, heading - 0.7), 0.0)  # knocked well off: turns on the spot again
    assert v == 0.0 and w == pytest.approx(robber.settings.max_turn)


def _rollout(scene, grid, seed: int, steps: int = 40) -> np.ndarray:  # type: ignore[no-untyped-def]
    seeds = np.random.SeedSequence(seed).spawn(2)
    world = World(scene, RandomGoalRobber(grid, np.random.default_rng(seeds[0])), seed=seeds[1])
    navigator = Navigator(grid)
    navigator.set_goal((-5.0, -2.5), world.cop_pose())
    poses = []
    for _ in range(steps):
        world.step(navigator.command)
        poses.append((*world.cop_pose(), *world.robber_pose()))
    return np.array(poses)


@pytest.mark.slow
def test_same_seed_same_trajectories(scene, grid) -> None:  # type: ignore[no-untyped-def]
    first, second = _rollout(scene, grid, 3), _rollout(scene, grid, 3)
    assert np.array_equal(first, second)
    assert not np.array_equal(first, _rollout(scene, grid, 4))
