"""Scene files: names -> MJCF files in assets/scenes (package data), compiled into a model and its Layout."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from assets import SCENES_DIR
from world import names
from world.backend import load_mujoco
from world.errors import SceneError
from world.files import input_fault
from world.layout import (
    DEFAULT_QUESTIONS,
    DIRECTIONS,
    LANDMARK_RELATIONS,
    ROOM_RELATIONS,
    CameraMount,
    CameraSpec,
    Footprint,
    GaussianComponent,
    Landmark,
    Layout,
    Question,
    RobberShape,
    Room,
    Wall,
)

if TYPE_CHECKING:
    import mujoco

MAX_GRID_CELLS = 40_000  # a larger belief grid is refused (the paper's Fleming grid: 9,792 cells)
MIN_PRIOR_INSIDE = 0.01  # the least share of the prior's mass that must lie inside the map bounds

# An explicit registry: scene name -> MJCF file name under assets/scenes.
SCENES: dict[str, str] = {
    "fleming": "fleming.xml",
}

__all__ = ["SCENES", "SCENES_DIR", "Scene", "SceneError", "load_scene", "load_scene_file", "read_layout"]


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
    fault = input_fault(path)
    if fault is not None:
        raise SceneError(f"scene file {path} {fault}")
    mj = load_mujoco()
    # MuJoCo's warnings (a NaN in the XML) would go to the terminal and to MUJOCO_LOG.TXT in the
    # working folder; they are taken here instead, and a scene that draws one is refused.
    warned: list[str] = []
    previous = mj.get_mju_user_warning()
    mj.set_mju_user_warning(warned.append)
    try:
        model = mj.MjModel.from_xml_path(str(path))
    except ValueError as err:  # MuJoCo reports XML and compile errors as ValueError
        message = " ".join(str(err).split())
        raise SceneError(f"cannot load scene file {path}: {message}") from None
    finally:
        mj.set_mju_user_warning(previous)
    if warned:
        raise SceneError(f"cannot load scene file {path}: MuJoCo warns: {' '.join(warned[0].split())}")
    return model


def load_scene(name: str) -> Scene:
    """Load a registered scene by name."""
    return load_scene_file(scene_path(name), name=name)


def load_scene_file(path: Path | str, name: str | None = None) -> Scene:
    """Load any MJCF file that follows the scene conventions of world.names."""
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


class _ModelReader:
    """Named elements of a compiled model, looked up once; SceneError naming the file when one is missing."""

    def __init__(self, model: mujoco.MjModel, source: Path | str) -> None:
        self.mj = load_mujoco()
        self.model = model
        self.source = source
        obj = self.mj.mjtObj
        self.sites = self._names(obj.mjOBJ_SITE, model.nsite)
        self.geoms = self._names(obj.mjOBJ_GEOM, model.ngeom)
        self.cameras = self._names(obj.mjOBJ_CAMERA, model.ncam)
        self.numerics = self._names(obj.mjOBJ_NUMERIC, model.nnumeric)
        self.texts = self._names(obj.mjOBJ_TEXT, model.ntext)

    def _names(self, obj: mujoco.mjtObj, count: int) -> list[str]:
        return [self.mj.mj_id2name(self.model, obj, i) or "" for i in range(count)]

    def fail(self, message: str) -> SceneError:
        return SceneError(f"scene file {self.source}: {message}")

    def require(self, kind: str, name: str, pool: list[str]) -> int:
        if name not in pool:
            raise SceneError(f"scene file {self.source} has no {kind} named {name!r}")
        return pool.index(name)

    def site_footprint(self, i: int) -> Footprint:
        m = self.model
        return Footprint(
            center=(float(m.site_pos[i, 0]), float(m.site_pos[i, 1])),
            half_size=(float(m.site_size[i, 0]), float(m.site_size[i, 1])),
            yaw=_yaw_of(m.site_quat[i]),
        )

    def geom_footprint(self, i: int) -> Footprint:
        m = self.model
        return Footprint(
            center=(float(m.geom_pos[i, 0]), float(m.geom_pos[i, 1])),
            half_size=(float(m.geom_size[i, 0]), float(m.geom_size[i, 1])),
            yaw=_yaw_of(m.geom_quat[i]),
        )

    def numeric(self, name: str) -> np.ndarray | None:
        if name not in self.numerics:
            return None
        i = self.numerics.index(name)
        m = self.model
        return np.array(m.numeric_data[m.numeric_adr[i] : m.numeric_adr[i] + m.numeric_size[i]], dtype=float)

    def text(self, name: str) -> str | None:
        if name not in self.texts:
            return None
        i = self.texts.index(name)
        m = self.model
        raw = bytes(m.text_data[m.text_adr[i] : m.text_adr[i] + m.text_size[i]])
        return raw.split(b"\0", 1)[0].decode()

    def world_geoms(self, *prefixes: str) -> list[tuple[int, str]]:
        """(index, name) of the world body's geoms whose names start with a prefix."""
        m = self.model
        return [(i, n) for i, n in enumerate(self.geoms) if n.startswith(prefixes) and m.geom_bodyid[i] == 0]


def _rooms(r: _ModelReader) -> tuple[Room, ...]:
    rooms = tuple(
        Room(name=display_name(n[len(names.ROOM_SITE_PREFIX) :]), key=n, footprint=r.site_footprint(i))
        for i, n in enumerate(r.sites)
        if n.startswith(names.ROOM_SITE_PREFIX)
    )
    if not rooms:
        raise SceneError(f"scene file {r.source} has no room sites ({names.ROOM_SITE_PREFIX}*)")
    return rooms


def _landmarks(r: _ModelReader, rooms: tuple[Room, ...]) -> tuple[Landmark, ...]:
    def room_of(footprint: Footprint) -> str:
        for room in rooms:
            if room.footprint.contains(np.asarray(footprint.center), margin=1e-6):
                return room.name
        return ""

    out = []
    slugs = set()
    for i, n in r.world_geoms(names.LANDMARK_GEOM_PREFIX):
        footprint = r.geom_footprint(i)
        slug = n[len(names.LANDMARK_GEOM_PREFIX) :]
        slugs.add(slug)
        height = 2.0 * float(r.model.geom_size[i, 2])
        front = _front_face(r, slug, footprint)
        out.append(Landmark(display_name(slug), n, footprint, height, room_of(footprint), front))
    for site in r.sites:
        if site.startswith(names.FRONT_SITE_PREFIX) and site[len(names.FRONT_SITE_PREFIX) :] not in slugs:
            raise r.fail(f"site {site!r} names no landmark geom ({names.LANDMARK_GEOM_PREFIX}*)")
    return tuple(out)


def _front_face(r: _ModelReader, slug: str, footprint: Footprint) -> int | None:
    """The face of a landmark's footprint its front_<slug> site lies on (None without one): the
    face whose outward normal points most nearly at the site, which must lie within 5 cm of it."""
    site = names.FRONT_SITE_PREFIX + slug
    if site not in r.sites:
        return None
    i = r.sites.index(site)
    point = np.array([float(r.model.site_pos[i, 0]), float(r.model.site_pos[i, 1])])
    normals, offsets = footprint.faces()
    face = int(np.argmax(normals @ (point - np.asarray(footprint.center))))
    if abs(float(normals[face] @ point - offsets[face])) > 0.05 or not footprint.contains(point, margin=0.05):
        raise r.fail(f"site {site!r} must lie on a face of landmark {names.LANDMARK_GEOM_PREFIX + slug!r}")
    return face


def _cameras(r: _ModelReader, rooms: tuple[Room, ...]) -> tuple[CameraSpec, ...]:
    m = r.model
    room_by_key = {room.key: room.name for room in rooms}
    out = []
    for i, n in enumerate(r.cameras):
        if m.cam_bodyid[i] != 0:
            continue
        key = names.ROOM_SITE_PREFIX + n[len(names.SECURITY_CAMERA_PREFIX) :]
        room = room_by_key.get(key) if n.startswith(names.SECURITY_CAMERA_PREFIX) else None
        position = (float(m.cam_pos[i, 0]), float(m.cam_pos[i, 1]), float(m.cam_pos[i, 2]))
        out.append(CameraSpec(n, position, float(m.cam_fovy[i]), bool(m.cam_projection[i]), room))
    return tuple(out)


def _cop_camera(r: _ModelReader) -> CameraMount:
    """The cop camera's mount in the cop's frame: it must look straight ahead, tilted down or level."""
    m = r.model
    i = r.require("camera", names.COP_CAMERA, r.cameras)
    rotation = np.zeros(9)
    r.mj.mju_quat2Mat(rotation, m.cam_quat[i])
    view = -rotation.reshape(3, 3)[:, 2]  # a MuJoCo camera looks along its -z axis
    x, y, z = (float(v) for v in m.cam_pos[i] + m.body_pos[m.cam_bodyid[i]] * [0.0, 0.0, 1.0])
    if abs(y) > 1e-6 or abs(view[1]) > 1e-6 or view[0] <= 0.0:
        raise r.fail(f"camera {names.COP_CAMERA!r} must sit on the cop's axis and look forward")
    tilt = math.degrees(math.atan2(-float(view[2]), float(view[0])))
    return CameraMount(forward=x, height=z, tilt_deg=tilt, fovy_deg=float(m.cam_fovy[i]))


def _robber_shape(
    r: _ModelReader, base_geom: str = names.ROBBER_BASE_GEOM, tower_geom: str = names.ROBBER_TOWER_GEOM
) -> RobberShape:
    """The robber's (or the grid world's target's) base and tower cylinders, heights from the floor."""
    m = r.model
    base = r.require("geom", base_geom, r.geoms)
    tower = r.require("geom", tower_geom, r.geoms)
    body_z = float(m.body_pos[m.geom_bodyid[base], 2])
    base_z, base_half = body_z + float(m.geom_pos[base, 2]), float(m.geom_size[base, 1])
    tower_z, tower_half = body_z + float(m.geom_pos[tower, 2]), float(m.geom_size[tower, 1])
    return RobberShape(
        base_radius=float(m.geom_size[base, 0]),
        base_bottom=base_z - base_half,
        base_top=base_z + base_half,
        tower_radius=float(m.geom_size[tower, 0]),
        top=tower_z + tower_half,
    )


def _prior(r: _ModelReader) -> tuple[GaussianComponent, ...] | None:
    data = r.numeric(names.PRIOR_NUMERIC)
    if data is None:
        return None
    if len(data) == 0 or len(data) % 5 or not np.all(np.isfinite(data)):
        raise r.fail(
            f"{names.PRIOR_NUMERIC} must hold 5 numbers per component (weight mean_x mean_y var_x var_y)"
        )
    parts = data.reshape(-1, 5)
    if np.any(parts[:, 0] <= 0.0) or np.any(parts[:, 3:] <= 0.0):
        raise r.fail(f"{names.PRIOR_NUMERIC}: weights and variances must be positive")
    return tuple(
        GaussianComponent(float(w), (float(mx), float(my)), (float(vx), float(vy)))
        for w, mx, my, vx, vy in parts
    )


def _questions(
    r: _ModelReader,
    rooms: tuple[Room, ...],
    landmarks: tuple[Landmark, ...],
    text_name: str = names.QUESTIONS_TEXT,
) -> tuple[Question, ...]:
    """A question list of the scene (the `questions` text by default); without one, 'near' each
    landmark then 'inside' each room. An entry is '<relation> <landmark geom or room site>'."""
    text = r.text(text_name)
    if text is None:
        return tuple(Question("near", lm.name) for lm in landmarks) + tuple(
            Question("inside", rm.name) for rm in rooms
        )
    subjects = {(rel, lm.key): lm.name for lm in landmarks for rel in LANDMARK_RELATIONS}
    subjects |= {(rel, rm.key): rm.name for rm in rooms for rel in ROOM_RELATIONS}
    fronts = {lm.key for lm in landmarks if lm.front is not None}
    out = []
    for entry in (e.strip() for e in text.split(";")):
        if not entry:
            continue
        relation, _, key = (" ".join(entry.split())).rpartition(" ")
        if (relation, key) not in subjects:
            raise r.fail(
                f"question {entry!r} must be '<{'|'.join(LANDMARK_RELATIONS)}> <landmark geom>' "
                f"or '<{'|'.join(ROOM_RELATIONS)}> <room site>' ({text_name})"
            )
        if relation in DIRECTIONS and key not in fronts:
            raise r.fail(f"question {entry!r} needs the landmark's front: a site {names.FRONT_SITE_PREFIX}*")
        out.append(Question(relation, subjects[relation, key]))
    if not out:
        raise r.fail(f"{text_name} lists no question")
    return tuple(out)


def _question_sets(
    r: _ModelReader, rooms: tuple[Room, ...], landmarks: tuple[Landmark, ...]
) -> tuple[tuple[str, tuple[Question, ...]], ...]:
    """Every question set of the scene: 'paper' (the `questions` text) and one per questions_<name> text."""
    sets = [(DEFAULT_QUESTIONS, _questions(r, rooms, landmarks))]
    for text_name in r.texts:
        if text_name.startswith(names.QUESTIONS_TEXT + "_"):
            sets.append(
                (text_name[len(names.QUESTIONS_TEXT) + 1 :], _questions(r, rooms, landmarks, text_name))
            )
    return tuple(sets)


def _cop_start(r: _ModelReader) -> tuple[float, float, float]:
    data = r.numeric(names.COP_START_NUMERIC)
    if data is None:
        body = r.model.body_pos[r.mj.mj_name2id(r.model, r.mj.mjtObj.mjOBJ_BODY, names.COP_BODY)]
        return float(body[0]), float(body[1]), 0.0
    if len(data) != 3 or not np.all(np.isfinite(data)):
        raise r.fail(f"{names.COP_START_NUMERIC} must be 'x y yaw_deg'")
    return float(data[0]), float(data[1]), math.radians(float(data[2]))


def _grid(
    r: _ModelReader, bounds: tuple[float, float, float, float]
) -> tuple[tuple[int, int] | None, float | None]:
    """The scene's belief grid; it starts at the south-west corner of the map bounds and must cover
    them (a robber outside every cell would make the filter wrong without a sign, so it is refused)."""
    data = r.numeric(names.BELIEF_GRID_NUMERIC)
    if data is None:
        return None, None
    if len(data) != 3 or not np.all(np.isfinite(data)) or min(data) <= 0 or np.any(data[:2] % 1):
        raise r.fail(f"{names.BELIEF_GRID_NUMERIC} must be 'rows cols cell_size'")
    rows, cols, size = int(data[0]), int(data[1]), float(data[2])
    if rows * cols > MAX_GRID_CELLS:
        raise r.fail(
            f"{names.BELIEF_GRID_NUMERIC} {rows} x {cols} has {rows * cols:,} cells; at most "
            f"{MAX_GRID_CELLS:,} are allowed (the motion model's memory and build time grow with them)"
        )
    xmin, xmax, ymin, ymax = bounds
    if cols * size < xmax - xmin - 1e-6 or rows * size < ymax - ymin - 1e-6:
        raise r.fail(
            f"{names.BELIEF_GRID_NUMERIC} {rows} x {cols} cells of {size:g} m covers {cols * size:g} x "
            f"{rows * size:g} m, less than the map bounds' {xmax - xmin:g} x {ymax - ymin:g} m"
        )
    return (rows, cols), size


def read_layout(model: mujoco.MjModel, scene: str, source: Path | str = "<model>") -> Layout:
    """Read the map from the compiled model's named elements (see world.names for the conventions)."""
    r = _ModelReader(model, source)
    b = r.site_footprint(r.require("site", names.BOUNDS_SITE, r.sites))
    (cx, cy), (hx, hy) = b.center, b.half_size
    rooms = _rooms(r)
    landmarks = _landmarks(r, rooms)
    walls = tuple(
        Wall(name=n, footprint=r.geom_footprint(i), height=2.0 * float(model.geom_size[i, 2]))
        for i, n in r.world_geoms(names.WALL_GEOM_PREFIX, names.OUTER_WALL_GEOM_PREFIX)
    )
    base = r.require("geom", names.COP_BASE_GEOM, r.geoms)
    bounds = (cx - hx, cx + hx, cy - hy, cy + hy)
    grid_shape, grid_resolution = _grid(r, bounds)
    question_sets = _question_sets(r, rooms, landmarks)
    layout = Layout(
        scene=scene,
        bounds=bounds,
        rooms=rooms,
        landmarks=landmarks,
        walls=walls,
        cameras=_cameras(r, rooms),
        robot_radius=float(model.geom_size[base, 0]),
        cop_camera=_cop_camera(r),
        robber_shape=_robber_shape(r),
        questions=question_sets[0][1],
        question_sets=question_sets,
        cop_start=_cop_start(r),
        prior=_prior(r),
        grid_shape=grid_shape,
        grid_resolution=grid_resolution,
    )
    _check_placements(r, layout)
    return layout


def _mass_inside(component: GaussianComponent, bounds: tuple[float, float, float, float]) -> float:
    """The share of one Gaussian's mass inside the bounds (a product of two normal intervals)."""
    xmin, xmax, ymin, ymax = bounds
    share = 1.0
    (mx, my), (vx, vy) = component.mean, component.variance
    for lo, hi, mean, var in ((xmin, xmax, mx, vx), (ymin, ymax, my, vy)):
        scale = math.sqrt(2.0 * var)
        share *= 0.5 * (math.erf((hi - mean) / scale) - math.erf((lo - mean) / scale))
    return share


def _check_placements(r: _ModelReader, layout: Layout) -> None:
    """The cop must start where it fits (inside the bounds, off every wall and landmark) and the
    prior must put some mass on the map: either mistake would run without a sign of it."""
    x, y, _ = layout.cop_start
    if not bool(layout.is_clear((x, y), layout.robot_radius)):
        raise r.fail(
            f"the cop's start ({x:g}, {y:g}) is outside the map or too close to a wall or landmark for "
            f"a robot of radius {layout.robot_radius:g} m"
        )
    if layout.prior is not None:
        total = sum(c.weight for c in layout.prior)
        inside = sum(c.weight * _mass_inside(c, layout.bounds) for c in layout.prior) / total
        if inside < MIN_PRIOR_INSIDE:
            raise r.fail(
                f"{names.PRIOR_NUMERIC} puts {inside:.2g} of its mass inside the map bounds: the robber "
                "would start outside the map"
            )
