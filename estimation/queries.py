"""Binary questions to a human (or any binary sensor) as likelihood arrays on the belief grid."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True, eq=False)
class Query:
    """A yes/no question: `p_yes[row, col]` = P(answer is yes | robber in that cell).

    `p_yes` already includes the answerer's error model; it is read-only.
    """

    text: str
    p_yes: np.ndarray
    relation: str = ""  # e.g. "near" or "inside"
    subject: str = ""  # the landmark or room the question is about

    def __post_init__(self) -> None:
        p = np.asarray(self.p_yes, dtype=np.float64)
        if p.ndim != 2:
            raise ValueError(f"p_yes of {self.text!r} must be a (rows, cols) array, got {p.shape}")
        if not np.all(np.isfinite(p)) or p.min() < 0.0 or p.max() > 1.0:
            raise ValueError(f"p_yes of {self.text!r} must lie in [0, 1]")
        p = p.copy()
        p.flags.writeable = False
        object.__setattr__(self, "p_yes", p)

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

    def index(self, text: str) -> int:
        """Position of the query with this exact text."""
        for i, q in enumerate(self.queries):
            if q.text == text:
                return i
        raise KeyError(f"no query {text!r} in this set")
