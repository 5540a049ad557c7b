"""The robber's behaviour: random feasible goals, planned paths, pure pursuit at up to 0.3 m/s."""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from estimation.grid import Grid
from planning.motion.paths import PathPlanner, Polyline
from world.geometry import Point, Pose, clamp, wrap_angle


@dataclass(frozen=True)
class RobberSettings:
    """The robber's driving: the testbed's robber moved up to 0.3 m and 30 deg per 1 s frame;
    turns here may be faster (up to 1 rad/s) so that it keeps to its path round corners."""

    speed: float = 0.3  # m/s
    max_turn: float = 1.0  # rad/s
    lookahead: float = 0.35  # m, pure pursuit
    # A pure-pursuit arc leaves the path sideways by about lookahead / 2 * tan(alpha / 2) (0.1 m at
    # alpha = 1 rad: into a wall, from a spot with 0.1 m of room). So the robber turns on the spot
    # when the carrot is this far off its heading, and also whenever it sets off (a new path, or
    # on from a sharp vertex), and keeps turning until the carrot is within `aligned`.
    turn_in_place: float = 0.5  # rad
    aligned: float = 0.1  # rad: the arc then leaves the path by under 1 cm
    turn_gain: float = 2.5  # 1/s: on the spot, w = gain * alpha (capped), so as not to overshoot
    goal_tolerance: float = 0.05  # m: tight, so that the next path starts with room around it
    min_goal_distance: float = 1.0  # m: goals nearer than this are redrawn
    goal_clearance: float = 0.2  # m beyond the robot radius: goals are feasible cells this far from walls
    stall_time: float = 5.0  # s with no progress along the path: a new goal
    off_path: float = 0.3  # m: replan to the same goal
    sharp_turn: float = 0.5  # rad: at a path vertex turning more, stop at the vertex and turn there
    # Giving way: the robber does not drive on while the cop stands this close (centre to centre)
    # within this angle of its heading; blocked for `stall_time`, it picks another goal.
    give_way: float = 0.8  # m
    give_way_angle: float = 1.3  # rad


class RandomGoalRobber:
    """Implements world.simulation.RobberDriver: picks a uniformly random feasible cell (with some room
    around it) as its goal, from its own generator; plans a path to it, drives there by pure
    pursuit, and repeats. Given `cop` (where the robber senses the cop, at the control rate), it
    gives way: it does not drive into the cop."""

    def __init__(
        self,
        grid: Grid,
        rng: np.random.Generator,
        settings: RobberSettings | None = None,
        planner: PathPlanner | None = None,
        cop: Callable[[], Point] | None = None,
    ) -> None:
        self.cop = cop
        self.grid = grid
        self.rng = rng
        self.settings = settings or RobberSettings()
        self.planner = planner or PathPlanner(grid)
        self._cells = np.argwhere(self.planner.clearance >= self.settings.goal_clearance - 1e-9)
        self.goal: tuple[float, float] | None = None
        self.path: Polyline | None = None
        self.goals_reached = 0
        self._progress = 0.0
        self._last_time = 0.0
        self._stall_mark = (0.0, 0.0)  # (time, progress) of the last progress
        self._turning = False  # turning on the spot until aligned with the carrot
        self._hold: float | None = None  # arc length of the sharp vertex the carrot waits at

    def reset(self, start: Pose) -> None:
        self.goal, self.path = None, None
        self.goals_reached = 0
        self._new_goal(start, 0.0)

    def _new_goal(self, pose: Pose, time: float) -> None:
        for _ in range(100):
            row, col = self._cells[self.rng.integers(len(self._cells))]
            goal = self.grid.centre_of(int(row), int(col))
            if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) < self.settings.min_goal_distance:
                continue
            points = self.planner.plan((pose[0], pose[1]), goal)
            if points is not None:
                self.goal, self.path = goal, Polyline(points)
                break
        self._set_off(time)

    def _set_off(self, time: float) -> None:
        """A new path: from its start, after turning to face along it."""
        self._progress = 0.0
        self._stall_mark = (time, 0.0)
        self._turning, self._hold = True, None

    def _replan(self, pose: Pose, time: float) -> None:
        assert self.goal is not None
        points = self.planner.plan((pose[0], pose[1]), self.goal)
        if points is None:
            self._new_goal(pose, time)
            return
        self.path = Polyline(points)
        self._set_off(time)

    def forecast(
        self, pose: Pose, time: float, horizon_s: float, dt_s: float, control_dt: float
    ) -> np.ndarray:
        """(K, 2) where the robber will be every `dt_s` s over `horizon_s` from `pose` at `time`: a copy
        of it (its plan and its generator's state, so its later goals too) driven on unicycle
        kinematics at the control rate, with no cop to give way to. The oracle's perfect
        information: the physics and the cop make the real course differ a little."""
        clone = copy.copy(self)
        clone.rng = copy.deepcopy(self.rng)
        clone.cop = None
        x, y, yaw = pose
        every = max(1, round(dt_s / control_dt))
        points = [(x, y)]
        for k in range(1, round(horizon_s / control_dt) + 1):
            v, w = clone.command((x, y, yaw), time + (k - 1) * control_dt)
            yaw += w * control_dt
            x, y = x + v * math.cos(yaw) * control_dt, y + v * math.sin(yaw) * control_dt
            if k % every == 0:
                points.append((x, y))
        return np.asarray(points)

    def _cop_ahead(self, pose: Pose) -> bool:
        """The cop stands in the way: within `give_way` m, within `give_way_angle` of the heading."""
        if self.cop is None:
            return False
        cx, cy = self.cop()
        dx, dy = cx - pose[0], cy - pose[1]
        cfg = self.settings
        if math.hypot(dx, dy) >= cfg.give_way:
            return False
        return abs(wrap_angle(math.atan2(dy, dx) - pose[2])) < cfg.give_way_angle

    def command(self, pose: Pose, time: float) -> tuple[float, float]:
        cfg = self.settings
        if self.path is None:
            self._new_goal(pose, time)
            if self.path is None:
                return 0.0, 0.0
        position = np.array(pose[:2])
        if np.linalg.norm(self.path.end - position) <= cfg.goal_tolerance:
            self.goals_reached += 1
            self._new_goal(pose, time)
        s, distance = self.path.project(position, self._progress - 0.05, self._progress + 0.5)
        if distance > cfg.off_path:
            self._replan(pose, time)
            s, distance = self.path.project(position, 0.0, 0.5)
        self._progress = max(self._progress, s)
        if self._progress - self._stall_mark[1] >= 0.05:
            self._stall_mark = (time, self._progress)
        elif time - self._stall_mark[0] > cfg.stall_time:
            self._new_goal(pose, time)  # blocked (by the cop): go somewhere else
        # The carrot waits at the next sharp vertex until the robber gets there: no corner cutting.
        vertices, turns = self.path.turn_angles()
        ahead = vertices[(turns > cfg.sharp_turn) & (vertices > self._progress + 0.03)]
        hold = float(ahead[0]) if len(ahead) else None
        if self._hold is not None and hold != self._hold:
            self._turning = True  # at the vertex: turn there, then set off along the next leg
        self._hold = hold
        limit = self.path.length if hold is None else hold
        carrot = self.path.point_at(min(self._progress + cfg.lookahead, limit))
        delta = carrot - position
        dist = float(np.linalg.norm(delta))
        if dist < 1e-6:
            return 0.0, 0.0
        alpha = wrap_angle(math.atan2(delta[1], delta[0]) - pose[2])
        if abs(alpha) > cfg.turn_in_place:
            self._turning = True
        elif abs(alpha) < cfg.aligned:
            self._turning = False
        if self._turning:
            return 0.0, clamp(cfg.turn_gain * alpha, -cfg.max_turn, cfg.max_turn)
        if self._cop_ahead(pose):
            return 0.0, 0.0
        curvature = 2.0 * math.sin(alpha) / max(dist, 1e-3)
        v = cfg.speed if abs(curvature) < 1e-9 else min(cfg.speed, cfg.max_turn / abs(curvature))
        v = min(v, dist * 2.0 + 0.05) if dist < cfg.lookahead * 0.99 else v  # slow down at a stop
        return v, clamp(v * curvature, -cfg.max_turn, cfg.max_turn)
