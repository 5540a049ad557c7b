"""Thin wrapper over MjData that answers named questions: robot poses, drive commands, contacts."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from world import names
from world.backend import load_mujoco
from world.errors import SceneError
from world.geometry import Pose, wrap_angle

if TYPE_CHECKING:
    import mujoco

# Per robot, the MJCF convention of include/robots.xml and include/actuators.xml:
# planar joints <robot>_x, <robot>_y, <robot>_yaw and body-frame velocity servos
# <robot>_forward, <robot>_lateral (held at zero: the wheels' side grip), <robot>_turn.
JOINT_SUFFIXES = ("_x", "_y", "_yaw")
ACTUATOR_SUFFIXES = ("_forward", "_lateral", "_turn")
ROBOTS = (names.COP_BODY, names.ROBBER_BODY)


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    index = load_mujoco().mj_name2id(model, obj, name)
    if index < 0:
        kind = obj.name.removeprefix("mjOBJ_").lower()
        raise SceneError(f"the scene has no {kind} named {name!r}")
    return index


@dataclass(frozen=True)
class _Robot:
    """Ids of one robot, looked up once."""

    body: int
    qpos: tuple[int, int, int]  # addresses of x, y, yaw
    qvel: tuple[int, int, int]
    actuators: tuple[int, int, int]  # forward, lateral, turn
    offset: tuple[float, float]  # the body's position in the MJCF (joints measure from it)
    geoms: frozenset[int]  # colliding geoms of the robot


class Physics:
    """MjModel + MjData of a scene with the two robots; the only place that touches qpos and ctrl."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self._mj = mj = load_mujoco()
        self.model = model
        self.data = mj.MjData(model)
        self._robots = {name: self._robot(name) for name in ROBOTS}
        # Walls and furniture: colliding geoms of the world body (the floor does not collide).
        self.obstacle_geoms = frozenset(
            int(g)
            for g in np.flatnonzero(model.geom_bodyid == 0)
            if model.geom_contype[g] or model.geom_conaffinity[g]
        )

    def _robot(self, name: str) -> _Robot:
        m, mj = self.model, self._mj
        body = _id(m, mj.mjtObj.mjOBJ_BODY, name)
        joints = [_id(m, mj.mjtObj.mjOBJ_JOINT, name + s) for s in JOINT_SUFFIXES]
        actuators = [_id(m, mj.mjtObj.mjOBJ_ACTUATOR, name + s) for s in ACTUATOR_SUFFIXES]
        geoms = np.flatnonzero(m.geom_bodyid == body)
        return _Robot(
            body=body,
            qpos=tuple(int(m.jnt_qposadr[j]) for j in joints),  # type: ignore[arg-type]
            qvel=tuple(int(m.jnt_dofadr[j]) for j in joints),  # type: ignore[arg-type]
            actuators=tuple(actuators),  # type: ignore[arg-type]
            offset=(float(m.body_pos[body, 0]), float(m.body_pos[body, 1])),
            geoms=frozenset(int(g) for g in geoms if m.geom_contype[g] or m.geom_conaffinity[g]),
        )

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        return float(self.model.opt.timestep)

    def pose(self, robot: str) -> Pose:
        """True pose of a robot's base: (x, y, yaw)."""
        r = self._robots[robot]
        q = self.data.qpos
        return (
            r.offset[0] + float(q[r.qpos[0]]),
            r.offset[1] + float(q[r.qpos[1]]),
            wrap_angle(float(q[r.qpos[2]])),
        )

    def reset(self) -> None:
        self._mj.mj_resetData(self.model, self.data)

    def place(self, robot: str, pose: Pose) -> None:
        """Put a robot at rest at a pose (for reset only: motion goes through the actuators)."""
        r = self._robots[robot]
        self.data.qpos[list(r.qpos)] = (pose[0] - r.offset[0], pose[1] - r.offset[1], pose[2])
        self.data.qvel[list(r.qvel)] = 0.0
        self.data.ctrl[list(r.actuators)] = 0.0

    def forward(self) -> None:
        self._mj.mj_forward(self.model, self.data)

    def drive(self, robot: str, v: float, w: float) -> None:
        """Set a robot's body-frame velocity servos: forward speed v (m/s), yaw rate w (rad/s).
        The actuators' ctrlrange clips the command."""
        forward, lateral, turn = self._robots[robot].actuators
        ctrl = self.data.ctrl
        ctrl[forward] = v
        ctrl[lateral] = 0.0
        ctrl[turn] = w

    def step(self) -> None:
        self._mj.mj_step(self.model, self.data)

    def touching(self) -> tuple[bool, bool, bool]:
        """Whether, in the current contacts, the cop touches a wall or furniture, the robber does,
        and the two robots touch each other."""
        d = self.data
        if d.ncon == 0:
            return False, False, False
        cop = self._robots[names.COP_BODY].geoms
        robber = self._robots[names.ROBBER_BODY].geoms
        obstacles = self.obstacle_geoms
        cop_hit = robber_hit = robots = False
        for g1, g2 in d.contact.geom[: d.ncon]:
            a, b = int(g1), int(g2)
            if (a in cop and b in obstacles) or (b in cop and a in obstacles):
                cop_hit = True
            elif (a in robber and b in obstacles) or (b in robber and a in obstacles):
                robber_hit = True
            elif (a in cop and b in robber) or (b in cop and a in robber):
                robots = True
        return cop_hit, robber_hit, robots
