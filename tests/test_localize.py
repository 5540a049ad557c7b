"""The localize rule against a plain double loop over cells, and its hand cases."""

from __future__ import annotations

import numpy as np
import pytest

from estimation.queries import Query, QuerySet
from planning.questions.localize import DiscSum, disc, localize_scheduler, phases, pooled, values_of


def plain_values(belief: np.ndarray, p_yes: np.ndarray, pool: int, cell_m: float, radius_m: float) -> list:
    """sum_a sum_x sum_y u_a(x) u_a(y) [|x - y| <= r] / P(a) over pooled cells, u_a = b L_a pooled."""
    b = belief / belief.sum()
    out = []
    for q in range(len(p_yes)):
        total = 0.0
        for likelihood in (p_yes[q], 1.0 - p_yes[q]):
            u = pooled(b * likelihood, pool)
            cells = [(r, c) for r in range(u.shape[0]) for c in range(u.shape[1])]
            pair = sum(
                u[x] * u[y]
                for x in cells
                for y in cells
                if np.hypot(x[0] - y[0], x[1] - y[1]) * cell_m <= radius_m + 1e-9
            )
            total += pair / u.sum()
        out.append(total)
    return out


def test_values_equal_the_plain_double_loop() -> None:
    rng = np.random.default_rng(3)
    belief = rng.random((7, 9))  # odd sides: the pooled grid pads its last row and column
    p_yes = rng.random((4, 7, 9))
    pool, cell = 2, 0.2
    near = DiscSum((4, 5), disc(0.45, cell))
    values = values_of(belief, phases(p_yes, pool), pool, near)
    assert values == pytest.approx(plain_values(belief, p_yes, pool, cell, 0.45), rel=1e-10)


def test_an_answer_that_says_nothing_leaves_the_belief_as_it_was() -> None:
    belief = np.array([[0.4, 0.3], [0.2, 0.1]])
    p_yes = np.stack([np.full((2, 2), 0.7), np.array([[1.0, 0.0], [0.0, 0.0]])])
    near = DiscSum((2, 2), disc(0.0, 1.0))  # the cell itself: V = sum_a sum_x u_a(x)^2 / P(a)
    values = values_of(belief, phases(p_yes, 1), 1, near)
    # no information: 0.7 b.b + 0.3 b.b = b.b = 0.16 + 0.09 + 0.04 + 0.01
    assert values[0] == pytest.approx(0.30)
    # 'top left?' is certain: yes -> all on (0, 0) (1.0 x 0.4), no -> 0.3, 0.2, 0.1 of 0.6: 0.14 / 0.6
    assert values[1] == pytest.approx(0.4 * 1.0 + (0.09 + 0.04 + 0.01) / 0.6)


def test_the_scheduler_asks_the_highest_value() -> None:
    rows, cols = 4, 6
    maps = np.zeros((3, rows, cols))
    maps[0, :, :3] = 1.0  # the left half
    maps[1, :2, :] = 1.0  # the top half
    maps[2, 0, 0] = 1.0  # one corner cell
    queries = QuerySet.of([Query(f"q{i}", m, "near", f"s{i}") for i, m in enumerate(maps)])
    belief = np.ones((rows, cols))
    belief[:, :3] = 5.0  # the left half likelier
    scheduler = localize_scheduler(queries, resolution_m=0.1, radius_m=0.25)
    decision = scheduler.select(belief)
    assert decision is not None
    assert decision.index == int(np.argmax(decision.scores))
    expected = plain_values(belief, maps, 2, 0.2, 0.25)
    assert decision.scores == pytest.approx(expected, rel=1e-10)
    assert decision.index == int(np.argmax(expected))
