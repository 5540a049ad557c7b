"""Search quality: seeded Fleming episodes per scheduler; capture rate and time to capture."""

from __future__ import annotations

import numpy as np

from sim.settings import EpisodeSettings
from sim.workers import episode, run_all

# Table rows: name -> (scheduler, horizon T).
VARIANTS: dict[str, tuple[str, int]] = {
    "exact": ("exact", 1),
    "exact T=2": ("exact", 2),
    "exact T=3": ("exact", 3),
    "cnn T=1": ("cnn", 1),
    "cnn T=3": ("cnn", 3),
    "random": ("random", 1),
    "none": ("none", 1),
}
STEPS = 400


def _episode(job: tuple[str, int, int]) -> dict:
    variant, seed, steps = job
    scheduler, depth = VARIANTS[variant]
    env = episode(EpisodeSettings(steps=steps, scheduler=scheduler, voi_depth=depth))
    result = env.run(seed)
    return {
        "scheduler": variant,
        "seed": seed,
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


# Seed-paired comparisons (same robber start and route): how often the first catches it sooner.
PAIRS = (
    ("exact", "random"),
    ("exact", "none"),
    ("cnn T=3", "exact T=3"),
    ("cnn T=3", "exact"),
    ("cnn T=1", "exact"),
)


def run(quick: bool = False, episodes: int | None = None) -> dict:
    episodes = episodes or (4 if quick else 40)
    steps = 100 if quick else STEPS
    jobs = [(name, seed, steps) for seed in range(episodes) for name in VARIANTS]
    rows = run_all(_episode, jobs)
    table = summarise(rows, steps)
    figures: dict = {"episodes_per_scheduler": episodes, "steps": steps, "table": table}
    exact = table["exact"]["mean_steps_to_capture_censored"]
    figures["exact_vs_none_reduction"] = round(
        1.0 - exact / table["none"]["mean_steps_to_capture_censored"], 3
    )
    figures["exact_vs_random_reduction"] = round(
        1.0 - exact / table["random"]["mean_steps_to_capture_censored"], 3
    )
    by = {(r["scheduler"], r["seed"]): r["capture_step"] if r["captured"] else steps for r in rows}
    for a, b in PAIRS:
        figures[f"{a} sooner than {b}"] = sum(by[a, k] < by[b, k] for k in range(episodes))
        figures[f"{a} later than {b}"] = sum(by[a, k] > by[b, k] for k in range(episodes))
    figures["episodes"] = rows
    return figures
