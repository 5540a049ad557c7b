"""Goal-to-goal driving for the cop: plan a path, turn onto it, track it with the MPC, replan."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from estimation.grid import Grid
from planning.motion.mpc import MPC, MPCSolution
from planning.motion.paths import PathPlanner, Polyline
from world.geometry import Point, Pose, clamp, wrap_angle


@dataclass(frozen=True)
class NavigatorSettings:
    """How the cop follows its path. control_dt must match the rate `command` is called at."""

    control_dt: float = 0.1
    cruise_speed: float = 0.45  # m/s along straight stretches of the reference
    corner_speed: float = 0.15  # m/s at a right-angle turn of the path
    corner_accel: float = 0.6  # m/s of reference speed gained per metre away from a turn
    goal_tolerance: float = 0.08  # m
    turn_in_place: float = 1.0  # rad off the path's heading: turn on the spot first ...
    turn_done: float = 0.25  # ... until within this
    turn_gain: float = 3.0  # rad/s per rad while turning on the spot
    off_path: float = 0.3  # m from the path: replan
    stall_time: float = 4.0  # s without progress along the path: replan
    stall_progress: float = 0.05  # m


class Navigator:
    """Drives the cop to a goal: `set_goal(goal)`, then `command(pose)` at the control rate until
    `reached`. The path comes from a PathPlanner on the grid, the (v, w) from the MPC."""

    def __init__(
        self,
        grid: Grid,
        mpc: MPC | None = None,
        settings: NavigatorSettings | None = None,
        planner: PathPlanner | None = None,
    ) -> None:
        self.grid = grid
        self.mpc = mpc or MPC()
        self.settings = settings or NavigatorSettings()
        self.planner = planner or PathPlanner(grid)
        self.reset()

    def reset(self) -> None:
        """No goal, no path, and the MPC's warm start forgotten (a new episode)."""
        self.goal: np.ndarray | None = None
        self.path: Polyline | None = None
        self.unreachable = False
        self.replans = 0
        self.last_solution: MPCSolution | None = None
        self.mpc.reset()
        self._reset_tracking()

    def _reset_tracking(self) -> None:
        self._progress = 0.0
        self._turning = False
        self._last_command = (0.0, 0.0)
        self._stall_clock = 0.0
        self._stall_mark = 0.0
        self._reached = False

    @property
    def reached(self) -> bool:
        """True once the cop stands within the goal tolerance of the (feasible) goal."""
        return self._reached

    def set_goal(self, goal: Point, pose: Pose | None = None) -> bool:
        """A new goal; plans now when `pose` is given (else at the next `command`). Returns False
        when the goal is known to be unreachable."""
        self.goal = np.asarray(goal, dtype=float)[:2]
        self.path = None
        self.unreachable = False
        self._reset_tracking()
        if pose is not None:
            return self._plan(pose)
        return True

    def _plan(self, pose: Pose) -> bool:
        assert self.goal is not None
        points = self.planner.plan((pose[0], pose[1]), (float(self.goal[0]), float(self.goal[1])))
        self._progress = 0.0
        self._stall_clock = self._stall_mark = 0.0
        if points is None:
            self.path, self.unreachable = None, True
            return False
        self.path = Polyline(points)
        return True

    def reference(self, pose: Pose) -> np.ndarray:
        """The MPC's reference (N+1, 3) from the cop's progress along the path: points spaced by a
        speed that slows down near turns, ending at the goal."""
        assert self.path is not None
        s_cfg, mpc = self.settings, self.mpc.settings
        path = self.path
        corners, turns = path.turn_angles()
        limits = s_cfg.cruise_speed - (s_cfg.cruise_speed - s_cfg.corner_speed) * np.clip(
            turns / (np.pi / 2), 0, 1
        )
        s = self._progress
        arcs = [s]
        for _ in range(mpc.intervals):
            v = s_cfg.cruise_speed
            if len(corners):
                v = min(v, float(np.min(limits + s_cfg.corner_accel * np.abs(corners - s))))
            s = min(s + v * mpc.dt, path.length)
            arcs.append(s)
        a = np.asarray(arcs)
        xy = path.point_at(a)
        heading = path.heading_at(a)
        # Headings near the cop's yaw, continuous along the horizon.
        heading = pose[2] + np.array([wrap_angle(h - pose[2]) for h in heading])
        heading = np.concatenate(
            [[heading[0]], heading[0] + np.cumsum([wrap_angle(d) for d in np.diff(heading)])]
        )
        return np.column_stack([xy, heading])

    def command(self, pose: Pose) -> tuple[float, float]:
        """(v, w) for the next control period from the cop's pose."""
        cfg = self.settings
        if self.goal is None or self._reached:
            return self._issue((0.0, 0.0))
        if self.path is None and (self.unreachable or not self._plan(pose)):
            return self._issue((0.0, 0.0))
        assert self.path is not None
        position = np.array(pose[:2])
        if np.linalg.norm(self.path.end - position) <= cfg.goal_tolerance:
            self._reached = True
            return self._issue((0.0, 0.0))
        window = cfg.cruise_speed * cfg.control_dt * 3 + 0.2
        s, distance = self.path.project(position, self._progress - 0.05, self._progress + window)
        if distance > cfg.off_path:
            self.replans += 1
            self._plan(pose)
            return self.command(pose) if self.path is not None else self._issue((0.0, 0.0))
        self._progress = max(self._progress, s)
        # Stalled (pushed, blocked by the robber): replan from here.
        self._stall_clock += cfg.control_dt
        if self._progress - self._stall_mark >= cfg.stall_progress:
            self._stall_clock, self._stall_mark = 0.0, self._progress
        elif self._stall_clock > cfg.stall_time and not self._turning:
            self.replans += 1
            self._plan(pose)
            return self._issue((0.0, 0.0))
        # Turn on the spot (a round base turns without sweeping anything) when far off heading.
        ahead = self.path.point_at(min(self._progress + 0.3, self.path.length)) - position
        error = wrap_angle(math.atan2(ahead[1], ahead[0]) - pose[2]) if np.linalg.norm(ahead) > 0.05 else 0.0
        if abs(error) > cfg.turn_in_place or (self._turning and abs(error) > cfg.turn_done):
            self._turning = True
            w_max = self.mpc.settings.w_max
            return self._issue((0.0, clamp(cfg.turn_gain * error, -w_max, w_max)))
        self._turning = False
        self.last_solution = self.mpc.solve(pose, self.reference(pose), last_command=self._last_command)
        return self._issue(self.last_solution.command)

    def _issue(self, command: tuple[float, float]) -> tuple[float, float]:
        self._last_command = command
        return command
