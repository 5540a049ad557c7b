"""The search episode as an environment: capture, reset against fresh builds, the question rules,
the robber's start distribution, and the checks on misuse."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation.belief import room_mass
from sim.environments.episode import Episode, run_episode
from sim.environments.scenarios import SCENARIOS, Scenario
from sim.environments.settings import EpisodeSettings
from tests.conftest import SceneVariant


def _without_timing(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k != "timing"}


@pytest.mark.slow
def test_exact_scheduler_captures_the_robber() -> None:
    # Seed 7: the lone robot needs 70 steps; exact depth-3 VOI (about a second a decision) 13.
    result = run_episode("fleming", 7, EpisodeSettings(steps=60, scheduler="exact"))
    assert result.captured
    assert result.capture_step is not None and result.capture_step < 30
    assert result.steps == result.capture_step + 1  # the episode ends at the capture
    assert result.collisions == 0
    # the capture comes with a belief that knows where the robber is
    assert result.map_error_m[-1] < 1.0
    assert result.truth_log_p[-1] > math.log(0.01)


@pytest.mark.slow
def test_same_seed_same_run() -> None:
    settings = EpisodeSettings(steps=25, scheduler="random", continue_after_capture=True)
    a, b = run_episode("fleming", 7, settings), run_episode("fleming", 7, settings)
    assert _without_timing(a.metrics()) == _without_timing(b.metrics())
    assert len(a.questions) == 5


@pytest.mark.slow
def test_other_seed_other_run() -> None:
    """The seed draws the robber's start and route: another seed, another robber (1.5 m apart at the start
    for seeds 1 and 2)."""

    def route(env: Episode, seed: int) -> np.ndarray:
        env.reset(seed)
        poses = [env.world.robber_pose()]
        while not env.done:
            env.step(None)
            poses.append(env.world.robber_pose())
        return np.array(poses)[:, :2]

    with Episode("fleming", EpisodeSettings(steps=6, continue_after_capture=True)) as env:
        one, two = route(env, 1), route(env, 2)
    assert np.hypot(*(one[0] - two[0])) > 1.0
    assert np.hypot(*(one - two).T).min() > 0.5  # never where the other is


@pytest.mark.slow
def test_resets_of_one_environment_match_fresh_builds() -> None:
    settings = EpisodeSettings(steps=12, scheduler="random", continue_after_capture=True)
    with Episode("fleming", settings) as reused:
        again = [_without_timing(reused.run(seed).metrics()) for seed in (8, 4, 8)]
    fresh = [_without_timing(run_episode("fleming", seed, settings).metrics()) for seed in (8, 4)]
    assert again[0] == fresh[0] and again[1] == fresh[1] and again[2] == fresh[0]
    assert again[0] != again[1]


@pytest.mark.slow
def test_questions_follow_the_period_and_carry_their_voi() -> None:
    settings = EpisodeSettings(
        steps=12, scheduler="exact", voi_depth=1, question_period=3, continue_after_capture=True
    )
    result = run_episode("fleming", 4, settings)
    assert [q.step for q in result.questions] == [0, 3, 6, 9]
    assert all(q.voi > 0.0 for q in result.questions)
    assert all(q.question.startswith("Is the robber ") for q in result.questions)


@pytest.mark.slow
def test_question_costlier_than_any_voi_is_never_asked() -> None:
    # A yes/no answer carries at most log 2 nats, so no question can be worth more.
    settings = EpisodeSettings(
        steps=11, scheduler="exact", question_cost=math.log(2.0) + 1e-6, continue_after_capture=True
    )
    assert run_episode("fleming", 4, settings).questions == ()


@pytest.mark.slow
def test_steps_report_the_world_and_the_question_asked() -> None:
    with Episode("fleming", EpisodeSettings(steps=4, scheduler="none", continue_after_capture=True)) as env:
        first = env.reset(5)
        assert first.step == 0 and first.time == 0.0
        assert first.cop_pose == pytest.approx(env.scene.layout.cop_start)
        records = [env.step(1 if k == 2 else None)[1] for k in range(4)]
        assert env.done
    assert [r.question is not None for r in records] == [False, False, True, False]
    assert records[2].question is not None and records[2].question.question == env.queries[1].text
    assert math.isnan(records[2].question.voi)  # an index, not a scheduler's decision: no VOI
    assert [r.step for r in records] == [0, 1, 2, 3]
    assert [round(r.time, 6) for r in records] == [1.0, 2.0, 3.0, 4.0]
    for r in records:
        assert abs(r.belief.sum() - 1.0) < 1e-9
        assert r.camera.shape == (240, 320, 3)
        assert r.overhead is None  # rendered only for an episode that records frames
        assert 0.0 <= r.truth_level <= 1.0


@pytest.mark.slow
def test_misuse_is_refused() -> None:
    with Episode("fleming", EpisodeSettings(steps=1)) as env:
        with pytest.raises(RuntimeError, match="reset"):
            env.step()
        env.reset(0)
        with pytest.raises(ValueError, match="question index"):
            env.step(len(env.queries))
        env.step()
        assert env.done
        with pytest.raises(RuntimeError, match="over"):
            env.step()
        with pytest.raises(ValueError, match="seed"):
            env.reset(-1)


@pytest.mark.slow
def test_robber_starts_where_the_filter_believes_it_may_be() -> None:
    with Episode("fleming", EpisodeSettings()) as env:
        task, grid = env.task, env.grid
        rng = np.random.default_rng(0)
        starts = np.array([task.robber_start(rng)[:2] for _ in range(3000)])
        cop = np.asarray(task.cop_start[:2])
        assert np.hypot(*(starts - cop).T).min() >= env.settings.world.start_separation - 0.08
        assert all(env.scene.layout.is_clear(p, env.scene.layout.robot_radius) for p in starts[:300])
        expected = room_mass(task.start_distribution, grid)
        names = list(expected)
        counts = np.zeros(len(names))
        for x, y in starts:
            room = env.scene.layout.room_of((x, y))
            if room is not None:
                counts[names.index(room)] += 1
        observed = counts / len(starts)
        # three standard errors of a binomial share
        for name, share in zip(names, observed, strict=True):
            sigma = math.sqrt(expected[name] * (1 - expected[name]) / len(starts))
            assert abs(share - expected[name]) < 3 * sigma + 1e-3, name
        # the filter starts from the same distribution
        assert np.allclose(env.reset(0).belief, task.start_distribution, rtol=1e-12, atol=0.0)


def test_a_scene_without_a_prior_gets_the_uniform_prior(scene_variant: SceneVariant) -> None:
    prior = '<numeric name="prior_mixture"'
    path = scene_variant(prior, '<numeric name="unused_prior"')
    bare = Scenario(name="bare", scene_file=path)
    with Episode(bare, EpisodeSettings(steps=2)) as env:
        assert env.scene.layout.prior is None
        assert env.prior_name == "uniform"
        belief = env.reset(0).belief
        assert np.allclose(belief[belief > 0], belief[belief > 0].max())  # flat where the robber may start
    with pytest.raises(ValueError, match="no mixture prior"):
        Episode(bare, EpisodeSettings(prior="mixture"))
    assert SCENARIOS["fleming"].prior == "mixture"


@pytest.mark.parametrize(
    ("field", "value"),
    [("steps", 0), ("scheduler", "psychic"), ("voi_depth", 0), ("voi_depth", 5), ("question_period", 0),
     ("question_cost", -0.5), ("question_cost", math.nan), ("prior", "flat"), ("capture_range", 0.0)],
)  # fmt: skip
def test_nonsense_settings_are_refused(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field.split("_")[0].replace("voi", "voi depth")):
        EpisodeSettings(**{field: value})  # type: ignore[arg-type]


def test_each_scenario_limits_its_horizon() -> None:
    SCENARIOS["gridworld"].check_horizon(4)  # the grid world's 6^4 sequences are cheap
    with pytest.raises(ValueError, match="between 1 and 3"):
        SCENARIOS["fleming"].check_horizon(4)  # 16^4 sequences a decision: minutes
    with pytest.raises(ValueError, match="between 1 and 3"):
        Episode("fleming", EpisodeSettings(steps=1, voi_depth=4, scheduler="exact"))
