"""Stage 5, the closed loop: runs with the CNN (policy and reward), both AMDPs, the mass and uncertainty
heuristics, exact VOI and random schedulers on the scene's rates, the same seeds for each; mean entropy
and MAP error with 95 % intervals over seeds, and scheduler against scheduler seed by seed."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.environments.settings import EpisodeSettings
from sim.experiments.design import DEPTH, PAIRS
from sim.experiments.study import Study
from sim.sweeps.runner import episode

Curves = dict[str, dict[str, np.ndarray]]  # scheduler -> entropy / map_error -> (seeds, steps)


@dataclass(frozen=True)
class LoopJob:
    scene: str
    seed: int
    name: str  # the row of the results (design.SCHEDULERS)
    scheduler: str
    model: str | None
    steps: int


def closed_loop(job: LoopJob) -> dict[str, np.ndarray | float]:
    """One closed-loop run on the scene's rates: entropy and MAP error per step, and the scheduler's
    time per decision (ms)."""
    settings = EpisodeSettings(steps=job.steps, scheduler=job.scheduler, voi_depth=DEPTH, model=job.model)
    env = episode(settings, job.scene)
    env.reset(job.seed)
    spent = []
    while not env.done:
        belief = env.observation().belief
        started = time.perf_counter()
        decision = env.scheduler.select(belief)
        spent.append(time.perf_counter() - started)
        for _ in env.period(decision):
            pass
    result = env.result()
    return {
        "entropy": np.asarray(result.entropy),
        "map_error": np.asarray(result.map_error_m),
        "decision_ms": 1e3 * float(np.median(spent)),
    }


def interval(values: Sequence[float]) -> dict[str, float | list[float]]:
    """Mean and its 95 % t interval over independent runs (seeds)."""
    from scipy import stats

    x = np.asarray(values, dtype=np.float64)
    mean = float(x.mean())
    if len(x) < 2:
        return {"mean": mean, "ci95": [mean, mean], "n": len(x)}
    half = float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    return {"mean": mean, "ci95": [mean - half, mean + half], "n": len(x)}


def schedulers(study: Study) -> tuple[dict, Curves]:
    """Every scheduler's runs on seeds 0, 1, ...: the summary per scheduler and the curves per seed."""
    s = study.sizes
    rows = {
        "cnn_policy": ("cnn", str(study.work / "gridworld_policy.pt")),
        "cnn_reward": ("cnn", str(study.work / "gridworld_reward.pt")),
        "amdp": ("amdp", str(study.work / "gridworld_amdp.npz")),
        "amdp_mass": ("amdp", str(study.work / "gridworld_amdp_mass.npz")),
        "most_mass": ("most-mass", None),
        "uncertain": ("uncertain", None),
        "exact": ("exact", None),
        "random": ("random", None),
    }
    for name, (_, model) in list(rows.items()):  # a network the work folder lacks: its row left out
        if name == "cnn_reward" and model is not None and not Path(model).is_file():
            study.log(f"closed loop: no {model}, the {name} row is left out")
            del rows[name]
    jobs = [
        LoopJob(study.scene, seed, name, scheduler, model, s.loop_steps)
        for name, (scheduler, model) in rows.items()
        for seed in range(s.loop_seeds)
    ]
    runs = study.sweep(closed_loop, jobs, "closed loop")
    by_name: dict[str, list[dict]] = {name: [] for name in rows}
    for job, run in zip(jobs, runs, strict=True):
        by_name[job.name].append(run)
    curves = {
        name: {k: np.stack([r[k] for r in rs]) for k in ("entropy", "map_error")}
        for name, rs in by_name.items()
    }
    out = {}
    for name, rs in by_name.items():
        out[name] = {
            "mean_entropy": interval([float(np.mean(r["entropy"])) for r in rs]),
            "mean_map_error": interval([float(np.mean(r["map_error"])) for r in rs]),
            "decision_ms": float(np.median([r["decision_ms"] for r in rs])),
        }
    return out, curves


def paired(curves: Curves) -> dict:
    """Scheduler against scheduler on the same seeds (the same target walk): the per-seed
    difference of the mean entropy and MAP error, its 95 % interval, the difference relative
    to the second scheduler's mean, the seeds where the first is lower (`wins`) and higher
    (`losses`), and the two-sided sign test's p of those counts (ties left out)."""
    from scipy import stats

    out = {}
    for a, b in (pair for pair in PAIRS if set(pair) <= set(curves)):
        row = {}
        for key in ("entropy", "map_error"):
            first, second = curves[a][key].mean(axis=1), curves[b][key].mean(axis=1)
            diff = interval(first - second)
            row[key] = {"difference": diff, "relative": float((first - second).mean() / second.mean())}
            wins, losses = int((first < second).sum()), int((first > second).sum())
            row[key] |= {"wins": wins, "losses": losses}
            tried = wins + losses
            row[key]["sign_test_p"] = float(stats.binomtest(wins, tried).pvalue) if tried else 1.0
        out[f"{a} - {b}"] = row
    return out
