"""The cop's behaviour: pursue a sighting, else drive to the belief's best goal, and look round there."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planning.motion.goals import Goal, GoalChooser
from planning.motion.navigation import Navigator
from world.geometry import Point, Pose, clamp


@dataclass(frozen=True)
class CopSettings:
    """How the cop looks round after reaching a goal: for up to `look_steps` decision steps it turns
    on the spot (w = gain x heading error, capped) toward the heading that sees the most belief mass."""

    look_steps: int = 2
    look_gain: float = 3.0  # 1/s
    look_max_rate: float = 1.5  # rad/s
    look_done: float = 0.2  # rad: close enough to the look heading
    repursue: float = 0.25  # m: a pursued robber seen this close to the pursued point keeps the path
    # Keeping clear of the robber: the cop does not drive forward while its short-range sensor
    # finds the robber within `keep_clear` m (centre to centre) ahead of it; it may still turn.
    keep_clear: float = 0.6  # m

    def __post_init__(self) -> None:
        if self.look_steps < 0:
            raise ValueError(f"look steps must be non-negative, got {self.look_steps}")
        if self.keep_clear < 0:
            raise ValueError(f"keep_clear must be non-negative, got {self.keep_clear}")


class CopAgent:
    """The cop as an agent with a narrow interface: `reset(pose, belief)` at the start,
    `observe(belief, pose, sighting, answered)` after each decision step's evidence, and
    `command(pose)` at the control rate. `goal` and `path` say where it is heading. `proximity` is
    its short-range sensor (a sonar ring): where the robber is when it is near and in line of
    sight, else None; it only keeps the cop from driving into the robber and never enters the
    belief."""

    def __init__(
        self,
        navigator: Navigator,
        chooser: GoalChooser,
        settings: CopSettings | None = None,
        proximity: Callable[[], Point | None] | None = None,
    ) -> None:
        self.proximity = proximity
        self.navigator = navigator
        self.chooser = chooser
        self.settings = settings or CopSettings()
        self.goal: Goal | None = None
        self.directed = False  # the current goal was given by a planner (`direct`), not chosen here
        self._look_left = 0
        self._look_heading: float | None = None
        self.held_back = 0  # control periods in which a forward command was held back

    def reset(self, pose: Pose, belief: np.ndarray) -> None:
        """A new episode: forget every goal and plan, then choose the first goal on `belief`."""
        self.navigator.reset()
        self.goal, self._look_heading, self._look_left = None, None, 0
        self.held_back, self.directed = 0, False
        self.observe(belief, pose)

    @property
    def path(self) -> np.ndarray | None:
        """Waypoints (K, 2) of the path to the current goal, if there is one."""
        return (
            self.navigator.path.points if self.navigator.path is not None and self.goal is not None else None
        )

    def command(self, pose: Pose) -> tuple[float, float]:
        """The cop's (v, w) at the control rate: look round, or follow the navigator, never driving
        forward into a robber it has just seen close by."""
        if self._look_heading is not None:
            s = self.settings
            error = math.remainder(self._look_heading - pose[2], 2 * math.pi)
            return 0.0, clamp(s.look_gain * error, -s.look_max_rate, s.look_max_rate)
        v, w = self.navigator.command(pose)
        near = self._closing_in(pose)
        if v > 0.0 and near is not None:
            # Held back: turn the camera toward the robber instead, so a robber that stands its ground
            # beside the cop (it gives way to a cop ahead of it) is seen, not waited for forever.
            self.held_back += 1
            s = self.settings
            error = math.remainder(math.atan2(near[1] - pose[1], near[0] - pose[0]) - pose[2], 2 * math.pi)
            return 0.0, clamp(s.look_gain * error, -s.look_max_rate, s.look_max_rate)
        return v, w

    def _closing_in(self, pose: Pose) -> Point | None:
        """Where the robber is when driving forward would bring the cop closer to a robber its sensor
        finds within `keep_clear` ahead; None otherwise."""
        near = None if self.proximity is None else self.proximity()
        if near is None:
            return None
        dx, dy = near[0] - pose[0], near[1] - pose[1]
        ahead = dx * math.cos(pose[2]) + dy * math.sin(pose[2]) > 0.0
        return near if ahead and math.hypot(dx, dy) < self.settings.keep_clear else None

    def direct(self, point: Point, pose: Pose) -> None:
        """Drive to `point`, a goal a planner chose: it is held until reached (then the cop looks
        round as usual), found unreachable, or a sighting of the robber calls for pursuit."""
        self._set_goal(Goal((float(point[0]), float(point[1])), math.nan), pose)
        self.directed = self.goal is not None

    def _set_goal(self, goal: Goal, pose: Pose) -> None:
        self.directed = False
        self.goal = goal
        self._look_heading, self._look_left = None, 0
        if not self.navigator.set_goal(goal.point, pose):
            self.goal = None

    def _on_course(self, pursuit: Goal) -> bool:
        """True when the cop already pursues a point within `repursue` m of this one along a path it
        can follow: the path is kept (no replanning at every sighting of a robber that barely moved)."""
        nav, current = self.navigator, self.goal
        if current is None or not current.pursuit or nav.path is None or nav.reached or nav.unreachable:
            return False
        moved = math.hypot(pursuit.point[0] - current.point[0], pursuit.point[1] - current.point[1])
        return moved < self.settings.repursue

    def _looking(self, pose: Pose, answered: bool) -> bool:
        """Count down a look round; True while it goes on."""
        self._look_left -= 1
        done = abs(math.remainder(self._look_heading - pose[2], 2 * math.pi)) < self.settings.look_done  # type: ignore[operator]
        if self._look_left > 0 and not done and not answered:
            return True
        self._look_heading = None
        return False

    def observe(
        self, belief: np.ndarray, pose: Pose, sighting: Point | None = None, answered: bool = False
    ) -> None:
        """Choose where to go after new evidence: pursue a sighting (the robber's world position);
        else the belief's best goal when there is none, it was reached (after a look round), an
        answer arrived, or a much better one appeared."""
        xy = (pose[0], pose[1])
        if sighting is not None:
            goal = self.chooser.pursuit(xy, sighting)
            if not self._on_course(goal):
                self._set_goal(goal, pose)
            return
        if self._look_heading is not None:
            if self._looking(pose, answered):
                return
        elif self.goal is not None and self.navigator.reached and self.settings.look_steps > 0:
            self._look_heading = self.chooser.look_heading(belief, pose)
            self._look_left = self.settings.look_steps
            self.goal = None
            return
        nav = self.navigator
        if self.directed and self.goal is not None and not (nav.reached or nav.unreachable):
            return
        if self.goal is None or self.goal.pursuit or nav.reached or nav.unreachable or answered:
            self._set_goal(self.chooser.choose(belief, xy), pose)
            return
        goal = self.chooser.choose(belief, xy, current=self.goal.point)
        if goal.point != self.goal.point:
            self._set_goal(goal, pose)
