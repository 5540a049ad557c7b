"""Exact VOI as a batched torch kernel (CPU, or a GPU when one is given): one sparse product per tree
level for all questions and answers, and look-ahead pruned by a bound that never changes the result."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import torch
from scipy.special import xlogy

from estimation.motion import MotionModel
from estimation.queries import QuerySet
from planning.voi.exact import VOIResult, given_up, question_likelihoods

PRUNE_MODES = ("none", "per_question", "best")
PRUNE_MARGIN = 1e-5  # nats: a sequence is skipped only when its bound is below the best by more than this


@dataclass(frozen=True)
class PruneStats:
    """How much of the deepest level a pruned decision evaluated: `sequences` of `of` open-loop
    sequences (each prefix of depth T-1 carries all n last questions at once)."""

    sequences: int
    of: int

    @property
    def fraction(self) -> float:
        return self.sequences / self.of


class BatchedVOI:
    """Exact VOI of every question on a belief, the same maths as `planning.voi.exact.ExactVOI` (expected
    entropy reduction of each open-loop sequence of `depth` questions, motion predicted between two
    questions, each first question scored by its best sequence), computed level by level on torch.

    Nodes of the answer tree are the columns of one (cells, nodes) tensor: a level's 'yes' children
    of every node and question are predicted in one sparse product of the transition, `steps` times,
    together with the nodes themselves; the 'no' children follow by linearity, P(w (1 - p)) = P(w) -
    P(w p). Every prediction is of a distinct belief, and prefixes are shared: each node is predicted
    once however many sequences start with it. The last question needs no prediction: its terms are
    two dense products, sum_x (v p) log(v p) = (v log v) . p + v . (p log p) (float64).

    Pruning (depth 3): the information of a sequence about the last state X obeys
    I(X; A1, A2, A3) <= I(X; A1, A2) + I(X; A3) <= V2(q1, q2) + V1'(q3), where V2 is the depth-2 VOI
    of (q1, q2) on the same belief (data processing: the answers reach X through the state at the
    second question) and V1' the myopic VOI of q3 on the belief predicted twice without answers
    (A3 depends on the past answers only through X). So a prefix (q1, q2) whose V2 + max V1' lies
    below the best sequence found by more than PRUNE_MARGIN is skipped: with `prune="per_question"`
    below the best of its first question (every `per_question` value stays exact, as does the best
    sequence), with `prune="best"` below the best overall (only the best sequence and its value are
    exact: another first question's `per_question` is a lower bound, or NaN when none of its
    sequences was evaluated; at depth 2 the bound is V1(q1) + V1'(q2)). Skipped sequences are NaN in
    `sequences`; `last_stats` counts what was evaluated.
    """

    def __init__(
        self,
        queries: QuerySet | np.ndarray,
        transition: sp.spmatrix | None = None,
        steps: int = 1,
        depth: int = 1,
        *,
        prune: str = "per_question",
        device: str | torch.device = "cpu",
        dtype: torch.dtype = torch.float32,
        max_chunk_mb: float = 256.0,
        stop: Callable[[], bool] | None = None,
    ) -> None:
        """`stop`, polled between chunks, gives the computation up (`Stopped`), as ExactVOI's."""
        p_yes = question_likelihoods(queries)
        if depth < 1:
            raise ValueError(f"depth must be at least 1, got {depth}")
        if depth > 1 and transition is None:
            raise ValueError("depth > 1 needs a motion model's transition")
        if steps < 0:
            raise ValueError(f"steps must be >= 0, got {steps}")
        if prune not in PRUNE_MODES:
            raise ValueError(f"unknown prune mode {prune!r}; known: {', '.join(PRUNE_MODES)}")
        if max_chunk_mb <= 0:
            raise ValueError(f"max_chunk_mb must be positive, got {max_chunk_mb}")
        self.depth, self.steps, self.prune = depth, steps, prune
        self.stop = stop
        self.device = torch.device(device)
        self.dtype = dtype
        self.grid_shape: tuple[int, int] = (int(p_yes.shape[1]), int(p_yes.shape[2]))
        self.n_queries = n = int(p_yes.shape[0])
        cells = self.grid_shape[0] * self.grid_shape[1]
        self._chunk_bytes = int(max_chunk_mb * 2**20)
        p = p_yes.reshape(n, cells).T.astype(np.float64)  # (cells, n)
        q = 1.0 - p
        last = np.concatenate([p, _xlogx_np(p), _xlogx_np(q)], axis=1)  # (cells, 3 n)
        self._p = torch.as_tensor(p, dtype=dtype, device=self.device)
        self._p64 = torch.as_tensor(p, dtype=torch.float64, device=self.device)
        self._last = torch.as_tensor(last, dtype=torch.float64, device=self.device)
        self._transition = None if transition is None else _csr(transition, cells, dtype, self.device)
        self.last_stats: PruneStats | None = None

    @classmethod
    def for_motion(
        cls,
        queries: QuerySet,
        motion: MotionModel,
        steps: int,
        depth: int,
        *,
        prune: str = "per_question",
        device: str | torch.device = "cpu",
        stop: Callable[[], bool] | None = None,
    ) -> BatchedVOI:
        """From a `MotionModel` (its sparse transition) and the motion steps between two questions."""
        return cls(queries, motion.transition, steps, depth, prune=prune, device=device, stop=stop)

    @property
    def n_cells(self) -> int:
        return self.grid_shape[0] * self.grid_shape[1]

    # ---------------------------------------------------------------- the kernel
    def predict(self, x: torch.Tensor) -> torch.Tensor:
        """`steps` motion steps of columns x (cells, k), in the kernel's dtype."""
        assert self._transition is not None
        for _ in range(self.steps):
            given_up(self.stop)  # a prediction of many columns is the kernel's longest part
            x = torch.sparse.mm(self._transition, x)
        return x

    def children(self, w: torch.Tensor, questions: torch.Tensor | None = None) -> torch.Tensor:
        """The predicted children of nodes w (cells, k) for each question (all, or `questions`) and
        answer: (cells, k, n', 2), yes before no; one sparse product for all of them."""
        p = self._p if questions is None else self._p[:, questions]
        k, m = w.shape[1], p.shape[1]
        yes = (w[:, :, None] * p[:, None, :]).reshape(self.n_cells, k * m)
        predicted = self.predict(torch.cat([yes, w], dim=1))
        yes_p = predicted[:, : k * m].reshape(self.n_cells, k, m)
        no_p = (predicted[:, k * m :, None] - yes_p).clamp_min_(0.0)  # rounding below zero
        return torch.stack([yes_p, no_p], dim=3)

    def last_level(self, v: torch.Tensor) -> torch.Tensor:
        """-sum over both answers of s_a H(posterior_a), per node of v (cells, k) and question: (k, n)."""
        n = self.n_queries
        vlogv = _xlogx(v).to(torch.float64)
        v = v.to(torch.float64)
        a = vlogv.T @ self._p64  # sum_x v log v p
        m = v.T @ self._last
        s_yes = m[:, :n].clamp_min(0.0)
        s_no = (v.sum(dim=0)[:, None] - m[:, :n]).clamp_min(0.0)
        f_yes = a + m[:, n : 2 * n]
        f_no = vlogv.sum(dim=0)[:, None] - a + m[:, 2 * n :]
        # each term is -s_a H(posterior_a) <= 0; the minimum removes rounding above zero
        return (f_yes - _xlogx(s_yes)).clamp_max(0.0) + (f_no - _xlogx(s_no)).clamp_max(0.0)

    def expand(self, w: torch.Tensor, levels: int) -> torch.Tensor:
        """The last-level terms of every answer path below nodes w (cells, k): (k, n, 2, ..., n)."""
        if levels == 1:
            return self.last_level(w)
        n = self.n_queries
        parts = []
        for chunk in self._chunks(w.shape[1], per_column=2 * n):
            given_up(self.stop)
            kids = self.children(w[:, chunk])  # (cells, k, n, 2)
            sub = self.expand(kids.reshape(self.n_cells, -1), levels - 1)
            parts.append(sub.reshape(len(chunk), n, 2, *sub.shape[1:]))
        return torch.cat(parts)

    def _chunks(self, k: int, per_column: int) -> Iterator[range]:
        """Column ranges so that one range's children (per_column each, with float64 work arrays of
        the same size) stay under max_chunk_mb."""
        itemsize = torch.finfo(self.dtype).bits // 8
        size = max(1, self._chunk_bytes // (per_column * self.n_cells * (itemsize + 3 * 8)))
        for start in range(0, k, size):
            yield range(start, min(k, start + size))

    # ---------------------------------------------------------------- a decision
    def __call__(self, belief: np.ndarray) -> VOIResult:
        b = np.asarray(belief, dtype=np.float64)
        if b.shape != self.grid_shape:
            raise ValueError(f"belief must have shape {self.grid_shape}, got {b.shape}")
        if not np.all(np.isfinite(b)) or b.min() < 0.0 or b.sum() <= 0.0:
            raise ValueError("belief must be finite, non-negative and have positive mass")
        with torch.no_grad():
            w = torch.as_tensor((b / b.sum()).reshape(-1, 1), dtype=self.dtype, device=self.device)
            priors = [w]
            for _ in range(self.depth - 1):
                priors.append(self.predict(priors[-1]))
            entropies = [float(-_xlogx(x.to(torch.float64)).sum()) for x in priors]
            self.last_stats = None
            if self.prune == "none" or self.depth == 1 or (self.depth == 2 and self.prune != "best"):
                sequences = self._plain(w, entropies[-1])
            elif self.depth == 2:
                sequences = self._pruned_depth2(w, priors, entropies)
            elif self.depth == 3:
                sequences = self._pruned_depth3(w, priors, entropies)
            else:
                sequences = self._plain(w, entropies[-1])
        per_question = _nanmax_rows(sequences.reshape(self.n_queries, -1))
        return VOIResult(per_question=per_question, sequences=sequences, prior_entropy=entropies[-1])

    def _plain(self, w: torch.Tensor, prior_entropy: float) -> np.ndarray:
        """Every sequence, by plain enumeration of the tree."""
        terms = self.expand(w, self.depth)[0]  # (n, 2, n, 2, ..., n)
        answer_axes = tuple(range(1, 2 * self.depth - 1, 2))
        total = terms.sum(dim=answer_axes) if answer_axes else terms
        return np.maximum(prior_entropy + total.cpu().numpy(), 0.0)

    def _myopic(self, w: torch.Tensor, entropy: float) -> np.ndarray:
        """Depth-1 VOI of every question on the (normalised) belief column w: (n,)."""
        return np.maximum(entropy + self.last_level(w)[0].cpu().numpy(), 0.0)

    def _pruned_depth2(
        self, w: torch.Tensor, priors: list[torch.Tensor], entropies: list[float]
    ) -> np.ndarray:
        """prune='best' at depth 2: V2(q1, q2) <= V1(q1) + V1'(q2); first questions by V1, best first."""
        n = self.n_queries
        bound = self._myopic(w, entropies[0]) + self._myopic(priors[1], entropies[1]).max()
        sequences = np.full((n, n), np.nan)
        best = -math.inf
        evaluated = 0
        for q1 in np.argsort(-bound, kind="stable"):
            if bound[q1] + PRUNE_MARGIN < best:
                break
            given_up(self.stop)
            kids = self.children(w, torch.tensor([int(q1)], device=self.device))  # (cells, 1, 1, 2)
            terms = self.last_level(kids.reshape(self.n_cells, 2)).sum(dim=0)
            sequences[q1] = np.maximum(entropies[1] + terms.cpu().numpy(), 0.0)
            best = max(best, float(sequences[q1].max()))
            evaluated += n
        self.last_stats = PruneStats(evaluated, n * n)
        return sequences

    def _pruned_depth3(
        self, w: torch.Tensor, priors: list[torch.Tensor], entropies: list[float]
    ) -> np.ndarray:
        """Depth 3 in rounds: each first question takes its next prefixes (q1, q2) in the order of
        their bound V2(q1, q2) + max V1'(q3), 2 in the first round, twice as many in each next one,
        and drops those that cannot beat its best (or the best overall); all first questions' prefixes
        of a round share one batched prediction."""
        n, cells = self.n_queries, self.n_cells
        level1 = self.children(w)[:, 0]  # (cells, n, 2): every first question's two answers, predicted
        terms2 = self.last_level(level1.reshape(cells, 2 * n)).reshape(n, 2, n).sum(dim=1)
        v2 = np.maximum(entropies[1] + terms2.cpu().numpy(), 0.0)
        bound = v2 + self._myopic(priors[2], entropies[2]).max()  # (q1, q2)
        level1_p = self.predict(level1.reshape(cells, 2 * n)).reshape(cells, n, 2)
        order = np.argsort(-bound, axis=1, kind="stable")
        taken = np.zeros(n, dtype=int)  # prefixes of each first question considered so far
        best = np.full(n, -np.inf)  # the best sequence found of each first question
        sums = np.zeros((n, n, n))
        evaluated = np.zeros((n, n), dtype=bool)
        size = 2
        while True:
            threshold = best if self.prune == "per_question" else np.full(n, best.max())
            q1s, q2s = [], []
            for q1 in range(n):
                cand = order[q1, taken[q1] : taken[q1] + size]
                cand = cand[bound[q1, cand] + PRUNE_MARGIN >= threshold[q1]]
                taken[q1] = taken[q1] + size if len(cand) == size else n  # a pruned one ends the row
                q1s.extend([q1] * len(cand))
                q2s.extend(cand.tolist())
            if not q1s:
                break
            for chunk in self._chunks(len(q1s), per_column=8):
                given_up(self.stop)
                a, b2 = np.asarray(q1s)[chunk], np.asarray(q2s)[chunk]
                sums[a, b2] = self._depth3_terms(level1, level1_p, a, b2)
                evaluated[a, b2] = True
                seq = np.maximum(entropies[2] + sums[a, b2], 0.0)
                np.maximum.at(best, a, seq.max(axis=1))
            size *= 2
        sequences = np.where(evaluated[:, :, None], np.maximum(entropies[2] + sums, 0.0), np.nan)
        self.last_stats = PruneStats(int(evaluated.sum()) * n, n**3)
        return sequences

    def _depth3_terms(
        self, level1: torch.Tensor, level1_p: torch.Tensor, q1: np.ndarray, q2: np.ndarray
    ) -> np.ndarray:
        """The last-level terms of sequences (q1[i], q2[i], .), summed over the answer paths: (k, n).
        `level1` (cells, n, 2) are the first answers' predicted nodes, `level1_p` their predictions."""
        cells, k = self.n_cells, len(q1)
        i1 = torch.as_tensor(np.repeat(q1, 2), device=self.device)
        a1 = torch.as_tensor(np.tile([0, 1], k), device=self.device)
        i2 = torch.as_tensor(np.repeat(q2, 2), device=self.device)
        yes = self.predict(level1[:, i1, a1] * self._p[:, i2])  # (cells, 2 k): (prefix, a1)
        no = (level1_p[:, i1, a1] - yes).clamp_min_(0.0)
        nodes = torch.stack([yes, no], dim=2).reshape(cells, 4 * k)  # (prefix, a1, a2)
        return self.last_level(nodes).reshape(k, 4, self.n_queries).sum(dim=1).cpu().numpy()


def _nanmax_rows(x: np.ndarray) -> np.ndarray:
    """Row maxima that skip NaN (a pruned sequence); NaN for a row that is all NaN."""
    filled = np.where(np.isnan(x), -np.inf, x).max(axis=1)
    return np.where(np.isinf(filled), np.nan, filled)


def _xlogx(v: torch.Tensor) -> torch.Tensor:
    """v log v elementwise, 0 log 0 = 0."""
    return torch.special.xlogy(v, v)


def _xlogx_np(v: np.ndarray) -> np.ndarray:
    return np.asarray(xlogy(v, v))


def _csr(matrix: sp.spmatrix, cells: int, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    """A scipy matrix as a torch sparse CSR tensor (int32 indices: the faster CPU kernel)."""
    m = sp.csr_matrix(matrix)
    if m.shape != (cells, cells):
        raise ValueError(f"the transition must be ({cells}, {cells}), got {m.shape}")
    index = torch.int32 if m.nnz < 2**31 else torch.int64
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "sparse CSR support is in beta"
        return _csr_tensor(m, index, dtype, device)


def _csr_tensor(
    m: sp.csr_matrix, index: torch.dtype, dtype: torch.dtype, device: torch.device
) -> torch.Tensor:
    return torch.sparse_csr_tensor(
        torch.as_tensor(m.indptr, dtype=index),
        torch.as_tensor(m.indices, dtype=index),
        torch.as_tensor(m.data, dtype=dtype),
        size=m.shape,
        device=device,
        check_invariants=False,
    )
