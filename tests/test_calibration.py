"""Calibration helpers against hand-computed cases: levels, ties, log p, snapping, coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from estimation.calibration import (
    coverage,
    randomised_level,
    reliability,
    true_cell,
    truth_level,
    truth_log_p,
)
from estimation.grid import Grid

BELIEF = np.array([[0.4, 0.3], [0.2, 0.1]])


def test_truth_level_is_the_mass_strictly_above() -> None:
    assert truth_level(BELIEF, (0, 0)) == 0.0
    assert truth_level(BELIEF, (0, 1)) == pytest.approx(0.4)
    assert truth_level(BELIEF, (1, 0)) == pytest.approx(0.7)
    assert truth_level(BELIEF, (1, 1)) == pytest.approx(0.9)
    assert truth_level(BELIEF * 5.0, (1, 0)) == pytest.approx(0.7)  # any scale


def test_ties_count_as_not_above_and_randomise_the_level() -> None:
    flat = np.full((2, 2), 0.25)
    assert truth_level(flat, (1, 1)) == 0.0
    u = np.random.default_rng(3).uniform()
    assert randomised_level(flat, (1, 1), np.random.default_rng(3)) == pytest.approx(u)
    b = np.array([[0.4, 0.2], [0.2, 0.2]])
    u = np.random.default_rng(5).uniform()
    assert randomised_level(b, (0, 1), np.random.default_rng(5)) == pytest.approx(0.4 + 0.6 * u)
    assert randomised_level(b, (0, 0), np.random.default_rng(5)) == pytest.approx(0.4 * u)


def test_randomised_level_is_uniform_when_the_truth_is_drawn_from_the_belief() -> None:
    rng = np.random.default_rng(11)
    b = np.array([[0.5, 0.25], [0.125, 0.125]])
    cells = rng.choice(4, size=4000, p=b.ravel())
    levels = [randomised_level(b, (int(c) // 2, int(c) % 2), rng) for c in cells]
    for q in (0.1, 0.5, 0.9):
        assert coverage(levels, q) == pytest.approx(q, abs=0.03)


def test_truth_log_p() -> None:
    assert truth_log_p(BELIEF, (1, 1)) == pytest.approx(math.log(0.1))
    assert truth_log_p(2.0 * BELIEF, (0, 0)) == pytest.approx(math.log(0.4))
    assert truth_log_p(np.array([[1.0, 0.0]]), (0, 1)) == pytest.approx(math.log(1e-300))


def test_true_cell_snaps_to_the_nearest_feasible_cell() -> None:
    feasible = np.ones((4, 5), dtype=bool)
    feasible[:, 2] = False
    feasible[0, :] = False
    grid = Grid(origin=(0.0, 0.0), resolution=0.1, shape=(4, 5), feasible=feasible)
    assert true_cell(grid, (0.35, 0.25)) == (2, 3)  # feasible: its own cell
    assert true_cell(grid, (0.25, 0.25)) == (2, 1)  # column 2 is a wall: both sides tie, first wins
    assert true_cell(grid, (0.05, 0.05)) == (1, 0)  # row 0 is infeasible: one row up
    assert true_cell(grid, (-1.0, 5.0)) == (3, 0)  # off the grid: clamped, then snapped


def test_coverage_and_reliability_by_hand() -> None:
    levels = [0.05, 0.2, 0.5, 0.7, 0.95]
    assert coverage(levels, 0.5) == pytest.approx(0.4)  # 0.05 and 0.2; 0.5 is not inside
    assert coverage(levels, 0.9) == pytest.approx(0.8)
    assert np.allclose(reliability(levels, [0.0, 0.5, 0.9, 1.0]), [0.0, 0.4, 0.8, 1.0])
    assert math.isnan(coverage([], 0.5))


def test_the_belief_benchmark_splits_coverage_at_the_capture() -> None:
    from benchmarks.belief import capture_split

    rows = [
        {"levels": [0.1, 0.6, 0.95, 0.2, 0.3], "capture_step": 2},  # before: 0.1, 0.6; after: 0.95, 0.2, 0.3
        {"levels": [0.4, 0.92], "capture_step": None},  # never caught: every step is before
    ]
    split = capture_split(rows)
    assert split["steps_by_capture"] == {"before": 4, "after": 3}
    # before: 0.1 and 0.4 lie below 1/2, 0.92 not below 0.9
    assert split["coverage_before_capture"] == {"50": 0.5, "90": 0.75}
    assert split["coverage_after_capture"] == {"50": round(2 / 3, 4), "90": round(2 / 3, 4)}
