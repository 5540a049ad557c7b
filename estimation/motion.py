"""The robber's motion model: a sparse, wall-aware random walk on the belief grid."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from estimation.grid import Grid


@dataclass(frozen=True)
class RandomWalk:
    """One step of the walk: with probability `stay` the robber stays in its cell; otherwise it jumps
    to a cell within `radius` m, weighted by exp(-d^2 / (2 sigma^2)) of the jump's length d
    (sigma = inf: uniform over the disc), among the cells whose straight segment from the start stays
    on feasible cells (renormalised over those), so probability mass never crosses a wall or furniture.

    The robber drives straight legs at 0.3 m/s, so its displacement grows about linearly with time
    while any Markov walk's spread grows with its square root; the defaults are fitted to the
    robber's measured k-step displacements over the k that matter (docs/estimation.md,
    `python -m benchmarks motion`).
    """

    radius: float = 1.4  # m: the farthest jump of one step
    inner: float = 0.0  # m: the shortest jump (staying put aside); > 0 makes the disc a ring
    sigma: float = math.inf  # m: Gaussian weighting of the jump length (inf: uniform over the disc)
    stay: float = 0.1  # probability of staying put for a step

    def __post_init__(self) -> None:
        if not (0.0 <= self.inner <= self.radius and self.sigma > 0.0 and 0.0 <= self.stay <= 1.0):
            raise ValueError(f"need 0 <= inner <= radius, sigma > 0 and 0 <= stay <= 1, got {self}")

    def weight(self, distance: np.ndarray) -> np.ndarray:
        """Unnormalised weight of a jump of `distance` m (within the radius)."""
        d = np.asarray(distance, dtype=np.float64)
        if math.isinf(self.sigma):
            return np.ones_like(d)
        return np.exp(-0.5 * (d / self.sigma) ** 2)


# The former walk (uniform over 0.3 m, the robber's top speed per step): the goal chooser's smoothing
# of the belief into 'mass worth seeing from a cell' (sim's episode.py, SPREAD_STEPS of it), kept as it
# was tuned so that search behaviour does not change with the filter's motion model.
LOCAL_SPREAD = RandomWalk(radius=0.3, stay=0.0)


def _offsets(reach_cells: float) -> np.ndarray:
    """Integer (drow, dcol) offsets within `reach_cells` of the origin, origin included."""
    r = int(np.floor(reach_cells + 1e-9))
    dr, dc = np.mgrid[-r : r + 1, -r : r + 1]
    keep = dr**2 + dc**2 <= reach_cells**2 + 1e-9
    return np.stack([dr[keep], dc[keep]], axis=-1)


def _segment_clear(padded: np.ndarray, pad: int, offset: np.ndarray) -> np.ndarray:
    """For every cell as the source and one offset, True where every cell the straight segment between
    the two centres passes through (sampled at a quarter cell) is feasible. `padded`: the feasibility
    mask with a border of `pad` > |offset| infeasible cells, so a sample off the grid is infeasible.

    The sample at t of the source cell (r, c) is (floor(r + 0.5 + t * offset[0]), the same for c); it is
    almost always the source shifted by a whole (dr, dc), so each distinct shift is one AND of a shifted
    view of the mask; a sample that rounds otherwise for some rows or columns is looked up cell by cell."""
    rows, cols = padded.shape[0] - 2 * pad, padded.shape[1] - 2 * pad
    length = float(np.hypot(*offset))
    n_samples = max(2, int(np.ceil(length * 4)) + 1)
    t = np.linspace(0.0, 1.0, n_samples)[:, None]
    r, c = np.arange(rows), np.arange(cols)
    dr = np.floor(r + 0.5 + t * offset[0]).astype(int) - r  # (samples, rows)
    dc = np.floor(c + 0.5 + t * offset[1]).astype(int) - c  # (samples, cols)
    ok = np.ones((rows, cols), dtype=bool)
    even = (dr == dr[:, :1]).all(axis=1) & (dc == dc[:, :1]).all(axis=1)
    for i, j in set(zip(dr[even, 0].tolist(), dc[even, 0].tolist(), strict=True)):
        ok &= padded[pad + i : pad + i + rows, pad + j : pad + j + cols]
    for k in np.flatnonzero(~even):
        ok &= padded[(pad + r + dr[k])[:, None], (pad + c + dc[k])[None, :]]
    return ok


def build_transition(feasible: np.ndarray, walk: RandomWalk, resolution: float) -> sp.csr_matrix:
    """The column-stochastic transition matrix T (cells x cells, row-major cell index):
    T[to, from] = P(robber in `to` after one step | robber in `from`), for cells of `resolution` m.

    Columns of feasible cells sum to one over the feasible cells reachable from them; columns of
    infeasible cells are zero (a belief never holds mass there).
    """
    feasible = np.asarray(feasible, dtype=bool)
    rows, cols = feasible.shape
    src = np.argwhere(feasible)
    src_idx = src[:, 0] * cols + src[:, 1]
    offsets = _offsets(walk.radius / resolution)
    pad = int(np.abs(offsets).max()) + 1
    padded = np.zeros((rows + 2 * pad, cols + 2 * pad), dtype=bool)
    padded[pad : pad + rows, pad : pad + cols] = feasible
    to_list, from_list, w_list = [], [], []
    for offset in offsets:
        if 0 < np.hypot(*offset) < walk.inner / resolution - 1e-9:
            continue
        ok = _segment_clear(padded, pad, offset)[src[:, 0], src[:, 1]]
        dst = src[ok] + offset
        to_list.append(dst[:, 0] * cols + dst[:, 1])
        from_list.append(src_idx[ok])
        w_list.append(np.full(int(ok.sum()), float(walk.weight(np.hypot(*offset) * resolution))))
    to_idx = np.concatenate(to_list)
    from_idx = np.concatenate(from_list)
    w = np.concatenate(w_list)
    n = rows * cols
    totals = np.bincount(from_idx, weights=w, minlength=n)
    weights = (1.0 - walk.stay) * w / totals[from_idx]
    jump = sp.csr_matrix((weights, (to_idx, from_idx)), shape=(n, n))
    stay = sp.diags(np.where(feasible.ravel(), walk.stay, 0.0))
    return (jump + stay).tocsr()


@dataclass(frozen=True, eq=False)
class MotionModel:
    """A transition operator on one grid; `predict` works on (rows, cols) or (B, rows, cols) beliefs."""

    grid: Grid
    walk: RandomWalk
    transition: sp.csr_matrix  # T[to, from], column-stochastic on feasible cells

    @cached_property
    def _transition32(self) -> sp.csr_matrix:
        return self.transition.astype(np.float32)

    @cached_property
    def _columns(self) -> sp.csc_matrix:
        return self.transition.tocsc()

    def draw_next(self, cell: int, rng: np.random.Generator) -> int:
        """A draw of the next cell (row-major index) from the walk's column for `cell`: the Markov
        chain itself, for a target that moves as the filter assumes."""
        t = self._columns
        lo, hi = t.indptr[cell], t.indptr[cell + 1]
        if hi <= lo:
            raise ValueError(f"cell {cell} is not feasible: the walk never leaves or enters it")
        weights = t.data[lo:hi]
        return int(t.indices[lo + int(rng.choice(hi - lo, p=weights / weights.sum()))])

    def predict(self, belief: np.ndarray, steps: int = 1) -> np.ndarray:
        """The belief(s) after `steps` steps of the walk; float32 input stays float32.

        Mass on feasible cells is preserved; any mass on infeasible cells is dropped."""
        if steps < 0:
            raise ValueError(f"steps must be >= 0, got {steps}")
        b = np.asarray(belief)
        shape = tuple(self.grid.shape)
        if b.shape[-2:] != shape or b.ndim not in (2, 3):
            raise ValueError(f"belief must have shape {shape} or (B, *{shape}), got {b.shape}")
        dtype = np.float32 if b.dtype == np.float32 else np.float64
        t = self._transition32 if dtype == np.float32 else self.transition
        # Cells along axis 0: one sparse product per step for the whole batch.
        cells = b.reshape(-1, self.grid.size).T.astype(dtype, copy=False)
        if steps == 0:
            cells = cells.copy()
        for _ in range(steps):
            cells = t @ cells
        return np.ascontiguousarray(cells.T).reshape(b.shape)


_CACHE: dict[tuple, MotionModel] = {}


def _grid_key(grid: Grid, walk: RandomWalk) -> tuple:
    digest = hashlib.sha1(np.packbits(grid.feasible).tobytes()).hexdigest()
    return (tuple(grid.shape), tuple(grid.origin), grid.resolution, digest, walk)


def motion_model(grid: Grid, walk: RandomWalk | None = None) -> MotionModel:
    """The motion model of a grid, built once per (grid contents, walk) and cached in memory.

    Building the Fleming model (2.7 M transitions) takes about 0.2 s, so an in-memory cache is enough."""
    walk = walk or RandomWalk()
    key = _grid_key(grid, walk)
    model = _CACHE.get(key)
    if model is None:
        transition = build_transition(grid.feasible, walk, grid.resolution)
        model = MotionModel(grid=grid, walk=walk, transition=transition)
        _CACHE[key] = model
    return model
