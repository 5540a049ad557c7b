"""Predicted against actual seconds saved: the pairs made from runs with one question left out, and their
binned means, on a hand-made set of runs; the wrapper that leaves one decision unasked."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.seconds_saved import Skipping, calibration, pairs
from planning.questions.interface import Decision


def run(seed: int, skip: int, capture_s: float, predicted: list[float | None] | None = None) -> dict:
    steps = [0, 5, 10][: len(predicted or [])]
    return {
        "row": "decision 68 swift",
        "seed": seed,
        "skip": skip,
        "capture_s": capture_s,
        "predicted_s": predicted or [],
        "asked_steps": steps,
        "question_period": 5,
    }


def test_each_left_out_question_pairs_its_prediction_with_the_seconds_lost() -> None:
    rows = [
        run(0, -1, 20.0, [4.0, 2.0, None]),
        run(0, 0, 26.0),  # without the first question: 6 s later
        run(0, 1, 19.0),  # without the second: 1 s sooner (the run parted, a luckier route)
        run(0, 2, 25.0),  # the third had no value recorded: no pair
        run(1, -1, 30.0, [1.0]),
        run(1, 0, 31.0),
        run(1, 1, 30.0),  # the search asked no second question: no pair
    ]
    found = pairs(rows)
    assert [(p["seed"], p["decision"], p["predicted_s"], p["saved_s"]) for p in found] == [
        (0, 0, 4.0, 6.0),
        (0, 1, 2.0, -1.0),
        (1, 0, 1.0, 1.0),
    ]
    entry = calibration(found, "decision 68 swift")
    assert entry["pairs"] == 3 and entry["mean_predicted_s"] == pytest.approx(7 / 3, abs=0.01)
    assert entry["mean_saved_s"] == pytest.approx(2.0)
    assert sum(b["pairs"] for b in entry["bins"]) == 3
    assert entry["correlation"] == pytest.approx(float(np.corrcoef([4, 2, 1], [6, -1, 1])[0, 1]), abs=1e-3)
    assert calibration(found, "lookahead 68 swift") == {"pairs": 0}


def test_the_wrapper_leaves_exactly_one_decision_unasked() -> None:
    class Always:
        def reset(self, rng: np.random.Generator) -> None:
            pass

        def select(self, belief: np.ndarray) -> Decision | None:
            return "asked"  # type: ignore[return-value]

    skipping = Skipping(Always(), 1)
    skipping.reset(np.random.default_rng(0))
    assert [skipping.select(np.zeros(1)) for _ in range(4)] == ["asked", None, "asked", "asked"]
    skipping.reset(np.random.default_rng(0))  # a new episode counts from its first decision again
    assert skipping.select(np.zeros(1)) == "asked" and skipping.select(np.zeros(1)) is None
