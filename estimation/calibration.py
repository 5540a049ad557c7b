"""Calibration of a grid belief against the truth: the true cell's level, its log probability, coverage."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from estimation.grid import Grid

# Cells whose probability lies within this relative distance of the true cell's tie with it.
TIE_RTOL = 1e-9
LOG_P_FLOOR = 1e-300  # log p of an (impossible) zero-probability true cell is log of this, not -inf


def true_cell(grid: Grid, point: tuple[float, float] | np.ndarray) -> tuple[int, int]:
    """The grid cell containing `point`; when that cell is infeasible or off the grid, the feasible
    cell nearest to it (Euclidean distance in cells, first in row-major order on ties): the same
    snapping as planning.motion.paths.PathPlanner.nearest_feasible_cell, done here without planning."""
    p = np.asarray(point, dtype=float)[:2]
    row = int(np.floor((p[1] - grid.origin[1]) / grid.resolution))
    col = int(np.floor((p[0] - grid.origin[0]) / grid.resolution))
    row = min(max(row, 0), grid.rows - 1)
    col = min(max(col, 0), grid.cols - 1)
    if grid.feasible[row, col]:
        return row, col
    cells = np.argwhere(grid.feasible)
    if len(cells) == 0:
        raise ValueError("the grid has no feasible cell")
    d2 = (cells[:, 0] - row) ** 2 + (cells[:, 1] - col) ** 2
    r, c = cells[int(np.argmin(d2))]
    return int(r), int(c)


def _split(belief: np.ndarray, cell: tuple[int, int], rtol: float) -> tuple[float, float, float]:
    """(mass strictly more probable than the cell, mass tied with it (itself included), its p)."""
    b = np.asarray(belief, dtype=np.float64)
    total = b.sum()
    if not np.isfinite(total) or total <= 0.0:
        raise ValueError("a belief must have positive finite mass")
    b = b / total
    p = float(b[cell])
    above = b > p * (1.0 + rtol)
    tied = ~above & (b >= p * (1.0 - rtol))
    return float(b[above].sum()), float(b[tied].sum()), p


def truth_level(belief: np.ndarray, cell: tuple[int, int], rtol: float = TIE_RTOL) -> float:
    """Belief mass of the cells strictly more probable than the true cell (uniform on [0, 1] for a
    calibrated belief, up to ties): the truth lies inside the alpha highest-density region iff
    this is below alpha."""
    return _split(belief, cell, rtol)[0]


def truth_log_p(belief: np.ndarray, cell: tuple[int, int]) -> float:
    """log p(true cell) in nats (the belief normalised first; floored at log 1e-300)."""
    b = np.asarray(belief, dtype=np.float64)
    return float(np.log(max(float(b[cell]) / float(b.sum()), LOG_P_FLOOR)))


def randomised_level(
    belief: np.ndarray, cell: tuple[int, int], rng: np.random.Generator, rtol: float = TIE_RTOL
) -> float:
    """The randomised probability integral transform of the truth under the belief's ranking of
    cells: level + u * (mass tied with the true cell), u ~ U(0, 1) from `rng`. Exactly uniform on
    [0, 1] for a calibrated belief, ties (flat regions such as a uniform prior) included."""
    above, tied, _ = _split(belief, cell, rtol)
    return min(1.0, above + float(rng.uniform()) * tied)


def coverage(levels: Sequence[float] | np.ndarray, nominal: float) -> float:
    """Fraction of the levels below `nominal`: how often the truth lay inside the `nominal`
    highest-density region (calibrated: `nominal`)."""
    x = np.asarray(levels, dtype=np.float64)
    if x.size == 0:
        return float("nan")
    return float(np.mean(x < nominal))


def reliability(levels: Sequence[float] | np.ndarray, nominals: Sequence[float] | np.ndarray) -> np.ndarray:
    """Coverage at every nominal level: the reliability diagram's curve (the diagonal when calibrated)."""
    x = np.sort(np.asarray(levels, dtype=np.float64))
    q = np.asarray(nominals, dtype=np.float64)
    if x.size == 0:
        return np.full(q.shape, np.nan)
    return np.searchsorted(x, q, side="left") / x.size
