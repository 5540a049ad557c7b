"""The reference cop that knows where the robber is: it drives to intercept it, re-planned every step."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planning.motion.goals import Goal
from planning.motion.navigation import Navigator
from world.geometry import Point, Pose, clamp


@dataclass(frozen=True)
class InterceptSettings:
    """How the intercepting cop closes in. The robber's course over `horizon_s` is its forecast (the
    robber's own driving played forward, later goals included) or, with none, straight ahead at its
    measured speed, stopped at the first wall; the goal is the first predicted point the cop can
    come within `reach` of no later than the robber gets there. Within `chase_range` of a robber in
    line of sight the cop drives straight at it, at v = top speed x cos(bearing error) and the same
    turn rate as below, so its camera comes onto the robber on the way (an intercept point beside the
    robber's course lets it pass outside the camera's view); within `face_range` it stops and turns
    its camera onto it (w = gain x bearing error, capped), so the camera, not the planner, decides
    the capture. The straight drive keeps `chase_clearance` of room except near its two ends, so a
    door frame between the two is passed on the planner's path. Chosen on the tuning seeds 100-199
    (ranges 1.5-6 m, room 0-0.2 m tried): 0.25 steps sooner on average than without the chase, a
    row sooner on 1 seed against 2 (with 0.1 m of room the cop touched a door frame on seed 95)."""

    horizon_s: float = 30.0  # s of the robber's course considered
    reach: float = 0.8  # m: as near as the cop must come (the capture range is 1.0 m)
    dt_s: float = 0.25  # s between two predicted points
    face_range: float = 0.8  # m: stop and face the robber this close (the capture range is 1.0 m)
    face_gain: float = 3.0  # 1/s
    face_max_rate: float = 1.5  # rad/s
    chase_range: float = 4.0  # m: a robber in line of sight this close is driven at
    chase_clearance: float = 0.2  # m of room (beyond the robot's radius) the straight drive keeps
    chase_leave: float = 0.5  # m: near the cop and the robber the straight drive needs no room

    def __post_init__(self) -> None:
        if not (self.horizon_s > 0.0 and self.dt_s > 0.0 and self.face_range > 0.0):
            raise ValueError("an intercept needs a positive horizon, time step and facing range")
        if not (self.chase_range >= 0.0 and self.chase_clearance >= 0.0 and self.chase_leave >= 0.0):
            raise ValueError("the chase's range, room and leave must be non-negative")


class InterceptCop:
    """The cop of the `oracle` reference, with the CopAgent's interface (`reset`, `observe`,
    `command`, `goal`, `path`): `target()` is the robber's true pose, read at every decision step,
    and `forecast(horizon_s, dt_s)` its positions every dt_s s from now (None: unknown).
    No hysteresis, no look round: the goal is the intercept point of the robber's predicted course,
    chosen anew each step, and the navigator (paths, MPC) drives there."""

    def __init__(
        self,
        navigator: Navigator,
        target: Callable[[], Pose],
        cop_speed: float,
        step_s: float,
        settings: InterceptSettings | None = None,
        forecast: Callable[[float, float], np.ndarray] | None = None,
    ) -> None:
        self.navigator = navigator
        self.target = target
        self.forecast = forecast
        self.cop_speed = cop_speed
        self.step_s = step_s
        self.settings = settings or InterceptSettings()
        self.goal: Goal | None = None
        self.directed = False
        self.held_back = 0
        self._last: Pose | None = None

    def reset(self, pose: Pose, belief: np.ndarray) -> None:
        self.navigator.reset()
        self.goal, self._last, self.held_back = None, None, 0
        self.observe(belief, pose)

    @property
    def path(self) -> np.ndarray | None:
        nav = self.navigator
        return nav.path.points if nav.path is not None and self.goal is not None else None

    def robber_speed(self, robber: Pose) -> float:
        """The robber's speed (m/s) over the last decision step; 0 at the first."""
        if self._last is None:
            return 0.0
        return math.hypot(robber[0] - self._last[0], robber[1] - self._last[1]) / self.step_s

    def course(self, robber: Pose, speed: float) -> np.ndarray:
        """(K, 2) the robber's predicted positions every `dt_s` from now: its forecast where there is
        one, else straight ahead at `speed` until the first point it could not stand on (then it
        stays there)."""
        s = self.settings
        if self.forecast is not None:
            return self.forecast(s.horizon_s, s.dt_s)
        t = np.arange(0.0, s.horizon_s + 1e-9, s.dt_s)
        heading = np.array([math.cos(robber[2]), math.sin(robber[2])])
        points = np.asarray(robber[:2], dtype=float) + speed * t[:, None] * heading
        grid = self.navigator.grid
        ok = np.array([grid.is_feasible((float(x), float(y))) for x, y in points])
        if not ok.all():
            first = int(np.argmin(ok))
            points[first:] = points[max(first - 1, 0)]
        return points

    def intercept(self, cop_xy: Point, robber: Pose) -> Point:
        """The first point of the robber's predicted course the cop comes within `reach` of no later
        than the robber gets there (the course's end when there is none)."""
        s = self.settings
        points = self.course(robber, self.robber_speed(robber))
        distance = self.navigator.planner.distances_from(cop_xy)
        grid = self.navigator.grid
        cells = [grid.cell_of(p) for p in points]
        travel = np.array(
            [distance[r, c] if grid.contains_cell(r, c) else math.inf for r, c in cells], dtype=float
        )
        t = np.arange(len(points)) * s.dt_s
        soon = np.nonzero(travel - s.reach <= self.cop_speed * t)[0]
        x, y = points[int(soon[0])] if len(soon) else points[-1]
        return float(x), float(y)

    def observe(
        self, belief: np.ndarray, pose: Pose, sighting: Point | None = None, answered: bool = False
    ) -> None:
        """Re-plan on the robber's true pose: the intercept point of its predicted course."""
        robber = self.target()
        point = self.intercept((pose[0], pose[1]), robber)
        self.goal = Goal(point, math.inf, pursuit=True)
        if not self.navigator.set_goal(point, pose):
            self.goal = None
        self._last = robber

    def _in_sight(self, pose: Pose, robber: Pose, within: float, clearance: float = 0.0) -> Point | None:
        """The robber's position when it is within `within` m and in line of sight, else None; with a
        `clearance`, the segment must keep that much room except within `chase_leave` of either end
        (the cop and the robber may stand close to furniture; a doorway between them is refused)."""
        xy, there = (pose[0], pose[1]), (robber[0], robber[1])
        if math.hypot(there[0] - xy[0], there[1] - xy[1]) > within:
            return None
        planner, leave = self.navigator.planner, self.settings.chase_leave if clearance > 0.0 else 0.0
        middle = ((xy[0] + there[0]) / 2.0, (xy[1] + there[1]) / 2.0)
        seen = planner.line_of_sight(xy, middle, clearance, leave) and planner.line_of_sight(
            there, middle, clearance, leave
        )
        return there if seen else None

    def _close(self, pose: Pose) -> Point | None:
        """The robber's position when it is within `face_range` and in line of sight, else None."""
        return self._in_sight(pose, self.target(), self.settings.face_range)

    def command(self, pose: Pose) -> tuple[float, float]:
        """(v, w) at the control rate: turn onto a close robber in sight; drive at one in sight within
        `chase_range` (slowing as it turns, so the camera comes onto it); else follow the navigator."""
        s = self.settings
        close = self._close(pose)
        there = close or self._in_sight(pose, self.target(), s.chase_range, s.chase_clearance)
        if there is None:
            return self.navigator.command(pose)
        error = math.remainder(math.atan2(there[1] - pose[1], there[0] - pose[0]) - pose[2], 2 * math.pi)
        w = clamp(s.face_gain * error, -s.face_max_rate, s.face_max_rate)
        if close is not None:
            self.held_back += 1
            return 0.0, w
        return self.cop_speed * max(0.0, math.cos(error)), w

    def direct(self, point: Point, pose: Pose) -> None:
        """A planner's goal means nothing to a cop that knows where the robber is."""
