"""The search statistics against hand computations: the sign test, the paired counts with uncaptured
episodes, capture figures, and the bootstrap interval against the exact bootstrap distribution."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from benchmarks.search import capture_steps, parse_schedulers, statistics
from sim.sweeps.statistics import (
    bootstrap_interval,
    capture_statistics,
    detectable,
    paired_comparison,
    steps_to_capture,
)
from world.cli import UsageError


def test_sign_test_against_the_binomial_by_hand() -> None:
    # 8 wins, 2 losses, 3 ties: p = 2 * (C(10,8) + C(10,9) + C(10,10)) / 2^10 = 2 * 56 / 1024.
    first = [1] * 8 + [9] * 2 + [5] * 3
    second = [2] * 8 + [3] * 2 + [5] * 3
    out = paired_comparison(first, second)
    assert (out["wins"], out["losses"], out["ties"], out["seeds"]) == (8, 2, 3, 13)
    assert out["sign_test_p"] == pytest.approx(112 / 1024, rel=1e-12)
    assert paired_comparison(second, first)["sign_test_p"] == pytest.approx(112 / 1024, rel=1e-12)
    # The mean of first - second over the 13 seeds: (8 * (1 - 2) + 2 * (9 - 3) + 3 * 0) / 13.
    assert out["both_captured"] == 13 and out["mean_difference"] == round(4 / 13, 2)
    lo, hi = out["mean_difference_ci95"]
    assert -1.0 <= lo < out["mean_difference"] < hi <= 6.0
    same = paired_comparison([3, 4], [3, 4])
    assert (same["wins"], same["losses"], same["ties"], same["sign_test_p"]) == (0, 0, 2, 1.0)
    assert same["mean_difference"] == 0.0 and same["mean_difference_ci95"] == [0.0, 0.0]


def test_what_a_paired_comparison_can_show_by_hand() -> None:
    # differences -3, -1, 1, -5: mean -2, squares about it 1 + 1 + 9 + 9 = 20, s.d. sqrt(20 / 3)
    got = detectable([-3.0, -1.0, 1.0, -5.0])
    sd = math.sqrt(20.0 / 3.0)
    z = 1.959964
    assert got["seeds"] == 4 and got["mean_difference"] == -2.0
    assert got["paired_sd"] == pytest.approx(sd)
    assert got["half_width"] == pytest.approx(z * sd / math.sqrt(4), rel=1e-6)  # 2.53 > |mean|: holds zero
    assert got["seeds_to_clear"] == math.ceil((z * sd / abs(-2.0)) ** 2) == 7  # (z sd / |mean|)^2 = 6.4
    assert detectable([1.0, -1.0])["seeds_to_clear"] is None  # a mean of zero clears at no size
    with pytest.raises(ValueError, match="at least two"):
        detectable([1.0])


def test_the_normal_half_width_is_near_the_bootstrap_one_at_a_hundred_seeds() -> None:
    """The docs read `detectable` beside the tables' bootstrap intervals: on 100 seeds of a spread like
    the search's (s.d. about 19 steps, a heavy tail) the two half-widths agree to within a tenth."""
    rng = np.random.default_rng(3)
    d = np.round(rng.standard_t(4, size=100) * 14.0 - 1.5)
    low, high = bootstrap_interval(d, np.mean)  # type: ignore[misc]
    assert detectable(d)["half_width"] == pytest.approx((high - low) / 2.0, rel=0.1)


def test_an_uncaptured_episode_loses_to_any_capture_and_ties_another() -> None:
    out = paired_comparison([None, 400, None, 7], [399, None, None, 7])
    assert (out["wins"], out["losses"], out["ties"]) == (1, 1, 2)
    assert out["both_captured"] == 1 and out["mean_difference"] == 0.0 and out["mean_difference_ci95"] is None
    assert out["sign_test_p"] == 1.0  # one win, one loss: P(X <= 1 or X >= 1) under Bin(2, 1/2)
    with pytest.raises(ValueError, match="same seeds"):
        paired_comparison([1], [1, 2])


def test_a_capture_step_counts_steps_from_one_and_an_uncaptured_episode_has_none() -> None:
    assert steps_to_capture({"capture_step": 0, "captured": True}) == 1  # caught in the first step
    assert steps_to_capture({"capture_step": 41, "captured": True}) == 42
    assert steps_to_capture({"capture_step": None, "captured": False}) is None


def test_capture_statistics_by_hand() -> None:
    out = capture_statistics([3, None, 5, 4])
    assert out["episodes"] == 4 and out["capture_rate"] == 0.75
    assert out["mean_capture_step"] == 4.0 and out["median_capture_step"] == 4.0
    assert out["capture_steps"] == [3, None, 5, 4]
    lo, hi = out["mean_capture_step_ci95"]
    assert 3.0 <= lo <= 4.0 <= hi <= 5.0
    lo, hi = out["capture_rate_ci95"]
    assert 0.0 <= lo < 0.75 < hi <= 1.0
    caught_all = capture_statistics([10, 10, 10])
    assert caught_all["capture_rate_ci95"] == [1.0, 1.0] and caught_all["mean_capture_step_ci95"] == [
        10.0,
        10.0,
    ]
    none_caught = capture_statistics([None, None])
    assert none_caught["capture_rate"] == 0.0 and none_caught["mean_capture_step"] is None
    assert none_caught["mean_capture_step_ci95"] is None and none_caught["capture_rate_ci95"] == [0.0, 0.0]


def _exact_percentiles(data: list[float], statistic, level: float = 0.95) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """The percentile interval of the exact bootstrap distribution: every one of the n^n ordered
    resamples, equally likely (a plain loop)."""
    values = sorted(float(statistic(np.array(r))) for r in itertools.product(data, repeat=len(data)))
    tail = (1 - level) / 2
    return values[math.floor(tail * len(values))], values[math.ceil((1 - tail) * len(values)) - 1]


@pytest.mark.parametrize(
    ("data", "statistic"),
    [
        ([1.0, 2.0, 6.0], np.mean),
        ([1.0, 2.0, 3.0, 10.0, 4.0], np.mean),
        ([1.0, 2.0, 3.0, 10.0, 4.0], np.median),
    ],
    ids=["mean-3", "mean-5", "median-5"],
)
def test_bootstrap_interval_against_the_exact_bootstrap_distribution(data: list[float], statistic) -> None:  # type: ignore[no-untyped-def]
    lo, hi = _exact_percentiles(data, statistic)
    interval = bootstrap_interval(data, statistic, resamples=40_000)
    assert interval is not None
    spread = max(data) - min(data)
    assert interval[0] == pytest.approx(lo, abs=0.03 * spread) and interval[1] == pytest.approx(
        hi, abs=0.03 * spread
    )
    assert bootstrap_interval(data, statistic, resamples=40_000) == interval  # seeded
    if data == [1.0, 2.0, 6.0]:
        assert interval == (1.0, 6.0)  # each extreme has probability 1/27 > 2.5 %
    assert bootstrap_interval([5.0], np.mean) is None


def test_search_statistics_of_rows() -> None:
    rows = [
        {"scheduler": "none", "seed": 1, "captured": False, "capture_step": None},
        {"scheduler": "none", "seed": 0, "captured": True, "capture_step": 9},
        {"scheduler": "cnn T=3", "seed": 0, "captured": True, "capture_step": 4},
        {"scheduler": "cnn T=3", "seed": 1, "captured": True, "capture_step": 30},
    ]
    assert capture_steps(rows, "none") == [10, None]  # in seed order, counted from 1
    per, paired = statistics(rows, ["cnn T=3", "none"])
    assert per["cnn T=3"]["capture_steps"] == [5, 31] and per["none"]["capture_rate"] == 0.5
    pair = paired["cnn T=3 vs none"]
    assert (pair["first"], pair["second"], pair["wins"], pair["losses"], pair["ties"]) == (
        "cnn T=3",
        "none",
        2,
        0,
        0,
    )
    assert pair["sign_test_p"] == 0.5 and pair["both_captured"] == 1 and pair["mean_difference"] == -5.0
    assert parse_schedulers("none, cnn T=3") == ["cnn T=3", "none"]
    assert parse_schedulers("none,oracle,default") == ["default", "oracle", "none"]
    with pytest.raises(UsageError, match="unknown 'psychic'"):
        parse_schedulers("none,psychic")


def test_search_rows_against_the_oracle_and_the_best_baseline() -> None:
    def row(name: str, seed: int, step: int | None, ms: tuple[float, ...] = ()) -> dict:
        return {
            "scheduler": name,
            "seed": seed,
            "captured": step is not None,
            "capture_step": step,
            "decision_ms": list(ms),
        }

    rows = [
        row("oracle", 0, 1), row("oracle", 1, 3),  # capture steps 2, 4: mean 3
        row("decision", 0, 5, (1.0, 3.0)), row("decision", 1, 7, (2.0,)),  # 6, 8: mean 7
        row("uncertain", 0, 8), row("uncertain", 1, 10),  # 9, 11: mean 10
        row("random", 0, 11), row("random", 1, 13),  # 12, 14: mean 13
        row("none", 0, 20), row("none", 1, None),
    ]  # fmt: skip
    per, _ = statistics(rows, ["oracle", "decision", "uncertain", "random", "none"])
    entry = per["decision"]
    assert entry["ratio_to_oracle"] == round(7 / 3, 3) and per["oracle"]["ratio_to_oracle"] == 1.0
    assert entry["decision_ms"] == {"decisions": 3, "median": 2.0, "p95": 2.9, "max": 3.0}
    assert per["none"]["decision_ms"]["decisions"] == 0
    assert entry["vs_best_baseline"]["second"] == "uncertain"  # random's mean is 13
    assert entry["vs_best_baseline"]["mean_difference"] == -3.0
    assert entry["vs_none"]["wins"] == 2 and entry["vs_none"]["both_captured"] == 1
    assert "vs_best_baseline" not in per["uncertain"]  # no comparison with itself


def test_share_of_gap_and_the_seeds_that_beat_the_oracle_on_a_hand_table() -> None:
    from benchmarks.search import oracle_beaten_on, share_of_gap

    def row(name: str, seed: int, step: int | None) -> dict:
        return {"scheduler": name, "seed": seed, "captured": step is not None, "capture_step": step}

    rows = [
        row("oracle", 0, 3), row("oracle", 1, 5),  # steps 4, 6
        row("clairvoyant", 0, 5), row("clairvoyant", 1, 7),  # 6, 8: mean 7
        row("decision", 0, 2), row("decision", 1, 21),  # 3 (sooner than the oracle's 4), 22: mean 12.5
        row("none", 0, 20), row("none", 1, 22),  # 21, 23: mean 22
    ]  # fmt: skip
    names = ["oracle", "clairvoyant", "decision", "none"]
    per, _ = statistics(rows, names)
    assert share_of_gap(per, "decision") == round((22 - 12.5) / (22 - 7), 3)
    assert share_of_gap(per, "none") == 0.0 and share_of_gap(per, "clairvoyant") == 1.0
    assert per["decision"]["share_of_gap"] == share_of_gap(per, "decision")
    assert oracle_beaten_on(rows, names) == [{"seed": 0, "oracle": 4, "sooner": {"decision": 3}}]
    missed = [*rows[:-1], row("none", 1, None)]  # a row that misses a robber has no comparable mean
    assert share_of_gap(statistics(missed, names)[0], "decision") is None


def test_the_oracles_approach_says_which_part_of_the_capture_rule_it_missed() -> None:
    from benchmarks.search import oracle_beaten_on, why_not_yet

    # per step: the robber's distance (m), its bearing off the cop's heading (deg), detected
    approach = {"capture_range_m": 1.0, "half_view_deg": 28.5, "steps": [
        [3.0, 0.0, True], [1.01, -5.0, True], [0.9, 36.0, False], [0.8, 10.0, False], [0.7, 2.0, True],
    ]}  # fmt: skip
    assert why_not_yet(approach, 2)["missed"] == "range"  # type: ignore[index]
    assert why_not_yet(approach, 3)["missed"] == "view"  # type: ignore[index]
    assert why_not_yet(approach, 4) == {
        "step": 4, "distance_m": 0.8, "bearing_deg": 10.0, "detected": False, "missed": "detection"
    }  # fmt: skip
    assert why_not_yet(approach, 6) is None and why_not_yet(None, 2) is None
    rows = [
        {"scheduler": "oracle", "seed": 7, "captured": True, "capture_step": 4, "approach": approach},
        {"scheduler": "decision", "seed": 7, "captured": True, "capture_step": 2},  # step 3: sooner
        {"scheduler": "random", "seed": 7, "captured": True, "capture_step": 1},  # step 2: soonest
    ]
    (entry,) = oracle_beaten_on(rows, ["oracle", "decision", "random"])
    assert entry["sooner"] == {"decision": 3, "random": 2}
    assert entry["oracle_then"]["step"] == 2 and entry["oracle_then"]["missed"] == "range"


@pytest.mark.slow
def test_a_row_run_alone_merges_into_the_figures_of_one_run() -> None:
    """The 100-seed search table split into two runs of different rows: merged, every figure (the
    paired comparisons across the two runs included) is that of the run that held them all."""
    import json
    from pathlib import Path

    from benchmarks.search import merge

    whole = json.loads((Path(__file__).resolve().parent.parent / "docs/benchmarks/search.json").read_text())
    names = list(whole["schedulers"])
    alone = names[1::3]
    runs = []
    for part in (alone, [n for n in names if n not in alone]):
        run = dict(whole, schedulers={n: whole["schedulers"][n] for n in part})
        run["episodes"] = [r for r in whole["episodes"] if r["scheduler"] in part]
        runs.append(run)
    assert merge(runs) == whole
    with pytest.raises(ValueError, match="same row"):
        merge([whole, runs[0]])
    with pytest.raises(ValueError, match="same seeds and steps"):
        merge([runs[0], dict(runs[1], steps=100)])
