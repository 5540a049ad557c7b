"""The robber's motion over (heading, cell): straight runs at its speed, turns on the spot, walls respected."""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from estimation.grid import Grid
from estimation.motion import _segment_clear

# Sub-batches of lifted beliefs predicted at once: (headings x cells) floats each, so bounded memory.
_LIFT_BATCH = 32


@dataclass(frozen=True)
class HeadingWalk:
    """One step of the robber as the filter models it. The state is a cell and one of `headings`
    equally spaced directions (heading h points at 2 pi h / headings). Each step, with probability
    `turn` the robber turns on the spot to a heading drawn uniformly (it stays in its cell);
    otherwise it drives `speed` m (less up to `speed_spread`) in a direction within its heading's
    sector, from a point anywhere in its cell, and lands in the cell that point reaches, provided
    the straight segment there stays on feasible cells. A blocked move becomes a turn on the spot.

    The robber drives straight legs of a planned path at its top speed and turns on the spot at
    sharp vertices, so its displacement grows about linearly with time until a turn: a walk over
    positions alone (spreading like the square root of time) cannot match that at both small and
    large k. Fitted to the robber's measured k-step displacements (docs/estimation.md,
    `python -m benchmarks motion`)."""

    headings: int = 16
    speed: float = 0.3  # m per 1 s step: the robber's top speed (FLEMING.md)
    speed_spread: float = 0.05  # m: speeds uniform in [speed - spread, speed] (slowing at stops)
    turn: float = 0.1  # probability per step of a turn on the spot
    drift: float = 0.0  # probability per step that the heading moves to a neighbouring one (half each way)
    samples: int = 6  # quadrature points per dimension of the forward kernel

    def __post_init__(self) -> None:
        if self.headings < 1 or self.samples < 1:
            raise ValueError(f"need at least one heading and one sample, got {self}")
        if not (
            0.0 <= self.turn <= 1.0 and 0.0 <= self.drift <= 1.0 and 0.0 <= self.speed_spread <= self.speed
        ):
            raise ValueError(f"need 0 <= turn <= 1 and 0 <= speed_spread <= speed, got {self}")

    def forward_kernel(self, heading: int, resolution: float) -> dict[tuple[int, int], float]:
        """P(landing offset (drow, dcol) | driving on heading `heading`), by quadrature over the
        position in the start cell, the direction within the sector and the speed."""
        n = self.samples
        sector = 2.0 * math.pi / self.headings
        centre = sector * heading
        sub = (np.arange(n) + 0.5) / n  # positions within the cell, in cells
        angles = centre + sector * ((np.arange(n) + 0.5) / n - 0.5)
        speeds = self.speed - self.speed_spread * (np.arange(n) + 0.5) / n
        u, v, a, s = np.meshgrid(sub, sub, angles, speeds, indexing="ij")
        dcol = np.floor(u + s * np.cos(a) / resolution).astype(int).ravel()
        drow = np.floor(v + s * np.sin(a) / resolution).astype(int).ravel()
        offsets, counts = np.unique(np.stack([drow, dcol], axis=1), axis=0, return_counts=True)
        total = counts.sum()
        return {(int(r), int(c)): float(k) / total for (r, c), k in zip(offsets, counts, strict=True)}


def _forward_moves(feasible: np.ndarray, src: np.ndarray, walk: HeadingWalk, resolution: float) -> list:
    """Per heading, its forward moves (to_cells, from_rows, probability) for the source cells and the
    probability mass of each source whose move is blocked."""
    rows, cols = feasible.shape
    out = []
    for h in range(walk.headings):
        moves, blocked = [], np.zeros(len(src))
        for (dr, dc), p in walk.forward_kernel(h, resolution).items():
            ok = _segment_clear(feasible, src, np.array([dr, dc]))
            dst = src[ok] + (dr, dc)
            moves.append((dst[:, 0] * cols + dst[:, 1], np.flatnonzero(ok), p))
            blocked[~ok] += p
        out.append((moves, blocked))
    return out


def build_heading_transition(feasible: np.ndarray, walk: HeadingWalk, resolution: float) -> sp.csr_matrix:
    """T[to, from] over states h * cells + cell (row-major cells): column-stochastic on the states of
    feasible cells, zero columns elsewhere. A blocked forward move is made instead along a heading
    drawn uniformly among those whose moves from the cell are clear (the robber follows walls and
    corridors); a cell with no clear heading turns on the spot."""
    feasible = np.asarray(feasible, dtype=bool)
    rows, cols = feasible.shape
    cells, n_h = rows * cols, walk.headings
    src = np.argwhere(feasible)
    src_idx = src[:, 0] * cols + src[:, 1]
    moves = _forward_moves(feasible, src, walk, resolution)
    free = np.stack([blocked < 1e-12 for _, blocked in moves])  # (headings, sources): a clear heading
    n_free = free.sum(axis=0)
    to, frm, w = [], [], []
    for h, (h_moves, blocked) in enumerate(moves):
        go = 1.0 - walk.turn
        detour = np.where(n_free > 0, go * blocked / np.maximum(n_free, 1), 0.0)  # per clear heading
        for h2 in range(n_h):
            # the turns on the spot (and, with no clear heading, the blocked mass) to every heading
            stay = walk.turn / n_h + np.where(n_free == 0, go * blocked / n_h, 0.0)
            to.append(h2 * cells + src_idx)
            frm.append(h * cells + src_idx)
            w.append(stay)
        for dst, which, p in h_moves:
            to.append(h * cells + dst)
            frm.append(h * cells + src_idx[which])
            w.append(np.full(len(which), go * p))
        for h2 in range(n_h):
            rows_ok = free[h2] & (detour > 0)
            for dst, which, p in moves[h2][0]:
                keep = rows_ok[which]
                to.append(h2 * cells + dst[keep])
                frm.append(h * cells + src_idx[which][keep])
                w.append(detour[which][keep] * p)
    n = n_h * cells
    t = sp.csr_matrix((np.concatenate(w), (np.concatenate(to), np.concatenate(frm))), shape=(n, n))
    t.sum_duplicates()
    return t


@dataclass(frozen=True, eq=False)
class ModeMotionModel:
    """A motion model over (mode, cell), the mode being what the filter cannot see (a heading, a
    target room). A state is an array (..., modes, rows, cols); its position belief is the sum over
    modes (`marginal`). `predict` takes position beliefs (rows, cols) or (B, rows, cols), lifts them
    with a mode distribution per cell (uniform unless given), predicts and marginalises."""

    grid: Grid
    modes: int
    transition: sp.csr_matrix  # T[to, from] over states mode * cells + cell
    walk: object = None  # the settings it was built from
    mode_prior: np.ndarray | None = None  # P(mode) where nothing else is known; uniform when None

    @property
    def headings(self) -> int:
        return self.modes

    @cached_property
    def _transition32(self) -> sp.csr_matrix:
        return self.transition.astype(np.float32)

    def lift(self, belief: np.ndarray, conditional: np.ndarray | None = None) -> np.ndarray:
        """The state (..., headings, rows, cols) of position belief(s) with P(heading | cell)
        `conditional` (headings, rows, cols; uniform when None)."""
        b = np.asarray(belief)
        if conditional is None and self.mode_prior is None:
            return np.repeat(b[..., None, :, :] / self.headings, self.headings, axis=-3)
        if conditional is None:
            conditional = np.asarray(self.mode_prior, dtype=np.float64)[:, None, None]
        return b[..., None, :, :] * np.asarray(conditional, dtype=b.dtype)

    @staticmethod
    def marginal(state: np.ndarray) -> np.ndarray:
        return np.asarray(state).sum(axis=-3)

    def predict_state(self, state: np.ndarray, steps: int = 1) -> np.ndarray:
        """The state(s) (headings, rows, cols) or (B, headings, rows, cols) after `steps` steps."""
        if steps < 0:
            raise ValueError(f"steps must be >= 0, got {steps}")
        s = np.asarray(state)
        shape = (self.headings, *self.grid.shape)
        if s.shape[-3:] != shape or s.ndim not in (3, 4):
            raise ValueError(f"state must have shape {shape} or (B, *{shape}), got {s.shape}")
        dtype = np.float32 if s.dtype == np.float32 else np.float64
        t = self._transition32 if dtype == np.float32 else self.transition
        x = s.reshape(-1, t.shape[0]).T.astype(dtype, copy=True)
        q = getattr(self.walk, "drift", 0.0)
        for _ in range(steps):
            if q > 0.0:
                y = x.reshape(self.headings, -1, x.shape[1])
                x = ((1.0 - q) * y + 0.5 * q * (np.roll(y, 1, axis=0) + np.roll(y, -1, axis=0))).reshape(
                    x.shape
                )
            x = t @ x
        return np.ascontiguousarray(x.T).reshape(s.shape)

    def predict(
        self, belief: np.ndarray, steps: int = 1, conditional: np.ndarray | None = None
    ) -> np.ndarray:
        """Position belief(s) after `steps` steps, headings given by `conditional` (uniform if None)."""
        b = np.asarray(belief)
        if b.shape[-2:] != tuple(self.grid.shape) or b.ndim not in (2, 3):
            raise ValueError(
                f"belief must have shape {self.grid.shape} or (B, *{self.grid.shape}), got {b.shape}"
            )
        if b.ndim == 2:
            return self.marginal(self.predict_state(self.lift(b, conditional), steps))
        out = np.empty(b.shape, dtype=np.float32 if b.dtype == np.float32 else np.float64)
        for start in range(0, len(b), _LIFT_BATCH):
            part = self.lift(b[start : start + _LIFT_BATCH], conditional)
            out[start : start + len(part)] = self.marginal(self.predict_state(part, steps))
        return out


def heading_conditional(state: np.ndarray) -> np.ndarray:
    """P(heading | cell) of a state (headings, rows, cols): uniform where a cell has no mass."""
    s = np.asarray(state, dtype=np.float64)
    mass = s.sum(axis=0, keepdims=True)
    uniform = np.full_like(s, 1.0 / s.shape[0])
    return np.divide(s, mass, out=uniform, where=mass > 0.0)


_CACHE: dict[tuple, ModeMotionModel] = {}


def heading_motion_model(grid: Grid, walk: HeadingWalk | None = None) -> ModeMotionModel:
    """The heading motion model of a grid, built once per (grid contents, walk) and cached in memory."""
    walk = walk or HeadingWalk()
    digest = hashlib.sha1(np.packbits(grid.feasible).tobytes()).hexdigest()
    key = (tuple(grid.shape), tuple(grid.origin), grid.resolution, digest, walk)
    model = _CACHE.get(key)
    if model is None:
        transition = build_heading_transition(grid.feasible, walk, grid.resolution)
        model = ModeMotionModel(grid=grid, modes=walk.headings, transition=transition, walk=walk)
        _CACHE[key] = model
    return model
