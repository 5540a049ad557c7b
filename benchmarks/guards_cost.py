"""A question with a cost, to guards the filter learns to distrust: seeded Fleming searches in which the
decision VOI (in seconds of search saved; the default scheduler when it was measured) asks only when a
question's value exceeds COST, with the filter learning the guard's reliability and not. Per profile,
how often the cop asks (the share of question periods with a question, before and after AFTER steps) and
the steps to capture: a question to a guard the filter has learned not to trust is worth less, so the
cop stops asking a coin or a liar, and goes on asking a guard who answers as modelled."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.guards import capture_steps, episode_head, guarded_settings
from sim.environments.episode import Episode
from sim.sweeps.runner import Backend, episode, run_sweep

COST = 0.5  # seconds of search saved: about a tenth of a first question's value
STEPS = 400
SEEDS = 40
AFTER = 25  # steps: about five answers, when the learned reliability has moved
GUARDS = ("model", "careless", "coin", "liar")


@dataclass(frozen=True)
class CostJob:
    """One search: a guard profile, the learning on or off, one seed, the question cost."""

    guard: str
    learn: bool
    seed: int
    steps: int
    cost: float


def cost_episode(job: CostJob) -> dict:
    """One job's search with its question cost: the sweep's row (the steps at which the cop asked)."""
    env = episode(guarded_settings(job.steps, job.guard, job.learn, job.cost))
    assert isinstance(env, Episode)  # the Fleming search
    result = env.run(job.seed)
    period = env.question_period
    return {
        **episode_head(job, result),
        "period": period,
        "asked_at": [q.step for q in result.questions],
    }


def asked_share(rows: list[dict], start: int, stop: int | None = None) -> float | None:
    """The share of question periods from step `start` (to `stop`, or the episode's end) in which the
    cop asked, over the episodes that lasted to `start`; None when none did."""
    asked = periods = 0
    for r in rows:
        end = r["steps"] if stop is None else min(stop, r["steps"])
        slots = [s for s in range(0, end, r["period"]) if s >= start]
        periods += len(slots)
        asked += sum(1 for s in r["asked_at"] if start <= s < end)
    return round(asked / periods, 4) if periods else None


def summarise(rows: list[dict], limit: int) -> dict:
    """Per learning setting and profile: the mean steps (an uncaptured episode counts `limit`), the
    questions per episode, and the share of periods asked before and after AFTER steps."""
    out: dict = {}
    for learn, key in ((True, "learning"), (False, "no_learning")):
        table = {}
        for name in GUARDS:
            mine = [r for r in rows if r["guard"] == name and r["learn"] == learn]
            if not mine:
                continue
            steps = [limit if s is None else s for s in capture_steps(mine)]
            table[name] = {
                "episodes": len(mine),
                "mean_steps_censored": round(float(np.mean(steps)), 2),
                "questions_per_episode": round(float(np.mean([len(r["asked_at"]) for r in mine])), 2),
                "asked_share_before": asked_share(mine, 0, AFTER),
                "asked_share_after": asked_share(mine, AFTER),
                "episodes_past": sum(1 for r in mine if r["steps"] > AFTER),
            }
        out[key] = table
    return out


def run(
    quick: bool = False,
    seeds: int | None = None,
    first_seed: int = 0,
    backend: Backend | None = None,
    results: Path | None = None,
) -> dict:
    """Seeds first_seed .. first_seed + seeds - 1, each guard of GUARDS with the learning on and off."""
    seeds = seeds or (2 if quick else SEEDS)
    steps = 60 if quick else STEPS
    jobs = [
        CostJob(name, learn, seed, steps, COST)
        for seed in range(first_seed, first_seed + seeds)
        for name in GUARDS
        for learn in (True, False)
    ]
    rows = run_sweep(
        cost_episode, jobs, backend, results=results, settings={"benchmark": "guards_cost", "steps": steps}
    )
    return {
        "seeds": seeds,
        "first_seed": first_seed,
        "steps": steps,
        "question_cost_s": COST,
        "after_step": AFTER,
        **summarise(rows, steps),
        "episodes": rows,
    }


def table(figures: dict) -> list[str]:
    """The Markdown rows of docs/guards.md: per guard, with the learning on and off, the share of
    question periods asked before and after AFTER steps (episodes past it) and the mean steps."""
    after = figures["after_step"]
    rows = [
        f"| guard | asked before step {after}, learning | no learning | after it, learning | no learning "
        "| mean steps, learning | no learning |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, on in figures["learning"].items():
        off = figures["no_learning"][name]
        rows.append(
            f"| {name} | {on['asked_share_before']:.3f} | {off['asked_share_before']:.3f} "
            f"| {on['asked_share_after']:.3f} ({on['episodes_past']}) "
            f"| {off['asked_share_after']:.3f} ({off['episodes_past']}) "
            f"| {on['mean_steps_censored']:.1f} | {off['mean_steps_censored']:.1f} |"
        )
    return rows
