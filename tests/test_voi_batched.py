"""The batched torch VOI kernel against the exact VOI of planning.voi.exact (the oracle), and its pruning
against plain enumeration: the same values, the same best sequence."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import torch

from estimation.belief import gaussian_mixture_prior
from estimation.grid import Grid
from estimation.motion import motion_model
from estimation.queries import Query, QuerySet
from estimation.semantic import Dictionary
from planning.voi.batched import BatchedVOI
from planning.voi.exact import ExactVOI
from planning.voi.schedulers import ExactVOIScheduler
from world.scenes import Scene


def walk(feasible: np.ndarray, move: float = 0.7) -> sp.csr_matrix:
    """A lazy 4-neighbour walk on the feasible cells (blocked moves stay put): matrix[to, from]."""
    rows, cols = feasible.shape
    to, frm, w = [], [], []
    for r in range(rows):
        for c in range(cols):
            if not feasible[r, c]:
                continue
            i = r * cols + c
            to.append(i), frm.append(i), w.append(1.0 - move)
            for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                rr, cc = r + dr, c + dc
                ok = 0 <= rr < rows and 0 <= cc < cols and feasible[rr, cc]
                to.append(rr * cols + cc if ok else i), frm.append(i), w.append(move / 4)
    return sp.csr_matrix((w, (to, frm)), shape=(rows * cols, rows * cols))


def world(
    seed: int, n: int = 12, rows: int = 9, cols: int = 12
) -> tuple[np.ndarray, np.ndarray, sp.csr_matrix]:
    """A walled grid, a lumpy belief and n questions from sharp (room-like) to nearly worthless."""
    rng = np.random.default_rng(seed)
    feasible = np.ones((rows, cols), dtype=bool)
    feasible[4, 1:9] = False
    belief = rng.random((rows, cols)) ** 4 * feasible
    belief /= belief.sum()
    r, c = np.mgrid[:rows, :cols]
    p = []
    for k in range(n):
        r0, c0 = rng.uniform(0, rows), rng.uniform(0, cols)
        sharp = 0.3 + 2.0 * k / n
        p.append(0.1 + 0.85 / (1 + np.exp(sharp * (np.hypot(r - r0, c - c0) - rng.uniform(1, 4)))))
    return belief, np.stack(p), walk(feasible)


def predict_of(matrix: sp.csr_matrix, steps: int):  # type: ignore[no-untyped-def]
    def predict(beliefs: np.ndarray) -> np.ndarray:
        x = beliefs.reshape(len(beliefs), -1).T
        for _ in range(steps):
            x = matrix @ x
        return np.ascontiguousarray(x.T).reshape(beliefs.shape)

    return predict


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_plain_and_pruned_depth_3_equal_the_exact_voi(seed: int) -> None:
    belief, p_yes, matrix = world(seed)
    oracle = ExactVOI(p_yes, predict_of(matrix, 2), 3, dtype=np.float64)(belief)
    plain = BatchedVOI(p_yes, matrix, 2, 3, prune="none", dtype=torch.float64)(belief)
    assert np.allclose(plain.sequences, oracle.sequences, atol=1e-10)
    kernel = BatchedVOI(p_yes, matrix, 2, 3, prune="per_question", dtype=torch.float64)
    pruned = kernel(belief)
    assert kernel.last_stats is not None and kernel.last_stats.fraction < 0.9  # pruning did skip work
    assert np.allclose(pruned.per_question, oracle.per_question, atol=1e-10)
    assert pruned.best_sequence == oracle.best_sequence
    done = ~np.isnan(pruned.sequences)
    assert np.allclose(pruned.sequences[done], oracle.sequences[done], atol=1e-10)
    # every skipped sequence was below the best of its first question
    assert np.all(np.where(done, 0.0, oracle.sequences) <= oracle.per_question[:, None, None] + 1e-12)
    best_only = BatchedVOI(p_yes, matrix, 2, 3, prune="best", dtype=torch.float64)(belief)
    assert best_only.best_sequence == oracle.best_sequence
    assert best_only.per_question[best_only.best] == pytest.approx(oracle.per_question.max(), abs=1e-10)
    assert np.all(np.nan_to_num(best_only.per_question, nan=0.0) <= oracle.per_question + 1e-10)


@pytest.mark.parametrize("seed", [3, 4])
def test_the_stated_bound_holds_for_every_sequence(seed: int) -> None:
    """V3(q1, q2, q3) <= V2(q1, q2) + V1(q3 on the belief predicted twice), by plain enumeration."""
    belief, p_yes, matrix = world(seed)
    predict = predict_of(matrix, 2)
    v3 = ExactVOI(p_yes, predict, 3, dtype=np.float64)(belief).sequences
    v2 = ExactVOI(p_yes, predict, 2, dtype=np.float64)(belief).sequences
    twice = predict(predict(belief[None]))[0]
    v1 = ExactVOI(p_yes, predict, 1, dtype=np.float64)(twice).sequences
    assert np.all(v3 <= v2[:, :, None] + v1[None, None, :] + 1e-12)
    assert np.all(v3 >= v2[:, :, None] * 0.0)  # and VOI is never negative


def test_best_pruning_at_depth_2_keeps_the_best(seed: int = 5) -> None:
    belief, p_yes, matrix = world(seed, n=16)
    oracle = ExactVOI(p_yes, predict_of(matrix, 3), 2, dtype=np.float64)(belief)
    kernel = BatchedVOI(p_yes, matrix, 3, 2, prune="best", dtype=torch.float64)
    result = kernel(belief)
    assert result.best_sequence == oracle.best_sequence
    assert np.nanmax(result.per_question) == pytest.approx(oracle.per_question.max(), abs=1e-10)
    assert kernel.last_stats is not None and kernel.last_stats.fraction < 1.0


def test_the_16_fleming_questions_give_the_exact_voi_in_float32(scene: Scene, grid: Grid) -> None:
    queries = Dictionary(scene.layout, grid).query_set()
    motion = motion_model(grid)
    belief = motion.predict(gaussian_mixture_prior(grid, scene.layout.prior), 5)
    for depth in (1, 2):
        oracle = ExactVOI(queries, lambda b: motion.predict(b, 5), depth)(belief)
        result = BatchedVOI.for_motion(queries, motion, 5, depth)(belief)
        assert result.best_sequence == oracle.best_sequence
        assert np.allclose(result.sequences, oracle.sequences, atol=2e-5)  # float32 inner levels


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no GPU on this machine")
def test_a_gpu_gives_the_cpus_results() -> None:
    belief, p_yes, matrix = world(6)
    cpu = BatchedVOI(p_yes, matrix, 2, 3)(belief)
    gpu = BatchedVOI(p_yes, matrix, 2, 3, device="cuda")(belief)
    assert gpu.best_sequence == cpu.best_sequence
    assert np.allclose(gpu.per_question, cpu.per_question, atol=1e-5)


def test_bad_settings_are_refused() -> None:
    belief, p_yes, matrix = world(0)
    with pytest.raises(ValueError, match="prune mode"):
        BatchedVOI(p_yes, matrix, 2, 3, prune="some")
    with pytest.raises(ValueError, match="transition"):
        BatchedVOI(p_yes, None, 2, 2)
    with pytest.raises(ValueError, match="must be"):
        BatchedVOI(p_yes, sp.identity(5, format="csr"), 2, 2)
    with pytest.raises(ValueError, match="belief"):
        BatchedVOI(p_yes)(belief[:-1])


def test_the_exact_scheduler_asks_the_same_with_the_pruned_kernel() -> None:
    """Pruned sequences are NaN in `sequences`: the scheduler's choice skips them and stays the plain one."""
    belief, p_yes, matrix = world(7)
    queries = QuerySet.of([Query(f"q{i}", p) for i, p in enumerate(p_yes)])
    plain = ExactVOIScheduler(queries, predict_of(matrix, 2), 3)
    pruned = ExactVOIScheduler(queries, predict_of(matrix, 2), 3, kernel=BatchedVOI(p_yes, matrix, 2, 3))
    a, b = plain.select(belief), pruned.select(belief)
    assert a is not None and b is not None and (a.index, a.voi) == (b.index, pytest.approx(b.voi, abs=1e-5))
