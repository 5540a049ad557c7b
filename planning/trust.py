"""A scheduler that values questions with the guard's learned reliability instead of the model's."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from estimation.queries import Query, QuerySet
from planning.decisions import Decision, Scheduler
from planning.schedulers import ExactVOIScheduler


def with_likelihoods(queries: QuerySet, p_yes: np.ndarray) -> QuerySet:
    """The same questions with other likelihoods of yes (n, rows, cols)."""
    return QuerySet.of(
        [
            Query(q.text, p, relation=q.relation, subject=q.subject)
            for q, p in zip(queries, p_yes, strict=True)
        ]
    )


def requeried(scheduler: Scheduler, queries: QuerySet) -> Scheduler:
    """`scheduler` valuing `queries` instead of its own: exact VOI gets tables of the new likelihoods;
    a scheduler that reads its `queries` at every decision (the decision VOI, the cheap baselines)
    reads the new ones. Any other (the cnn, whose network learned the model's likelihoods; random;
    none; plan) is returned as it is."""
    if isinstance(scheduler, ExactVOIScheduler):
        return dataclasses.replace(scheduler, queries=queries)
    params = getattr(scheduler, "__dataclass_params__", None)
    if params is None or params.frozen:
        return scheduler
    if "queries" in {f.name for f in dataclasses.fields(scheduler)}:  # type: ignore[arg-type]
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
