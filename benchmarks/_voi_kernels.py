"""The Fleming decision both VOI benchmarks time (voi, scaling): the belief, the question sets, the two
exact kernels (planning.voi.exact's and the batched one), estimates from a sample, and peak memory."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from estimation.belief import gaussian_mixture_prior
from estimation.grid import Grid
from estimation.motion import MotionModel, motion_model
from estimation.queries import QuerySet
from estimation.semantic import Dictionary
from planning.voi.exact import ExactVOI
from world.scenes import load_scene

N_Q = 5  # motion steps between two questions (the paper's question period)
SAMPLE_ROWS = 2  # first-level nodes timed to estimate a depth-3 decision of planning.voi.exact's kernel
# The documented 32-question subset of the testbed's 68: each landmark near and in front of (20),
# each room inside and near (12).
SUBSET_32 = {"near", "in front of", "inside"}


@dataclass(frozen=True, eq=False)
class Decision:
    """One Fleming decision: the prior predicted one question period, the questions, the motion."""

    grid: Grid
    belief: np.ndarray
    queries: QuerySet
    motion: MotionModel

    def predict(self, beliefs: np.ndarray) -> np.ndarray:
        return self.motion.predict(beliefs, N_Q)


def fleming_decision(questions: str = "paper", n: int | None = None) -> Decision:
    """The belief of the voi benchmark (the scene's mixture prior, predicted one period) and the named
    question set; n = 32 picks SUBSET_32 of the testbed's questions."""
    layout = load_scene("fleming").layout
    grid = Grid.for_layout(layout)
    motion = motion_model(grid)
    assert layout.prior is not None
    belief = motion.predict(gaussian_mixture_prior(grid, layout.prior), N_Q)
    queries = Dictionary(layout, grid, questions=questions).query_set()
    if n == 32:
        rooms = {room.name for room in layout.rooms}
        keep = [
            q
            for q in queries
            if (q.subject in rooms and q.relation in ("inside", "near"))
            or (q.subject not in rooms and q.relation in ("near", "in front of"))
        ]
        queries = QuerySet.of(keep)
    if n is not None and len(queries) != n:
        raise ValueError(f"no question set of {n} questions (got {len(queries)})")
    return Decision(grid, belief / belief.sum(), queries, motion)


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, float]:
    """Median wall and CPU milliseconds of `fn()` over `repeats` calls after one warm-up call. The CPU
    time (this process's, single-threaded kernels) is what a quiet machine's wall time would be; on
    a shared machine the wall time also holds the waits for a core."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return round(float(np.median(wall)) * 1e3, 2), round(float(np.median(cpu)) * 1e3, 2)


def reference_depth3_ms_estimated(d: Decision) -> float:
    """planning.voi.exact's depth-3 decision (CPU ms), estimated: the first level (n + 1 predictions)
    measured, then SAMPLE_ROWS of its 2 n nodes expanded through the two last levels, scaled to all 2 n."""
    voi = ExactVOI(d.queries, d.predict, 3)
    n, cells = len(d.queries), d.grid.size
    b = d.belief.reshape(1, cells).astype(np.float32)
    start = time.process_time()
    yes = b * voi._p_inner  # (n, cells)
    predicted = voi._predict_rows(np.concatenate([yes, b]))
    first = time.process_time() - start
    children = np.concatenate([predicted[:n], predicted[n:] - predicted[:n]])  # yes nodes, then no nodes
    sample = np.maximum(children[:SAMPLE_ROWS], 0.0)
    start = time.process_time()
    voi._expand(sample, 2)
    per_row = (time.process_time() - start) / SAMPLE_ROWS
    return (first + 2 * n * per_row) * 1e3


def peak_rss_delta_mb(fn: Callable[[], object]) -> float | None:
    """Resident memory a call adds at its peak (Linux: VmHWM after resetting it, less VmRSS before)."""

    def status(key: str) -> int:
        with open("/proc/self/status") as f:
            return int(next(line for line in f if line.startswith(key)).split()[1])

    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        before = status("VmRSS:")
        fn()
        return round((status("VmHWM:") - before) / 1024, 1)
    except (OSError, StopIteration, ValueError):
        return None
