"""Search quality: seeded Fleming episodes per scheduler; capture rate and time to capture, with 95%
bootstrap intervals, each row's mean as a ratio to the perfect-information reference (`oracle`) and
its share of the gap from the lone robot (`none`) to the clairvoyant question asker that it closes,
the scheduler's decision time, and seed-paired comparisons (wins, losses, ties, sign test, the paired
mean difference with its interval) against the lone robot and the best cheap baseline. The seeds on
which any row catches the robber sooner than the oracle are listed (`oracle_beaten_on`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np

from planning.problems.capture import PlanSettings
from planning.registry import scheduler_label, spec
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.environments.task import StepRecord
from sim.sweeps.runner import Backend, episode, run_sweep
from sim.sweeps.statistics import (
    BOOTSTRAP_SEED,
    LEVEL,
    RESAMPLES,
    capture_statistics,
    paired_comparison,
    steps_to_capture,
)
from world.cli import UsageError

# Table rows: name -> (scheduler, horizon T); None: the scenario's default (what python -m sim.run uses).
# A row named '... 68' asks the testbed's 68 questions, '... swift' drives the swift moves; the default
# row and the references take the scenario's question set and moves, every other row the paper's 16
# and the steady moves (the rows as they were first measured).
VARIANTS: dict[str, tuple[str | None, int | None]] = {
    "default": (None, None),
    "oracle": ("oracle", 1),
    "all-questions": ("all-questions", 1),
    "clairvoyant": ("clairvoyant", 1),
    "cnn-decision 68 swift": ("cnn-decision", 1),
    "lookahead 68 swift": ("lookahead", 1),
    "decision 68 swift": ("decision", 1),
    "opening 68 swift": ("opening", 1),
    "localize 68 swift": ("localize", 1),
    "localize 68": ("localize", 1),
    "lookahead 68": ("lookahead", 1),
    "plan": ("plan", 1),
    "decision": ("decision", 1),
    "decision-goal": ("decision-goal", 1),
    "exact": ("exact", 1),
    "exact T=2": ("exact", 2),
    "exact T=3": ("exact", 3),
    "cnn T=1": ("cnn", 1),
    "cnn T=3": ("cnn", 3),
    "cnn-decision": ("cnn-decision", 1),
    "uncertain": ("uncertain", 1),
    "likely-room": ("likely-room", 1),
    "most-mass": ("most-mass", 1),
    "random": ("random", 1),
    "none": ("none", 1),
    "decision 68": ("decision", 1),
    "exact 68": ("exact", 1),
    "cnn T=1 68": ("cnn", 1),
    "cnn T=2 68": ("cnn", 2),
    "uncertain 68": ("uncertain", 1),
    "likely-room 68": ("likely-room", 1),
    "random 68": ("random", 1),
}
SWIFT_ROWS = " swift"  # a row named so drives the swift moves (sim.run --moves swift)
TESTBED_ROWS = " 68"  # a row named so asks the testbed's 68 questions (sim.run --questions testbed)
# The plan row searches a fixed number of simulations, not a wall-time budget, so it reproduces on
# any machine (its decision times are still measured).
PLAN_SETTINGS = PlanSettings(budget_s=None, simulations=500)
DEFAULT = "default"
REFERENCE = "oracle"  # the limit: a cop that knows where the robber is and drives to intercept it
CEILING = "clairvoyant"  # the best of one question a period: share_of_gap is measured up to it
LONE = "none"  # the lone robot: share_of_gap is measured from it
# cheap schedulers to beat, with either question set
BASELINES = ("random", "uncertain", "likely-room", "most-mass", "uncertain 68", "likely-room 68", "random 68")
# Run unless --schedulers says otherwise; exact T=3 (about 1.4 s a decision) only when named.
DEFAULT_SCHEDULERS = (
    "default", "oracle", "decision", "cnn-decision", "cnn T=1", "uncertain", "likely-room", "random", "none"
)  # fmt: skip
STEPS = 400
SEEDS = 100


@dataclass(frozen=True)
class SearchJob:
    """One search episode: a table row's scheduler on one seed."""

    variant: str
    seed: int
    steps: int


def row_questions(name: str) -> str | None:
    """The question set a row asks: the testbed's 68 for a row named '... 68', the scenario's default
    for the default row and the references (the testbed's 68 in Fleming, since they catch sooner:
    "decision 68" against "decision"), else the paper's 16."""
    if _scenario_row(name):
        return None
    return "testbed" if name.removesuffix(SWIFT_ROWS).endswith(TESTBED_ROWS) else "paper"


def row_moves(name: str) -> str | None:
    """How a row's cop drives: the scenario's moves for the default row and the references, swift for a
    row named '... swift', else the steady moves every other row was first measured with."""
    if _scenario_row(name):
        return None
    return "swift" if name.endswith(SWIFT_ROWS) else "steady"


def _scenario_row(name: str) -> bool:
    """The default row and the references take the scenario's settings."""
    scheduler = VARIANTS[name][0]
    return name == DEFAULT or (scheduler is not None and spec(scheduler).reference)


def row_settings(name: str, steps: int) -> EpisodeSettings:
    """The episode settings of a table row: its scheduler and depth, question set and moves, the plan
    row's fixed simulation count."""
    scheduler, depth = VARIANTS[name]
    return EpisodeSettings(
        steps=steps,
        scheduler=scheduler,
        voi_depth=depth,
        plan=PLAN_SETTINGS,
        questions=row_questions(name),
        moves=row_moves(name),
    )


def _episode(job: SearchJob) -> dict:
    env = episode(row_settings(job.variant, job.steps))
    approach: list[list] = []
    result = env.run(job.seed, on_step=_approach_of(approach) if job.variant == REFERENCE else None)
    row = {
        "decision_ms": [round(t * 1000.0, 3) for t in env.decision_s],
        "scheduler": job.variant,
        "seed": job.seed,
        "captured": result.captured,
        "capture_step": result.capture_step,
        "steps": result.steps,
        "mean_entropy": float(np.mean(result.entropy)),
        "mean_map_error_m": float(np.mean(result.map_error_m)),
        "questions": len(result.questions),
        "collisions": result.collisions,
        "scheduler_used": env.scheduler_name,
        "horizon": env.voi_depth,
        "moves": getattr(env, "moves", None),
    }
    if job.variant == REFERENCE and isinstance(env, Episode):
        row["approach"] = {
            "capture_range_m": env.settings.capture_range,
            "half_view_deg": round(math.degrees(env.camera.model.geometry.hfov) / 2.0, 2),
            "steps": approach,
        }
    return row


def _approach_of(approach: list[list]) -> Callable[[StepRecord], None]:
    """An on_step that appends, at every step, the robber's distance from the cop (m), its bearing
    off the cop's heading (degrees) and whether the camera detected it: what decides a capture."""

    def record(step: StepRecord) -> None:
        assert step.cop_pose is not None  # the search episode always has a cop
        (cx, cy, heading), (rx, ry, _) = step.cop_pose, step.robber_pose
        bearing = math.degrees(math.remainder(math.atan2(ry - cy, rx - cx) - heading, 2.0 * math.pi))
        approach.append([round(math.hypot(rx - cx, ry - cy), 3), round(bearing, 1), step.detection.detected])

    return record


def why_not_yet(approach: dict | None, step: int) -> dict | None:
    """Where the oracle's cop stood at a step (from 1) on which another row caught the robber (its
    episode's `approach`): the robber's distance and bearing, and which part of the capture rule the
    oracle missed there; None for a run that did not record its approach."""
    if not approach or not 1 <= step <= len(approach["steps"]):
        return None
    distance, bearing, detected = approach["steps"][step - 1]
    if distance > approach["capture_range_m"]:
        missed = "range"  # farther than the capture range
    elif abs(bearing) > approach["half_view_deg"]:
        missed = "view"  # within range, outside the camera's view
    else:
        missed = "detection"  # within range and view: occluded, or the detector missed it
    return {
        "step": step, "distance_m": distance, "bearing_deg": bearing, "detected": detected, "missed": missed
    }  # fmt: skip


def summarise(rows: list[dict], steps: int) -> dict:
    """Per scheduler: capture rate, mean capture step (captured episodes), mean time to capture with
    uncaptured episodes counted at the step budget (with its standard error), mean entropy and MAP
    error over all steps run. Steps are counted from 1: a capture in the first step takes 1 step."""
    table = {}
    order = list(VARIANTS)
    for name in sorted({r["scheduler"] for r in rows}, key=order.index):
        mine = [r for r in rows if r["scheduler"] == name]
        caught = [s for s in map(steps_to_capture, mine) if s is not None]
        censored = [steps if s is None else s for s in map(steps_to_capture, mine)]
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
    return [steps_to_capture(r) for r in mine]


def default_scheduler(rows: list[dict]) -> str | None:
    """What the `default` row ran: the main command's scheduler and its horizon."""
    for r in rows:
        if r["scheduler"] == DEFAULT:
            return scheduler_label(r["scheduler_used"], r["horizon"])
    return None


def decision_times(rows: list[dict], name: str) -> dict:
    """One scheduler's decision times over all its episodes: median, 95th percentile and maximum (ms)."""
    times = [t for r in rows if r["scheduler"] == name for t in r.get("decision_ms", [])]
    if not times:
        return {"decisions": 0, "median": None, "p95": None, "max": None}
    return {
        "decisions": len(times),
        "median": round(float(np.median(times)), 3),
        "p95": round(float(np.percentile(times, 95)), 3),
        "max": round(float(np.max(times)), 3),
    }


def best_baseline(per: dict) -> str | None:
    """The cheap baseline with the lowest mean capture step (uncaptured episodes count as the worst)."""
    ran = [n for n in BASELINES if n in per and per[n]["mean_capture_step"] is not None]
    return min(ran, key=lambda n: (-per[n]["capture_rate"], per[n]["mean_capture_step"]), default=None)


def statistics(rows: list[dict], names: list[str]) -> tuple[dict, dict]:
    """Per scheduler its capture statistics with bootstrap intervals, its decision times, its mean as
    a ratio to the oracle's, and its seed-paired comparison against `none` and against the best cheap
    baseline; per pair of schedulers (the earlier in the table first) the seed-paired comparison."""
    steps = {name: capture_steps(rows, name) for name in names}
    per = {name: capture_statistics(steps[name]) for name in names}
    paired = {f"{a} vs {b}": {"first": a, "second": b, **paired_comparison(steps[a], steps[b])} for a, b in
              combinations(names, 2)}  # fmt: skip
    best = best_baseline(per)
    limit = per.get(REFERENCE, {}).get("mean_capture_step")
    for name, entry in per.items():
        entry["decision_ms"] = decision_times(rows, name)
        mean = entry["mean_capture_step"]
        entry["ratio_to_oracle"] = round(mean / limit, 3) if mean is not None and limit else None
        entry["share_of_gap"] = share_of_gap(per, name)
        for key, other in (("vs_none", "none"), ("vs_best_baseline", best)):
            if other is not None and other in steps and other != name:
                entry[key] = {"second": other, **paired_comparison(steps[name], steps[other])}
    return per, paired


def share_of_gap(per: dict, name: str) -> float | None:
    """(none - row) / (none - clairvoyant) in mean capture step on the same seeds: 0 for the lone
    robot, 1 for the clairvoyant; None unless both references ran and every episode was caught (a
    mean over caught episodes only is not comparable)."""
    rows = [per.get(n) for n in (LONE, CEILING, name)]
    if any(r is None or r["capture_rate"] < 1.0 for r in rows):
        return None
    lone, ceiling, mine = (r["mean_capture_step"] for r in rows)  # type: ignore[index]
    return round((lone - mine) / (lone - ceiling), 3) if lone != ceiling else None


def oracle_beaten_on(rows: list[dict], names: list[str]) -> list[dict]:
    """The seeds on which some row catches the robber sooner than the oracle (or the oracle misses
    and some row catches): each with the oracle's step and the rows that beat it, with theirs."""
    if REFERENCE not in names:
        return []
    steps = {name: steps_by_seed(rows, name) for name in names}
    approaches = {r["seed"]: r.get("approach") for r in rows if r["scheduler"] == REFERENCE}
    beaten = []
    for seed, limit in steps[REFERENCE].items():
        sooner = {}
        for name, s in steps.items():
            mine = s.get(seed)
            if name != REFERENCE and mine is not None and (limit is None or mine < limit):
                sooner[name] = mine
        if sooner:
            entry = {"seed": seed, "oracle": limit, "sooner": sooner}
            why = why_not_yet(approaches.get(seed), min(sooner.values()))
            if why is not None:
                entry["oracle_then"] = why
            beaten.append(entry)
    return beaten


def steps_by_seed(rows: list[dict], name: str) -> dict[int, int | None]:
    """One scheduler's capture steps by seed (from 1; None when not captured)."""
    return {r["seed"]: steps_to_capture(r) for r in rows if r["scheduler"] == name}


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


def run(
    quick: bool = False,
    episodes: int | None = None,
    seeds: int | None = None,
    schedulers: str | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
    first_seed: int = 0,
) -> dict:
    """`seeds` (or its old name `episodes`) seeded episodes per scheduler, seeds first_seed ..
    first_seed + seeds - 1."""
    names = parse_schedulers(schedulers)
    seeds = seeds or episodes or (4 if quick else SEEDS)
    steps = 100 if quick else STEPS
    jobs = [SearchJob(name, seed, steps) for seed in range(first_seed, first_seed + seeds) for name in names]
    rows = run_sweep(
        _episode,
        jobs,
        backend,
        results=results,
        settings=sweep_settings(steps),
    )
    return figures_from(rows, names, seeds, first_seed, steps)


def sweep_settings(steps: int) -> dict:
    """The settings a results folder of this benchmark is kept under; a folder kept before the default
    row asked the scenario's default question set (the paper's 16 then) is refused, not resumed."""
    return {"benchmark": "search", "steps": steps, "default_questions": "scenario"}


def figures_from(rows: list[dict], names: list[str], seeds: int, first_seed: int, steps: int) -> dict:
    """The benchmark's figures from its episodes' rows (`names`: the table rows, in table order)."""
    table = summarise(rows, steps)
    per, paired = statistics(rows, names)
    figures: dict = {
        "seeds": seeds,
        "first_seed": first_seed,
        "episodes_per_scheduler": seeds,
        "steps": steps,
        "default_scheduler": default_scheduler(rows),
        "reference": REFERENCE,
        "best_baseline": best_baseline(per),
        "bootstrap": {"level": LEVEL, "method": "percentile", "resamples": RESAMPLES, "seed": BOOTSTRAP_SEED},
        "schedulers": per,
        "oracle_beaten_on": oracle_beaten_on(rows, names),
        "paired": paired,
        "table": table,
    }
    figures["episodes"] = rows
    return figures


def merge(runs: list[dict]) -> dict:
    """One set of figures from runs of the same seeds and steps with different rows (a row added
    later is run alone, then merged): every paired comparison is recomputed over all the rows.
    ValueError when the runs' seeds or steps differ, or two runs hold the same row."""
    first = runs[0]
    key = (first["seeds"], first["first_seed"], first["steps"])
    if any((r["seeds"], r["first_seed"], r["steps"]) != key for r in runs):
        raise ValueError("only runs of the same seeds and steps can be merged")
    names = [n for r in runs for n in r["schedulers"]]
    if len(set(names)) != len(names):
        raise ValueError("two runs hold the same row")
    order = list(VARIANTS).index
    rows = sorted(
        (row for r in runs for row in r["episodes"]), key=lambda e: (e["seed"], order(e["scheduler"]))
    )
    return figures_from(rows, sorted(names, key=order), *key)


if __name__ == "__main__":
    # python -m benchmarks.search A.json B.json ...: the merged figures of runs with different rows
    import json
    import sys

    print(json.dumps(merge([json.loads(Path(f).read_text()) for f in sys.argv[1:]])))
