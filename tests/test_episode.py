"""Seeded Fleming episodes: capture with exact VOI questions, reproducibility, the question rules."""

from __future__ import annotations

import math

import pytest

from sim.episode import Episode, EpisodeSettings, run_episode


def _without_timing(metrics: dict) -> dict:
    return {k: v for k, v in metrics.items() if k != "timing"}


def test_exact_scheduler_captures_the_robber() -> None:
    result = run_episode(EpisodeSettings(seed=2, steps=150, scheduler="exact"))
    assert result.captured
    assert result.capture_step is not None and result.capture_step < 150
    assert result.steps == result.capture_step + 1  # the episode ends at the capture
    assert result.collisions == 0
    # the capture comes with a belief that knows where the robber is
    assert result.map_error_m[-1] < 1.0


def test_same_seed_same_run() -> None:
    settings = EpisodeSettings(seed=7, steps=25, scheduler="random", continue_after_capture=True)
    a, b = run_episode(settings), run_episode(settings)
    assert _without_timing(a.metrics()) == _without_timing(b.metrics())
    assert len(a.questions) == 5


def test_other_seed_other_run() -> None:
    a = run_episode(EpisodeSettings(seed=1, steps=6, continue_after_capture=True))
    b = run_episode(EpisodeSettings(seed=2, steps=6, continue_after_capture=True))
    assert a.map_error_m != b.map_error_m


def test_questions_follow_the_period_and_carry_their_voi() -> None:
    result = run_episode(EpisodeSettings(seed=4, steps=12, question_period=3, continue_after_capture=True))
    assert [q.step for q in result.questions] == [0, 3, 6, 9]
    assert all(q.voi > 0.0 for q in result.questions)
    assert all(q.question.startswith("Is the robber ") for q in result.questions)


def test_question_costlier_than_any_voi_is_never_asked() -> None:
    # A yes/no answer carries at most log 2 nats, so no question can be worth more.
    result = run_episode(
        EpisodeSettings(seed=4, steps=11, question_cost=math.log(2.0) + 1e-6, continue_after_capture=True)
    )
    assert result.questions == ()


def test_none_scheduler_never_asks_and_steps_report_the_world() -> None:
    episode = Episode(EpisodeSettings(seed=5, steps=4, scheduler="none", continue_after_capture=True))
    try:
        records = [episode.step() for _ in range(4)]
    finally:
        episode.close()
    assert all(r.question is None for r in records)
    assert [r.step for r in records] == [0, 1, 2, 3]
    assert [round(r.time, 6) for r in records] == [1.0, 2.0, 3.0, 4.0]
    for r in records:
        assert abs(r.belief.sum() - 1.0) < 1e-9
        assert r.camera.shape == (240, 320, 3)


@pytest.mark.parametrize(
    ("field", "value"),
    [("steps", 0), ("seed", -1), ("scheduler", "oracle"), ("horizon", 0), ("question_period", 0),
     ("question_cost", -0.5), ("question_cost", math.nan), ("prior", "flat"), ("capture_range", 0.0)],
)  # fmt: skip
def test_nonsense_settings_are_refused(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field.split("_")[0]):
        EpisodeSettings(**{field: value})  # type: ignore[arg-type]
