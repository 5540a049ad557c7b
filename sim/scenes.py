"""Scene registry: names -> MJCF files in assets/scenes, compiled into a model plus its Layout."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from sim import names
from sim.layout import CameraSpec, Footprint, Landmark, Layout, Room, Wall

ASSETS_DIR = Path(__file__).resolve().parent.parent / "assets"
SCENES_DIR = ASSETS_DIR / "scenes"

# An explicit registry: scene name -> MJCF file name under assets/scenes.
SCENES: dict[str, str] = {
    "fleming": "fleming.xml",
}


class SceneError(ValueError):
    """A scene that cannot be loaded: unknown name, missing or malformed MJCF, missing elements."""


@dataclass(frozen=True, eq=False)
class Scene:
    """A compiled scene: its name, MJCF path, MuJoCo model and pure-data layout."""

    name: str
    path: Path
    model: mujoco.MjModel
    layout: Layout


def scene_names() -> tuple[str, ...]:
    return tuple(sorted(SCENES))


def scene_path(name: str) -> Path:
    """The MJCF file of a registered scene; SceneError listing the known scenes otherwise."""
    try:
        return SCENES_DIR / SCENES[name]
    except KeyError:
        raise SceneError(f"unknown scene {name!r}; known scenes: {', '.join(scene_names())}") from None


def compile_model(path: Path | str) -> mujoco.MjModel:
    """Compile an MJCF file; SceneError naming the file and MuJoCo's message on failure."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"scene file {path} does not exist")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:  # MuJoCo reports XML and compile errors as ValueError
        message = " ".join(str(err).split())
        raise SceneError(f"cannot load scene file {path}: {message}") from None


def load_scene(name: str) -> Scene:
    """Load a registered scene by name."""
    return load_scene_file(scene_path(name), name=name)


def load_scene_file(path: Path | str, name: str | None = None) -> Scene:
    """Load any MJCF file that follows the scene conventions of sim.names."""
    path = Path(path)
    model = compile_model(path)
    layout = read_layout(model, name or path.stem, source=path)
    return Scene(name=name or path.stem, path=path, model=model, layout=layout)


def display_name(key: str) -> str:
    """'billiard_room' -> 'Billiard Room': the MJCF slug of a room or landmark as people say it."""
    return " ".join(word.capitalize() for word in key.split("_"))


def _yaw_of(quat: np.ndarray) -> float:
    w, x, y, z = (float(v) for v in quat)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _names_of(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or "" for i in range(count)]


def read_layout(model: mujoco.MjModel, scene: str, source: Path | str = "<model>") -> Layout:
    """Read the map from the compiled model's named elements (see sim.names for the conventions)."""
    site_names = _names_of(model, mujoco.mjtObj.mjOBJ_SITE, model.nsite)
    geom_names = _names_of(model, mujoco.mjtObj.mjOBJ_GEOM, model.ngeom)
    cam_names = _names_of(model, mujoco.mjtObj.mjOBJ_CAMERA, model.ncam)

    def require(kind: str, name: str, pool: list[str]) -> int:
        if name not in pool:
            raise SceneError(f"scene file {source} has no {kind} named {name!r}")
        return pool.index(name)

    def site_footprint(i: int) -> Footprint:
        return Footprint(
            center=(float(model.site_pos[i, 0]), float(model.site_pos[i, 1])),
            half_size=(float(model.site_size[i, 0]), float(model.site_size[i, 1])),
            yaw=_yaw_of(model.site_quat[i]),
        )

    def geom_footprint(i: int) -> Footprint:
        return Footprint(
            center=(float(model.geom_pos[i, 0]), float(model.geom_pos[i, 1])),
            half_size=(float(model.geom_size[i, 0]), float(model.geom_size[i, 1])),
            yaw=_yaw_of(model.geom_quat[i]),
        )

    b = site_footprint(require("site", names.BOUNDS_SITE, site_names))
    (cx, cy), (hx, hy) = b.center, b.half_size
    bounds = (cx - hx, cx + hx, cy - hy, cy + hy)

    rooms = tuple(
        Room(name=display_name(n[len(names.ROOM_SITE_PREFIX) :]), key=n, footprint=site_footprint(i))
        for i, n in enumerate(site_names)
        if n.startswith(names.ROOM_SITE_PREFIX)
    )
    if not rooms:
        raise SceneError(f"scene file {source} has no room sites ({names.ROOM_SITE_PREFIX}*)")

    def room_of(point: tuple[float, float]) -> str:
        for room in rooms:
            if room.footprint.contains(np.asarray(point), margin=1e-6):
                return room.name
        return ""

    landmarks = tuple(
        Landmark(
            name=display_name(n[len(names.LANDMARK_GEOM_PREFIX) :]),
            key=n,
            footprint=geom_footprint(i),
            height=2.0 * float(model.geom_size[i, 2]),
            room=room_of((float(model.geom_pos[i, 0]), float(model.geom_pos[i, 1]))),
        )
        for i, n in enumerate(geom_names)
        if n.startswith(names.LANDMARK_GEOM_PREFIX) and model.geom_bodyid[i] == 0
    )
    walls = tuple(
        Wall(name=n, footprint=geom_footprint(i), height=2.0 * float(model.geom_size[i, 2]))
        for i, n in enumerate(geom_names)
        if n.startswith((names.WALL_GEOM_PREFIX, names.OUTER_WALL_GEOM_PREFIX)) and model.geom_bodyid[i] == 0
    )
    cameras = tuple(
        CameraSpec(
            name=n,
            position=tuple(float(v) for v in model.cam_pos[i]),  # type: ignore[arg-type]
            fovy_deg=float(model.cam_fovy[i]),
            orthographic=bool(model.cam_projection[i]),
            room=next(
                (
                    r.name
                    for r in rooms
                    if r.key == names.ROOM_SITE_PREFIX + n[len(names.SECURITY_CAMERA_PREFIX) :]
                ),
                None,
            ),
        )
        for i, n in enumerate(cam_names)
        if model.cam_bodyid[i] == 0
    )
    base = require("geom", names.COP_BASE_GEOM, geom_names)
    require("geom", names.ROBBER_BASE_GEOM, geom_names)
    require("camera", names.COP_CAMERA, cam_names)
    grid_shape, grid_resolution = None, None
    numeric = _names_of(model, mujoco.mjtObj.mjOBJ_NUMERIC, model.nnumeric)
    if names.BELIEF_GRID_NUMERIC in numeric:
        i = numeric.index(names.BELIEF_GRID_NUMERIC)
        data = model.numeric_data[model.numeric_adr[i] : model.numeric_adr[i] + model.numeric_size[i]]
        if len(data) != 3 or min(data) <= 0:
            raise SceneError(
                f"scene file {source}: {names.BELIEF_GRID_NUMERIC} must be 'rows cols cell_size'"
            )
        grid_shape, grid_resolution = (int(data[0]), int(data[1])), float(data[2])
    return Layout(
        scene=scene,
        bounds=bounds,
        rooms=rooms,
        landmarks=landmarks,
        walls=walls,
        cameras=cameras,
        robot_radius=float(model.geom_size[base, 0]),
        grid_shape=grid_shape,
        grid_resolution=grid_resolution,
    )
