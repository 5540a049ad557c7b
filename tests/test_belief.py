"""The grid Bayes filter: update against a plain loop, robustness, priors and the state object."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from estimation.belief import (
    Belief,
    entropy,
    gaussian_mixture_prior,
    map_cell,
    map_point,
    room_mass,
    uniform_prior,
    update,
)
from estimation.grid import Grid
from estimation.motion import motion_model


def loop_update(belief: np.ndarray, likelihood: np.ndarray, outlier: float) -> np.ndarray:
    rows, cols = belief.shape
    peak = max(likelihood[r, c] for r, c in itertools.product(range(rows), range(cols)))
    post = np.zeros_like(belief)
    for r, c in itertools.product(range(rows), range(cols)):
        post[r, c] = belief[r, c] * ((1 - outlier) * likelihood[r, c] / peak + outlier)
    total = sum(post[r, c] for r, c in itertools.product(range(rows), range(cols)))
    return post / total


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("outlier", [0.0, 1e-9, 0.2])
def test_update_matches_a_plain_loop(seed: int, outlier: float) -> None:
    rng = np.random.default_rng(seed)
    belief = rng.random((5, 6)) ** 2
    belief /= belief.sum()
    likelihood = rng.random((5, 6)) * 3.0
    assert np.allclose(update(belief, likelihood, outlier), loop_update(belief, likelihood, outlier))


def test_update_of_a_batch() -> None:
    rng = np.random.default_rng(3)
    beliefs = rng.random((4, 5, 6))
    beliefs /= beliefs.sum(axis=(1, 2), keepdims=True)
    likelihoods = rng.random((4, 5, 6))
    out = update(beliefs, likelihoods)
    for b, lik, o in zip(beliefs, likelihoods, out, strict=True):
        assert np.allclose(update(b, lik), o)


def test_contradictory_and_empty_evidence_leave_the_belief() -> None:
    belief = np.zeros((4, 4))
    belief[0, :2] = 0.5
    contradiction = np.zeros((4, 4))
    contradiction[3, 3] = 1.0  # all the likelihood where the belief has none
    assert np.allclose(update(belief, contradiction), belief)
    assert np.allclose(update(belief, np.zeros((4, 4))), belief)  # no information at all
    assert np.array_equal(update(belief, None), belief)  # no measurement
    with pytest.raises(ValueError):
        update(belief, np.full((4, 4), np.nan))
    with pytest.raises(ValueError):
        update(belief, -np.ones((4, 4)))


@pytest.mark.slow
def test_ten_thousand_random_updates_stay_finite_and_normalised(grid: Grid) -> None:
    rng = np.random.default_rng(4)
    motion = motion_model(grid)
    feasible = grid.feasible
    belief = uniform_prior(grid)
    for i in range(10_000):
        kind = i % 4
        if kind == 0:  # sharp random evidence
            lik = rng.random(grid.shape) ** 8
        elif kind == 1:  # contradictory: zero wherever the belief has mass
            lik = np.where(belief > 0, 0.0, 1.0)
        elif kind == 2:  # a box of evidence, zero elsewhere (often contradicts the belief)
            lik = np.zeros(grid.shape)
            r, c = rng.integers(0, 60), rng.integers(0, 120)
            lik[r : r + 12, c : c + 16] = rng.random()
        else:  # extreme scales
            lik = rng.random(grid.shape) * 10.0 ** rng.integers(-300, 300)
        belief = update(belief, lik)
        if i % 50 == 0:
            belief = motion.predict(belief)
        assert np.isfinite(belief).all()
        assert belief.sum() == pytest.approx(1.0, abs=1e-9)
        assert belief.min() >= 0.0
    assert belief[~feasible].sum() == 0.0


def test_priors(grid: Grid) -> None:
    assert grid.layout is not None and grid.layout.prior is not None
    mixture = grid.layout.prior
    for prior in (uniform_prior(grid), gaussian_mixture_prior(grid, mixture)):
        assert prior.sum() == pytest.approx(1.0)
        assert np.all(prior[~grid.feasible] == 0.0)
        assert np.all(prior[grid.feasible] > 0.0)
    masses = room_mass(gaussian_mixture_prior(grid, mixture), grid)
    assert sum(masses.values()) == pytest.approx(1.0)
    assert min(masses.values()) > 0.03  # every room has its component
    assert len(mixture) == 6  # FLEMING.md: one component per room
    assert [c.weight for c in mixture] == [32, 14, 15, 14, 14, 14]


def test_entropy_and_map(grid: Grid) -> None:
    uniform = uniform_prior(grid)
    assert entropy(uniform) == pytest.approx(np.log(grid.feasible.sum()))
    spike = np.zeros(grid.shape)
    row, col = grid.cell_of((1.0, 0.5))
    spike[row, col] = 1.0
    assert entropy(spike) == 0.0
    assert map_cell(spike) == (row, col)
    assert np.hypot(*(np.subtract(map_point(spike, grid), (1.0, 0.5)))) < 0.08
    assert np.allclose(entropy(np.stack([uniform, spike])), [np.log(grid.feasible.sum()), 0.0])


def test_belief_object_keeps_prior_and_posterior(grid: Grid) -> None:
    motion = motion_model(grid)
    belief = Belief.start(grid, motion, gaussian_mixture_prior(grid, grid.layout.prior or ()))
    predicted = belief.predict()
    assert np.allclose(predicted.p, motion.predict(belief.p))
    kitchen = grid.room_mask("Kitchen").astype(float) + 0.1
    posterior = predicted.update(kitchen)
    assert np.array_equal(posterior.previous, predicted.p)
    assert np.allclose(posterior.p, update(predicted.p, kitchen))
    assert posterior.update(None) is posterior
    assert posterior.room_mass()["Kitchen"] > predicted.room_mass()["Kitchen"]
    assert posterior.entropy() == pytest.approx(entropy(posterior.p))
    assert posterior.map_point() == grid.centre_of(*posterior.map_cell())
    with pytest.raises(ValueError):
        posterior.p[0, 0] = 1.0  # read-only
    assert Belief.start(grid, motion).p.sum() == pytest.approx(1.0)
