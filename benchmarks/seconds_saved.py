"""Predicted against actual seconds saved: the seconds a question scheduler says an answer saves, against the
seconds the search actually lost when that question was not asked.

For each seed the episode runs once as it is (each decision's value, the predicted seconds, recorded)
and once per early decision k with that one question left unasked (the period goes without one; every
other decision is the scheduler's own). The actual seconds saved by the question of decision k are
the capture time without it less the capture time with it (both counted to the step budget when the
robber is not caught). A single pair is noisy (the robber's route and every later answer differ once
the runs part), so the figures are means over decisions binned by their predicted seconds.

The depth-1 decision VOI predicts against a cop that never hears another answer; the look-ahead
against one that hears the next period's best question: the look-ahead's counterfactual is the one
measured here (one question left out, the later ones asked).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.search import parse_schedulers, row_settings
from planning.questions.interface import Decision, Scheduler
from sim.sweeps.runner import Backend, episode, run_sweep
from sim.sweeps.statistics import bootstrap_interval, steps_to_capture

ROWS = ("decision 68 swift", "lookahead 68 swift")
SKIPPED = 3  # the first decisions of each episode left out, one at a time
SEEDS = 40
FIRST_SEED = 100  # tuning seeds: a measurement of the teachers, chosen on no report seed
STEPS = 400
BINS = 4


@dataclass(frozen=True)
class SkipJob:
    """One episode of a row: `skip` is the decision left unasked (-1: none)."""

    row: str
    seed: int
    skip: int


class Skipping:
    """The scheduler, but its decision number `skip` (from 0) asks nothing."""

    def __init__(self, inner: Scheduler, skip: int) -> None:
        self.inner, self.skip, self.calls = inner, skip, 0

    def reset(self, rng: np.random.Generator) -> None:
        self.inner.reset(rng)
        self.calls = 0

    def select(self, belief: np.ndarray) -> Decision | None:
        decision = self.inner.select(belief)
        self.calls += 1
        return None if self.calls - 1 == self.skip else decision


def _episode(job: SkipJob) -> dict:
    env = episode(row_settings(job.row, STEPS))
    inner = env.scheduler
    env.scheduler = Skipping(inner, job.skip)
    try:
        result = env.run(job.seed)
    finally:
        env.scheduler = inner
    asked = [q for q in result.questions if q.step < SKIPPED * env.question_period]
    return {
        "row": job.row,
        "seed": job.seed,
        "skip": job.skip,
        "capture_s": (steps_to_capture(vars(result)) or STEPS) * result.dt_s,  # uncaught: the budget
        "predicted_s": [None if not math.isfinite(q.voi) else q.voi for q in asked],
        "asked_steps": [q.step for q in asked],
        "question_period": env.question_period,
    }


def pairs(rows: list[dict]) -> list[dict]:
    """Per (row, seed, decision k): the predicted seconds of the question asked at k in the run as it
    is, and the seconds actually saved (the run without it less the run with it)."""
    whole = {(r["row"], r["seed"]): r for r in rows if r["skip"] < 0}
    out = []
    for r in rows:
        base = whole.get((r["row"], r["seed"]))
        if r["skip"] < 0 or base is None:
            continue
        step = r["skip"] * base["question_period"]
        if step not in base["asked_steps"]:
            continue  # the search ended before decision k, or asked nothing there
        predicted = base["predicted_s"][base["asked_steps"].index(step)]
        if predicted is None:
            continue
        saved = r["capture_s"] - base["capture_s"]
        out.append(
            {
                "row": r["row"],
                "seed": r["seed"],
                "decision": r["skip"],
                "predicted_s": predicted,
                "saved_s": saved,
            }
        )
    return out


def calibration(found: list[dict], row: str) -> dict:
    """One row's pairs binned by predicted seconds (quantile bins): per bin the mean predicted and the
    mean saved with its bootstrap interval; overall the means and the correlation."""
    mine = [p for p in found if p["row"] == row]
    if not mine:
        return {"pairs": 0}
    predicted = np.array([p["predicted_s"] for p in mine])
    saved = np.array([p["saved_s"] for p in mine])
    edges = np.quantile(predicted, np.linspace(0.0, 1.0, BINS + 1))
    which = np.clip(np.searchsorted(edges, predicted, side="right") - 1, 0, BINS - 1)
    bins = []
    for b in range(BINS):
        inside = which == b
        if not inside.any():
            continue
        interval = bootstrap_interval(list(saved[inside]), np.mean)
        bins.append(
            {
                "pairs": int(inside.sum()),
                "predicted_s": round(float(predicted[inside].mean()), 2),
                "saved_s": round(float(saved[inside].mean()), 2),
                "saved_ci95": None if interval is None else [round(v, 2) for v in interval],
            }
        )
    r = float(np.corrcoef(predicted, saved)[0, 1]) if len(mine) > 2 and predicted.std() > 0 else None
    return {
        "pairs": len(mine),
        "mean_predicted_s": round(float(predicted.mean()), 2),
        "mean_saved_s": round(float(saved.mean()), 2),
        "correlation": None if r is None else round(r, 3),
        "bins": bins,
    }


def plot(figures: dict, path: Path) -> None:
    """Predicted against actual seconds saved, one line of binned means per row, with their intervals."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sim.outputs.plots import save_figure

    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    top = 1.0
    for row, entry in figures["rows"].items():
        bins = entry.get("bins", [])
        if not bins:
            continue
        x = [b["predicted_s"] for b in bins]
        y = [b["saved_s"] for b in bins]
        low = [b["saved_s"] - (b["saved_ci95"] or [b["saved_s"]] * 2)[0] for b in bins]
        high = [(b["saved_ci95"] or [b["saved_s"]] * 2)[1] - b["saved_s"] for b in bins]
        ax.errorbar(x, y, yerr=[low, high], marker="o", capsize=3, label=row)
        top = max(top, *x)
    ax.plot([0, top], [0, top], color="grey", linestyle=":", label="as predicted")
    ax.axhline(0.0, color="black", linewidth=0.5)
    ax.set_xlabel("predicted seconds saved by the question")
    ax.set_ylabel("seconds lost without it (mean of the bin)")
    ax.set_title(f"Seeds {figures['seeds'][0]}-{figures['seeds'][1]}, the first {SKIPPED} questions")
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=120)


def run(
    quick: bool = False,
    seeds: int | None = None,
    schedulers: str | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
    first_seed: int | None = None,
    figure: Path | None = None,
) -> dict:
    """`seeds` seeds from `first_seed` (default: the tuning seeds 100-139) per row (`schedulers`:
    rows of the search table valued in seconds; default ROWS); with `figure`, the plot drawn there."""
    names = parse_schedulers(schedulers or ",".join(ROWS))
    count = seeds or (2 if quick else SEEDS)
    first = FIRST_SEED if first_seed is None else first_seed
    jobs = [SkipJob(n, s, k) for s in range(first, first + count) for n in names for k in range(-1, SKIPPED)]
    rows = run_sweep(_episode, jobs, backend, results=results, settings={"benchmark": "seconds_saved"})
    found = pairs(rows)
    figures = {
        "seeds": [first, first + count - 1],
        "skipped_decisions": SKIPPED,
        "rows": {n: calibration(found, n) for n in names},
        "pairs": found,
    }
    if figure is not None:
        plot(figures, figure)
        figures["plot"] = str(figure)
    return figures
