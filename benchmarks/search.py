"""Search quality: seeded Fleming episodes per scheduler; capture rate and time to capture, with 95%
bootstrap intervals, and seed-paired comparisons (wins, losses, ties, sign test) between schedulers."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np

from sim.environments.settings import EpisodeSettings
from sim.sweeps.runner import Backend, episode, run_sweep
from sim.sweeps.statistics import BOOTSTRAP_SEED, LEVEL, RESAMPLES, capture_statistics, paired_comparison
from world.cli import UsageError

# Table rows: name -> (scheduler, horizon T). "cnn T=3" is the scenario's default scheduler.
VARIANTS: dict[str, tuple[str, int]] = {
    "exact": ("exact", 1),
    "exact T=2": ("exact", 2),
    "exact T=3": ("exact", 3),
    "cnn T=1": ("cnn", 1),
    "cnn T=3": ("cnn", 3),
    "random": ("random", 1),
    "none": ("none", 1),
}
DEFAULT = "cnn T=3"
# Run unless --schedulers says otherwise; exact T=3 (about 1.4 s a decision) only when named.
DEFAULT_SCHEDULERS = ("exact", "exact T=2", "cnn T=1", "cnn T=3", "random", "none")
STEPS = 400
SEEDS = 100


@dataclass(frozen=True)
class SearchJob:
    """One search episode: a table row's scheduler on one seed."""

    variant: str
    seed: int
    steps: int


def _episode(job: SearchJob) -> dict:
    scheduler, depth = VARIANTS[job.variant]
    env = episode(EpisodeSettings(steps=job.steps, scheduler=scheduler, voi_depth=depth))
    result = env.run(job.seed)
    return {
        "scheduler": job.variant,
        "seed": job.seed,
        "captured": result.captured,
        "capture_step": result.capture_step,
        "steps": result.steps,
        "mean_entropy": float(np.mean(result.entropy)),
        "mean_map_error_m": float(np.mean(result.map_error_m)),
        "questions": len(result.questions),
        "collisions": result.collisions,
    }


def summarise(rows: list[dict], steps: int) -> dict:
    """Per scheduler: capture rate, mean capture step (captured episodes), mean time to capture with
    uncaptured episodes counted at the step budget (with its standard error), mean entropy and MAP
    error over all steps run. Steps are counted from 1: a capture in the first step takes 1 step."""
    table = {}
    order = list(VARIANTS)
    for name in sorted({r["scheduler"] for r in rows}, key=order.index):
        mine = [r for r in rows if r["scheduler"] == name]
        caught = [r["capture_step"] + 1 for r in mine if r["captured"]]
        censored = [r["capture_step"] + 1 if r["captured"] else steps for r in mine]
        table[name] = {
            "episodes": len(mine),
            "capture_rate": round(len(caught) / len(mine), 3),
            "mean_capture_step": round(float(np.mean(caught)), 1) if caught else None,
            "mean_steps_to_capture_censored": round(float(np.mean(censored)), 1),
            "median_steps_to_capture_censored": round(float(np.median(censored)), 1),
            "sem_steps_to_capture": round(float(np.std(censored, ddof=1) / np.sqrt(len(mine))), 1)
            if len(mine) > 1
            else None,
            "mean_entropy": round(float(np.mean([r["mean_entropy"] for r in mine])), 3),
            "mean_map_error_m": round(float(np.mean([r["mean_map_error_m"] for r in mine])), 3),
            "questions_per_episode": round(float(np.mean([r["questions"] for r in mine])), 1),
            "collisions": int(sum(r["collisions"] for r in mine)),
        }
    return table


def capture_steps(rows: list[dict], name: str) -> list[int | None]:
    """One scheduler's capture steps (from 1; None when not captured), in seed order."""
    mine = sorted((r for r in rows if r["scheduler"] == name), key=lambda r: r["seed"])
    return [r["capture_step"] + 1 if r["captured"] else None for r in mine]


def statistics(rows: list[dict], names: list[str]) -> tuple[dict, dict]:
    """Per scheduler its capture statistics with bootstrap intervals; per pair of schedulers (the
    earlier in the table first) the seed-paired comparison."""
    steps = {name: capture_steps(rows, name) for name in names}
    per = {name: capture_statistics(steps[name]) for name in names}
    paired = {f"{a} vs {b}": {"first": a, "second": b, **paired_comparison(steps[a], steps[b])} for a, b in
              combinations(names, 2)}  # fmt: skip
    return per, paired


def parse_schedulers(text: str | None) -> list[str]:
    """The table rows `--schedulers` names (comma-separated), in table order."""
    if text is None:
        return list(DEFAULT_SCHEDULERS)
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in VARIANTS]
    if not names or unknown:
        raise UsageError(
            f"--schedulers: unknown {', '.join(repr(n) for n in unknown) or '(none given)'}; "
            f"known: {', '.join(VARIANTS)}"
        )
    return sorted(set(names), key=list(VARIANTS).index)


# Seed-paired comparisons kept under their old keys: how often the first catches it sooner.
PAIRS = (
    ("exact", "random"),
    ("exact", "none"),
    ("cnn T=3", "exact T=3"),
    ("cnn T=3", "exact"),
    ("cnn T=1", "exact"),
)


def _legacy(table: dict, rows: list[dict], seeds: int, steps: int) -> dict:
    """The figures of the earlier table: reductions against exact T=1 and sooner/later counts."""
    figures: dict = {}
    mean = {name: entry["mean_steps_to_capture_censored"] for name, entry in table.items()}
    for a, b in (("exact", "none"), ("exact", "random"), (DEFAULT, "none")):
        if a in mean and b in mean:
            figures[f"{a}_vs_{b}_reduction".replace(" ", "_").replace("=", "")] = round(
                1 - mean[a] / mean[b], 3
            )
    by = {(r["scheduler"], r["seed"]): r["capture_step"] if r["captured"] else steps for r in rows}
    for a, b in PAIRS:
        if a in table and b in table:
            figures[f"{a} sooner than {b}"] = sum(by[a, k] < by[b, k] for k in range(seeds))
            figures[f"{a} later than {b}"] = sum(by[a, k] > by[b, k] for k in range(seeds))
    return figures


def run(
    quick: bool = False,
    episodes: int | None = None,
    seeds: int | None = None,
    schedulers: str | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
) -> dict:
    """`seeds` (or its old name `episodes`) seeded episodes per scheduler, seeds 0 .. seeds-1."""
    names = parse_schedulers(schedulers)
    seeds = seeds or episodes or (4 if quick else SEEDS)
    steps = 100 if quick else STEPS
    jobs = [SearchJob(name, seed, steps) for seed in range(seeds) for name in names]
    rows = run_sweep(
        _episode, jobs, backend, results=results, settings={"benchmark": "search", "steps": steps}
    )
    table = summarise(rows, steps)
    per, paired = statistics(rows, names)
    figures: dict = {
        "seeds": seeds,
        "episodes_per_scheduler": seeds,
        "steps": steps,
        "default_scheduler": DEFAULT,
        "bootstrap": {"level": LEVEL, "method": "percentile", "resamples": RESAMPLES, "seed": BOOTSTRAP_SEED},
        "schedulers": per,
        "paired": paired,
        "table": table,
    }
    figures.update(_legacy(table, rows, seeds, steps))
    figures["episodes"] = rows
    return figures
