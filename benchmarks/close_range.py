"""The detector at close range (the cop following the robber after the capture): its range and
bearing errors on rendered frames, by the kind of detection (whole robber, cut by the image side,
range guessed), against MuJoCo's ground truth; what the camera likelihood's close-range widths are
measured against (estimation/camera.py)."""

from __future__ import annotations

import numpy as np

from benchmarks.estimation import Frames, Placement
from estimation.detector import DetectorSettings, detect
from estimation.grid import Grid
from estimation.pinhole import CameraGeometry
from world.scenes import load_scene

NEAREST = 0.36  # m between the robots' centres when they touch (radius 0.17 each, and a little)
FARTHEST = 1.0  # m from the camera to the robber's centre


def placements(grid: Grid, n: int, rng: np.random.Generator, geometry: CameraGeometry) -> list[Placement]:
    """Seeded placements of the robber ahead of the cop: camera-to-centre range uniform on
    [0.2, FARTHEST] m, bearing uniform over the field of view and 10 deg past each edge, the robber's
    heading at random; both robots on feasible cells, their centres at least NEAREST apart."""
    cells = np.argwhere(grid.feasible)
    out: list[Placement] = []
    while len(out) < n:
        row, col = cells[rng.integers(len(cells))]
        cop = np.array(grid.centre_of(row, col))
        yaw = float(rng.uniform(-np.pi, np.pi))
        cam = np.array(geometry.position((cop[0], cop[1], yaw)))
        rho = rng.uniform(0.2, FARTHEST)
        beta = yaw + rng.uniform(-1.0, 1.0) * (geometry.hfov / 2.0 + np.radians(10.0))
        robber = cam + rho * np.array([np.cos(beta), np.sin(beta)])
        if not grid.is_feasible(robber) or np.hypot(*(robber - cop)) < NEAREST:
            continue
        out.append(
            Placement(
                (float(cop[0]), float(cop[1]), yaw),
                (float(robber[0]), float(robber[1]), float(rng.uniform(-np.pi, np.pi))),
            )
        )
    return out


def _errors(bearing: np.ndarray, range_: np.ndarray, truth: np.ndarray) -> dict:
    if len(bearing) == 0:
        return {"detections": 0}
    b, r = np.degrees(np.abs(bearing)), np.abs(range_)
    return {
        "detections": len(b),
        "bearing_deg_median": round(float(np.median(b)), 3),
        "bearing_deg_p95": round(float(np.percentile(b, 95)), 3),
        "bearing_deg_max": round(float(b.max()), 3),
        "range_m_median": round(float(np.median(r)), 4),
        "range_m_p95": round(float(np.percentile(r, 95)), 4),
        "range_m_max": round(float(r.max()), 4),
        "range_m_signed_mean": round(float(np.mean(range_)), 4),
        "true_range_m": [round(float(truth.min()), 3), round(float(truth.max()), 3)],
    }


def run(quick: bool = False) -> dict:
    scene = load_scene("fleming")
    grid = Grid.for_layout(scene.layout)
    geometry = CameraGeometry.of(scene.layout.mounted_camera())
    detector = DetectorSettings.for_layout(scene.layout)
    n = 100 if quick else 600
    frames = Frames(scene)
    kinds: dict[str, list[tuple[float, float, float]]] = {"whole": [], "clipped": [], "guessed": []}
    seen = missed = 0
    try:
        for p in placements(grid, n, np.random.default_rng(7), geometry):
            frames.place(p.cop, p.robber)
            if not frames.robber_visible(geometry.hfov):
                continue
            detection = detect(frames.render(), detector)
            if not detection.detected or detection.point is None:
                missed += 1
                continue
            seen += 1
            cam = np.array(geometry.position(p.cop))
            d = np.array(p.robber[:2]) - cam
            true_range, true_bearing = float(np.hypot(*d)), float(np.arctan2(d[1], d[0]) - p.cop[2])
            mx, my = detection.point[0] - geometry.forward, detection.point[1]
            bearing_err = float(np.angle(np.exp(1j * (np.arctan2(my, mx) - true_bearing))))
            kind = "guessed" if detection.range_guessed else "clipped" if detection.clipped else "whole"
            kinds[kind].append((bearing_err, float(np.hypot(mx, my)) - true_range, true_range))
    finally:
        frames.close()
    figures: dict = {"placements": n, "visible": seen + missed, "detected": seen, "missed": missed}
    for kind, rows in kinds.items():
        a = np.asarray(rows).reshape(-1, 3)
        figures[kind] = _errors(a[:, 0], a[:, 1], a[:, 2])
    return figures
