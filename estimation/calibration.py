"""Calibration of a grid belief against the truth: the truth's level and log probability."""

from __future__ import annotations

import math

import numpy as np


def truth_level(belief: np.ndarray, cell: tuple[int, int]) -> float:
    """The belief mass of the cells strictly more probable than the true `cell` (row, col): the
    truth lies inside the belief's highest-density region of mass a exactly when this is below a,
    so for a calibrated belief it is uniform on [0, 1]."""
    b = np.asarray(belief, dtype=np.float64)
    p_true = b[cell]
    return float(b[b > p_true].sum())


def truth_log_p(belief: np.ndarray, cell: tuple[int, int]) -> float:
    """log P(true cell) in nats (-inf where the belief rules the true cell out)."""
    p_true = float(np.asarray(belief, dtype=np.float64)[cell])
    return math.log(p_true) if p_true > 0.0 else -math.inf
