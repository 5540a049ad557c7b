"""The evaluation's choice figures (`python -m sim.evaluate`) against hand-computed cases."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from planning.learned.scoreboard import belief_key, first_of_each, most_often_best
from sim.evaluate import choice_figures


def _row(keys: list[str], voi: list, scores: list, mass: list, uncertain: list) -> dict:
    return {
        "belief_keys": keys,
        "voi": np.array(voi),
        "scores": np.array(scores),
        "most_mass": np.array(mass),
        "uncertain": np.array(uncertain),
        "questions": ["q0", "q1", "q2"],
    }


def test_choice_figures_count_each_belief_once_and_score_the_baselines() -> None:
    prior = [0.1, 0.3, 0.0]  # both episodes start from it: one decision, not two
    a = _row(["p", "a"], [prior, [0.5, 0.2, 0.4]], [[0, 1, 0], [0, 0, 1]], [[1, 0, 0], [0, 0, 1]],
             [[0, 1, 0], [1, 0, 0]])  # fmt: skip
    b = _row(["p", "b"], [prior, [0.0, 0.6, 0.2]], [[0, 1, 0], [0, 1, 0]], [[1, 0, 0], [0, 0, 1]],
             [[0, 1, 0], [1, 0, 0]])  # fmt: skip
    f = choice_figures([a, b])
    assert f["decisions"] == 4 and f["unique_decisions"] == 3
    # the network: right on the prior and on b; on a it picks 0.4 of 0.5 (spread 0.5 - 0.2)
    assert math.isclose(f["top1_agreement"], 2 / 3)
    assert math.isclose(f["regret"], 0.2 / 3)
    assert math.isclose(f["normalised_regret"], (1 / 3) / 3)
    assert math.isclose(f["all_decisions"]["top1_agreement"], 3 / 4)  # the prior counted twice
    # constant: q1 is best on the prior and on b (twice), q0 on a (once)
    assert f["constant_question"] == "q1"
    constant = f["baselines"]["constant"]
    assert math.isclose(constant["top1_agreement"], 2 / 3)
    assert math.isclose(constant["regret"], 0.6 / 3)  # a: (0.5 - 0.2) / 0.5
    assert math.isclose(constant["normalised_regret"], 1 / 3)  # a: the worst question
    mass = f["baselines"]["most-mass"]  # q0 on the prior, q2 on a and on b: never the best
    assert mass["top1_agreement"] == 0.0
    assert math.isclose(mass["regret"], (2 / 3 + 0.2 + 2 / 3) / 3)
    assert math.isclose(mass["normalised_regret"], (2 / 3 + 1 / 3 + 2 / 3) / 3)
    uncertain = f["baselines"]["uncertain"]  # q1 on the prior, q0 on a and on b
    assert math.isclose(uncertain["top1_agreement"], 2 / 3)
    assert math.isclose(uncertain["regret"], 1 / 3) and math.isclose(uncertain["normalised_regret"], 1 / 3)


def test_a_belief_key_tells_one_ulp_apart_and_equal_beliefs_together() -> None:
    b = np.random.default_rng(0).dirichlet(np.ones(12)).reshape(3, 4)
    c = b.copy()
    c[1, 2] = np.nextafter(c[1, 2], 1.0)
    assert belief_key(b) == belief_key(b.copy())
    assert belief_key(b) != belief_key(c)
    assert belief_key(b) != belief_key(b.reshape(4, 3))
    assert first_of_each(["x", "y", "x", "z", "y"]).tolist() == [0, 1, 3]


@pytest.mark.parametrize(
    ("voi", "best"),
    [([[1.0, 2.0, 2.0], [0.0, 3.0, 3.0], [5.0, 0.0, 0.0]], 1), ([[1.0, 0.0], [0.0, 1.0]], 0)],
    ids=["most-often", "tie-lowest"],
)
def test_the_constant_question_is_the_one_most_often_best(voi: list, best: int) -> None:
    assert most_often_best(np.array(voi)) == best


@pytest.mark.slow
def test_the_evaluation_json_carries_the_new_keys(tmp_path: Path) -> None:
    from sim.evaluate import main

    out = tmp_path / "e.json"
    assert main(["--trials", "2", "--steps", "12", "--horizon", "1", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    # three question times an episode; both episodes start on the same prior, counted once
    assert report["decisions"] == 6 and 1 <= report["unique_decisions"] <= 5
    assert 0.0 <= report["normalised_regret"] <= 1.0
    assert set(report["baselines"]) == {"constant", "most-mass", "uncertain"}
    for figures in report["baselines"].values():
        assert set(figures) == {"top1_agreement", "regret", "normalised_regret"}
    assert report["constant_question"].startswith("Is the robber")
