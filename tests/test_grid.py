"""The Fleming belief grid: cell <-> world conversion, feasibility and room masks."""

from __future__ import annotations

import numpy as np
import pytest

from estimation.grid import Grid


def test_shape_and_origin(grid: Grid) -> None:
    assert grid.shape == (72, 136)  # the paper's grid, named by the scene's belief_grid
    assert grid.origin == pytest.approx((-9.5, -3.33))
    assert grid.centre_of(0, 0) == pytest.approx((-9.45, -3.28))


def test_cell_world_round_trip(grid: Grid) -> None:
    rows, cols = np.mgrid[0 : grid.rows, 0 : grid.cols]
    centres = grid.centres()
    assert np.array_equal(grid.cell_of(centres), np.stack([rows, cols], axis=-1))
    rng = np.random.default_rng(0)
    for row, col in rng.integers((0, 0), grid.shape, size=(50, 2)):
        x, y = grid.centre_of(int(row), int(col))
        assert grid.cell_of((x, y)) == (row, col)
        assert grid.cell_of((x + 0.049, y - 0.049)) == (row, col)
        assert np.allclose(centres[row, col], (x, y))


@pytest.mark.parametrize(
    ("point", "free"),
    [
        ((0.0, 0.0), True),  # hallway origin, the cop's start
        ((-5.5, 2.5), True),  # kitchen
        ((-3.0, -2.5), True),  # study
        ((-5.5, -2.0), False),  # the desk
        ((-4.0, 1.4), False),  # the kitchen / hallway wall
        ((-7.0, -2.0), False),  # the closed dining / study wall
        ((-9.45, 0.0), False),  # within a robot radius of the west bound
        ((3.95, 3.6), False),  # a corner outside the shrunk bounds
    ],
)
def test_known_free_and_blocked_points(grid: Grid, point: tuple[float, float], free: bool) -> None:
    assert grid.is_feasible(point) is free


def test_last_column_and_rows_are_infeasible(grid: Grid) -> None:
    assert not grid.feasible[:, -1].any()
    assert not grid.feasible[-1, :].any()


def test_room_masks_partition_the_feasible_cells(grid: Grid) -> None:
    layout = grid.layout
    assert layout is not None
    masks = np.stack([grid.room_mask(room.name) for room in layout.rooms])
    assert np.array_equal(masks.sum(axis=0), grid.feasible.astype(int))
    index = grid.room_index
    assert np.all(index[grid.feasible] >= 0)
    for i in range(len(layout.rooms)):
        assert np.array_equal(masks[i], (index == i) & grid.feasible)
