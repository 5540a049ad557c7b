"""Schedulers: exact VOI choice and its cost rule, random reproducibility, the registry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation.queries import Query, QuerySet
from planning.questions.basic import NoneScheduler, RandomScheduler
from planning.questions.interface import SchedulerInputs
from planning.registry import SCHEDULERS, make_scheduler
from planning.voi.exact import exact_voi
from planning.voi.schedulers import ExactVOIScheduler
from tests.test_voi import crafted_look_ahead, lazy_walk, small_world


def query_set(p_yes: np.ndarray) -> QuerySet:
    return QuerySet.of([Query(f"question {i}", p) for i, p in enumerate(p_yes)])


def test_exact_picks_the_highest_voi() -> None:
    _, belief, p_yes = small_world(5, n_queries=4)
    scheduler = ExactVOIScheduler(query_set(p_yes))
    decision = scheduler.select(belief)
    expected = exact_voi(belief, p_yes).per_question
    assert decision is not None
    assert decision.index == int(np.argmax(expected)) and decision.query.text == f"question {decision.index}"
    assert decision.voi == pytest.approx(expected.max())
    assert decision.sequence == (decision.index,)
    np.testing.assert_allclose(decision.scores, expected)


def test_exact_depth_two_plans_a_sequence() -> None:
    belief, p_yes, predict = crafted_look_ahead()
    decision = ExactVOIScheduler(query_set(p_yes), predict, depth=2).select(belief)
    assert decision is not None and decision.sequence == (1, 2) and decision.index == 1
    h = -(0.9 * math.log(0.9) + 0.1 * math.log(0.1))
    assert decision.voi == pytest.approx(2 * math.log(2) - h)


def test_costs_above_every_voi_mean_no_question() -> None:
    _, belief, p_yes = small_world(6)
    queries = query_set(p_yes)
    best = exact_voi(belief, p_yes).per_question
    assert ExactVOIScheduler(queries, cost=float(best.max()) + 1e-6).select(belief) is None
    assert ExactVOIScheduler(queries, cost=tuple(best + 1e-6)).select(belief) is None
    # a question that pays its own cost is asked even if a dearer one has more VOI
    costs = best + 1e-6
    cheapest = int(np.argmin(best))
    costs[cheapest] = best[cheapest] - 1e-3
    decision = ExactVOIScheduler(queries, cost=tuple(costs)).select(belief)
    assert decision is not None and decision.index == cheapest


def test_depth_two_costs_count_both_questions() -> None:
    belief, p_yes, predict = crafted_look_ahead()
    queries = query_set(p_yes)
    # sequences: (M, F) is worth 2 ln 2 - h(0.1) = 1.06 nats; any two questions cost 2 x 0.6
    assert ExactVOIScheduler(queries, predict, depth=2, cost=0.6).select(belief) is None
    assert ExactVOIScheduler(queries, predict, depth=2, cost=0.5).select(belief) is not None


def test_nothing_to_learn_means_no_question() -> None:
    belief = np.zeros((4, 5))
    belief[2, 3] = 1.0  # the robber's cell is known: no answer changes the belief
    _, _, p_yes = small_world(0)
    feasible = np.ones((4, 5), dtype=bool)
    assert ExactVOIScheduler(query_set(p_yes)).select(belief) is None
    # after motion the belief spreads, so a depth-2 plan finds something to ask
    decision = ExactVOIScheduler(query_set(p_yes), lazy_walk(feasible), depth=2).select(belief)
    assert decision is not None and np.isfinite(decision.voi) and decision.voi > 0.0


def test_beliefs_with_zeros_give_consistent_decisions() -> None:
    feasible, belief, p_yes = small_world(7)
    belief[:, :2] = 0.0  # half the grid ruled out
    belief /= belief.sum()
    p_yes[0] = np.where(belief > 0, 0.5, p_yes[0])  # question 0 is only about ruled-out cells
    scheduler = ExactVOIScheduler(query_set(p_yes), lazy_walk(feasible), depth=2)
    result = scheduler.evaluate(belief)
    assert np.all(np.isfinite(result.sequences)) and np.all(result.sequences >= 0.0)
    decision = scheduler.select(belief)
    assert decision is not None and decision.voi == pytest.approx(result.sequences.max())
    assert decision.scores is not None and decision.scores[decision.index] == pytest.approx(decision.voi)
    assert ExactVOIScheduler(query_set(p_yes)).evaluate(belief).per_question[0] == pytest.approx(0.0)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_is_reproducible_per_seed(seed: int) -> None:
    _, belief, p_yes = small_world(0, n_queries=5)
    queries = query_set(p_yes)

    def picks(seed: int) -> list[int]:
        scheduler = RandomScheduler(queries, np.random.default_rng(seed))
        decisions = [scheduler.select(belief) for _ in range(30)]
        assert all(d is not None and math.isnan(d.voi) for d in decisions)
        return [d.index for d in decisions if d is not None]

    first = picks(seed)
    assert first == picks(seed)
    assert first != picks(seed + 10)
    assert set(first) == set(range(5))


def test_none_never_asks() -> None:
    _, belief, _ = small_world(0)
    assert NoneScheduler().select(belief) is None


def test_registry_refuses_unknown_names_and_missing_inputs() -> None:
    _, _, p_yes = small_world(0)
    known = ", ".join(sorted(SCHEDULERS))  # the message names every registered scheduler
    with pytest.raises(ValueError, match=rf"unknown scheduler 'psychic'; known: {known}"):
        make_scheduler("psychic", SchedulerInputs(query_set(p_yes)))
    with pytest.raises(ValueError, match="needs a model file"):
        make_scheduler("cnn", SchedulerInputs(query_set(p_yes)))
    with pytest.raises(ValueError, match="needs a policy file"):
        make_scheduler("amdp", SchedulerInputs(query_set(p_yes)))
    with pytest.raises(ValueError, match="generator"):
        make_scheduler("random", SchedulerInputs(query_set(p_yes)))
    with pytest.raises(ValueError, match="costs"):
        ExactVOIScheduler(query_set(p_yes), cost=-1.0)
