"""Exact value of information (expected entropy reduction) of yes/no questions, myopic and depth T."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.special import xlogy

from estimation.queries import QuerySet
from planning.errors import Stopped
from planning.questions.interface import Predict


def question_likelihoods(queries: QuerySet | np.ndarray) -> np.ndarray:
    """The questions' P(yes | cell), (n, rows, cols), from a QuerySet or the array itself; ValueError
    unless it has that shape and lies in [0, 1]."""
    p_yes = queries.p_yes if isinstance(queries, QuerySet) else np.asarray(queries, dtype=np.float64)
    if p_yes.ndim != 3:
        raise ValueError(f"question likelihoods must be (n, rows, cols), got shape {p_yes.shape}")
    if not np.all(np.isfinite(p_yes)) or p_yes.min() < 0.0 or p_yes.max() > 1.0:
        raise ValueError("question likelihoods must lie in [0, 1]")
    return p_yes


def _entropy(belief: np.ndarray) -> float:
    """Shannon entropy in nats of a belief array (any shape, summing to 1); 0 log 0 = 0."""
    p = np.asarray(belief, dtype=np.float64).ravel()
    return float(-xlogy(p, p).sum())


@dataclass(frozen=True, eq=False)
class VOIResult:
    """Exact VOI of one decision.

    `sequences[q1, ..., qT]` is the VOI (nats) of asking q1 now and q2 .. qT after each motion prediction,
    whatever the answers (open loop); `per_question[q]` scores a first question by the best sequence
    that starts with it.
    """

    per_question: np.ndarray
    sequences: np.ndarray
    prior_entropy: float  # entropy of the belief predicted depth - 1 times without questions
    best_sequence: tuple[int, ...] = field(init=False)

    def __post_init__(self) -> None:
        scored = np.where(np.isnan(self.sequences), -np.inf, self.sequences)  # NaN: a pruned sequence
        best = np.unravel_index(int(np.argmax(scored)), self.sequences.shape)
        object.__setattr__(self, "best_sequence", tuple(int(i) for i in best))

    @property
    def depth(self) -> int:
        return self.sequences.ndim

    @property
    def best(self) -> int:
        """Index of the first question with the highest VOI."""
        return self.best_sequence[0]


class ExactVOI:
    """Exact VOI of every question (and every open-loop sequence of `depth` questions) on a belief.

    Built once per question set: the per-question tables are precomputed. With unnormalised joint
    vectors u (their sum is the probability of the answer path), the expected posterior entropy is
    -sum over answer paths of [sum_x u log u - s log s]. At the last question the terms are matrix
    products: sum_x (v p) log(v p) = (v log v) . p + v . (p log p). Only inner levels materialise
    joints and predict them, and a 'no' branch is predicted as P(v) - P(v p) by linearity, so each
    node costs n + 1 predictions instead of 2 n.
    """

    def __init__(
        self,
        queries: QuerySet | np.ndarray,
        predict: Predict | None = None,
        depth: int = 1,
        *,
        dtype: type[np.floating] = np.float32,
        max_chunk_mb: float = 256.0,
        stop: Callable[[], bool] | None = None,
    ) -> None:
        """`stop`, polled between chunks, gives the computation up (`Stopped`): the run was asked
        to stop, and a deep VOI may take seconds."""
        p_yes = question_likelihoods(queries)
        if depth < 1:
            raise ValueError(f"depth must be at least 1, got {depth}")
        if depth > 1 and predict is None:
            raise ValueError("depth > 1 needs a motion prediction")
        if max_chunk_mb <= 0:
            raise ValueError(f"max_chunk_mb must be positive, got {max_chunk_mb}")
        self.depth = depth
        self.predict = predict
        self.stop = stop
        self.grid_shape: tuple[int, int] = (int(p_yes.shape[1]), int(p_yes.shape[2]))
        self.n_queries = int(p_yes.shape[0])
        self.dtype = np.dtype(dtype)
        self._chunk_bytes = int(max_chunk_mb * 2**20)
        p = p_yes.reshape(self.n_queries, -1).astype(np.float64)
        q = 1.0 - p
        self._p_inner = p.astype(self.dtype)  # multiplies joints at the inner levels
        self._p_t = np.ascontiguousarray(p.T)  # (cells, n)
        self._last = np.ascontiguousarray(np.concatenate([p, xlogy(p, p), xlogy(q, q)]).T)  # (cells, 3 n)

    @property
    def n_cells(self) -> int:
        return self.grid_shape[0] * self.grid_shape[1]

    def __call__(self, belief: np.ndarray) -> VOIResult:
        b = np.asarray(belief, dtype=np.float64)
        if b.shape != self.grid_shape:
            raise ValueError(f"belief must have shape {self.grid_shape}, got {b.shape}")
        if not np.all(np.isfinite(b)) or b.min() < 0.0 or b.sum() <= 0.0:
            raise ValueError("belief must be finite, non-negative and have positive mass")
        b = (b / b.sum()).reshape(1, -1)
        prior = b
        for _ in range(self.depth - 1):
            prior = self._predict_rows(prior)
        prior_entropy = _entropy(prior)
        joint = self._expand(b, self.depth)[0]  # (n, 2, n, 2, ..., n): -sum_x f(u) terms per path
        answer_axes = tuple(range(1, 2 * self.depth - 1, 2))
        sequences = np.maximum(prior_entropy + joint.sum(axis=answer_axes), 0.0)
        per_question = sequences.reshape(self.n_queries, -1).max(axis=1)
        return VOIResult(per_question=per_question, sequences=sequences, prior_entropy=prior_entropy)

    def _expand(self, w: np.ndarray, levels: int) -> np.ndarray:
        """Expected negative-entropy mass per answer path for rows `w` (B, cells) before a question."""
        if levels == 1:
            return self._last_level(w)
        n, cells = self.n_queries, self.n_cells
        rows = len(w)
        out = np.empty((rows, n, 2, *((n, 2) * (levels - 2)), n), dtype=np.float64)
        # a chunk of nodes holds 2 n children in dtype, then float64 work arrays of the same size
        per_node = 2 * n * cells * (self.dtype.itemsize + 3 * 8)
        chunk = max(1, self._chunk_bytes // per_node)
        for start in range(0, rows, chunk):
            given_up(self.stop)
            wc = w[start : start + chunk].astype(self.dtype, copy=False)
            b = len(wc)
            yes = (wc[:, None, :] * self._p_inner[None]).reshape(b * n, cells)
            predicted = self._predict_rows(np.concatenate([yes, wc]))
            del yes
            children = np.empty((b, n, 2, cells), dtype=self.dtype)
            children[:, :, 0] = predicted[: b * n].reshape(b, n, cells)
            np.subtract(predicted[b * n :, None, :], children[:, :, 0], out=children[:, :, 1])
            np.maximum(children, 0.0, out=children)  # clears rounding below zero in the 'no' branch
            del predicted
            sub = self._expand(children.reshape(b * n * 2, cells), levels - 1)
            out[start : start + b] = sub.reshape(b, n, 2, *sub.shape[1:])
        return out

    def _last_level(self, v: np.ndarray) -> np.ndarray:
        """-sum over both answers of s_a H(posterior_a) for each row of `v` and each question: (B, n)."""
        n = self.n_queries
        vlogv = _xlogx(v).astype(np.float64, copy=False)  # elementwise in v's dtype, sums in float64
        v = v.astype(np.float64, copy=False)
        a = _matmul(vlogv, self._p_t)  # sum_x v log v p
        m = _matmul(v, self._last)
        s_yes = np.clip(m[:, :n], 0.0, None)
        s_no = np.clip(v.sum(axis=1)[:, None] - m[:, :n], 0.0, None)
        f_yes = a + m[:, n : 2 * n]
        f_no = vlogv.sum(axis=1)[:, None] - a + m[:, 2 * n :]
        # each term is -s_a H(posterior_a) <= 0; min() removes rounding above zero
        return np.minimum(f_yes - xlogy(s_yes, s_yes), 0.0) + np.minimum(f_no - xlogy(s_no, s_no), 0.0)

    def _predict_rows(self, rows: np.ndarray) -> np.ndarray:
        """Predict unnormalised rows (B, cells): each row with mass is scaled to 1, predicted, scaled back."""
        assert self.predict is not None
        mass = rows.sum(axis=1, dtype=np.float64)
        live = mass > 0.0
        dtype = np.result_type(rows.dtype, self.dtype)
        if live.all():
            scale = mass.astype(dtype)[:, None]
            predicted = self._predicted(rows / scale)
            return np.multiply(predicted.reshape(len(rows), -1), scale, dtype=dtype)
        out = np.zeros(rows.shape, dtype=dtype)
        if live.any():
            scale = mass[live].astype(dtype)[:, None]
            predicted = self._predicted(rows[live] / scale)
            out[live] = predicted.reshape(len(scale), -1) * scale
        return out

    def _predicted(self, rows: np.ndarray) -> np.ndarray:
        """The motion prediction of rows (B, cells); with a stop check, in blocks of STOP_ROWS rows with
        the check between them (the prediction is row by row: the same numbers, block or not)."""
        assert self.predict is not None
        if self.stop is None:
            return np.asarray(self.predict(rows.reshape(-1, *self.grid_shape)))
        parts = []
        for start in range(0, len(rows), STOP_ROWS):
            given_up(self.stop)
            parts.append(
                np.asarray(self.predict(rows[start : start + STOP_ROWS].reshape(-1, *self.grid_shape)))
            )
        return np.concatenate(parts)


def given_up(stop: Callable[[], bool] | None) -> None:
    """Stopped when `stop` says the run was asked to stop (between two chunks of an exact VOI)."""
    if stop is not None and stop():
        raise Stopped("the exact VOI was given up: the run was asked to stop")


_BLAS_MIN_ROWS = 128
STOP_ROWS = 32  # rows a block of the prediction between two stop checks (about 0.1-0.3 s of work)


def _matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a @ b; a few rows go through numpy's own single-threaded loop instead of BLAS.

    A multi-threaded BLAS waits for its threads on every call: on a CPU that other processes keep
    busy, that made a depth-2 decision ten times slower. Large batches keep BLAS, where it pays.
    """
    if len(a) >= _BLAS_MIN_ROWS:
        return a @ b
    return np.einsum("bn,nk->bk", a, b, optimize=False)


def _xlogx(v: np.ndarray) -> np.ndarray:
    """v log v elementwise with 0 log 0 = 0, in v's dtype (faster than scipy's xlogy)."""
    out = np.log(v, where=v > 0.0, out=np.zeros_like(v))
    out *= v
    return out


def exact_voi(
    belief: np.ndarray,
    queries: QuerySet | np.ndarray,
    predict: Predict | None = None,
    depth: int = 1,
) -> VOIResult:
    """One-off exact VOI; build an `ExactVOI` once to rank many beliefs with the same questions."""
    return ExactVOI(queries, predict, depth)(belief)
