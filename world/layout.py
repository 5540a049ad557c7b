"""Pure-data description of a scene's map, read from the compiled MJCF (see world.scenes)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Footprint:
    """A rotated rectangle on the floor plane: centre (x, y), half sizes, yaw (rad, CCW)."""

    center: tuple[float, float]
    half_size: tuple[float, float]
    yaw: float = 0.0

    def corners(self) -> np.ndarray:
        """The four corners, shape (4, 2), counter-clockwise."""
        hx, hy = self.half_size
        local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        rot = np.array([[c, -s], [s, c]])
        return local @ rot.T + np.asarray(self.center)

    def faces(self) -> tuple[np.ndarray, np.ndarray]:
        """Outward unit normals (4, 2) and offsets (4,) so that inside means normals @ x <= offsets."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        ex, ey = np.array([c, s]), np.array([-s, c])
        normals = np.stack([ex, ey, -ex, -ey])
        hx, hy = self.half_size
        offsets = normals @ np.asarray(self.center) + np.array([hx, hy, hx, hy])
        return normals, offsets

    def contains(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Boolean mask of points (..., 2) inside the footprint grown by `margin` on every side.

        The growth is a Minkowski sum with a disc: corners are rounded.
        """
        p = np.asarray(points, dtype=float) - np.asarray(self.center)
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        lx = np.abs(p[..., 0] * c + p[..., 1] * s)
        ly = np.abs(-p[..., 0] * s + p[..., 1] * c)
        dx = np.maximum(lx - self.half_size[0], 0.0)
        dy = np.maximum(ly - self.half_size[1], 0.0)
        return dx * dx + dy * dy <= margin * margin + 1e-12


@dataclass(frozen=True)
class Room:
    """An axis-aligned room; `name` is its display name ("Billiard Room"), `key` its MJCF slug."""

    name: str
    key: str
    footprint: Footprint

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax)."""
        (cx, cy), (hx, hy) = self.footprint.center, self.footprint.half_size
        return cx - hx, cx + hx, cy - hy, cy + hy


@dataclass(frozen=True)
class Landmark:
    """A named piece of furniture or a poster; `room` is the display name of the room it stands in."""

    name: str
    key: str
    footprint: Footprint
    height: float
    room: str
    front: int | None = None  # index into footprint.faces() of the front face (a front_* site), if any


@dataclass(frozen=True)
class Wall:
    """A wall segment (interior or outer) as a floor footprint."""

    name: str
    footprint: Footprint
    height: float


@dataclass(frozen=True)
class CameraSpec:
    """A fixed camera of the scene (security or overhead); the cop's camera rides on the cop."""

    name: str
    position: tuple[float, float, float]
    fovy_deg: float
    orthographic: bool
    room: str | None


@dataclass(frozen=True)
class PatchCamera:
    """A fixed camera looking straight down on its own patch of the floor (the grid world's sensors):
    it reports the target with probability `detection_rate` when the target is in the patch, and with
    `false_alarm_rate` when it is not."""

    name: str  # the MJCF camera
    patch: Footprint
    detection_rate: float
    false_alarm_rate: float


@dataclass(frozen=True)
class GaussianComponent:
    """One component of a Gaussian-mixture prior: weight, mean (x, y), diagonal variances (m^2)."""

    weight: float
    mean: tuple[float, float]
    variance: tuple[float, float]


@dataclass(frozen=True)
class CameraMount:
    """The cop's onboard camera as mounted on the cop: `forward` m ahead of the cop centre at
    `height` m, pitched `tilt_deg` down, vertical field of view `fovy_deg` (a MuJoCo pinhole)."""

    forward: float
    height: float
    tilt_deg: float
    fovy_deg: float


@dataclass(frozen=True)
class RobberShape:
    """The robber's silhouette: a base cylinder (radius, bottom and top heights) and a tower
    (radius, top height), in metres."""

    base_radius: float
    base_bottom: float
    base_top: float
    tower_radius: float
    top: float


LANDMARK_RELATIONS = ("near", "behind", "in front of", "left of", "right of")
ROOM_RELATIONS = ("inside", "near", "outside")
DIRECTIONS = ("in front of", "left of", "right of", "behind")  # face front + 0, 1, 2, 3 (faces run CCW)
DEFAULT_QUESTIONS = "paper"  # the question set of the scene's `questions` text


@dataclass(frozen=True)
class Question:
    """One question of a scene's dictionary: a relation (LANDMARK_RELATIONS of a landmark,
    ROOM_RELATIONS of a room) and the display name of its subject."""

    relation: str
    subject: str


@dataclass(frozen=True)
class Layout:
    """Everything about a scene's map that estimation and planning need, as plain data."""

    scene: str
    bounds: tuple[float, float, float, float]  # xmin, xmax, ymin, ymax
    rooms: tuple[Room, ...]
    landmarks: tuple[Landmark, ...]
    walls: tuple[Wall, ...]
    cameras: tuple[CameraSpec, ...]
    robot_radius: float
    cop_camera: CameraMount | None  # None in a scene without a cop (the grid world)
    robber_shape: RobberShape
    questions: tuple[Question, ...]  # the question dictionary, in the order the schedulers index it
    cop_start: tuple[float, float, float]  # where the cop starts: x, y (m), yaw (rad)
    prior: tuple[GaussianComponent, ...] | None = None  # the scene's prior over the robber, if it has one
    grid_shape: tuple[int, int] | None = None  # the scene's belief grid (rows, cols), if it names one
    grid_resolution: float | None = None  # ... and its cell size (m)
    patch_cameras: tuple[PatchCamera, ...] = ()  # the grid world's cameras, in the order queries index them
    # every named question set of the scene (`questions` is "paper", `questions_<name>` is <name>)
    question_sets: tuple[tuple[str, tuple[Question, ...]], ...] = ()

    def named_question_sets(self) -> dict[str, tuple[Question, ...]]:
        """Every question set of the scene by name, the paper's first (a scene without named sets:
        its `questions` as the paper's)."""
        return dict(self.question_sets) or {DEFAULT_QUESTIONS: self.questions}

    def question_set(self, name: str = DEFAULT_QUESTIONS) -> tuple[Question, ...]:
        """A named question list; KeyError naming the scene's sets for an unknown one."""
        sets = self.named_question_sets()
        if name not in sets:
            raise KeyError(f"scene {self.scene!r} has no question set {name!r}; it has: {', '.join(sets)}")
        return sets[name]

    def mounted_camera(self) -> CameraMount:
        """The cop's camera; ValueError in a scene without a cop."""
        if self.cop_camera is None:
            raise ValueError(f"scene {self.scene!r} has no cop camera")
        return self.cop_camera

    def room(self, name: str) -> Room:
        for room in self.rooms:
            if room.name == name:
                return room
        raise KeyError(f"no room named {name!r}; rooms: {', '.join(r.name for r in self.rooms)}")

    def landmark(self, name: str) -> Landmark:
        for landmark in self.landmarks:
            if landmark.name == name:
                return landmark
        known = ", ".join(lm.name for lm in self.landmarks)
        raise KeyError(f"no landmark named {name!r}; landmarks: {known}")

    @property
    def obstacles(self) -> tuple[Footprint, ...]:
        """Footprints of every wall and landmark."""
        return tuple(w.footprint for w in self.walls) + tuple(lm.footprint for lm in self.landmarks)

    def is_clear(self, points: np.ndarray | tuple[float, float], margin: float) -> np.ndarray:
        """Boolean mask of points (..., 2) where a disc of radius `margin` lies inside the bounds
        and off every wall and landmark footprint."""
        p = np.asarray(points, dtype=float)
        xmin, xmax, ymin, ymax = self.bounds
        x, y = p[..., 0], p[..., 1]
        clear = (x >= xmin + margin) & (x <= xmax - margin) & (y >= ymin + margin) & (y <= ymax - margin)
        for footprint in self.obstacles:
            clear &= ~footprint.contains(p, margin=margin)
        return clear

    def room_of(self, point: tuple[float, float]) -> str | None:
        """Display name of the room containing `point`, or None outside every room."""
        for room in self.rooms:
            if room.footprint.contains(np.asarray(point)):
                return room.name
        return None
