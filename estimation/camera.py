"""The cop camera as a hard sensor: its geometry, visibility on the grid and the detection likelihood."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.special import ndtr

from estimation.detector import Detection
from estimation.grid import Grid
from estimation.pinhole import USEFUL_RANGE, CameraGeometry
from world.layout import Layout


@dataclass(frozen=True)
class CameraModel:
    """The camera's sensor model on the grid.

    A robber whose centre lies in the horizontal field of view, within `max_range` of the camera
    and with a clear line of sight (ray cast over the occupancy of walls and landmarks, all taller
    than the camera) is visible. Then the detector reports it with probability `p_detect`;
    otherwise it reports a (false) detection with probability `p_false_alarm`. A detection's
    bearing and range from the camera are Gaussian about the truth (sigma `bearing_sigma` rad and
    `range_sigma + range_sigma_rel * range` m; the `clipped_*` sigmas when the image's side cuts
    the robber; when nothing in the frame gave the range, which in the closed loop means the robots
    about touch, the range is uniform over `guessed_ranges` and the bearing sigma is
    `guessed_bearing_sigma`, below), widened by the spread of
    the robber's position inside a cell (resolution / sqrt(12) per axis); a false alarm's are
    uniform over the view.

    At close range (a detection within `close_range` m of the camera, not a guessed range: the cop
    following the robber after the capture) the likelihood is the detector's own error there,
    measured with `python -m benchmarks close_range` on 600 rendered placements at 0.2-1.0 m (435
    detections; each sigma is the 95th-percentile error / 1.96: whole robber 0.93 deg and 0.011 m,
    cut by the image side 0.18 deg and 0.027 m), about the cell as it is: a square seen along the
    ray, blurred by that error. The far field's Gaussian of the cell's variance (0.029 m) is five
    times the detector's error here, and its tails put mass on neighbouring cells that the robber
    is seldom in: the belief was underconfident while the cop followed the robber (the truth inside
    the 50 % region at 0.62 of the steps after the capture, 20 episodes). A guessed range is
    uniform over the band the true ranges were measured in (0.243-0.683 m, rounded outward to
    0.24-0.69 m) with the measured 95th
    percentile of the bearing error (14.9 deg) as its sigma.

    Rates and noise: measured with `python -m benchmarks estimation` on 1,000 rendered 320x240
    frames (recall 0.99, false-positive rate 0.007; 95th-percentile errors 0.6 deg and 0.03 m for a
    whole robber, 3.5 deg and 0.13 m when clipped). The rates are made more cautious here
    (p_detect 0.95, p_false_alarm floored at 0.01) and the sigmas are about half those 95th
    percentiles, so one odd frame cannot wipe out the truth.
    """

    geometry: CameraGeometry
    max_range: float = USEFUL_RANGE
    p_detect: float = 0.95
    p_false_alarm: float = 0.01
    bearing_sigma: float = 0.01
    range_sigma: float = 0.02
    range_sigma_rel: float = 0.01
    clipped_bearing_sigma: float = 0.04
    clipped_range_sigma: float = 0.08
    guessed_bearing_sigma: float = 0.26  # rad, when the range is the detector's guess (robots touching)
    guessed_ranges: tuple[float, float] = (0.24, 0.69)  # m: a guessed range is anywhere in here
    close_range: float = 1.0  # m: a detection nearer the camera uses the close-range sigmas
    close_bearing_sigma: float = 0.0083  # rad (0.47 deg)
    close_range_sigma: float = 0.0057
    close_clipped_bearing_sigma: float = 0.0016
    close_clipped_range_sigma: float = 0.014
    detect_margin: float = 0.3  # m past the range (and the sides) a detection may still come from

    def __post_init__(self) -> None:
        if not 0.0 < self.p_false_alarm < self.p_detect <= 1.0:
            raise ValueError("need 0 < p_false_alarm < p_detect <= 1")


def _blurred_box(offset: np.ndarray, half_width: np.ndarray | float, sigma: float) -> np.ndarray:
    """Density at `offset` from a box's centre of a uniform box of `half_width` blurred by a Gaussian
    of `sigma`: where a robber anywhere in its cell is measured with that error."""
    return (ndtr((offset + half_width) / sigma) - ndtr((offset - half_width) / sigma)) / (2.0 * half_width)


def _wrap(angles: np.ndarray) -> np.ndarray:
    """Angles in [-pi, pi)."""
    return np.remainder(angles + np.pi, 2.0 * np.pi) - np.pi


def occupancy(grid: Grid, layout: Layout, margin: float = 0.03) -> np.ndarray:
    """Cells covered by a wall or landmark footprint grown by `margin`: what blocks the camera.
    The margin makes every wall at least one cell thick so no ray slips through it."""
    occ = np.zeros(grid.shape, dtype=bool)
    footprints = [wall.footprint for wall in layout.walls] + [lm.footprint for lm in layout.landmarks]
    for footprint in footprints:
        occ |= grid.footprint_mask(footprint, margin=margin)
    return occ


@dataclass(frozen=True, eq=False)
class CameraSensor:
    """Visibility and likelihoods of the cop camera on one grid (occupancy built once)."""

    grid: Grid
    blocked: np.ndarray
    model: CameraModel

    @classmethod
    def of(
        cls,
        grid: Grid,
        layout: Layout | None = None,
        model: CameraModel | None = None,
        frame_size: tuple[int, int] = (320, 240),
    ) -> CameraSensor:
        """The sensor on a grid; by default the scene's cop camera for frames of `frame_size`
        (width, height) with the measured rates of CameraModel."""
        layout = layout or grid.layout
        if layout is None:
            raise ValueError("a camera sensor needs the layout's walls and landmarks")
        if model is None:
            model = CameraModel(geometry=CameraGeometry.of(layout.mounted_camera(), *frame_size))
        return cls(grid=grid, blocked=occupancy(grid, layout), model=model)

    @cached_property
    def _flat_centres(self) -> np.ndarray:
        return self.grid.centres().reshape(-1, 2)

    def polar(self, cop_pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
        """Range (m) and bearing (rad, left positive) of every cell centre from the camera."""
        cx, cy = self.model.geometry.position(cop_pose)
        d = self.grid.centres() - np.array([cx, cy])
        distance = np.hypot(d[..., 0], d[..., 1])
        bearing = _wrap(np.arctan2(d[..., 1], d[..., 0]) - cop_pose[2])
        return distance, bearing

    def visibility(self, cop_pose: tuple[float, float, float], margin: float = 0.0) -> np.ndarray:
        """Boolean (rows, cols): cell centres in view, in range and unoccluded; `margin` m widens
        the range and (at the range) the sides of the view."""
        distance, bearing = self.polar(cop_pose)
        half = self.model.geometry.hfov / 2.0 + np.arctan2(margin, np.maximum(distance, 1e-6))
        candidate = (distance <= self.model.max_range + margin) & (np.abs(bearing) <= half) & (distance > 0.0)
        idx = np.flatnonzero(candidate)
        visible = np.zeros(self.grid.size, dtype=bool)
        if idx.size == 0:
            return visible.reshape(self.grid.shape)
        cam = np.array(self.model.geometry.position(cop_pose))
        ends = self._flat_centres[idx]
        # Samples every half cell along each ray, endpoint included (an occupied target is hidden).
        n = int(np.ceil((self.model.max_range + margin) / (0.5 * self.grid.resolution))) + 1
        t = np.linspace(0.0, 1.0, n)[1:]
        pts = cam + (ends - cam)[:, None, :] * t[None, :, None]
        # Cell indices shifted by one into the blocked map padded with a blocked border: off the grid
        # counts as blocked (outside the walls), with no bounds masks.
        rows, cols = self.grid.shape
        col = np.floor((pts[..., 0] - self.grid.origin[0]) / self.grid.resolution).astype(np.intp) + 1
        row = np.floor((pts[..., 1] - self.grid.origin[1]) / self.grid.resolution).astype(np.intp) + 1
        np.clip(col, 0, cols + 1, out=col)
        np.clip(row, 0, rows + 1, out=row)
        hit = self._padded_blocked[row, col]
        visible[idx] = ~hit.any(axis=1)
        return visible.reshape(self.grid.shape)

    @cached_property
    def _padded_blocked(self) -> np.ndarray:
        return np.pad(self.blocked, 1, constant_values=True)

    def likelihood(self, cop_pose: tuple[float, float, float], detection: Detection) -> np.ndarray:
        """P(this detector outcome | robber in cell) on the grid; never zero anywhere."""
        m = self.model
        if not detection.detected:
            visible = self.visibility(cop_pose)
            return np.where(visible, 1.0 - m.p_detect, 1.0 - m.p_false_alarm)
        measured_range, measured_bearing = self.measured_polar(detection)
        distance, bearing = self.polar(cop_pose)
        close = measured_range < m.close_range
        if detection.range_guessed:
            sigma_b, sigma_r = m.guessed_bearing_sigma, 0.0
        elif detection.clipped and close:
            sigma_b, sigma_r = m.close_clipped_bearing_sigma, m.close_clipped_range_sigma
        elif detection.clipped:
            sigma_b, sigma_r = m.clipped_bearing_sigma, m.clipped_range_sigma
        elif close:
            sigma_b, sigma_r = m.close_bearing_sigma, m.close_range_sigma
        else:
            sigma_b, sigma_r = m.bearing_sigma, m.range_sigma + m.range_sigma_rel * measured_range
        db = _wrap(bearing - measured_bearing)
        if close and not detection.range_guessed:
            # the cell as it is, a square seen along the ray (width res (|cos| + |sin|) of the ray's
            # heading), blurred by the detector's small error: a Gaussian of the cell's variance
            # spreads mass into the neighbouring cells that the truth is seldom in
            heading = bearing + cop_pose[2]
            half = 0.5 * self.grid.resolution * (np.abs(np.cos(heading)) + np.abs(np.sin(heading)))
            range_density = _blurred_box(distance - measured_range, half, sigma_r)
            bearing_density = _blurred_box(db, half / np.maximum(distance, 0.1), sigma_b)
        else:
            bearing_density, range_density = self._gaussian_densities(
                detection, distance, db, measured_range, sigma_b, sigma_r
            )
        density = bearing_density * range_density
        uniform = 1.0 / (m.geometry.hfov * m.max_range)
        seen = self.visibility(cop_pose, margin=m.detect_margin)
        return np.where(seen, m.p_detect * density, 0.0) + m.p_false_alarm * uniform

    def _gaussian_densities(
        self,
        detection: Detection,
        distance: np.ndarray,
        db: np.ndarray,
        measured_range: float,
        sigma_b: float,
        sigma_r: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Bearing and range densities of a detection with Gaussian errors, widened by the robber's
        spread in its cell (uniform over the guessed band when the range was guessed)."""
        m = self.model
        cell_var = self.grid.resolution**2 / 12.0  # the robber is anywhere in its cell
        var_r = sigma_r**2 + cell_var
        var_b = sigma_b**2 + cell_var / np.maximum(distance, 0.1) ** 2
        bearing_density = np.exp(-0.5 * db**2 / var_b) / np.sqrt(2.0 * np.pi * var_b)
        if detection.range_guessed:  # uniform over the guessed band, soft-edged by the cell spread
            lo, hi = m.guessed_ranges
            outside = np.maximum(lo - distance, 0.0) + np.maximum(distance - hi, 0.0)
            range_density = np.exp(-0.5 * outside**2 / var_r) / (hi - lo + np.sqrt(2.0 * np.pi * var_r))
        else:
            range_density = np.exp(-0.5 * (distance - measured_range) ** 2 / var_r) / np.sqrt(
                2.0 * np.pi * var_r
            )
        return bearing_density, range_density

    def measured_polar(self, detection: Detection) -> tuple[float, float]:
        """A detection's (range, bearing) as seen from the camera (it reports them from the cop centre)."""
        if detection.point is None:
            raise ValueError("a detection without a position")
        x, y = detection.point
        x -= self.model.geometry.forward
        return float(np.hypot(x, y)), float(np.arctan2(y, x))
