"""`localize`: the question whose answer is expected to leave the most belief near the robber.

The belief-only counterpart of the clairvoyant reference (planning/questions/references.py): the
clairvoyant asks the question whose truthful answer leaves the most posterior mass within `radius`
of the robber's true position; not knowing that position, this rule takes the expectation over the
robber's cell x drawn from the belief and the answer a drawn from the guard's model at x:

    V(q) = sum_a sum_x b(x) L_a(x) [K (b L_a)](x) / P(a),   P(a) = sum_x b(x) L_a(x),

K the disc of `radius` ([K u](x) is the mass of u within `radius` of x), b normalised. V(q) is the
expected posterior probability that the robber lies within `radius` of where it is, after the
answer. With u = b L_yes and b L_no = b - u, and K symmetric, the two answers need K b and K u
alone: u.Ku / P(yes) + (b.Kb - 2 u.Kb + u.Ku) / P(no). The sums are taken on cells pooled
`pool` x `pool` and K applied by FFT (one transform per question and one of the belief), so a
decision costs milliseconds at 68 questions (the search JSON's `decision_ms`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import fft

from estimation.queries import QuerySet
from planning.questions.interface import Decision, Scheduler, SchedulerInputs

RADIUS = 1.5  # m: the clairvoyant's radius
POOL_M = 0.2  # m: the side of a pooled cell


def disc(radius_m: float, cell_m: float) -> np.ndarray:
    """(2n+1, 2n+1) 1 on the cells whose centre lies within `radius_m` of the middle one's."""
    n = math.floor(radius_m / cell_m + 1e-9)
    i = np.arange(-n, n + 1) * cell_m
    return (np.hypot(i[:, None], i[None, :]) <= radius_m + 1e-9).astype(np.float64)


def _padded(maps: np.ndarray, pool: int) -> np.ndarray:
    rows, cols = maps.shape[-2:]
    return np.pad(maps, [(0, 0)] * (maps.ndim - 2) + [(0, (-rows) % pool), (0, (-cols) % pool)])


def phases(maps: np.ndarray, pool: int) -> np.ndarray:
    """(pool * pool, ..., R, C) the maps' cells split by their place in a pool x pool block (the
    grid zero-padded to whole blocks), each part contiguous: a pooled sum of a product of two maps
    is the sum over the parts of the parts' products."""
    padded = _padded(maps, pool)
    return np.stack([padded[..., i::pool, j::pool] for i in range(pool) for j in range(pool)])


def pooled(maps: np.ndarray, pool: int) -> np.ndarray:
    """(..., ceil(rows / pool), ceil(cols / pool)) sums over pool x pool blocks."""
    return phases(maps, pool).sum(axis=0)


class DiscSum:
    """K u for maps u of one pooled shape: the mass of u within a disc of every cell, by FFT."""

    def __init__(self, shape: tuple[int, int], kernel: np.ndarray) -> None:
        n = kernel.shape[0] // 2
        self.shape, self.n = shape, n
        self.fft_shape = tuple(fft.next_fast_len(s + 2 * n, real=True) for s in shape)
        self.kernel_f = fft.rfft2(kernel, self.fft_shape)

    def __call__(self, maps: np.ndarray) -> np.ndarray:
        full = fft.irfft2(fft.rfft2(maps, self.fft_shape) * self.kernel_f, self.fft_shape)
        rows, cols = self.shape
        return full[..., self.n : self.n + rows, self.n : self.n + cols]


def values_of(belief: np.ndarray, p_yes: np.ndarray, pool: int, near: DiscSum) -> np.ndarray:
    """(n_queries,) V(q) of the module docstring for every question; `p_yes` (pool * pool, n, R, C)
    the questions' P(yes | x) split by `phases`."""
    b = np.asarray(belief, dtype=np.float64)
    parts = phases(b / b.sum(), pool)
    u = np.einsum("krc,knrc->nrc", parts, p_yes)  # (n, R, C): b L_yes, pooled
    bp = parts.sum(axis=0)
    kb = near(bp)
    ku = near(u)
    uku = np.einsum("nrc,nrc->n", u, ku)
    ukb = np.einsum("nrc,rc->n", u, kb)
    bkb = float((bp * kb).sum())
    yes = u.sum(axis=(1, 2))
    no = 1.0 - yes
    with np.errstate(divide="ignore", invalid="ignore"):
        v_yes = np.where(yes > 1e-12, uku / yes, 0.0)
        v_no = np.where(no > 1e-12, (bkb - 2.0 * ukb + uku) / no, 0.0)
    return v_yes + v_no


@dataclass(eq=False)
class LocalizeScheduler:
    """Asks the question of highest V(q) (the module docstring)."""

    queries: QuerySet
    pool: int
    near: DiscSum = field(repr=False)
    p_yes: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.p_yes = phases(np.asarray(self.queries.p_yes, dtype=np.float64), self.pool)

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def values(self, belief: np.ndarray) -> np.ndarray:
        return values_of(belief, self.p_yes, self.pool, self.near)

    def select(self, belief: np.ndarray) -> Decision | None:
        values = self.values(belief)
        index = int(np.argmax(values))
        return Decision(query=self.queries[index], index=index, sequence=(index,), scores=values)


def localize_scheduler(queries: QuerySet, resolution_m: float, radius_m: float = RADIUS) -> LocalizeScheduler:
    """The rule on a grid of `resolution_m` cells: pooled to about POOL_M, its disc built once."""
    pool = max(1, round(POOL_M / resolution_m))
    rows, cols = queries.p_yes.shape[1:]
    shape = (-(-rows // pool), -(-cols // pool))
    return LocalizeScheduler(queries, pool, DiscSum(shape, disc(radius_m, pool * resolution_m)))


def make_localize(inputs: SchedulerInputs) -> Scheduler:
    search = inputs.search_of("the localize scheduler reads the grid's cell size")
    return localize_scheduler(inputs.queries, search.grid.resolution)
