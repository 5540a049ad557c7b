"""The filter that learns the guard: the joint posterior over (hypothesis, cell) against enumeration
by plain loops on a small grid, and what the learned reliability does."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from estimation.belief import Belief
from estimation.grid import Grid
from estimation.motion import RandomWalk, motion_model
from estimation.semantic import HumanErrorModel
from estimation.trust import WITH_SHIFTS, Reliability, TrustBelief, fitted_accuracy

ROWS, COLS = 4, 5


def small_grid() -> Grid:
    feasible = np.ones((ROWS, COLS), dtype=bool)
    feasible[1, 2] = False  # a pillar: motion must go round it
    return Grid(origin=(0.0, 0.0), resolution=0.5, shape=(ROWS, COLS), feasible=feasible)


def enumerate_posterior(
    prior_cells: np.ndarray,
    reliability: Reliability,
    transition: np.ndarray,
    events: list[tuple[str, np.ndarray, bool | None]],
) -> tuple[np.ndarray, np.ndarray]:
    """The joint posterior P(k, x | events) by plain loops: for every hypothesis k and every path of
    cells x_0 .. x_T the prior times each event's likelihood, summed over the paths' earlier cells.
    Events: ('move', _, None), ('camera', likelihood, None), ('answer', model p_yes, answer)."""
    cells = [(r, c) for r, c in itertools.product(range(ROWS), range(COLS))]
    n = len(cells)
    levels, shifts, weights = reliability.levels, reliability.shifts, reliability.weights
    moves = sum(1 for e in events if e[0] == "move")
    joint = np.zeros((len(levels), n))
    for k, level in enumerate(levels):
        for path in itertools.product(range(n), repeat=moves + 1):
            p = weights[k] * prior_cells.ravel()[path[0]]
            t = 0
            for kind, data, answer in events:
                if kind == "move":
                    p *= transition[path[t + 1], path[t]]
                    t += 1
                    continue
                r, c = cells[path[t]]
                if kind == "camera":
                    p *= data[r, c]
                else:
                    yes = min(1.0, max(0.0, 0.5 + level * (data[r, c] - 0.5) + shifts[k]))
                    p *= yes if answer else 1.0 - yes
            joint[k, path[-1]] += p
    joint /= joint.sum()
    return joint.reshape(len(levels), ROWS, COLS), joint.sum(axis=1)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_joint_posterior_matches_enumeration(seed: int) -> None:
    rng = np.random.default_rng(seed)
    grid = small_grid()
    motion = motion_model(grid, RandomWalk(radius=0.6, stay=0.3))
    prior = np.where(grid.feasible, rng.random((ROWS, COLS)), 0.0)
    prior /= prior.sum()
    reliability = Reliability(
        levels=(-1.0, 0.0, 0.6, 0.6, 1.0, 1.2),
        prior=(0.1, 0.2, 0.1, 0.1, 0.4, 0.1),
        shifts=(0.0, 0.0, 0.25, -0.1, 0.0, 0.05),  # the last clips where m is near 1
    )
    events: list[tuple[str, np.ndarray, bool | None]] = [
        ("answer", 0.1 + 0.85 * rng.random((ROWS, COLS)), True),
        ("move", np.empty(0), None),
        ("camera", 0.05 + rng.random((ROWS, COLS)), None),
        ("answer", 0.1 + 0.85 * rng.random((ROWS, COLS)), False),
        ("move", np.empty(0), None),
        ("answer", 0.1 + 0.85 * rng.random((ROWS, COLS)), True),
        ("camera", 0.05 + rng.random((ROWS, COLS)), None),
    ]
    belief = TrustBelief.start(grid, motion, prior, reliability)
    for kind, data, answer in events:
        if kind == "move":
            belief = belief.predict()
        elif kind == "camera":
            belief = belief.update(data)
        else:
            assert answer is not None
            belief = belief.hear(data, answer)
    joint, weights = enumerate_posterior(prior, reliability, motion.transition.toarray(), events)
    # the filter mixes in an outlier probability of 1e-9 at every update: a relative change of that order
    assert np.allclose(belief.joint, joint, rtol=1e-6, atol=1e-12)
    assert np.allclose(belief.weights, weights, rtol=1e-6)
    assert np.allclose(belief.p, joint.sum(axis=0), rtol=1e-6, atol=1e-12)
    # the hypothesis marginalised per cell gives exactly the marginal after a yes
    m = 0.1 + 0.85 * rng.random((2, ROWS, COLS))
    after_yes = belief.hear(m[0], True).p
    p_yes = belief.answer_p_yes(m)[0]
    assert np.allclose(after_yes, belief.p * p_yes / (belief.p * p_yes).sum(), rtol=1e-6, atol=1e-12)


def test_the_model_hypothesis_alone_is_todays_filter() -> None:
    """With one hypothesis at c = 1 the joint filter is the plain grid filter."""
    rng = np.random.default_rng(5)
    grid = small_grid()
    motion = motion_model(grid, RandomWalk(radius=0.6, stay=0.3))
    only_model = Reliability(levels=(1.0,), prior=(1.0,))
    trust = TrustBelief.start(grid, motion, None, only_model)
    plain = Belief.start(grid, motion)
    for _ in range(3):
        m = 0.1 + 0.85 * rng.random((ROWS, COLS))
        camera = 0.05 + rng.random((ROWS, COLS))
        trust, plain = trust.predict().update(camera).hear(m, True), plain.predict().update(camera).update(m)
    assert np.allclose(trust.p, plain.p, rtol=1e-12, atol=1e-15)


def test_contradicted_answers_lower_the_trust() -> None:
    """A guard who keeps saying the robber is in the left half while the camera keeps seeing the
    left half empty is believed less and less: the weight moves to hypotheses below the model."""
    grid = small_grid()
    motion = motion_model(grid, RandomWalk(radius=0.6, stay=0.3))
    human = HumanErrorModel()
    belief = TrustBelief.start(grid, motion)
    left = np.zeros((ROWS, COLS))
    left[:, :2] = 1.0
    model_p_yes = human.p_yes(left)
    camera_empty_left = np.where(left > 0.0, 0.1, 1.0)  # the camera sees the left half and no robber
    trust = [belief.reliability_mean(human)]
    for _ in range(4):
        belief = belief.hear(model_p_yes, True).update(camera_empty_left)
        trust.append(belief.reliability_mean(human))
    assert all(b < a for a, b in itertools.pairwise(trust))
    assert trust[-1] < 0.5  # by now the guard looks more wrong than right
    # ... and a guard the camera agrees with is trusted more
    agreeing = TrustBelief.start(grid, motion)
    for _ in range(4):
        agreeing = agreeing.hear(model_p_yes, True).update(np.where(left > 0.0, 1.0, 0.1))
    assert agreeing.reliability_mean(human) > trust[0]


def test_an_untrusted_guards_answers_carry_less() -> None:
    grid = small_grid()
    motion = motion_model(grid, RandomWalk(radius=0.6, stay=0.3))
    left = np.zeros((ROWS, COLS))
    left[:, :2] = 1.0
    m = HumanErrorModel().p_yes(left)
    coin = TrustBelief.start(grid, motion, None, Reliability(levels=(0.0, 1.0), prior=(0.9, 0.1)))
    model = TrustBelief.start(grid, motion, None, Reliability(levels=(0.0, 1.0), prior=(0.1, 0.9)))
    mass_left = [b.hear(m, True).p[:, :2].sum() for b in (coin, model)]
    assert 0.4 < mass_left[0] < mass_left[1]
    # the per-cell likelihood a VOI reads sits between the coin's 1/2 and the model's
    p_coin = coin.answer_p_yes(m[None])[0]
    assert np.all(np.abs(p_coin - 0.5) <= np.abs(m - 0.5) + 1e-12)


def test_accuracies_of_the_hypotheses() -> None:
    human = HumanErrorModel()
    acc = Reliability(levels=(-1.0, 0.0, 1.0), prior=(1, 1, 1)).accuracies(human)
    assert np.allclose(acc, [0.075, 0.5, 0.925])
    # a shift that clips nowhere leaves the balanced accuracy as it is: 1/2 + c (0.95 - 0.1) / 2
    shifted = Reliability(levels=(0.5, 0.5, 0.5), prior=(1, 1, 1), shifts=(0.2, 0.0, -0.2))
    assert np.allclose(shifted.accuracies(human), 0.5 + 0.5 * 0.85 / 2)
    # the eight hypotheses' extremes: always wrong and always right, to the clip
    extremes = Reliability(**WITH_SHIFTS).accuracies(human)
    assert extremes.min() == pytest.approx(0.5 * (0.0 + 1.0 - 0.972), abs=1e-12)
    assert extremes.max() == pytest.approx(0.5 * (1.0 + 1.0 - 0.028), abs=1e-12)


@pytest.mark.parametrize(
    "levels, prior, shifts",
    [
        ((1.0,), (1.0, 2.0), None),
        ((1.0, np.nan), (1.0, 1.0), None),
        ((0.0, 1.0), (-1.0, 2.0), None),
        ((0.0,), (0.0,), None),
        ((0.0, 1.0), (1.0, 1.0), (0.1,)),
        ((0.0, 1.0), (1.0, 1.0), (0.1, np.inf)),
        ((0.0, 1.0), (1.0, 1.0), (0.5, 0.0)),
        ((0.0, 1.0), (1.0, 1.0), (0.0, 0.0, 0.0)),
    ],
)
def test_bad_hypotheses_are_refused(levels: tuple, prior: tuple, shifts: tuple | None) -> None:
    with pytest.raises(ValueError):
        Reliability(levels=levels, prior=prior, shifts=shifts)


@pytest.mark.parametrize(
    "reliability",
    [
        Reliability(),  # the default: none clips on the model's likelihoods, the shortcut through E[c | x]
        # shifts that clip nowhere either: the shortcut through E[c | x] and E[d | x]
        Reliability(levels=(-1.1, 0.0, 0.5, 0.5, 1.0), prior=(1, 1, 1, 1, 4), shifts=(0, 0, 0.2, -0.2, 0)),
        Reliability(**WITH_SHIFTS),  # its extremes clip: the sum over hypotheses itself
    ],
)
def test_the_per_cell_likelihoods_match_the_sum_over_hypotheses(reliability: Reliability) -> None:
    rng = np.random.default_rng(9)
    grid = small_grid()
    motion = motion_model(grid, RandomWalk(radius=0.6, stay=0.3))
    belief = TrustBelief.start(grid, motion, None, reliability)
    m = HumanErrorModel().p_yes(rng.random((3, ROWS, COLS)))
    belief = belief.hear(m[0], True).predict().hear(m[1], False)
    local = belief.joint / np.where(belief.p > 0.0, belief.p, 1.0)
    expected = np.einsum("krc,knrc->nrc", local, belief.reliability.p_yes(m))
    feasible = grid.feasible
    assert np.allclose(belief.answer_p_yes(m)[:, feasible], expected[:, feasible], rtol=1e-12)


@pytest.mark.parametrize("reliability", [Reliability(), Reliability(**WITH_SHIFTS)])
def test_what_answers_at_known_cells_teach(reliability: Reliability) -> None:
    """Reliability.posterior against a plain loop over the hypotheses, and against the joint filter
    when it knows the robber's cell (all its mass on one cell, no motion between the answers)."""
    rng = np.random.default_rng(11)
    grid = small_grid()
    motion = motion_model(grid, RandomWalk(radius=0.6, stay=0.3))
    cell = (2, 3)
    at_cell = np.zeros((ROWS, COLS))
    at_cell[cell] = 1.0
    belief = TrustBelief.start(grid, motion, at_cell, reliability)
    m, answers = [], []
    for _ in range(7):
        model_p_yes = 0.1 + 0.85 * rng.random((ROWS, COLS))
        answer = bool(rng.random() < 0.5)
        belief = belief.hear(model_p_yes, answer)
        m.append(model_p_yes[cell])
        answers.append(answer)
    loop = []
    for c, d, w in zip(reliability.levels, reliability.shifts or (), reliability.weights, strict=True):
        for m_i, yes in zip(m, answers, strict=True):
            p = min(max(0.5 + c * (m_i - 0.5) + d, 0.0), 1.0)
            w *= p if yes else 1.0 - p
        loop.append(w)
    expected = np.asarray(loop) / sum(loop)
    posterior = reliability.posterior(np.asarray(m), np.asarray(answers))
    assert np.allclose(posterior, expected, rtol=1e-10, atol=1e-15)
    assert np.allclose(posterior, belief.weights, rtol=1e-6, atol=1e-12)
    with pytest.raises(ValueError):
        reliability.posterior(np.asarray(m), np.asarray(answers[:-1]))


def test_the_guard_as_the_model_reads_it() -> None:
    """fitted_accuracy on answers in the exact proportions of a guard half as sure as the model
    (c = 0.5: P(yes) 0.3 where m = 0.1, 0.725 where m = 0.95) finds its accuracy 1/2 + 0.5 * 0.85 / 2;
    on a liar's answers (yes where m = 0.1, no where m = 0.95) the most hostile level, to the clip."""
    human = HumanErrorModel()
    m = np.array([0.1] * 100 + [0.95] * 40)
    half_sure = np.array([True] * 30 + [False] * 70 + [True] * 29 + [False] * 11)
    step = 2.0 / (human.hit_rate - human.false_alarm_rate) / 400 * 0.85 / 2  # one grid level's accuracy
    assert fitted_accuracy(human, m, half_sure) == pytest.approx(0.7125, abs=step)
    liar = m < 0.5
    assert fitted_accuracy(human, m, liar) == pytest.approx(0.5 * (0.0 + 1.0 - 0.97), abs=1e-3)
    with pytest.raises(ValueError):
        fitted_accuracy(human, m[:0], liar[:0])
