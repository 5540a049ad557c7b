"""A scheduler that values questions with the guard's learned reliability instead of the model's."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from estimation.queries import Query, QuerySet
from planning.questions.interface import Decision, Scheduler


def with_likelihoods(queries: QuerySet, p_yes: np.ndarray) -> QuerySet:
    """The same questions with other likelihoods of yes (n, rows, cols)."""
    return QuerySet.of(
        [
            Query(q.text, p, relation=q.relation, subject=q.subject)
            for q, p in zip(queries, p_yes, strict=True)
        ]
    )


def requeried(scheduler: Scheduler, queries: QuerySet) -> Scheduler:
    """`scheduler` valuing `queries` instead of its own, where it is a dataclass with a `queries`
    field: a frozen one (exact VOI, whose tables are built from its questions) is rebuilt with the
    new ones, a mutable one (the decision VOI, the cheap baselines, which read their `queries` at
    every decision) reads them from now on. Any other (random; none; plan) is returned as it is."""
    params = getattr(scheduler, "__dataclass_params__", None)
    if params is None or "queries" not in {f.name for f in dataclasses.fields(scheduler)}:  # type: ignore[arg-type]
        return scheduler
    if params.frozen:
        return dataclasses.replace(scheduler, queries=queries)  # type: ignore[type-var]
    scheduler.queries = queries  # type: ignore[attr-defined]
    return scheduler


class TrustingScheduler:
    """Wraps the episode's scheduler: before each decision the question likelihoods are the guard's
    as the filter has learned them (`p_yes()`: the hypothesis marginalised per cell, see
    estimation.trust.TrustBelief.answer_p_yes), so a question to a guard the filter does not trust
    is worth less, and with a question cost none is asked once no answer is worth its cost."""

    def __init__(self, inner: Scheduler, queries: QuerySet, p_yes: Callable[[], np.ndarray]) -> None:
        self.inner = inner
        self.queries = queries
        self.p_yes = p_yes

    def reset(self, rng: np.random.Generator) -> None:
        self.inner.reset(rng)

    def select(self, belief: np.ndarray) -> Decision | None:
        chosen = requeried(self.inner, with_likelihoods(self.queries, self.p_yes()))
        decision = chosen.select(belief)
        if decision is None:
            return None
        # the question as the episode asks it: its text and the model's likelihood
        return dataclasses.replace(decision, query=self.queries[decision.index])

    def __getattr__(self, name: str) -> object:
        if name == "inner":  # not set yet (a copy being built)
            raise AttributeError(name)
        return getattr(self.inner, name)
