"""The cheap baselines, the oracle reference and the decision-theoretic VOI, against hand cases and
plain loops; the schedulers that read the cop's side of the search run in a real Fleming episode."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from estimation.belief import update
from estimation.queries import Query, QuerySet
from planning.questions.baselines import (
    LikelyRoomScheduler,
    UncertainScheduler,
    most_mass_scores,
    p_yes_under,
    uncertain_scores,
)
from planning.questions.interface import SchedulerInputs
from planning.registry import make_scheduler
from planning.voi.decision import DecisionVOIScheduler, decision_values
from planning.voi.tour import SearchTour, tour_values
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings


def hand_set() -> tuple[np.ndarray, QuerySet]:
    """A 2 x 2 grid: belief 0.4, 0.3 / 0.2, 0.1; three questions with hand-computable P(yes)."""
    belief = np.array([[0.4, 0.3], [0.2, 0.1]])
    queries = QuerySet.of(
        [
            Query("Is it inside the top row?", np.array([[1.0, 1.0], [0.0, 0.0]]), "inside", "Top"),  # 0.7
            Query("Is it near the left?", np.array([[1.0, 0.0], [1.0, 0.0]]), "near", "Left"),  # 0.6
            Query("Is it near the corner?", np.array([[0.0, 0.0], [0.0, 1.0]]), "near", "Corner"),  # 0.1
        ]
    )
    return belief, queries


def test_p_yes_under_the_belief_against_a_plain_loop() -> None:
    rng = np.random.default_rng(3)
    belief = rng.random((4, 5))
    belief /= belief.sum()
    queries = QuerySet.of([Query(f"q{i}", rng.random((4, 5))) for i in range(6)])
    loop = [sum(belief[r, c] * q.p_yes[r, c] for r in range(4) for c in range(5)) for q in queries]
    assert p_yes_under(belief, queries) == pytest.approx(loop, rel=1e-12)


def test_uncertain_and_most_mass_on_a_hand_case() -> None:
    belief, queries = hand_set()
    assert p_yes_under(belief, queries) == pytest.approx([0.7, 0.6, 0.1])
    assert uncertain_scores(belief, queries) == pytest.approx([-0.2, -0.1, -0.4])
    assert UncertainScheduler(queries).select(belief).index == 1  # type: ignore[union-attr]
    assert int(np.argmax(most_mass_scores(belief, queries))) == 0


def test_most_mass_is_the_mass_on_each_cameras_patch() -> None:
    # 2 x 3 grid; camera A sees cell (0, 0) with false alarms 0.3, camera B cells (1, 1) and (1, 2) with
    # 1e-4; both detect with 0.99. Masses: A 0.3, B 0.2 + 0.15 = 0.35, so B holds more; yet P(yes) is
    # 0.99 * 0.3 + 0.3 * 0.7 = 0.507 for A against 0.99 * 0.35 + 1e-4 * 0.65 = 0.346565 for B.
    belief = np.array([[0.3, 0.2, 0.1], [0.05, 0.2, 0.15]])
    patch_a = np.array([[1, 0, 0], [0, 0, 0]], dtype=bool)
    patch_b = np.array([[0, 0, 0], [0, 1, 1]], dtype=bool)
    queries = QuerySet.of(
        [
            Query("Camera A", np.where(patch_a, 0.99, 0.3), "in view of", "A", rates=(0.3, 0.99)),
            Query("Camera B", np.where(patch_b, 0.99, 1e-4), "in view of", "B", rates=(1e-4, 0.99)),
        ]
    )
    assert p_yes_under(belief, queries) == pytest.approx([0.507, 0.346565], rel=1e-12)
    assert most_mass_scores(belief, queries) == pytest.approx([0.3, 0.35], rel=1e-12)
    assert queries.subject_maps()[1].tolist() == patch_b.astype(float).tolist()
    decision = make_scheduler("most-mass", SchedulerInputs(queries)).select(belief)
    assert decision is not None and decision.index == 1


def test_most_mass_with_one_answer_model_is_p_yes_itself() -> None:
    # one person's error model for every question (Fleming's): P(yes) = 0.1 + 0.85 p(x) orders the
    # questions as their masses do, and the scores stay the very P(yes) the Fleming runs used
    belief, plain = hand_set()
    queries = QuerySet.of([Query(q.text, 0.1 + 0.85 * q.p_yes, rates=(0.1, 0.95)) for q in plain])
    scores = most_mass_scores(belief, queries)
    assert np.array_equal(scores, p_yes_under(belief, queries))
    assert scores == pytest.approx([0.1 + 0.85 * m for m in (0.7, 0.6, 0.1)], rel=1e-12)
    assert queries.subject_maps() == pytest.approx(plain.p_yes)


def test_likely_room_takes_turns_and_rounds() -> None:
    belief, queries = hand_set()
    scheduler = LikelyRoomScheduler(queries)
    scheduler.reset(np.random.default_rng(0))
    picks = [scheduler.select(belief).index for _ in range(6)]  # type: ignore[union-attr]
    # room, landmark, room (its round over: the only room again), the other landmark, ...
    assert picks == [0, 1, 0, 2, 0, 1]
    scheduler.reset(np.random.default_rng(0))
    assert scheduler.select(belief).index == 0  # type: ignore[union-attr]


@pytest.fixture(scope="module")
def episode() -> Iterator[Episode]:
    with Episode("fleming", EpisodeSettings(steps=30, scheduler="decision")) as env:
        env.reset(4)
        for _ in range(3):
            env.step()
        yield env


def brute_force_values(env: Episode, belief: np.ndarray) -> np.ndarray:
    """sum_a P(a) max_g U(g; b_a) - max_g U(g; b), each posterior normalised: a plain loop."""
    chooser, (x, y, _) = env.search_context.chooser, env.world.cop_pose()
    base = chooser.scores(belief, (x, y)).max()
    values = []
    for query in env.queries:
        value = -base
        for answer in (True, False):
            likelihood = query.likelihood(answer)
            p_answer = float((belief * likelihood).sum())
            posterior = update(belief, likelihood, outlier=0.0)
            value += p_answer * chooser.scores(posterior, (x, y)).max()
        values.append(value)
    return np.array(values)


@pytest.mark.slow
def test_decision_values_equal_the_plain_definition(episode: Episode) -> None:
    belief = episode.belief.p
    values = decision_values(belief, episode.queries, episode.search_context)
    expected = brute_force_values(episode, belief)
    assert values == pytest.approx(np.maximum(expected, 0.0), rel=1e-9, abs=1e-15)
    assert values.max() > 0.0  # some answer moves the cop on this belief


@pytest.mark.slow
def test_an_answer_that_cannot_move_the_cop_is_worth_nothing(episode: Episode) -> None:
    flat = QuerySet.of([Query("Is it anywhere?", np.full(episode.grid.shape, 0.7))])
    assert decision_values(episode.belief.p, flat, episode.search_context) == pytest.approx([0.0], abs=1e-15)


@pytest.mark.slow
def test_decision_scheduler_asks_the_highest_value_and_respects_a_cost(episode: Episode) -> None:
    context = episode.search_context
    scheduler = DecisionVOIScheduler(episode.queries, context, utility="goal")
    decision = scheduler.select(episode.belief.p)
    assert decision is not None and scheduler.last_values is not None
    assert decision.index == int(np.argmax(scheduler.last_values))
    costly = DecisionVOIScheduler(
        episode.queries, context, cost=float(scheduler.last_values.max()) * 2, utility="goal"
    )
    assert costly.select(episode.belief.p) is None


def test_search_schedulers_need_a_search() -> None:
    _, queries = hand_set()
    for name in ("oracle", "decision", "plan"):
        with pytest.raises(ValueError, match="needs a search scenario with a cop"):
            make_scheduler(name, SchedulerInputs(queries))


@pytest.mark.slow
def test_the_oracle_knows_the_robbers_cell_and_asks_nothing() -> None:
    with Episode("fleming", EpisodeSettings(steps=12, scheduler="oracle")) as env:
        result = env.run(2)
        assert result.questions == ()
        assert set(result.truth_level) == {0.0}  # no cell is more probable than the true one
        # At every step the belief's one cell is the robber's own, measured from where MuJoCo has the robber:
        # its centre within half a cell's diagonal.
        assert max(result.map_error_m) <= env.grid.resolution * math.sqrt(2.0) / 2.0
        assert result.captured  # it intercepts (seed 2: within 12 steps; the lone robot: not in 60)
        x, y, _ = env.world.robber_pose()
        assert env.belief.p[env.task.true_cell((x, y))] == 1.0


def plain_tour_time(tour: SearchTour, belief: np.ndarray, cop_xy: tuple[float, float]) -> float:
    """J(b) of one belief by plain loops over the stops and the candidates (the oracle)."""
    context, s = tour.context, tour.settings
    left = np.asarray(context.chooser.spread(belief), dtype=np.float64).ravel()
    total = left.sum()
    travel = context.planner.distances_from(cop_xy)[tour._cells]
    clock = cost = found = 0.0
    for _ in range(s.stops):
        best, best_score = 0, -1.0
        for c in range(len(tour.points)):
            mass = float(sum(left[i] for i in np.flatnonzero(tour.seen[c])))
            score = mass * math.exp(-travel[c] / context.chooser.settings.travel_scale)
            if score > best_score:
                best, best_score = c, score
        gained = float(left[tour.seen[best] > 0].sum())
        leg = travel[best] if math.isfinite(travel[best]) else 0.0
        clock += leg / context.cop_speed + s.look_s
        cost += clock * gained
        found += gained
        left = np.where(tour.seen[best] > 0, 0.0, left)
        travel = tour.between[best]
    return cost + (clock + s.tail_s) * max(total - found, 0.0)


@pytest.mark.slow
def test_the_search_tour_against_plain_loops(episode: Episode) -> None:
    tour = SearchTour(episode.search_context)
    x, y, _ = episode.world.cop_pose()
    belief = episode.belief.p
    beliefs = np.stack([belief, 0.5 * belief, belief * episode.queries.p_yes[3]])
    fast = tour.expected_time(beliefs)
    plain = [plain_tour_time(tour, b, (x, y)) for b in beliefs]
    assert fast == pytest.approx(plain, rel=1e-4)
    assert fast[1] == pytest.approx(0.5 * fast[0], rel=1e-5)  # homogeneous of degree one


@pytest.mark.slow
def test_tour_values_are_the_expected_seconds_saved(episode: Episode) -> None:
    tour = SearchTour(episode.search_context)
    belief, p_yes = episode.belief.p, episode.queries.p_yes
    values = tour_values(belief, p_yes, tour)
    j = lambda b: float(tour.expected_time(b[None])[0])  # noqa: E731
    for q in (0, 11):
        expected = j(belief) - j(belief * p_yes[q]) - j(belief * (1.0 - p_yes[q]))
        assert values[q] == pytest.approx(expected, rel=1e-4, abs=1e-6)
    flat = np.full((1, *belief.shape), 0.7)  # an answer that says nothing saves nothing
    assert tour_values(belief, flat, tour) == pytest.approx([0.0], abs=1e-3)


@pytest.mark.slow
def test_a_cop_held_back_by_the_robber_turns_to_see_it() -> None:
    # Seed 14: the robber gives way to the cop in a doorway 0.58 m away, out of the camera's view;
    # a cop that only stopped (the keep-clear rule) waited 330 steps for it, one that turns its
    # camera toward the robber close by catches it at once (the searching cop by its short-range
    # sensor, tests/test_keep_clear.py; the oracle's intercepting cop, here, by the truth).
    with Episode("fleming", EpisodeSettings(steps=40, scheduler="oracle")) as env:
        result = env.run(14)
    assert result.captured and result.capture_step is not None and result.capture_step < 12
    assert result.collisions == 0
