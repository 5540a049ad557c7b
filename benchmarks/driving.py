"""The cop's driving, tried on tuning seeds: the default questions (`decision`, the 68) with each variant of
the navigator's speeds and the goal chooser's settings, seed-paired against the steady moves.

This is how the swift moves (sim.environments.settings.MOVES) were chosen: on tuning seeds 100-139,
never on the seeds the tables report."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from benchmarks.search import capture_steps
from sim.environments.settings import EpisodeSettings
from sim.sweeps.runner import Backend, episode, run_sweep
from sim.sweeps.statistics import capture_statistics, paired_comparison

FIRST_SEED = 100
SEEDS = 40
STEPS = 400
BASE = "steady"
# name -> (navigator fields, goal chooser fields) laid over the defaults
VARIANTS: dict[str, tuple[dict[str, float], dict[str, float]]] = {
    "steady": ({}, {}),
    "cruise 0.5": ({"cruise_speed": 0.5}, {}),
    "swift": ({"cruise_speed": 0.5, "corner_speed": 0.25}, {}),
    "cruise 0.5, corner 0.35": ({"cruise_speed": 0.5, "corner_speed": 0.35}, {}),
    "swift, corner accel 1.2": ({"cruise_speed": 0.5, "corner_speed": 0.25, "corner_accel": 1.2}, {}),
    "swift, switch 1.1": ({"cruise_speed": 0.5, "corner_speed": 0.25}, {"switch_ratio": 1.1}),
    "swift, travel 3 m": ({"cruise_speed": 0.5, "corner_speed": 0.25}, {"travel_scale": 3.0}),
}


@dataclass(frozen=True)
class DriveJob:
    variant: str
    seed: int


def settings_of(variant: str) -> EpisodeSettings:
    navigator, search = VARIANTS[variant]
    base = EpisodeSettings(steps=STEPS, scheduler="decision", questions="testbed", moves="steady")
    return dataclasses.replace(
        base,
        navigator=dataclasses.replace(base.navigator, **navigator),
        search=dataclasses.replace(base.search, **search),  # type: ignore[arg-type]
    )


def _episode(job: DriveJob) -> dict:
    env = episode(settings_of(job.variant))
    result = env.run(job.seed)
    return {
        "scheduler": job.variant,
        "seed": job.seed,
        "captured": result.captured,
        "capture_step": result.capture_step,
        "collisions": result.collisions,
    }


def run(
    quick: bool = False,
    seeds: int | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
    first_seed: int | None = None,
) -> dict:
    """Every variant on `seeds` seeds from `first_seed` (default: tuning seeds 100-139)."""
    count = seeds or (2 if quick else SEEDS)
    first = FIRST_SEED if first_seed is None else first_seed
    jobs = [DriveJob(v, s) for s in range(first, first + count) for v in VARIANTS]
    rows = run_sweep(
        _episode, jobs, backend, results=results, settings={"benchmark": "driving", "steps": STEPS}
    )
    steps = {v: [r for r in rows if r["scheduler"] == v] for v in VARIANTS}
    captured = {v: capture_steps(rows, v) for v in VARIANTS}
    variants = {}
    for v in VARIANTS:
        entry = capture_statistics(captured[v])
        entry["settings"] = {"navigator": VARIANTS[v][0], "search": VARIANTS[v][1]}
        entry["collisions"] = int(sum(r["collisions"] for r in steps[v]))
        if v != BASE:
            entry["vs_steady"] = paired_comparison(captured[v], captured[BASE])
        variants[v] = entry
    return {"seeds": [first, first + count - 1], "steps": STEPS, "questions": "testbed", "variants": variants}
