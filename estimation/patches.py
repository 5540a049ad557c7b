"""The grid world's sensors: cameras over patches of the grid, each a yes/no query with a detection
rate inside its patch and a false-alarm rate outside it (Lore et al. 2016, figure 1)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from estimation.grid import Grid
from estimation.queries import Query, QuerySet
from world.layout import PatchCamera


def camera_label(index: int) -> str:
    """The question text of camera `index` (0-based): 'Camera 1', ... as the paper numbers them."""
    return f"Camera {index + 1}"


def in_patch(grid: Grid, camera: PatchCamera) -> np.ndarray:
    """Cells whose centre lies in the camera's patch."""
    return grid.footprint_mask(camera.patch)


def camera_queries(
    grid: Grid, cameras: Sequence[PatchCamera], false_alarms: Sequence[float] | None = None
) -> QuerySet:
    """One query per camera: P(report | target in cell) is the detection rate on the patch's cells and
    the false-alarm rate elsewhere (`false_alarms` replaces the scene's rates, one per camera)."""
    rates = [c.false_alarm_rate for c in cameras] if false_alarms is None else list(false_alarms)
    if len(rates) != len(cameras) or not all(0.0 <= r <= 1.0 for r in rates):
        raise ValueError(f"need {len(cameras)} false-alarm rates in [0, 1], got {rates}")
    return QuerySet.of(
        [
            Query(
                text=camera_label(i),
                p_yes=np.where(in_patch(grid, c), c.detection_rate, rate),
                relation="in view of",
                subject=c.name,
                rates=(rate, c.detection_rate),
            )
            for i, (c, rate) in enumerate(zip(cameras, rates, strict=True))
        ]
    )


def patch_maps(queries: QuerySet) -> np.ndarray:
    """(n, rows, cols) float32: each query's likelihood of 'yes' scaled to [0, 1], which for a camera is
    its patch lit on the grid (the paper's sensor map), whatever its rates."""
    p = queries.p_yes.astype(np.float64)
    low = p.min(axis=(1, 2), keepdims=True)
    span = p.max(axis=(1, 2), keepdims=True) - low
    return np.divide(p - low, span, out=np.zeros_like(p), where=span > 0).astype(np.float32)


class CameraReports:
    """What a queried camera reports: yes with its detection rate when the target is in view (as the
    detector found it in the camera's frame), else with its false-alarm rate; one seeded generator."""

    def __init__(
        self, detection: Sequence[float], false_alarm: Sequence[float], rng: np.random.Generator
    ) -> None:
        self.detection = np.asarray(detection, dtype=np.float64)
        self.false_alarm = np.asarray(false_alarm, dtype=np.float64)
        if self.detection.shape != self.false_alarm.shape:
            raise ValueError("one detection and one false-alarm rate per camera")
        self._rng = rng

    def report(self, index: int, in_view: bool) -> bool:
        p = self.detection[index] if in_view else self.false_alarm[index]
        return bool(self._rng.random() < p)
