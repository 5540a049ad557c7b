"""The wall-aware random walk: against a plain loop, mass preservation, walls and batches."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from estimation.grid import Grid
from estimation.motion import RandomWalk, _offsets, _segment_clear, build_transition, motion_model
from world.scenes import load_scene


def small_grid() -> Grid:
    feasible = np.ones((7, 9), dtype=bool)
    feasible[:, 4] = False  # a wall down the middle with a one-cell doorway
    feasible[3, 4] = True
    feasible[0, 0] = False
    return Grid(origin=(0.0, 0.0), resolution=0.1, shape=(7, 9), feasible=feasible)


def loop_predict(belief: np.ndarray, feasible: np.ndarray, walk: RandomWalk, res: float = 0.1) -> np.ndarray:
    """One step by explicit loops: every feasible cell keeps `stay` of its mass and spreads the rest
    over the feasible cells at a distance in [inner, radius] (or itself) whose straight segment
    (sampled finely) stays on feasible cells, weighted by exp(-d^2 / 2 sigma^2) and renormalised."""
    rows, cols = feasible.shape
    out = np.zeros_like(belief)
    for r, c in itertools.product(range(rows), range(cols)):
        if not feasible[r, c]:
            continue
        targets = {}
        for rr, cc in itertools.product(range(rows), range(cols)):
            d = np.hypot(rr - r, cc - c) * res
            if d > walk.radius + 1e-9 or (0 < d < walk.inner - 1e-9) or not feasible[rr, cc]:
                continue
            n = max(2, int(np.ceil(np.hypot(rr - r, cc - c) * 4)) + 1)
            path = [
                (int(np.floor(r + 0.5 + t * (rr - r))), int(np.floor(c + 0.5 + t * (cc - c))))
                for t in np.linspace(0, 1, n)
            ]
            if all(feasible[p] for p in path):
                targets[rr, cc] = 1.0 if math.isinf(walk.sigma) else math.exp(-0.5 * (d / walk.sigma) ** 2)
        total = sum(targets.values())
        for target, w in targets.items():
            out[target] += (1.0 - walk.stay) * belief[r, c] * w / total
        out[r, c] += walk.stay * belief[r, c]
    return out


@pytest.mark.parametrize(
    "walk",
    [
        RandomWalk(radius=0.3, stay=0.0),
        RandomWalk(radius=0.35, sigma=0.2, stay=0.1),
        RandomWalk(radius=0.3, inner=0.2, stay=0.2),
    ],
    ids=["disc", "gaussian-stay", "ring"],
)
def test_predict_matches_a_plain_loop(walk: RandomWalk) -> None:
    grid = small_grid()
    model = motion_model(grid, walk)
    rng = np.random.default_rng(1)
    belief = rng.random(grid.shape) * grid.feasible
    belief /= belief.sum()
    expected = loop_predict(belief, grid.feasible, walk)
    assert np.allclose(model.predict(belief), expected, atol=1e-14)
    assert np.allclose(model.predict(belief, 2), loop_predict(expected, grid.feasible, walk), atol=1e-14)


def test_mass_only_crosses_the_wall_through_the_doorway() -> None:
    grid = small_grid()
    model = motion_model(grid, RandomWalk(radius=0.3, stay=0.0))
    belief = np.zeros(grid.shape)
    belief[0, 3] = 1.0  # next to the wall, far from the doorway
    after = model.predict(belief)
    assert after[:, 5:].sum() == 0.0
    belief = np.zeros(grid.shape)
    belief[3, 3] = 1.0  # at the doorway
    assert model.predict(belief, 2)[:, 5:].sum() > 0.0


@pytest.fixture(scope="module")
def fleming() -> Grid:
    return Grid.for_layout(load_scene("fleming").layout)


def test_fleming_transition_is_stochastic_and_cached(fleming: Grid) -> None:
    model = motion_model(fleming)
    assert motion_model(Grid.for_layout(fleming.layout)) is model  # same contents, same cached model
    sums = np.asarray(model.transition.sum(axis=0)).ravel().reshape(fleming.shape)
    assert np.allclose(sums[fleming.feasible], 1.0)
    assert np.all(sums[~fleming.feasible] == 0.0)
    rows = np.asarray(model.transition.sum(axis=1)).ravel().reshape(fleming.shape)
    assert np.all(rows[~fleming.feasible] == 0.0)  # nothing ever lands on an infeasible cell
    # Nothing moves farther than the walk's radius.
    to, frm = model.transition.nonzero()
    cols = fleming.cols
    reach = model.walk.radius / fleming.resolution
    assert np.max(np.hypot(to // cols - frm // cols, to % cols - frm % cols)) <= reach + 1e-9


def test_walls_stop_mass_on_fleming(fleming: Grid) -> None:
    model = motion_model(fleming)
    belief = np.zeros(fleming.shape)
    row, col = fleming.cell_of((-4.0, 1.7))  # kitchen, just north of the kitchen / hallway wall
    belief[row, col] = 1.0
    steps = int(2.3 // model.walk.radius)  # at most 2.3 m: not far enough to reach a doorway (2.4 m away)
    after = model.predict(belief, steps)
    assert np.count_nonzero(after) > 100
    hallway = fleming.room_mask("Hallway")
    assert after[hallway].sum() == 0.0
    assert after.sum() == pytest.approx(1.0)


def test_batch_and_float32(fleming: Grid) -> None:
    model = motion_model(fleming)
    rng = np.random.default_rng(2)
    beliefs = rng.random((3, *fleming.shape)) * fleming.feasible
    beliefs /= beliefs.sum(axis=(1, 2), keepdims=True)
    batch = model.predict(beliefs, 3)
    for b, out in zip(beliefs, batch, strict=True):
        assert np.allclose(model.predict(b, 3), out)
    assert np.allclose(batch.sum(axis=(1, 2)), 1.0)
    single32 = model.predict(beliefs[0].astype(np.float32), 3)
    assert single32.dtype == np.float32
    assert np.allclose(single32, batch[0], atol=1e-6)
    assert np.array_equal(model.predict(beliefs, 0), beliefs)
    with pytest.raises(ValueError):
        model.predict(np.ones((5, 5)))


def test_build_transition_without_a_grid() -> None:
    feasible = np.ones((3, 3), dtype=bool)
    t = build_transition(feasible, RandomWalk(radius=1.0, stay=0.0), 1.0)
    assert np.allclose(np.asarray(t.sum(axis=0)).ravel(), 1.0)
    assert t[4, 4] == pytest.approx(1 / 5)  # the centre reaches itself and its 4 neighbours
    t = build_transition(feasible, RandomWalk(radius=1.0, inner=1.0, stay=0.2), 1.0)
    assert t[4, 4] == pytest.approx(0.2 + 0.8 / 5)  # staying, or a jump of length 0 (or 1)
    assert t[0, 4] == 0.0  # a diagonal (1.41 cells) is out of reach


def sampled_segment_clear(feasible: np.ndarray, src: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The segment check sample by sample for each source cell: every sampled cell inside the grid and
    feasible."""
    rows, cols = feasible.shape
    ok = np.ones(len(src), dtype=bool)
    for t in np.linspace(0.0, 1.0, max(2, int(np.ceil(float(np.hypot(*offset)) * 4)) + 1)):
        rr = np.floor(src[:, 0] + 0.5 + t * offset[0]).astype(int)
        cc = np.floor(src[:, 1] + 0.5 + t * offset[1]).astype(int)
        inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        ok &= inside
        ok[inside] &= feasible[rr[inside], cc[inside]]
    return ok


@pytest.mark.parametrize("seed", range(4))
def test_the_segment_check_by_shifted_masks_is_the_sampled_one(seed: int) -> None:
    rng = np.random.default_rng(seed)
    feasible = rng.random((int(rng.integers(5, 30)), int(rng.integers(5, 40)))) < rng.uniform(0.4, 0.95)
    offsets = _offsets(float(rng.uniform(2.0, 14.0)))  # up to the fitted walk's 14 cells
    pad = int(np.abs(offsets).max()) + 1
    padded = np.pad(feasible, pad, constant_values=False)
    src = np.argwhere(feasible)
    for offset in offsets:
        expected = sampled_segment_clear(feasible, src, offset)
        assert np.array_equal(_segment_clear(padded, pad, offset)[src[:, 0], src[:, 1]], expected), offset
