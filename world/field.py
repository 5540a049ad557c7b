"""The grid world's scene: a target robot on an open field, watched by fixed cameras over patches of it.

The scene conventions (assets/scenes/gridworld.xml): `map_bounds` and `room_*` sites as in any scene,
a `target` body on planar joints `target_x`, `target_y` with world-frame velocity servos `target_vx`,
`target_vy`, geoms `target_base` and `target_tower`, cameras `camera_1` .. `camera_n` each above its
`patch_1` .. `patch_n` site, and the numerics `belief_grid`, `camera_detection` and
`camera_false_alarm` (one rate per camera). There is no cop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from world import names
from world.backend import Frames, load_mujoco
from world.errors import SceneError
from world.layout import Layout, PatchCamera, Wall
from world.scenes import Scene, _cameras, _grid, _ModelReader, _robber_shape, _rooms, compile_model

if TYPE_CHECKING:
    import mujoco

TARGET_BODY = "target"
TARGET_JOINTS = ("target_x", "target_y")
TARGET_ACTUATORS = ("target_vx", "target_vy")
TARGET_BASE_GEOM = "target_base"
TARGET_TOWER_GEOM = "target_tower"
PATCH_SITE_PREFIX = "patch_"
PATCH_CAMERA_PREFIX = "camera_"
DETECTION_NUMERIC = "camera_detection"
FALSE_ALARM_NUMERIC = "camera_false_alarm"


def _patch_cameras(r: _ModelReader) -> tuple[PatchCamera, ...]:
    patches = sorted(
        (int(n[len(PATCH_SITE_PREFIX) :]), i)
        for i, n in enumerate(r.sites)
        if n.startswith(PATCH_SITE_PREFIX) and n[len(PATCH_SITE_PREFIX) :].isdigit()
    )
    if not patches or [k for k, _ in patches] != list(range(1, len(patches) + 1)):
        raise r.fail(f"the patches must be sites {PATCH_SITE_PREFIX}1 .. {PATCH_SITE_PREFIX}n")
    n = len(patches)
    rates = {}
    for numeric in (DETECTION_NUMERIC, FALSE_ALARM_NUMERIC):
        data = r.numeric(numeric)
        if data is None or len(data) != n or not np.all((data >= 0.0) & (data <= 1.0)):
            raise r.fail(f"numeric {numeric!r} must hold {n} probabilities, one per camera")
        rates[numeric] = data
    out = []
    for k, site in patches:
        camera = f"{PATCH_CAMERA_PREFIX}{k}"
        i = r.require("camera", camera, r.cameras)
        if not r.model.cam_projection[i]:
            raise r.fail(
                f"camera {camera!r} must be orthographic, looking straight down on {PATCH_SITE_PREFIX}{k}"
            )
        patch = r.site_footprint(site)
        if abs(patch.yaw) > 1e-6:
            raise r.fail(f"patch {PATCH_SITE_PREFIX}{k} must be axis-aligned")
        out.append(
            PatchCamera(
                name=camera,
                patch=patch,
                detection_rate=float(rates[DETECTION_NUMERIC][k - 1]),
                false_alarm_rate=float(rates[FALSE_ALARM_NUMERIC][k - 1]),
            )
        )
    return tuple(out)


def read_field_layout(model: mujoco.MjModel, scene: str, source: Path | str = "<model>") -> Layout:
    """The grid world's map from the compiled model (see the module's conventions)."""
    r = _ModelReader(model, source)
    b = r.site_footprint(r.require("site", names.BOUNDS_SITE, r.sites))
    (cx, cy), (hx, hy) = b.center, b.half_size
    rooms = _rooms(r)
    walls = tuple(
        Wall(name=n, footprint=r.geom_footprint(i), height=2.0 * float(model.geom_size[i, 2]))
        for i, n in r.world_geoms(names.WALL_GEOM_PREFIX, names.OUTER_WALL_GEOM_PREFIX)
    )
    bounds = (cx - hx, cx + hx, cy - hy, cy + hy)
    grid_shape, grid_resolution = _grid(r, bounds)
    if grid_shape is None or grid_resolution is None:
        raise r.fail(f"the grid world needs a {names.BELIEF_GRID_NUMERIC!r} numeric")
    shape = _robber_shape(r, TARGET_BASE_GEOM, TARGET_TOWER_GEOM)
    return Layout(
        scene=scene,
        bounds=(cx - hx, cx + hx, cy - hy, cy + hy),
        rooms=rooms,
        landmarks=(),
        walls=walls,
        cameras=_cameras(r, rooms),
        robot_radius=shape.base_radius,
        cop_camera=None,
        robber_shape=shape,
        questions=(),
        cop_start=(cx, cy, 0.0),
        grid_shape=grid_shape,
        grid_resolution=grid_resolution,
        patch_cameras=_patch_cameras(r),
    )


def load_field_scene(path: Path | str, name: str | None = None) -> Scene:
    """Load a grid-world MJCF file; SceneError (one line) for anything off the conventions."""
    path = Path(path)
    model = compile_model(path)
    layout = read_field_layout(model, name or path.stem, source=path)
    return Scene(name=name or path.stem, path=path, model=model, layout=layout)


@dataclass(frozen=True)
class FieldSettings:
    """Timing of the field and how the target drives from cell centre to cell centre."""

    decision_dt: float = 1.0  # simulated seconds per step
    control_dt: float = 0.1  # the target's controller runs at 10 Hz
    speed: float = 1.0  # m/s: the target's top speed (a cell of 0.5 m in about 0.6 s)
    gain: float = 4.0  # 1/s: the proportional gain from the position error to the commanded velocity

    def __post_init__(self) -> None:
        if not (self.decision_dt > 0 and self.control_dt > 0 and self.speed > 0 and self.gain > 0):
            raise ValueError(f"field timing, speed and gain must be positive, got {self}")


class FieldWorld:
    """The target on the field: `step(goal)` drives it through its servos towards a point for one decision
    step; `render(camera, width, height)` gives an offscreen RGB frame of any camera."""

    def __init__(self, scene: Scene, settings: FieldSettings | None = None) -> None:
        self.mj = mj = load_mujoco()
        self.scene = scene
        self.layout = scene.layout
        self.settings = s = settings or FieldSettings()
        self.model = m = scene.model
        self.data = mj.MjData(m)
        try:
            joints = [int(m.jnt_qposadr[self._id(mj.mjtObj.mjOBJ_JOINT, n)]) for n in TARGET_JOINTS]
            self._actuators = [self._id(mj.mjtObj.mjOBJ_ACTUATOR, n) for n in TARGET_ACTUATORS]
            body = self._id(mj.mjtObj.mjOBJ_BODY, TARGET_BODY)
        except KeyError as err:
            raise SceneError(f"scene file {scene.path} has no {err.args[0]}") from None
        self._qpos = joints
        self._offset = (float(m.body_pos[body, 0]), float(m.body_pos[body, 1]))
        dt = float(m.opt.timestep)
        self.substeps = round(s.control_dt / dt)
        self.controls_per_step = round(s.decision_dt / s.control_dt)
        if (
            self.substeps < 1
            or abs(self.substeps * dt - s.control_dt) > 1e-9
            or abs(self.controls_per_step * s.control_dt - s.decision_dt) > 1e-9
        ):
            raise SceneError(
                f"scene file {scene.path}: the decision step {s.decision_dt} s must be a multiple of the "
                f"control period {s.control_dt} s, itself a multiple of the physics timestep {dt} s"
            )
        self._cameras = {mj.mj_id2name(m, mj.mjtObj.mjOBJ_CAMERA, i) for i in range(m.ncam)}
        self._frames = Frames(self.model)
        self.reset((self.layout.cop_start[0], self.layout.cop_start[1]))

    def _id(self, kind: mujoco.mjtObj, name: str) -> int:
        index = self.mj.mj_name2id(self.model, kind, name)
        if index < 0:
            raise KeyError(f"{kind.name.removeprefix('mjOBJ_').lower()} named {name!r}")
        return int(index)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def reset(self, target_xy: tuple[float, float]) -> None:
        """The target at rest at `target_xy`, time zero."""
        self.mj.mj_resetData(self.model, self.data)
        self.data.qpos[self._qpos] = (target_xy[0] - self._offset[0], target_xy[1] - self._offset[1])
        self.mj.mj_forward(self.model, self.data)

    def target_xy(self) -> tuple[float, float]:
        q = self.data.qpos
        return self._offset[0] + float(q[self._qpos[0]]), self._offset[1] + float(q[self._qpos[1]])

    def step(self, goal: tuple[float, float]) -> None:
        """One decision step: at the control rate, a velocity towards `goal` (proportional, capped at
        the top speed) through the servos; the physics does the rest."""
        s = self.settings
        if not (math.isfinite(goal[0]) and math.isfinite(goal[1])):
            raise ValueError(f"the target's goal must be finite, got {goal}")
        for _ in range(self.controls_per_step):
            x, y = self.target_xy()
            vx, vy = s.gain * (goal[0] - x), s.gain * (goal[1] - y)
            scale = min(1.0, s.speed / max(math.hypot(vx, vy), 1e-12))
            self.data.ctrl[self._actuators] = (vx * scale, vy * scale)
            for _ in range(self.substeps):
                self.mj.mj_step(self.model, self.data)
        self.data.ctrl[self._actuators] = 0.0
        self.mj.mj_forward(self.model, self.data)

    @property
    def camera_names(self) -> tuple[str, ...]:
        return tuple(sorted(self._cameras))

    def render(self, camera: str, width: int, height: int) -> np.ndarray:
        """An offscreen RGB frame (height, width, 3) uint8 of a named camera."""
        if camera not in self._cameras:
            raise ValueError(f"unknown camera {camera!r}; cameras: {', '.join(self.camera_names)}")
        return self._frames.render(self.data, camera, width, height)

    def close(self) -> None:
        """Free the renderers' OpenGL contexts."""
        self._frames.close()
