"""The simulated world: two robots in a scene, advanced one decision step at a time, rendered offscreen."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from world import names
from world.backend import Frames, load_mujoco
from world.errors import SceneError
from world.geometry import Pose
from world.physics import Physics
from world.scenes import Scene, load_scene

Command = tuple[float, float]  # forward speed v (m/s), yaw rate w (rad/s)
CopController = Callable[[Pose], Command]  # called at the control rate with the cop's true pose
CopCommand = Command | CopController
Seed = int | np.random.SeedSequence | np.random.Generator | None


class RobberDriver(Protocol):
    """The robber's own behaviour, injected into the World (planning.motion.robber implements it)."""

    def reset(self, start: Pose) -> None:
        """Forget any plan; the robber now stands at `start`."""
        ...

    def command(self, pose: Pose, time: float) -> Command:
        """(v, w) for the next control period, from the robber's true pose and the simulated time."""
        ...


class StandStill:
    """A robber driver that never moves (for tests and scripted scenes)."""

    def reset(self, start: Pose) -> None:
        pass

    def command(self, pose: Pose, time: float) -> Command:
        return 0.0, 0.0


@dataclass(frozen=True)
class WorldSettings:
    """Timing of the world and how random robber starts are drawn."""

    decision_dt: float = 1.0  # simulated seconds per World.step
    control_dt: float = 0.1  # the controllers run at 10 Hz
    start_clearance: float = 0.1  # a random start keeps this much room beyond the robot radius
    start_separation: float = 1.0  # ... and at least this distance from the cop (the search's too)


@dataclass(frozen=True)
class StepReport:
    """What happened during one decision step. Contacts are counted in physics substeps;
    collisions are new touches (a contact that was not there the substep before): of a robot with a
    wall or furniture, and (`robot_collisions`) of the two robots with each other."""

    time: float
    cop_contacts: int
    robber_contacts: int
    cop_collisions: int
    robber_collisions: int
    robot_contacts: int  # substeps in which the cop and the robber touched
    robot_collisions: int = 0  # new touches of the cop and the robber

    @property
    def cop_touches(self) -> int:
        """New touches of the cop with anything: an obstacle or the robber."""
        return self.cop_collisions + self.robot_collisions


def _check_command(command: Command) -> None:
    """A drive command must be two finite numbers: NaN or infinity would be clamped silently by the
    actuators, or make the robot coast."""
    v, w = command
    if not (math.isfinite(v) and math.isfinite(w)):
        raise ValueError(f"a drive command (v, w) must be finite, got ({v}, {w})")


def _generator(seed: Seed) -> np.random.Generator:
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(seed)


class World:
    """Cop and robber in a scene. The cop follows `step`'s command; the robber its RobberDriver.

    The world is passive: it advances time, reports true poses and contacts, and renders cameras.
    Every motion goes through the robots' actuators; poses are only set at reset.
    """

    def __init__(
        self,
        scene: Scene | str,
        robber: RobberDriver | None = None,
        seed: Seed = None,
        settings: WorldSettings | None = None,
    ) -> None:
        self.scene = load_scene(scene) if isinstance(scene, str) else scene
        self.layout = self.scene.layout
        self.robber = robber if robber is not None else StandStill()
        self.settings = settings or WorldSettings()
        self.rng = _generator(seed)
        self.physics = Physics(self.scene.model)
        dt = self.physics.timestep
        s = self.settings
        self.substeps = round(s.control_dt / dt)
        self.controls_per_step = round(s.decision_dt / s.control_dt)
        if (
            abs(self.substeps * dt - s.control_dt) > 1e-9
            or abs(self.controls_per_step * s.control_dt - s.decision_dt) > 1e-9
        ):
            raise SceneError(
                f"scene file {self.scene.path}: the physics timestep {dt:g} s must divide the control "
                f"period {s.control_dt:g} s, itself a divisor of the decision step {s.decision_dt:g} s"
            )
        # frames are black until the derived quantities exist: a new renderer's mj_forward is on its own data
        self._frames = Frames(self.scene.model, made=lambda: self.physics.forward())
        mj = load_mujoco()
        self._cameras = {
            mj.mj_id2name(self.scene.model, mj.mjtObj.mjOBJ_CAMERA, i) for i in range(self.scene.model.ncam)
        }
        self.last_report = StepReport(0.0, 0, 0, 0, 0, 0)
        self.reset()

    # --- state -------------------------------------------------------------------------------
    def reset(self, cop_pose: Pose | None = None, robber_pose: Pose | None = None) -> None:
        """Both robots at rest: the cop at `cop_pose` (default: the scene's cop start), the robber at
        `robber_pose` or at a random feasible start drawn from the world's generator. Resets the
        robber driver too."""
        if cop_pose is None:
            cop_pose = self.layout.cop_start
        self.physics.reset()
        self.physics.place(names.COP_BODY, cop_pose)
        if robber_pose is None:
            robber_pose = self.random_pose(avoid=cop_pose[:2])
        self.physics.place(names.ROBBER_BODY, robber_pose)
        self.physics.forward()
        self.robber.reset(self.robber_pose())
        self._touching = self.physics.touching()
        self.last_report = StepReport(self.time, 0, 0, 0, 0, 0)

    def random_pose(self, avoid: tuple[float, float] | None = None) -> Pose:
        """A uniformly random feasible pose (clear of obstacles by the robot radius plus the start
        clearance, and away from `avoid`), drawn from the world's generator."""
        xmin, xmax, ymin, ymax = self.layout.bounds
        margin = self.layout.robot_radius + self.settings.start_clearance
        for _ in range(10_000):
            x, y, yaw = self.rng.uniform((xmin, ymin, -math.pi), (xmax, ymax, math.pi))
            if avoid is not None and math.hypot(x - avoid[0], y - avoid[1]) < self.settings.start_separation:
                continue
            if self.layout.is_clear((x, y), margin):
                return float(x), float(y), float(yaw)
        raise RuntimeError(f"no feasible start found in scene {self.layout.scene!r}")

    @property
    def time(self) -> float:
        """Simulated time (s) since reset."""
        return self.physics.time

    def cop_pose(self) -> Pose:
        return self.physics.pose(names.COP_BODY)

    def robber_pose(self) -> Pose:
        return self.physics.pose(names.ROBBER_BODY)

    # --- dynamics ----------------------------------------------------------------------------
    def step(self, cop_command: CopCommand = (0.0, 0.0)) -> StepReport:
        """Advance one decision step. `cop_command` is a fixed (v, w) held for the whole step, or a
        controller called at the control rate with the cop's true pose."""
        physics = self.physics
        controller = cop_command if callable(cop_command) else None
        if controller is None:
            _check_command(cop_command)  # type: ignore[arg-type]
        counts = [0, 0, 0, 0, 0, 0]  # contacts: cop, robber; onsets: cop, robber; robots: contacts, onsets
        was_cop, was_robber, were_robots = self._touching
        for _ in range(self.controls_per_step):
            v, w = controller(self.cop_pose()) if controller is not None else cop_command  # type: ignore[misc]
            if controller is not None:
                _check_command((v, w))
            physics.drive(names.COP_BODY, float(v), float(w))
            rv, rw = self.robber.command(self.robber_pose(), self.time)
            physics.drive(names.ROBBER_BODY, float(rv), float(rw))
            for _ in range(self.substeps):
                physics.step()
                cop, robber, robots = touching = physics.touching()
                if cop:
                    counts[0] += 1
                    counts[2] += not was_cop
                if robber:
                    counts[1] += 1
                    counts[3] += not was_robber
                counts[4] += robots
                counts[5] += robots and not were_robots
                was_cop, was_robber, were_robots = cop, robber, robots
                self._touching = touching
        # Derived quantities (body poses, cameras) for the state reached, so a render shows it as it
        # is now, whether or not a renderer was made just before (which runs mj_forward too).
        physics.forward()
        self.last_report = StepReport(self.time, *counts)
        return self.last_report

    # --- rendering ---------------------------------------------------------------------------
    @property
    def camera_names(self) -> tuple[str, ...]:
        return tuple(sorted(self._cameras))

    def render(self, camera: str = names.COP_CAMERA, width: int = 320, height: int = 240) -> np.ndarray:
        """An offscreen RGB frame (height, width, 3) uint8 of a named camera."""
        if camera not in self._cameras:
            raise ValueError(f"unknown camera {camera!r}; cameras: {', '.join(self.camera_names)}")
        return self._frames.render(self.physics.data, camera, width, height)

    def close(self) -> None:
        """Free the renderers' OpenGL contexts."""
        self._frames.close()

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
