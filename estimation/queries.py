"""Binary questions to a human (or any binary sensor) as likelihood arrays on the belief grid."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class Query:
    """A yes/no question: `p_yes[row, col]` = P(answer is yes | robber in that cell).

    `p_yes` already includes the answerer's error model; it is read-only. `rates` are that model's
    P(yes) where the subject surely does not hold and where it surely holds (a camera's false-alarm
    and detection rates); None: the least and the most of `p_yes` over the grid.
    """

    text: str
    p_yes: np.ndarray
    relation: str = ""  # e.g. "near" or "inside"
    subject: str = ""  # the landmark or room the question is about
    rates: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        p = np.asarray(self.p_yes, dtype=np.float64)
        if p.ndim != 2:
            raise ValueError(f"p_yes of {self.text!r} must be a (rows, cols) array, got {p.shape}")
        if not np.all(np.isfinite(p)) or p.min() < 0.0 or p.max() > 1.0:
            raise ValueError(f"p_yes of {self.text!r} must lie in [0, 1]")
        if self.rates is not None:
            low, high = (float(r) for r in self.rates)
            if not (0.0 <= low <= 1.0 and 0.0 <= high <= 1.0):
                raise ValueError(f"the answer rates of {self.text!r} must lie in [0, 1], got {self.rates}")
            object.__setattr__(self, "rates", (low, high))
        p = p.copy()
        p.flags.writeable = False
        object.__setattr__(self, "p_yes", p)

    @property
    def answer_rates(self) -> tuple[float, float]:
        """P(yes) where the subject does not hold and where it holds (see `rates`)."""
        if self.rates is not None:
            return self.rates
        return float(self.p_yes.min()), float(self.p_yes.max())

    def likelihood(self, answer: bool) -> np.ndarray:
        """P(this answer | cell) on the grid."""
        return self.p_yes if answer else 1.0 - self.p_yes


@dataclass(frozen=True, eq=False)
class QuerySet:
    """An ordered set of queries on one grid; `p_yes` stacks them as (n_queries, rows, cols)."""

    queries: tuple[Query, ...]
    p_yes: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        queries = tuple(self.queries)
        if not queries:
            raise ValueError("a QuerySet needs at least one query")
        shapes = {q.p_yes.shape for q in queries}
        if len(shapes) != 1:
            raise ValueError(f"queries of one set must share a grid shape, got {sorted(shapes)}")
        stacked = np.stack([q.p_yes for q in queries])
        stacked.flags.writeable = False
        object.__setattr__(self, "queries", queries)
        object.__setattr__(self, "p_yes", stacked)

    @classmethod
    def of(cls, queries: Sequence[Query]) -> QuerySet:
        return cls(tuple(queries))

    def __len__(self) -> int:
        return len(self.queries)

    def __iter__(self) -> Iterator[Query]:
        return iter(self.queries)

    def __getitem__(self, index: int) -> Query:
        return self.queries[index]

    @property
    def texts(self) -> tuple[str, ...]:
        return tuple(q.text for q in self.queries)

    def answer_rates(self) -> tuple[np.ndarray, np.ndarray]:
        """(n_queries,) P(yes) of each query where its subject does not hold, and where it holds."""
        rates = np.array([q.answer_rates for q in self.queries], dtype=np.float64)
        return rates[:, 0], rates[:, 1]

    def subject_maps(self) -> np.ndarray:
        """(n_queries, rows, cols) how surely each query's subject holds at each cell, in [0, 1]:
        P(yes) rescaled by the query's answer rates (a camera's patch, a room's semantic probability);
        0 everywhere for a query whose two rates are equal (its answer says nothing)."""
        low, high = (r[:, None, None] for r in self.answer_rates())
        span = high - low
        scaled = np.divide(self.p_yes - low, span, out=np.zeros_like(self.p_yes), where=span != 0)
        return np.clip(scaled, 0.0, 1.0)

    def index(self, text: str) -> int:
        """Position of the query with this exact text."""
        for i, q in enumerate(self.queries):
            if q.text == text:
                return i
        raise KeyError(f"no query {text!r} in this set")
