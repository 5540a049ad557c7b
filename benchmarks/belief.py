"""Belief consistency: over seeded Fleming episodes, how often the robber's true cell lies inside the
belief's 50% and 90% highest-density regions, and the mean log probability of the true cell; over
all steps, by bins of steps, and before and after the capture (while the cop searches, and while it
follows the robber at close range)."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from estimation.calibration import coverage, randomised_level, reliability, true_cell, truth_log_p
from sim.environments.settings import EpisodeSettings
from sim.environments.task import StepRecord
from sim.sweeps.runner import Backend, episode, run_sweep

SCHEDULERS = ("exact", "none")  # the default (exact VOI, depth 1) and the lone robot
STEPS = 200
EPISODES = 20
BINS = ((0, 10), (10, 30), (30, 100), (100, 200))
NOMINALS = np.linspace(0.0, 1.0, 21)


@dataclass(frozen=True)
class BeliefJob:
    """One calibration episode: a scheduler (exact VOI at depth 1, or none) on one seed."""

    scheduler: str
    seed: int
    steps: int
    questions: str = "paper"  # the scene's question set (the paper's 16: docs/benchmarks/belief_*.json)


def _episode(job: BeliefJob) -> dict:
    """One episode's per-step randomised truth levels, log p(true cell) and MAP errors."""
    scheduler, seed, steps = job.scheduler, job.seed, job.steps
    settings = EpisodeSettings(  # the steady moves, as every belief JSON in docs/benchmarks was measured
        steps=steps,
        scheduler=scheduler,
        voi_depth=1,
        continue_after_capture=True,
        questions=job.questions,
        moves="steady",
    )
    env = episode(settings)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 2016]))  # ties only; one per episode
    levels: list[float] = []
    log_p: list[float] = []

    def on_step(record: StepRecord) -> None:
        cell = true_cell(env.grid, record.robber_pose[:2])
        levels.append(randomised_level(record.belief, cell, rng))
        log_p.append(truth_log_p(record.belief, cell))

    result = env.run(seed, on_step)
    return {
        "scheduler": scheduler,
        "seed": seed,
        "levels": levels,
        "log_p": log_p,
        "map_error_m": list(result.map_error_m),
        "capture_step": result.capture_step,  # index of the step of the capture, or None
        "feasible_cells": int(env.grid.feasible.sum()),
    }


def _summary(levels: np.ndarray, log_p: np.ndarray) -> dict:
    """Coverage and log score of (episodes, steps) arrays, with standard errors over episodes (steps
    of one episode are strongly correlated, so the episode is the independent unit)."""
    n = levels.shape[0]

    def se(per_episode: np.ndarray) -> float:
        return round(float(np.std(per_episode, ddof=1) / np.sqrt(n)), 4) if n > 1 else float("nan")

    return {
        "coverage": {
            "50": round(coverage(levels.ravel(), 0.5), 4),
            "90": round(coverage(levels.ravel(), 0.9), 4),
        },
        "coverage_se": {"50": se(np.mean(levels < 0.5, axis=1)), "90": se(np.mean(levels < 0.9, axis=1))},
        "log_score": round(float(np.mean(log_p)), 3),
        "log_score_se": se(np.mean(log_p, axis=1)),
        "steps": int(levels.size),
    }


def capture_split(rows: list[dict]) -> dict[str, dict[str, float]]:
    """Coverage of the steps before the capture (a step's index below the capture step's; every step
    of an episode without a capture) and from the capture on, all episodes pooled; and the steps of
    each part."""
    parts: dict[str, list[float]] = {"before": [], "after": []}
    for r in rows:
        cut = len(r["levels"]) if r["capture_step"] is None else r["capture_step"]
        parts["before"] += r["levels"][:cut]
        parts["after"] += r["levels"][cut:]

    def cover(levels: list[float]) -> dict[str, float]:
        return {"50": round(coverage(levels, 0.5), 4), "90": round(coverage(levels, 0.9), 4)}

    return {
        "coverage_before_capture": cover(parts["before"]),
        "coverage_after_capture": cover(parts["after"]),
        "steps_by_capture": {"before": len(parts["before"]), "after": len(parts["after"])},
    }


def summarise(rows: list[dict], steps: int) -> dict:
    """Per scheduler: overall and per-bin coverage and log score, MAP error, the reliability curve."""
    out = {}
    for name in SCHEDULERS:
        mine = [r for r in rows if r["scheduler"] == name]
        levels = np.array([r["levels"] for r in mine])  # (episodes, steps)
        log_p = np.array([r["log_p"] for r in mine])
        entry = _summary(levels, log_p)
        entry["uniform_log_score"] = round(-math.log(mine[0]["feasible_cells"]), 3)
        entry["map_error_m"] = round(float(np.mean([r["map_error_m"] for r in mine])), 3)
        entry["episodes"] = len(mine)
        by_steps, se_by_steps, log_by_steps = {}, {}, {}
        for lo, hi in BINS:
            if lo >= steps:
                continue
            part = _summary(levels[:, lo:hi], log_p[:, lo:hi])
            by_steps[f"{lo}-{hi}"] = part["coverage"]
            se_by_steps[f"{lo}-{hi}"] = part["coverage_se"]
            log_by_steps[f"{lo}-{hi}"] = part["log_score"]
        entry["coverage_by_steps"] = by_steps
        entry["coverage_se_by_steps"] = se_by_steps
        entry["log_score_by_steps"] = log_by_steps
        entry.update(capture_split(mine))
        entry["reliability"] = [round(float(v), 4) for v in reliability(levels.ravel(), NOMINALS)]
        out[name] = entry
    return out


def plot(table: dict, path: Path) -> None:
    """The reliability diagram: nominal level vs the fraction of steps whose truth lies inside it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sim.outputs.plots import save_figure

    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.plot([0, 1], [0, 1], color="0.6", linestyle="--", label="calibrated")
    for name, entry in table.items():
        ax.plot(NOMINALS, entry["reliability"], marker="o", markersize=3, label=name)
    ax.set_xlabel("nominal level of the highest-density region")
    ax.set_ylabel("fraction of steps with the robber inside")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.legend(loc="upper left")
    ax.set_title("Belief reliability (Fleming)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def run(
    quick: bool = False,
    episodes: int | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
    questions: str = "paper",
    figure: Path | None = None,
) -> dict:
    """The belief's calibration on closed-loop episodes; with `figure`, the reliability diagram drawn
    there (docs/reliability.png is the one docs/estimation.md shows)."""
    episodes = episodes or (2 if quick else EPISODES)
    steps = 40 if quick else STEPS
    jobs = [BeliefJob(name, seed, steps, questions) for seed in range(episodes) for name in SCHEDULERS]
    settings = {"benchmark": "belief", "steps": steps} | (
        {} if questions == "paper" else {"questions": questions}
    )
    rows = run_sweep(_episode, jobs, backend, results=results, settings=settings)
    table = summarise(rows, steps)
    if figure is not None:
        plot(table, figure)
        print(f"reliability diagram: {figure}", file=sys.stderr)
    figures: dict = {
        "episodes": episodes,
        "steps_per_episode": steps,
        "questions": questions,
        "schedulers": table,
    }
    default = table[SCHEDULERS[0]]
    figures.update({k: default[k] for k in ("coverage", "coverage_by_steps", "log_score")})
    figures.update(
        {k: default[k] for k in ("coverage_before_capture", "coverage_after_capture", "steps_by_capture")}
    )
    figures.update({k: default[k] for k in ("uniform_log_score", "map_error_m", "steps")})
    return figures
