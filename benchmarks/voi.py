"""Exact VOI of one decision on a Fleming belief: time at depths 1-3 and peak memory at depth 3.

`--questions testbed`: the testbed's 68 questions, timed with the batched kernel (planning.voi.batched,
depth 3 pruned) and, as before, with planning.voi.exact's (its depth 3 estimated from a sample)."""

from __future__ import annotations

import json
import subprocess
import sys
import tracemalloc
from functools import partial

import numpy as np
import scipy.sparse as sp

from benchmarks._timing import median_ms
from estimation.grid import Grid
from planning.voi.exact import ExactVOI, Predict
from world.scenes import load_scene

N_Q = 5  # motion steps between two questions (paper)
SUBSTEPS = 4  # nearest-neighbour moves per motion step of the stand-in random walk
PRIOR = (  # FLEMING.md: weight, mean (x, y), diagonal variance
    (32, (-5.5, 2.0), (5.0, 2.0)),
    (14, (2.0, 2.0), (1.0, 2.0)),
    (15, (-4.0, -0.5), (7.5, 0.5)),
    (14, (-9.0, -2.5), (2.0, 1.0)),
    (14, (-4.0, -2.5), (2.0, 1.0)),
    (14, (1.5, -2.5), (2.0, 1.0)),
)
ROOMS = (  # FLEMING.md: x range, y range of Study, Library, Kitchen, Billiard Room, Hallway, Dining Room
    (-7.0, -2.0, -3.33, -1.0),
    (-2.0, 4.0, -3.33, -1.0),
    (-9.5, 0.0, 1.4, 3.68),
    (0.0, 4.0, 1.4, 3.68),
    (-9.5, 4.0, -1.0, 1.4),
    (-9.5, -7.0, -3.33, -1.0),
)


def random_walk(feasible: np.ndarray, move: float = 0.8) -> sp.csr_matrix:
    """One nearest-neighbour move of a lazy random walk that stays on feasible cells: matrix[to, from]."""
    rows, cols = feasible.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    free = feasible.ravel()
    to, frm = [], []
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        src = index[max(0, -dr) : rows - max(0, dr), max(0, -dc) : cols - max(0, dc)].ravel()
        dst = index[max(0, dr) : rows + min(0, dr), max(0, dc) : cols + min(0, dc)].ravel()
        ok = free[src] & free[dst]
        to.append(dst[ok])
        frm.append(src[ok])
    to_all, frm_all = np.concatenate(to), np.concatenate(frm)
    moves = sp.csr_matrix((np.full(len(to_all), move / 4), (to_all, frm_all)), shape=(free.size, free.size))
    stay = (1.0 - np.asarray(moves.sum(axis=0)).ravel()) * free
    return (moves + sp.diags(stay)).tocsr()


def stand_in_predict(feasible: np.ndarray) -> Predict:
    """n_q motion steps of SUBSTEPS wall-aware nearest-neighbour moves each, on a batch of beliefs."""
    step64 = random_walk(feasible)
    step32 = step64.astype(np.float32)

    def predict(beliefs: np.ndarray) -> np.ndarray:
        step = step32 if beliefs.dtype == np.float32 else step64
        x = np.ascontiguousarray(beliefs.reshape(len(beliefs), -1).T)  # (cells, batch)
        for _ in range(N_Q * SUBSTEPS):
            x = step @ x
        return np.ascontiguousarray(x.T).reshape(beliefs.shape)

    return predict


def fleming_predict(grid: Grid) -> tuple[Predict, str]:
    """n_q steps of the project's motion model when it exists, else of the stand-in random walk."""
    try:
        from estimation.motion import motion_model
    except ImportError:
        return stand_in_predict(grid.feasible), f"stand-in random walk ({N_Q} steps x {SUBSTEPS} moves)"
    model = motion_model(grid)
    nnz = model.transition.nnz

    def predict(beliefs: np.ndarray) -> np.ndarray:
        return model.predict(beliefs, N_Q)

    return predict, f"estimation.motion.MotionModel ({N_Q} steps, {nnz} transitions)"


def fleming_questions(centres: np.ndarray, feasible: np.ndarray) -> tuple[np.ndarray, str]:
    """A stand-in for the 16 questions (10 'near', 6 'inside'): P(yes | cell) = 0.1 + 0.9 p(cell)."""
    rng = np.random.default_rng(0)
    xy = centres.reshape(-1, 2)
    p = []
    for _ in range(10):  # near a landmark: soft bump around a random feasible point
        centre = xy[rng.choice(np.flatnonzero(feasible.ravel()))]
        d = np.linalg.norm(xy - centre, axis=1)
        p.append(0.63 * np.exp(-(((d - 0.6) / 1.0) ** 2)))
    for x0, x1, y0, y1 in ROOMS:  # inside a room: a softmax-like plateau
        x, y = xy[:, 0], xy[:, 1]
        margin = np.minimum.reduce([x - x0, x1 - x, y - y0, y1 - y])
        p.append(1.0 / (1.0 + np.exp(-10.0 * margin)))
    p_yes = 0.1 + 0.9 * np.stack(p).reshape(16, *feasible.shape)
    return p_yes, "synthetic near/inside likelihoods (estimation.semantic not used)"


def fleming_belief(centres: np.ndarray, feasible: np.ndarray, predict: Predict) -> np.ndarray:
    """The paper's 6-component prior on the feasible cells, predicted once (n_q steps)."""
    density = np.zeros(feasible.shape)
    for weight, mean, var in PRIOR:
        d = (centres - np.asarray(mean)) ** 2 / np.asarray(var)
        density += weight * np.exp(-0.5 * d.sum(axis=-1)) / np.sqrt(np.prod(var))
    density *= feasible
    density /= density.sum()
    belief = predict(density[None])[0]
    return belief / belief.sum()


def setup(questions: str = "paper") -> tuple[np.ndarray, np.ndarray, Predict, dict[str, str]]:
    layout = load_scene("fleming").layout
    grid = Grid.for_layout(layout)
    centres, feasible = np.asarray(grid.centres()), np.asarray(grid.feasible)
    predict, motion_source = fleming_predict(grid)
    try:
        from estimation.semantic import Dictionary

        p_yes = Dictionary(layout, grid, questions=questions).query_set().p_yes
        question_source = f"estimation.semantic.Dictionary ({questions}, {len(p_yes)} questions)"
    except ImportError:
        p_yes, question_source = fleming_questions(centres, feasible)
    belief = fleming_belief(centres, feasible, predict)
    notes = {
        "grid": f"Fleming scene, {grid.shape[0]}x{grid.shape[1]}",
        "motion": motion_source,
        "questions": question_source,
    }
    return belief, p_yes, predict, notes


def run(quick: bool, questions: str | None = None) -> dict:
    if questions == "testbed":
        return run_testbed(quick)
    belief, p_yes, predict, notes = setup()
    reps = (5, 3, 1) if quick else (50, 10, 3)
    figures: dict[str, object] = {}
    results = {}
    for depth, repeats in zip((1, 2, 3), reps, strict=True):
        voi = ExactVOI(p_yes, predict, depth)
        figures[f"T{depth}_ms"] = round(median_ms(partial(voi, belief), repeats), 2)
        results[depth] = voi(belief)
    voi3 = ExactVOI(p_yes, predict, 3)
    tracemalloc.start()
    voi3(belief)
    figures["T3_peak_mb"] = round(tracemalloc.get_traced_memory()[1] / 2**20, 1)
    tracemalloc.stop()
    figures.update(_rss_figures())
    reference = ExactVOI(p_yes, predict, 3, dtype=np.float64)(belief)
    figures["T3_float32_max_abs_err"] = float(np.abs(results[3].sequences - reference.sequences).max())
    # depth 3 predicts 32 second-level nodes x (16 'yes' children + the node itself)
    one = np.ascontiguousarray(np.repeat(belief[None], 32 * 17, axis=0).astype(np.float32))
    figures["predict_544_rows_ms"] = round(median_ms(partial(predict, one), 1 if quick else 3), 1)
    for depth, result in results.items():
        figures[f"T{depth}_best_sequence"] = list(result.best_sequence)
        figures[f"T{depth}_best_voi"] = round(float(result.per_question.max()), 5)
    figures.update(notes)
    figures.update(_batched_figures(p_yes, belief, results, quick))
    figures["peak_memory_method"] = (
        "T3_peak_mb: tracemalloc peak of Python/numpy allocations during one depth-3 decision; "
        "T3_rss_*: resident memory of a fresh process (VmRSS before, VmHWM peak reset just before the "
        "decision; interpreter and libraries included)"
    )
    return figures


def _rss_figures() -> dict[str, float]:
    """Resident memory of a fresh process around one depth-3 decision: the peak (VmHWM) is reset first."""
    code = (
        "import json\n"
        "from benchmarks.voi import setup\n"
        "from planning.voi.exact import ExactVOI\n"
        "def status(key):\n"
        "    line = [s for s in open('/proc/self/status') if s.startswith(key)][0]\n"
        "    return int(line.split()[1])\n"
        "belief, p_yes, predict, _ = setup()\n"
        "voi = ExactVOI(p_yes, predict, depth=3)\n"
        "open('/proc/self/clear_refs', 'w').write('5')\n"
        "before = status('VmRSS:')\n"
        "voi(belief)\n"
        "print(json.dumps([before, status('VmHWM:')]))\n"
    )
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        before, peak = json.loads(out.stdout.strip().splitlines()[-1])
    except (subprocess.CalledProcessError, ValueError, IndexError):
        return {}
    return {
        "T3_rss_before_mb": round(before / 1024, 1),
        "T3_rss_peak_mb": round(peak / 1024, 1),
        "T3_rss_delta_mb": round((peak - before) / 1024, 1),
    }


def _batched_figures(p_yes: np.ndarray, belief: np.ndarray, results: dict, quick: bool) -> dict:
    """The batched kernel on the same decision: its times and its largest difference from the
    plain kernel (planning.voi.exact)."""
    from estimation.motion import motion_model
    from planning.voi.batched import BatchedVOI

    motion = motion_model(Grid.for_layout(load_scene("fleming").layout))
    out: dict[str, object] = {}
    for depth, repeats in zip((1, 2, 3), (5, 3, 1) if quick else (50, 10, 3), strict=True):
        kernel = BatchedVOI(p_yes, motion.transition, N_Q, depth)
        out[f"batched_T{depth}_ms"] = round(median_ms(partial(kernel, belief), repeats), 2)
        got = kernel(belief)
        out[f"batched_T{depth}_max_abs_diff"] = float(
            np.nanmax(np.abs(got.per_question - results[depth].per_question))
        )
        out[f"batched_T{depth}_same_best"] = got.best_sequence == results[depth].best_sequence
        if kernel.last_stats is not None:
            out[f"batched_T{depth}_evaluated_fraction"] = round(kernel.last_stats.fraction, 4)
    return out


def run_testbed(quick: bool) -> dict:
    """The 68 questions: the batched kernel (T1_ms, T2_ms, T3_ms) and planning.voi.exact's (before_*)."""
    import torch

    from benchmarks._voi_kernels import (
        fleming_decision,
        peak_rss_delta_mb,
        reference_depth3_ms_estimated,
        timed,
    )
    from planning.voi.batched import BatchedVOI

    torch.set_num_threads(1)
    d = fleming_decision("testbed")
    figures: dict[str, object] = {
        "n_questions": len(d.queries),
        "kernel": "planning.voi.batched.BatchedVOI (torch, CPU)",
    }
    before = {}
    for depth, repeats in zip((1, 2), (5, 2) if quick else (30, 5), strict=True):
        reference = ExactVOI(d.queries, d.predict, depth)
        figures[f"before_T{depth}_ms"], figures[f"before_T{depth}_cpu_ms"] = timed(
            partial(reference, d.belief), repeats
        )
        before[depth] = reference(d.belief)
    figures["before_T3_cpu_ms_estimated"] = round(reference_depth3_ms_estimated(d), 0)
    for depth, repeats in zip((1, 2, 3), (5, 2, 1) if quick else (30, 5, 2), strict=True):
        kernel = BatchedVOI.for_motion(d.queries, d.motion, 5, depth)
        figures[f"T{depth}_ms"], figures[f"T{depth}_cpu_ms"] = timed(partial(kernel, d.belief), repeats)
        result = kernel(d.belief)
        figures[f"T{depth}_best_sequence"] = list(result.best_sequence)
        figures[f"T{depth}_best_voi"] = round(float(np.nanmax(result.per_question)), 5)
        if depth in before:
            diff = np.abs(result.per_question - before[depth].per_question).max()
            figures[f"T{depth}_max_abs_diff_from_before"] = float(diff)
            figures[f"T{depth}_same_best_as_before"] = result.best_sequence == before[depth].best_sequence
        if kernel.last_stats is not None:
            figures[f"T{depth}_evaluated_fraction"] = round(kernel.last_stats.fraction, 4)
            figures["T3_peak_rss_delta_mb"] = peak_rss_delta_mb(partial(kernel, d.belief))
    figures.update(_prediction_figures(d, quick))
    figures["timing"] = (
        "*_ms: median wall time; *_cpu_ms: median CPU time of this process (single-threaded kernels: "
        "the wall time of a quiet machine; on a shared one the wall time holds the waits for a core too)"
    )
    figures["before_T3_method"] = (
        "planning.voi.exact.ExactVOI: the first level measured, 2 of its 2 n nodes expanded through the "
        "last two levels and scaled to all 2 n"
    )
    return figures


def _prediction_figures(d, quick: bool) -> dict:  # type: ignore[no-untyped-def]
    """The motion prediction of one tree level at 68 questions (69 beliefs, 5 steps): scipy's and torch's
    sparse products, float32, and how much denser the two-step operator is than the one-step one."""
    import torch

    from benchmarks._voi_kernels import timed
    from planning.voi.batched import BatchedVOI

    rng = np.random.default_rng(0)
    columns = rng.random((d.grid.size, len(d.queries) + 1)).astype(np.float32)
    t32 = d.motion.transition.astype(np.float32)

    def scipy_predict() -> np.ndarray:
        x = columns
        for _ in range(N_Q):
            x = t32 @ x
        return x

    kernel = BatchedVOI.for_motion(d.queries, d.motion, N_Q, 2)
    as_tensor = torch.from_numpy(columns)
    repeats = 2 if quick else 5
    out: dict[str, object] = {"transition_nnz": int(d.motion.transition.nnz)}
    out["predict_69_scipy_ms"], out["predict_69_scipy_cpu_ms"] = timed(scipy_predict, repeats)
    out["predict_69_torch_ms"], out["predict_69_torch_cpu_ms"] = timed(
        partial(kernel.predict, as_tensor), repeats
    )
    if not quick:
        out["transition_squared_nnz"] = int((t32 @ t32).nnz)
    return out
