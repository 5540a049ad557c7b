"""Statistics of a sweep's captures: bootstrap intervals per scheduler, and seed-paired sign tests.

A capture step counts steps from 1 (a capture in the first step takes 1 step); None is an episode
that ended uncaptured. Intervals are seeded percentile bootstraps over episodes (the episode is the
independent unit), so the same sweep gives the same interval; an uncaptured episode is worse than any
capture when two schedulers are compared on one seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from scipy import stats

BOOTSTRAP_SEED = 2016
RESAMPLES = 10_000
LEVEL = 0.95


def steps_to_capture(row: Mapping[str, Any]) -> int | None:
    """An episode row's capture step counted from 1 (its `capture_step` is the index of the capture's
    step), None when it ended uncaptured: the count every table of captures uses."""
    return row["capture_step"] + 1 if row["captured"] else None


def bootstrap_interval(
    values: Sequence[float],
    statistic: Callable[..., np.ndarray],
    *,
    seed: int = BOOTSTRAP_SEED,
    resamples: int = RESAMPLES,
    level: float = LEVEL,
) -> tuple[float, float] | None:
    """The `level` percentile bootstrap interval of `statistic` (vectorised, taking `axis`) over
    `values`; None for fewer than two values. Identical values give the degenerate interval."""
    data = np.asarray(values, dtype=np.float64)
    if data.size < 2:
        return None
    if np.all(data == data[0]):
        value = float(statistic(data, axis=-1))
        return value, value
    result = stats.bootstrap(
        (data,),
        statistic,
        n_resamples=resamples,
        confidence_level=level,
        method="percentile",
        vectorized=True,
        rng=np.random.default_rng(seed),
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def _rounded(interval: tuple[float, float] | None, digits: int) -> list[float] | None:
    return None if interval is None else [round(interval[0], digits), round(interval[1], digits)]


def capture_statistics(capture_steps: Sequence[int | None]) -> dict:
    """Capture rate (all episodes) and the mean and median capture step (captured episodes), each
    with its 95% bootstrap interval; `capture_steps` as given, in seed order."""
    if not capture_steps:
        raise ValueError("no episodes")
    caught = [s for s in capture_steps if s is not None]
    indicator = [0.0 if s is None else 1.0 for s in capture_steps]
    return {
        "episodes": len(capture_steps),
        "capture_rate": round(len(caught) / len(capture_steps), 3),
        "capture_rate_ci95": _rounded(bootstrap_interval(indicator, np.mean), 3),
        "mean_capture_step": round(float(np.mean(caught)), 2) if caught else None,
        "mean_capture_step_ci95": _rounded(bootstrap_interval(caught, np.mean), 2),
        "median_capture_step": round(float(np.median(caught)), 2) if caught else None,
        "median_capture_step_ci95": _rounded(bootstrap_interval(caught, np.median), 2),
        "capture_steps": list(capture_steps),
    }


def detectable(differences: Sequence[float], level: float = LEVEL) -> dict:
    """What a seed-paired comparison with this spread can show. Over per-seed differences (one row's
    capture step minus the other's): their mean and standard deviation (the paired s.d.), the
    half-width of the normal `level` interval of the mean on these seeds (the smallest mean
    difference whose interval clears zero here), and the seeds a mean difference of this size would
    need for its interval to clear zero, the s.d. held (None for a mean of zero). Normal
    approximation: the tables' bootstrap intervals come out within a few tenths of a step of it."""
    d = np.asarray(differences, dtype=np.float64)
    if d.size < 2:
        raise ValueError("the spread of paired differences needs at least two seeds")
    z = float(stats.norm.ppf(0.5 + level / 2.0))
    mean, sd = float(d.mean()), float(d.std(ddof=1))
    return {
        "seeds": int(d.size),
        "mean_difference": mean,
        "paired_sd": sd,
        "half_width": z * sd / math.sqrt(d.size),
        "seeds_to_clear": math.ceil((z * sd / abs(mean)) ** 2) if mean != 0.0 else None,
    }


def _cost(step: int | None) -> float:
    return math.inf if step is None else float(step)


def paired_comparison(first: Sequence[int | None], second: Sequence[int | None]) -> dict:
    """Seed by seed (the same robber start and route): `wins` where the first scheduler captured
    sooner, `losses` later, `ties` the same step (or neither captured), and the two-sided sign
    test's p-value over the untied seeds (1.0 when all tie); over the seeds both captured, the mean
    of the first's capture step minus the second's, with its bootstrap interval (paired)."""
    if len(first) != len(second):
        raise ValueError(f"paired comparison needs the same seeds: {len(first)} against {len(second)}")
    wins = sum(_cost(a) < _cost(b) for a, b in zip(first, second, strict=True))
    losses = sum(_cost(a) > _cost(b) for a, b in zip(first, second, strict=True))
    untied = wins + losses
    p = float(stats.binomtest(wins, untied, 0.5).pvalue) if untied else 1.0
    both = [a - b for a, b in zip(first, second, strict=True) if a is not None and b is not None]
    return {
        "seeds": len(first),
        "wins": wins,
        "losses": losses,
        "ties": len(first) - untied,
        "sign_test_p": p,
        "both_captured": len(both),
        "mean_difference": round(float(np.mean(both)), 2) if both else None,
        "mean_difference_ci95": _rounded(bootstrap_interval(both, np.mean), 2),
    }
