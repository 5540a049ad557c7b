"""The look-ahead teacher (decision VOI two questions deep): its tour replays the tour's own J, its costs are
homogeneous in the belief, a belief the cop sees at once leaves no question worth anything, and the
scheduler asks the best look-ahead value."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from planning.voi.lookahead import Lookahead, LookaheadScheduler, LookaheadSettings
from planning.voi.tour import SearchTour, tour_plan, tour_values
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings


@pytest.fixture(scope="module")
def episode() -> Iterator[Episode]:
    with Episode("fleming", EpisodeSettings(steps=10, scheduler="none", questions="testbed")) as env:
        env.reset(5)
        yield env


@pytest.fixture(scope="module")
def tour(episode: Episode) -> SearchTour:
    return SearchTour(episode.search_context)


@pytest.mark.slow
def test_the_tour_plan_replays_the_tours_expected_time(episode: Episode, tour: SearchTour) -> None:
    x, y, _ = episode.world.cop_pose()
    for belief in (episode.belief.p, episode.belief.p * episode.queries.p_yes[7]):
        spread = tour.spread(belief[None])[0]
        plan = tour_plan(tour, spread, (x, y))
        rest = float(spread.sum()) - sum(plan.found)
        replayed = sum(c * m for c, m in zip(plan.clock, plan.found, strict=True))
        replayed += (plan.clock[-1] + tour.settings.tail_s) * max(rest, 0.0)
        assert replayed == pytest.approx(float(tour.expected_time(belief[None], (x, y))[0]), rel=1e-4)
        assert list(plan.clock) == sorted(plan.clock) and len(plan.stops) == tour.settings.stops


def test_a_branch_costs_in_proportion_to_its_mass(episode: Episode, tour: SearchTour) -> None:
    look = Lookahead(episode.queries, tour)
    x, y, _ = episode.world.cop_pose()
    second = np.arange(len(episode.queries))[:10]
    u = episode.belief.p * episode.queries.p_yes[3]
    one, two = look.branch_cost(u, (x, y), second), look.branch_cost(2.0 * u, (x, y), second)
    assert two == pytest.approx(2.0 * one, rel=1e-5) and one > 0.0
    assert look.branch_cost(np.zeros_like(u), (x, y), second) == 0.0


def test_a_robber_the_cop_finds_at_its_first_stop_leaves_nothing_to_ask(
    episode: Episode, tour: SearchTour
) -> None:
    x, y, _ = episode.world.cop_pose()
    first = tour.points[int(np.argmin(np.hypot(*(tour.points - np.array([x, y])).T)))]  # the nearest stop
    belief = np.zeros(episode.grid.shape)
    belief[episode.grid.cell_of(first)] = 1.0  # seen from its first stop, within the period
    values = Lookahead(episode.queries, tour, LookaheadSettings(candidates=4, second=4)).values(belief)
    assert np.abs(values).max() < 1e-3


def test_the_scheduler_asks_the_best_look_ahead_value(episode: Episode, tour: SearchTour) -> None:
    settings = LookaheadSettings(candidates=3, second=6)
    scheduler = LookaheadScheduler(episode.queries, episode.search_context, settings=settings, tour=tour)
    belief = episode.belief.p
    decision = scheduler.select(belief)
    values = scheduler.last_values
    assert decision is not None and values is not None and decision.index == int(np.argmax(values))
    first = tour_values(belief, episode.queries.p_yes, tour)
    looked = np.argsort(-first, kind="stable")[:3]
    assert decision.index in looked  # only the depth-1 best are looked ahead ...
    rest = np.setdiff1d(np.arange(len(values)), looked)
    assert values[rest].max() < values[looked].min()  # ... and every other question ranks below them
    assert scheduler.values(belief) is values  # read again for the same belief: not recomputed
