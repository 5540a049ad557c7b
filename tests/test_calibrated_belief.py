"""The belief matches the world: the motion model's spread against the simulated robber's, robber
and a seeded episode whose truth is not always in the tail (tests/test_episode.py checks that the
robber starts where the filter's prior says)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from benchmarks.motion import measured_spread, model_rms, robber_route
from estimation.grid import Grid
from estimation.motion import RandomWalk, motion_model
from sim.environments.episode import run_episode
from sim.environments.settings import EpisodeSettings

KS = (5, 10, 20)


@pytest.fixture(scope="module")
def routes() -> np.ndarray:
    """Two short routes of the random-goal robber driven in the MuJoCo world (seeds as the benchmark's)."""
    return np.stack([robber_route(seed, 120) for seed in (100, 101)])


@pytest.mark.slow
def test_motion_spread_follows_the_robber(grid: Grid, routes: np.ndarray) -> None:
    measured = measured_spread(routes, KS)
    fitted = model_rms(motion_model(grid), routes, KS, every=10)
    for k in KS:
        assert 0.6 < fitted[k] / measured[k]["rms_m"] < 1.5, (k, fitted[k], measured[k])
    # The old 0.3 m walk spreads like a random walk of the robber's top speed: far too little.
    narrow = model_rms(motion_model(grid, RandomWalk(radius=0.3, stay=0.0)), routes, (10,), every=10)
    assert narrow[10] / measured[10]["rms_m"] < 0.4


@pytest.mark.slow
def test_truth_is_not_stuck_in_the_tail_of_the_belief() -> None:
    result = run_episode(
        "fleming", 1, EpisodeSettings(steps=60, scheduler="none", continue_after_capture=True)
    )
    metrics = result.metrics()
    levels = np.array(metrics["truth_level"])
    assert len(levels) == len(metrics["truth_log_p"]) == 60
    # The level is the mass of the cells more probable than the true one: where the true cell is more
    # probable, fewer cells are above it (seed 1: Spearman's rho -0.82).
    assert stats.spearmanr(levels, metrics["truth_log_p"]).statistic < -0.5
    assert np.mean(levels > 0.9) < 0.25
    # better than knowing nothing: a uniform belief over the 7,091 feasible cells scores -8.87
    assert np.mean(metrics["truth_log_p"]) > -np.log(7091)
