"""The OpenCV robber detector: magenta segmentation in HSV, contour filtering, position from geometry."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from estimation.pinhole import USEFUL_RANGE, CameraGeometry, Pinhole
from world.layout import Layout, RobberShape


@dataclass(frozen=True)
class DetectorSettings:
    """Colour thresholds (OpenCV HSV: hue 0-180) and the rules that turn a blob into a detection.

    The robber's magenta renders at hue 153-154 with saturation above 230; nothing else in the
    scene is within 30 hue steps of it. `max_range` is the camera's useful range: a robber
    farther than that is not reported. `min_visible_fraction`: a blob narrower than this share of
    the robber's expected width at its range (and not cut by the image border) is a robber mostly
    behind an obstacle's edge, whose centre is out of sight, and is not reported. `geometry` and
    `shape` come from the scene (`for_layout`)."""

    geometry: CameraGeometry
    shape: RobberShape
    hue_low: int = 138
    hue_high: int = 168
    min_saturation: int = 120
    min_value: int = 40
    min_pixels: int = 12
    max_range: float = USEFUL_RANGE
    min_visible_fraction: float = 0.5

    @classmethod
    def for_layout(cls, layout: Layout, width: int = 320, height: int = 240) -> DetectorSettings:
        """The detector for a scene's cop camera (frames of width x height) and robber."""
        return cls(
            geometry=CameraGeometry.of(layout.mounted_camera(), width, height), shape=layout.robber_shape
        )


@dataclass(frozen=True)
class Detection:
    """What the detector made of one frame. `box` is (x0, y0, x1, y1) in pixels, inclusive;
    `point` the robber centre (x forward, y left) in the cop frame, `bearing` (rad, left positive)
    and `range` (m) of that point from the cop centre."""

    detected: bool
    box: tuple[int, int, int, int] | None = None
    point: tuple[float, float] | None = None
    bearing: float | None = None
    range: float | None = None
    pixels: int = 0
    clipped: bool = False  # the image's side cuts the robber: bearing (and maybe range) less sure
    range_guessed: bool = False  # nothing in the frame told the range: FALLBACK_RANGE (robots about touching)

    def within(self, distance: float) -> bool:
        """Seen, and at most `distance` m from the cop centre (capture uses 1.0 m)."""
        return self.detected and self.range is not None and self.range <= distance


NO_DETECTION = Detection(detected=False)


@dataclass(frozen=True)
class ColourSettings:
    """The robber's colour thresholds alone, for a camera that only needs to know whether it is in view
    (the grid world's cameras looking straight down); the same values as DetectorSettings'."""

    hue_low: int = 138
    hue_high: int = 168
    min_saturation: int = 120
    min_value: int = 40
    min_pixels: int = 12


def detect_in_view(rgb: np.ndarray, settings: ColourSettings | None = None) -> Detection:
    """Whether the robber-coloured target is in an RGB frame: its box and pixel count, no range."""
    found = _robber_blob(rgb, settings or ColourSettings())
    if found is None:
        return NO_DETECTION
    blob, box = found
    height, width = rgb.shape[:2]
    cut = box[0] == 0 or box[1] == 0 or box[2] == width - 1 or box[3] == height - 1
    return Detection(detected=True, box=box, pixels=int(np.count_nonzero(blob)), clipped=cut)


# Camera-to-centre range assumed when nothing in the frame tells it: the tower is cut at the top,
# the bottom and a side, which happens from about 0.7 m down to 0.22 m, where the robots touch.
FALLBACK_RANGE = 0.55


def robber_mask(rgb: np.ndarray, settings: DetectorSettings | ColourSettings) -> np.ndarray:
    """uint8 mask (255 where the pixel has the robber's colour), small specks removed."""
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)
    low = np.array([settings.hue_low, settings.min_saturation, settings.min_value], dtype=np.uint8)
    high = np.array([settings.hue_high, 255, 255], dtype=np.uint8)
    return cv2.inRange(hsv, low, high)


def _centre_from_rim(rim: np.ndarray, origin: np.ndarray, radius: float) -> np.ndarray:
    """The robber's centre (x, y) behind the rim point nearest the camera."""
    d = rim[:2] - origin[:2]
    return rim[:2] + radius * d / max(float(np.hypot(*d)), 1e-9)


def _robber_blob(
    rgb: np.ndarray, settings: DetectorSettings | ColourSettings
) -> tuple[np.ndarray, tuple[int, int, int, int]] | None:
    """The robber-coloured blob (uint8 mask of the kept contours) and its bounding box (x0, y0, x1, y1)."""
    mask = robber_mask(rgb, settings)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    keep = [c for c in contours if cv2.contourArea(c) + len(c) / 2.0 >= settings.min_pixels]
    if not keep:
        return None
    x0, y0, bw, bh = cv2.boundingRect(np.concatenate(keep))
    blob = np.zeros_like(mask)
    cv2.drawContours(blob, keep, -1, 255, thickness=cv2.FILLED)
    blob &= mask
    if int(np.count_nonzero(blob)) < settings.min_pixels:
        return None
    return blob, (int(x0), int(y0), int(x0 + bw - 1), int(y0 + bh - 1))


@dataclass(frozen=True)
class _Silhouette:
    """The tower's continuous pixel edges, where the blob is cut by the image border, and its middle."""

    left: float
    right: float
    cut_left: bool
    cut_right: bool
    cut_top: bool
    cut_bottom: bool
    u_mid: float
    v_mid: float

    @classmethod
    def of(cls, blob: np.ndarray, box: tuple[int, int, int, int]) -> _Silhouette:
        height, width = blob.shape[:2]
        _, y0, _, y1 = box
        bh = y1 - y0 + 1
        tower = blob[y0 : y0 + max(1, int(np.ceil(0.4 * bh)))] > 0
        cols = np.flatnonzero(tower.any(axis=0))
        left, right = float(cols[0]), float(cols[-1] + 1)
        return cls(
            left,
            right,
            left == 0,
            right == width,
            y0 == 0,
            y1 == height - 1,
            (left + right) / 2.0,
            y0 + 0.2 * bh,
        )


def _distance(
    cam: Pinhole, shape: RobberShape, sil: _Silhouette, box: tuple[int, int, int, int]
) -> tuple[float, bool]:
    """Camera-to-centre distance (m) from the rims, else the tower's width, else FALLBACK_RANGE
    (then `clipped` is True)."""
    centres = []
    if not sil.cut_bottom:
        rim = cam.on_plane(sil.u_mid, box[3] + 1.0, shape.base_bottom)
        if rim is not None:
            centres.append(_centre_from_rim(rim, cam.origin, shape.base_radius))
    if not sil.cut_top:
        rim = cam.on_plane(sil.u_mid, float(box[1]), shape.top)
        if rim is not None:
            centres.append(_centre_from_rim(rim, cam.origin, shape.tower_radius))
    if centres:
        return float(np.hypot(*(np.mean(centres, axis=0) - cam.origin[:2]))), False
    if not (sil.cut_left or sil.cut_right):
        tower_angle = cam.bearing(sil.left, sil.v_mid) - cam.bearing(sil.right, sil.v_mid)
        return shape.tower_radius / float(np.sin(max(tower_angle, 1e-6) / 2.0)), False
    return FALLBACK_RANGE, True


def detect(rgb: np.ndarray, settings: DetectorSettings) -> Detection:
    """Find the robber in an RGB frame (H, W, 3) uint8 from the cop camera.

    Bearing: from the tower's silhouette (the upper 40 % of the blob, always tower), its middle or,
    when the image's side cuts it, its inner edge plus the tower's angular half width. Range: where
    the robber's bottom rim (z = 0.03 m) and top rim (z = 0.49 m) fall in the image, each ray
    intersected with its plane (the mean of the two that are not cut off); when both are cut off
    (closer than about 0.65 m), from the tower's apparent width (0.24 m), or, if a side is cut too,
    the middle of the possible ranges (FALLBACK_RANGE), reported as `clipped`."""
    found = _robber_blob(rgb, settings)
    if found is None:
        return NO_DETECTION
    blob, box = found
    height, width = rgb.shape[:2]
    cam = Pinhole(settings.geometry, width, height)
    shape = settings.shape
    sil = _Silhouette.of(blob, box)
    dist, guessed = _distance(cam, shape, sil, box)
    clipped = guessed
    half_angle = float(np.arcsin(min(1.0, shape.tower_radius / max(dist, shape.tower_radius))))
    if sil.cut_left and sil.cut_right:
        bearing = cam.bearing(sil.u_mid, sil.v_mid)
    elif sil.cut_left:
        bearing = cam.bearing(sil.right, sil.v_mid) + half_angle
    elif sil.cut_right:
        bearing = cam.bearing(sil.left, sil.v_mid) - half_angle
    else:
        bearing = cam.bearing(sil.u_mid, sil.v_mid)
        tower_angle = cam.bearing(sil.left, sil.v_mid) - cam.bearing(sil.right, sil.v_mid)
        if tower_angle < settings.min_visible_fraction * 2.0 * half_angle:
            return NO_DETECTION
    clipped = clipped or sil.cut_left or sil.cut_right
    if abs(bearing) > np.arctan(cam.cx / cam.focal) or dist > settings.max_range:
        return NO_DETECTION
    px = cam.origin[0] + dist * np.cos(bearing)
    py = cam.origin[1] + dist * np.sin(bearing)
    return Detection(
        detected=True,
        box=box,
        point=(float(px), float(py)),
        bearing=float(np.arctan2(py, px)),
        range=float(np.hypot(px, py)),
        pixels=int(np.count_nonzero(blob)),
        clipped=clipped,
        range_guessed=guessed,
    )
