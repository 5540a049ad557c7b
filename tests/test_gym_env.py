"""The Gymnasium environment: the API checker, seeded rollouts, rewards, the VOI info and rendering."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, data_equivalence

import sim.gym_env  # registers the deepvoi/* ids
from estimation.belief import entropy
from planning.voi.exact import ExactVOI
from sim.environments.scenarios import SCENARIOS
from sim.environments.settings import EpisodeSettings
from sim.gym_env import SearchEnv, env_id

SHORT = EpisodeSettings(steps=20)


def test_every_scenario_has_an_id() -> None:
    assert env_id("fleming") == "deepvoi/FlemingSearch-v0"
    for name in SCENARIOS:
        assert env_id(name) in gymnasium.registry
    sim.gym_env.register_scenarios()  # idempotent


@pytest.mark.slow
def test_check_env_passes_without_a_warning() -> None:
    env = gymnasium.make("deepvoi/FlemingSearch-v0", settings=SHORT, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def _rollout(env: gymnasium.Env, seed: int, actions: list[int]) -> list[tuple]:
    out = [env.reset(seed=seed)]
    for action in actions:
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, reward, terminated, truncated, {k: v for k, v in info.items() if k != "voi"}))
        if terminated or truncated:
            break
    return out


@pytest.mark.slow
def test_same_seed_and_actions_same_rollout() -> None:
    actions = [3, 16, 12, 0]
    a = gymnasium.make("deepvoi/FlemingSearch-v0", settings=SHORT)
    b = gymnasium.make("deepvoi/FlemingSearch-v0", settings=SHORT)
    first, second, again = _rollout(a, 5, actions), _rollout(b, 5, actions), _rollout(a, 5, actions)
    assert data_equivalence(first, second, exact=True)
    assert data_equivalence(first, again, exact=True)  # a reset of the same env
    assert not data_equivalence(first, _rollout(b, 6, actions))
    a.close()
    b.close()


@pytest.mark.slow
def test_one_step_is_one_question_period_with_the_information_reward() -> None:
    env = SearchEnv("fleming", EpisodeSettings(steps=20, voi_depth=1), info_voi=True)  # exact VOI: 0.4 ms
    obs, info = env.reset(seed=3)
    assert obs["belief"].dtype == np.float32 and obs["belief"].shape == (72, 136)
    assert obs["step"] == 0 and info["episode_seed"] == 3
    before = env.episode.belief.p
    episode = env.episode
    expected_voi = ExactVOI(episode.queries, episode.predict_period, episode.voi_depth)(before).per_question
    obs, reward, _, _, info = env.step(episode.queries.texts.index("Is the robber inside the kitchen?"))
    assert np.allclose(info["voi"], expected_voi)
    assert info["question"] == "Is the robber inside the kitchen?" and isinstance(info["answer"], bool)
    assert obs["step"] == 5  # n_q = 5 decision steps
    assert reward == pytest.approx(entropy(before) - entropy(env.episode.belief.p))
    assert env.n_questions == 68  # the default question set: the testbed's
    obs, reward, *_, info = env.step(68)  # ask nothing
    assert info["question"] is None and obs["step"] == 10
    env.close()


@pytest.mark.slow
def test_capture_reward_counts_the_steps_to_the_capture() -> None:
    env = SearchEnv("fleming", EpisodeSettings(steps=150), reward="capture")
    env.reset(seed=15)  # asking nothing, captured at step 8
    total, terminated, truncated, info = 0.0, False, False, {}
    while not (terminated or truncated):
        _, reward, terminated, truncated, info = env.step(env.n_questions)  # ask nothing
        total += reward
    assert terminated and info["captured"]
    assert total == -(info["capture_step"] + 1)
    with pytest.raises(RuntimeError, match="over"):
        env.step(0)
    with pytest.raises(ValueError, match="action"):
        SearchEnv("fleming", SHORT).step(69)
    env.close()


@pytest.mark.slow
def test_render_is_the_video_frame() -> None:
    env = SearchEnv("fleming", SHORT, render_mode="rgb_array")
    env.reset(seed=1)
    first = env.render()
    env.step(4)
    frame = env.render()
    assert first is not None and frame is not None
    assert frame.shape == first.shape == (752, 960, 3) and frame.dtype == np.uint8
    assert not np.array_equal(first, frame)
    assert SearchEnv("fleming", SHORT).render() is None
    with pytest.raises(ValueError, match="reward"):
        SearchEnv("fleming", SHORT, reward="money")
    # a rendered picture, not a blank or black one (a uint8 frame is always finite: no check there)
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 100 and 20.0 < frame.mean() < 235.0
    env.close()


@pytest.mark.slow
def test_step_before_reset_and_an_oversized_seed_are_refused() -> None:
    env = SearchEnv("fleming", settings=SHORT)
    try:
        with pytest.raises(gymnasium.error.ResetNeeded, match="call reset before step"):
            env.step(0)
        with pytest.raises(ValueError, match=r"seed must lie in \[0, 2\*\*63\)"):
            env.reset(seed=2**63)
        env.reset(seed=2**63 - 1)  # the largest seed python -m sim.run takes
    finally:
        env.close()
