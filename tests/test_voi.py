"""Exact VOI checked by hand, against a plain-loop oracle, and on crafted look-ahead cases."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from estimation.grid import Grid
from estimation.queries import Query, QuerySet
from planning.voi.exact import ExactVOI, Predict, exact_voi


def entropy(belief: np.ndarray) -> float:
    """Entropy in nats by a plain loop over the cells, 0 log 0 = 0."""
    return -sum(float(p) * math.log(p) for p in np.ravel(belief) if p > 0.0)


def lazy_walk(feasible: np.ndarray, move: float = 0.6, steps: int = 2) -> Predict:
    """A 4-neighbour lazy random walk on the feasible cells: blocked moves stay put."""
    rows, cols = feasible.shape
    n = rows * cols
    matrix = np.zeros((n, n))
    for r, c in itertools.product(range(rows), range(cols)):
        if not feasible[r, c]:
            continue
        i = r * cols + c
        matrix[i, i] += 1.0 - move
        for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            rr, cc = r + dr, c + dc
            ok = 0 <= rr < rows and 0 <= cc < cols and feasible[rr, cc]
            matrix[rr * cols + cc if ok else i, i] += move / 4
    step_matrix = np.linalg.matrix_power(matrix, steps)

    def predict(beliefs: np.ndarray) -> np.ndarray:
        flat = beliefs.reshape(len(beliefs), -1)
        return (flat @ step_matrix.T).reshape(beliefs.shape)

    return predict


def small_world(seed: int, rows: int = 4, cols: int = 5, n_queries: int = 3) -> tuple:
    """A grid with an obstacle, a random belief on its feasible cells, and random questions."""
    rng = np.random.default_rng(seed)
    feasible = np.ones((rows, cols), dtype=bool)
    feasible[1, 1:3] = False
    belief = rng.random((rows, cols)) ** 3 * feasible
    belief /= belief.sum()
    p_yes = rng.random((n_queries, rows, cols))
    return feasible, belief, p_yes


def oracle(belief: np.ndarray, p_yes: np.ndarray, predict: Predict, depth: int) -> np.ndarray:
    """VOI of every open-loop sequence by explicit enumeration with normalised posteriors."""
    n = len(p_yes)

    def propagate(b: np.ndarray) -> np.ndarray:
        return predict(b[None])[0]

    prior = belief
    for _ in range(depth - 1):
        prior = propagate(prior)
    h_prior = entropy(prior)
    values = np.zeros((n,) * depth)
    for seq in itertools.product(range(n), repeat=depth):

        def walk(b: np.ndarray, prob: float, level: int, seq: tuple[int, ...] = seq) -> float:
            total = 0.0
            for answer in (True, False):
                lik = p_yes[seq[level]] if answer else 1.0 - p_yes[seq[level]]
                s = float((b * lik).sum())
                if s == 0.0:
                    continue
                post = b * lik / s
                if level == depth - 1:
                    total += prob * s * entropy(post)
                else:
                    total += walk(propagate(post), prob * s, level + 1)
            return total

        expected = walk(belief, 1.0, 0)
        values[seq] = h_prior - expected
    return values


def test_two_cell_example_by_hand() -> None:
    # belief (0.5, 0.5); P(yes | cell) = (0.9, 0.2)
    # P(yes) = 0.5*0.9 + 0.5*0.2 = 0.55, posterior yes = (0.45, 0.10) / 0.55 = (9/11, 2/11)
    # P(no)  = 0.5*0.1 + 0.5*0.8 = 0.45, posterior no  = (0.05, 0.40) / 0.45 = (1/9, 8/9)
    # H(9/11, 2/11) = 0.8182 * 0.2007 + 0.1818 * 1.7047 = 0.4741
    # H(1/9, 8/9)   = 0.1111 * 2.1972 + 0.8889 * 0.1178 = 0.3488
    # VOI = ln 2 - 0.55 * 0.4741 - 0.45 * 0.3488 = 0.6931 - 0.2608 - 0.1570 = 0.2754 nats
    def h(*p: float) -> float:
        return -sum(x * math.log(x) for x in p)

    expected = math.log(2) - 0.55 * h(9 / 11, 2 / 11) - 0.45 * h(1 / 9, 8 / 9)
    assert expected == pytest.approx(0.2754, abs=1e-4)
    belief = np.array([[0.5, 0.5]])
    p_yes = np.array([[[0.9, 0.2]], [[0.5, 0.5]]])  # the second question says nothing
    result = exact_voi(belief, p_yes)
    assert result.prior_entropy == pytest.approx(math.log(2))
    np.testing.assert_allclose(result.per_question, [expected, 0.0], atol=1e-12)
    assert result.best == 0 and result.best_sequence == (0,)


@pytest.mark.parametrize("depth", [1, 2, 3])
@pytest.mark.parametrize("seed", [0, 1])
def test_matches_loop_oracle(depth: int, seed: int) -> None:
    feasible, belief, p_yes = small_world(seed)
    predict = lazy_walk(feasible)
    expected = oracle(belief, p_yes, predict, depth)
    for dtype in (np.float64, np.float32):
        result = ExactVOI(p_yes, predict, depth, dtype=dtype)(belief)
        tol = 1e-10 if dtype is np.float64 else 1e-5
        np.testing.assert_allclose(result.sequences, expected, atol=tol)
        np.testing.assert_allclose(result.per_question, expected.reshape(len(p_yes), -1).max(1), atol=tol)
        assert result.best_sequence == np.unravel_index(np.argmax(expected), expected.shape)


def test_chunking_does_not_change_the_result() -> None:
    feasible, belief, p_yes = small_world(3, n_queries=4)
    predict = lazy_walk(feasible)
    whole = ExactVOI(p_yes, predict, 3, dtype=np.float64)(belief)
    tiny = ExactVOI(p_yes, predict, 3, dtype=np.float64, max_chunk_mb=1e-6)(belief)  # one node a chunk
    np.testing.assert_allclose(tiny.sequences, whole.sequences, atol=1e-12)


def test_query_set_input_matches_array_input() -> None:
    _, belief, p_yes = small_world(4)
    queries = QuerySet.of([Query(f"q{i}", p) for i, p in enumerate(p_yes)])
    np.testing.assert_array_equal(
        exact_voi(belief, queries).per_question, exact_voi(belief, p_yes).per_question
    )


@pytest.mark.parametrize("seed", range(25))
def test_voi_is_never_negative(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    feasible, belief, p_yes = small_world(seed)
    belief = belief * (rng.random(belief.shape) < 0.5)  # sparse beliefs too
    if belief.sum() == 0:
        belief[0, 0] = 1.0
    belief /= belief.sum()
    p_yes = np.where(rng.random(p_yes.shape) < 0.3, rng.integers(0, 2, p_yes.shape), p_yes)  # hard 0 / 1
    result = ExactVOI(p_yes, lazy_walk(feasible), depth=2)(belief)
    assert np.all(result.sequences >= 0.0) and np.all(np.isfinite(result.sequences))
    assert np.all(result.per_question <= math.log(2) * 2 + 1e-9)  # two binary answers


def test_zero_probability_answers_and_certain_beliefs() -> None:
    feasible, _, _ = small_world(0)
    belief = np.zeros(feasible.shape)
    belief[0, 0] = 1.0  # the robber's cell is known
    p_yes = np.stack([np.ones(feasible.shape), np.zeros(feasible.shape), np.full(feasible.shape, 0.3)])
    predict = lazy_walk(feasible)
    for depth in (1, 2, 3):
        result = ExactVOI(p_yes, predict, depth)(belief)
        assert np.all(np.isfinite(result.sequences))
        if depth == 1:
            np.testing.assert_array_equal(result.per_question, 0.0)
        np.testing.assert_allclose(result.sequences, oracle(belief, p_yes, predict, depth), atol=1e-5)


def crafted_look_ahead() -> tuple[np.ndarray, np.ndarray, Predict]:
    """Four source cells (0-3) move to two destinations: 0, 1 -> {4, 5} and 2, 3 -> {6, 7}.

    W ('0 or 2?', exact) is the best question now, but motion erases what it tells. M ('0 or 1?', 90 %
    right) is worse now, but survives motion. F ('4 or 6?', exact) is worthless now and worth ln 2 after
    motion. Greedy asks W; looking two questions ahead asks M, then F.
    """
    belief = np.array([[0.25, 0.25, 0.25, 0.25, 0, 0, 0, 0]])
    matrix = np.zeros((8, 8))  # matrix[to, from]
    matrix[[4, 5], 0] = matrix[[4, 5], 1] = 0.5
    matrix[[6, 7], 2] = matrix[[6, 7], 3] = 0.5
    matrix[[4, 5, 6, 7], [4, 5, 6, 7]] = 1.0

    def predict(beliefs: np.ndarray) -> np.ndarray:
        return (beliefs.reshape(len(beliefs), -1) @ matrix.T).reshape(beliefs.shape)

    w = [1, 0, 1, 0, 0.5, 0.5, 0.5, 0.5]
    m = [0.9, 0.9, 0.1, 0.1, 0.9, 0.9, 0.1, 0.1]
    f = [0.5, 0.5, 0.5, 0.5, 1, 0, 1, 0]
    return belief, np.array([w, m, f], dtype=np.float64)[:, None, :], predict


def realised_two_steps(belief: np.ndarray, p_yes: np.ndarray, predict: Predict, first: int) -> float:
    """Entropy reduction over two questions when the second is chosen myopically after the first answer."""
    h_prior = entropy(predict(belief[None])[0])
    expected = 0.0
    for lik in (p_yes[first], 1.0 - p_yes[first]):
        s = float((belief * lik).sum())
        if s == 0.0:
            continue
        post = predict((belief * lik / s)[None])[0]
        second = int(np.argmax(exact_voi(post, p_yes).per_question))
        expected += s * (entropy(post) - exact_voi(post, p_yes).per_question[second])
    return h_prior - expected


def test_looking_ahead_beats_greedy_on_a_crafted_case() -> None:
    belief, p_yes, predict = crafted_look_ahead()
    greedy = exact_voi(belief, p_yes).best
    ahead = exact_voi(belief, p_yes, predict, depth=2)
    assert greedy == 0 and ahead.best == 1 and ahead.best_sequence == (1, 2)
    greedy_value = realised_two_steps(belief, p_yes, predict, greedy)
    ahead_value = realised_two_steps(belief, p_yes, predict, ahead.best)
    assert greedy_value == pytest.approx(math.log(2))
    h = -(0.9 * math.log(0.9) + 0.1 * math.log(0.1))
    assert ahead_value == pytest.approx(2 * math.log(2) - h)
    assert ahead_value > greedy_value + 0.2


def test_bad_inputs_are_refused() -> None:
    _, belief, p_yes = small_world(0)
    with pytest.raises(ValueError, match="motion prediction"):
        ExactVOI(p_yes, None, depth=2)
    with pytest.raises(ValueError, match="depth"):
        ExactVOI(p_yes, None, depth=0)
    with pytest.raises(ValueError, match="shape"):
        ExactVOI(p_yes)(belief[:, :3])
    with pytest.raises(ValueError, match="mass"):
        ExactVOI(p_yes)(np.zeros_like(belief))


def test_matches_oracle_with_the_project_motion_model() -> None:
    motion = pytest.importorskip("estimation.motion")
    feasible, belief, p_yes = small_world(9, rows=5, cols=6)
    grid = Grid(origin=(0.0, 0.0), resolution=0.1, shape=(5, 6), feasible=feasible)
    model = motion.motion_model(grid, motion.RandomWalk(radius=0.15, stay=0.0))

    def predict(beliefs: np.ndarray) -> np.ndarray:
        return model.predict(beliefs, 2)

    for depth in (2, 3):
        result = ExactVOI(p_yes, predict, depth)(belief)
        np.testing.assert_allclose(result.sequences, oracle(belief, p_yes, predict, depth), atol=1e-5)
