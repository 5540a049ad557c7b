"""What a scheduler that plans for the capture may read of the search, as plain data and callables."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from estimation.camera import CameraSensor
from estimation.grid import Grid
from estimation.motion import MotionModel
from planning.motion.goals import GoalChooser
from planning.motion.paths import PathPlanner
from world.geometry import Pose


@dataclass(frozen=True, eq=False)
class SearchContext:
    """The search as a scheduler sees it, never the MuJoCo world: the cop's pose now (a callable,
    read at each decision), the cop's own goal chooser, the path planner, the camera model, the
    robber's motion model (one step per decision step), and the timing of the loop.

    A scheduler that chooses the cop's goal as well as the question returns it in `Decision.goal`;
    the cop then drives there until it reaches it, finds it unreachable or sees the robber."""

    grid: Grid
    cop_pose: Callable[[], Pose]
    chooser: GoalChooser
    planner: PathPlanner
    camera: CameraSensor
    motion: MotionModel
    question_period: int  # decision steps between two questions
    step_s: float  # simulated seconds per decision step
    cop_speed: float  # m/s: the cop's cruise speed along a path
    capture_range: float  # m: a detection this close is a capture
