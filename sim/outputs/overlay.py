"""Video frames of a run: the overhead view with the belief as a heat map, the cop's view, text."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from world.layout import CameraSpec

PANEL_BG = (24, 24, 28)
COP_COLOUR = (60, 140, 255)
ROBBER_COLOUR = (255, 40, 220)
GOAL_COLOUR = (80, 230, 120)


@dataclass(frozen=True)
class OverheadProjection:
    """World (x, y) -> pixel (u, v) of a top-down orthographic camera rendered at width x height."""

    centre: tuple[float, float]
    extent_m: float  # vertical extent of the view in metres (MuJoCo's fovy of an orthographic camera)
    width: int
    height: int

    @classmethod
    def of(cls, camera: CameraSpec, width: int, height: int) -> OverheadProjection:
        if not camera.orthographic:
            raise ValueError(f"camera {camera.name!r} is not orthographic")
        return cls((camera.position[0], camera.position[1]), camera.fovy_deg, width, height)

    @property
    def pixels_per_m(self) -> float:
        return self.height / self.extent_m

    def to_pixel(self, xy: np.ndarray | Sequence[float]) -> np.ndarray:
        p = np.asarray(xy, dtype=float)
        u = self.width / 2 + (p[..., 0] - self.centre[0]) * self.pixels_per_m
        v = self.height / 2 - (p[..., 1] - self.centre[1]) * self.pixels_per_m
        return np.stack([u, v], axis=-1)


def belief_overlay(
    overhead: np.ndarray,
    belief: np.ndarray,
    origin: tuple[float, float],
    resolution: float,
    projection: OverheadProjection,
) -> np.ndarray:
    """Blend the belief over the overhead image: colour by probability, opacity by relative mass."""
    rows, cols = belief.shape
    # Pixel rectangle covered by the grid (row 0 is the southern edge, image row 0 the top).
    u0, v1 = projection.to_pixel((origin[0], origin[1]))
    u1, v0 = projection.to_pixel((origin[0] + cols * resolution, origin[1] + rows * resolution))
    u0, u1, v0, v1 = round(u0), round(u1), round(v0), round(v1)
    peak = float(belief.max())
    if peak <= 0.0 or u1 <= u0 or v1 <= v0:
        return overhead.copy()
    heat = np.sqrt(np.clip(belief / peak, 0.0, 1.0))[::-1]
    heat = cv2.resize(heat.astype(np.float32), (u1 - u0, v1 - v0), interpolation=cv2.INTER_NEAREST)
    colour = cv2.applyColorMap((heat * 255).astype(np.uint8), cv2.COLORMAP_INFERNO)[..., ::-1]
    alpha = 0.75 * np.clip(heat * 1.6, 0.0, 1.0)
    out = overhead.copy()
    h, w = out.shape[:2]
    cu0, cv0, cu1, cv1 = max(u0, 0), max(v0, 0), min(u1, w), min(v1, h)
    a = np.ascontiguousarray(alpha[cv0 - v0 : cv1 - v0, cu0 - u0 : cu1 - u0], dtype=np.float32)
    c = np.ascontiguousarray(colour[cv0 - v0 : cv1 - v0, cu0 - u0 : cu1 - u0])
    patch = np.ascontiguousarray(out[cv0:cv1, cu0:cu1])
    out[cv0:cv1, cu0:cu1] = cv2.blendLinear(patch, c, 1.0 - a, a)  # per-pixel alpha, in OpenCV
    return out


def draw_pose(
    image: np.ndarray,
    projection: OverheadProjection,
    pose: Sequence[float],
    colour: tuple[int, int, int],
    radius_m: float,
) -> None:
    centre = projection.to_pixel(pose[:2])
    tip = projection.to_pixel(
        (pose[0] + 1.6 * radius_m * np.cos(pose[2]), pose[1] + 1.6 * radius_m * np.sin(pose[2]))
    )
    r = max(2, round(radius_m * projection.pixels_per_m))
    c = tuple(round(v) for v in centre)
    cv2.circle(image, c, r, colour, 2, cv2.LINE_AA)
    cv2.line(image, c, tuple(round(v) for v in tip), colour, 2, cv2.LINE_AA)


def draw_patch(
    image: np.ndarray, projection: OverheadProjection, corners: np.ndarray, label: str, lit: bool
) -> None:
    """A camera's patch as an outline with its number; the queried one bright."""
    pts = np.round(projection.to_pixel(corners)).astype(np.int32)
    colour = (255, 230, 60) if lit else (150, 190, 235)
    cv2.polylines(image, [pts.reshape(-1, 1, 2)], True, colour, 3 if lit else 1, cv2.LINE_AA)
    corner = pts.min(axis=0)
    cv2.putText(
        image,
        label,
        (int(corner[0]) + 4, int(corner[1]) + 16),
        cv2.FONT_HERSHEY_SIMPLEX,
        0.5,
        colour,
        1,
        cv2.LINE_AA,
    )


def draw_path(image: np.ndarray, projection: OverheadProjection, points: np.ndarray | None) -> None:
    if points is None or len(points) < 2:
        return
    pts = np.round(projection.to_pixel(np.asarray(points)[:, :2])).astype(np.int32)
    cv2.polylines(image, [pts.reshape(-1, 1, 2)], False, GOAL_COLOUR, 1, cv2.LINE_AA)
    cv2.drawMarker(image, tuple(int(v) for v in pts[-1]), GOAL_COLOUR, cv2.MARKER_TILTED_CROSS, 12, 2)


def text_panel(lines: Sequence[str], width: int, height: int) -> np.ndarray:
    panel = np.empty((height, width, 3), np.uint8)
    panel[:] = PANEL_BG
    y = 28
    for line in lines:
        for chunk in _wrap(line, max(10, width // 11)):
            if y > height - 8:
                return panel
            cv2.putText(
                panel, chunk, (12, y), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (235, 235, 235), 1, cv2.LINE_AA
            )
            y += 24
    return panel


def _wrap(line: str, limit: int) -> list[str]:
    words, out, current = line.split(), [], ""
    for word in words:
        if current and len(current) + 1 + len(word) > limit:
            out.append(current)
            current = word
        else:
            current = f"{current} {word}" if current else word
    return [*out, current] if current else [""]


def camera_panel(
    view: np.ndarray,
    box: tuple[int, int, int, int] | None,
    width: int,
    height: int,
    label: str = "cop camera",
) -> np.ndarray:
    """A camera frame scaled to (width, height), with the detector's box if it saw the robber."""
    sy, sx = height / view.shape[0], width / view.shape[1]
    out = cv2.resize(view, (width, height), interpolation=cv2.INTER_LINEAR)
    if box is not None:
        x, y, w, h = box
        p0 = (round(x * sx), round(y * sy))
        p1 = (round((x + w) * sx), round((y + h) * sy))
        cv2.rectangle(out, p0, p1, (40, 255, 40), 2, cv2.LINE_AA)
    cv2.putText(out, label, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return out
