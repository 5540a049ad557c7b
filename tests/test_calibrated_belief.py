"""The belief matches the world: the motion model's spread against the simulated robber's, robber
starts drawn from the filter's prior, and a seeded episode whose truth is not always in the tail."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.motion import measured_spread, model_rms, robber_route
from estimation.belief import gaussian_mixture_prior
from estimation.grid import Grid
from estimation.motion import RandomWalk, motion_model
from sim.episode import EpisodeSettings, run_episode
from sim.scenes import Scene
from sim.world import World

KS = (5, 10, 20)


@pytest.fixture(scope="module")
def routes() -> np.ndarray:
    """Two short routes of the random-goal robber driven in the MuJoCo world (seeds as the benchmark's)."""
    return np.stack([robber_route(seed, 120) for seed in (100, 101)])


def test_motion_spread_follows_the_robber(grid: Grid, routes: np.ndarray) -> None:
    measured = measured_spread(routes, KS)
    fitted = model_rms(motion_model(grid), routes, KS, every=10)
    for k in KS:
        assert 0.6 < fitted[k] / measured[k]["rms_m"] < 1.5, (k, fitted[k], measured[k])
    # The old 0.3 m walk spreads like a random walk of the robber's top speed: far too little.
    narrow = model_rms(motion_model(grid, RandomWalk(radius=0.3, stay=0.0)), routes, (10,), every=10)
    assert narrow[10] / measured[10]["rms_m"] < 0.4


def test_robber_start_is_drawn_from_the_prior(scene: Scene, grid: Grid) -> None:
    with World(scene, seed=3) as world:
        one = np.zeros(grid.shape)
        row, col = grid.cell_of((-5.5, 2.0))
        one[row, col] = 1.0
        x, y, _ = world.pose_from_prior(one, grid.origin, grid.resolution)
        assert grid.cell_of((x, y)) == (row, col)
        prior = gaussian_mixture_prior(grid)
        starts = np.array(
            [world.pose_from_prior(prior, grid.origin, grid.resolution)[:2] for _ in range(300)]
        )
    kitchen = grid.layout.room("Kitchen").footprint if grid.layout is not None else None
    assert kitchen is not None
    in_kitchen = kitchen.contains(starts).mean()
    mass = prior[grid.room_mask("Kitchen")].sum()
    assert in_kitchen == pytest.approx(mass, abs=0.1)
    assert all(scene.layout.is_clear((float(x), float(y)), scene.layout.robot_radius) for x, y in starts)


def test_truth_is_not_stuck_in_the_tail_of_the_belief() -> None:
    result = run_episode(EpisodeSettings(seed=1, steps=60, scheduler="none", continue_after_capture=True))
    metrics = result.metrics()
    levels = np.array(metrics["truth_level"])
    assert len(levels) == len(metrics["truth_log_p"]) == 60
    assert np.all((levels >= 0.0) & (levels <= 1.0))
    assert np.mean(levels > 0.9) < 0.25
    assert np.mean(metrics["truth_log_p"]) > -8.0  # uniform over the 7,091 feasible cells: -8.87
