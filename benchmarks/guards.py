"""Guards who are not the model: seeded Fleming searches with each simulated guard profile, the filter
learning the guard's reliability and not; the capture step (paired against the lone robot and
against the `model` guard), the calibration of the belief while the cop searches (coverage of the
50% and 90% regions), and the learned reliability against the profile's accuracy, beside what the
same answers teach where the robber's cells are known (the bound on what the filter can learn)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks._timing import median_ms
from estimation.belief import Belief, gaussian_mixture_prior
from estimation.calibration import coverage, randomised_level, true_cell
from estimation.grid import Grid
from estimation.guards import PROFILES
from estimation.motion import motion_model
from estimation.semantic import Dictionary, HumanErrorModel
from estimation.trust import Reliability, TrustBelief, fitted_accuracy
from planning.questions.trust import TrustingScheduler, with_likelihoods
from planning.voi.schedulers import ExactVOIScheduler
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.environments.task import EpisodeResult, StepRecord
from sim.sweeps.runner import Backend, episode, run_sweep
from sim.sweeps.statistics import capture_statistics, paired_comparison, steps_to_capture
from world.scenes import load_scene

STEPS = 400
SEEDS = 40
ANSWERS = 10  # the learned reliability is read once this many answers have reached the filter
LONE = "none"  # the lone robot: no questions at all


@dataclass(frozen=True)
class GuardJob:
    """One search: a guard profile (or the lone robot), the learning on or off, one seed."""

    guard: str
    learn: bool
    seed: int
    steps: int


def guarded_settings(steps: int, guard: str, learn: bool, question_cost: float = 0.0) -> EpisodeSettings:
    """A search asking `guard`: the decision VOI, the paper's 16 questions and the steady moves, as
    docs/benchmarks/guards.json and guards_cost.json were measured (the default then)."""
    return EpisodeSettings(
        steps=steps,
        guard=guard,
        learn_guard=learn,
        scheduler="decision",
        questions="paper",
        moves="steady",
        question_cost=question_cost,
    )


def _settings(job: GuardJob) -> EpisodeSettings:
    if job.guard == LONE:
        return EpisodeSettings(steps=job.steps, scheduler="none", moves="steady")
    return guarded_settings(job.steps, job.guard, job.learn)


def _episode(job: GuardJob) -> dict:
    env = episode(_settings(job))
    assert isinstance(env, Episode)  # the Fleming search
    rng = np.random.default_rng(np.random.SeedSequence([job.seed, 2016]))  # ties only; one per episode
    levels: list[float] = []
    asked_from: list[tuple[int, int]] = []  # the robber's cell before the coming step (its question's)
    heard_m: list[float] = []  # per answer, the model's P(yes) at the robber's cell when asked
    heard_yes: list[bool] = []
    by_text = {q.text: q for q in env.queries}

    def before_step() -> bool:  # `stop` is called before every step: where the robber is when asked
        x, y, _ = env.world.robber_pose()
        asked_from[:] = [true_cell(env.grid, (x, y))]
        return False

    def on_step(record: StepRecord) -> None:
        cell = true_cell(env.grid, record.robber_pose[:2])
        levels.append(randomised_level(record.belief, cell, rng))
        asked = record.question
        if asked is not None and asked.answer is not None:
            heard_m.append(float(by_text[asked.question].p_yes[asked_from[0]]))
            heard_yes.append(asked.answer)

    result = env.run(job.seed, on_step, before_step)
    return {
        **episode_head(job, result),
        "questions": len(result.questions),
        "levels": levels,
        "reliability_after_answers": _after_answers(result.guard_reliability, result.questions, result.steps),
        "reliability_final": float(result.guard_reliability[-1]) if result.guard_reliability else None,
        "known_cells_after_answers": _known_cells(
            env.settings.reliability, env.filter_human, heard_m, heard_yes
        ),
        "answers_model_p_yes": [round(m, 6) for m in heard_m],
        "answers": heard_yes,
    }


def episode_head(job: Any, result: EpisodeResult) -> dict:
    """The first figures of a guard episode's record (`job`: a GuardJob or a guards_cost.CostJob): who
    answered, whether the filter learned, the seed, and how the search ended."""
    return {
        "guard": job.guard,
        "learn": job.learn,
        "seed": job.seed,
        "captured": result.captured,
        "capture_step": result.capture_step,
        "steps": result.steps,
    }


def _after_answers(reliability: tuple[float, ...], questions: tuple, steps: int) -> float | None:
    """The filter's learned reliability at the step the ANSWERS-th answer reached it (None: never)."""
    heard = np.zeros(steps, dtype=int)
    for q in questions:
        applied = q.step if q.answer_step is None else q.answer_step
        if q.answer is not None and applied < steps:
            heard[applied:] += 1
    reached = np.flatnonzero(heard >= ANSWERS)
    return float(reliability[int(reached[0])]) if reached.size else None


def _known_cells(
    reliability: Reliability, human: HumanErrorModel, m: list[float], yes: list[bool]
) -> float | None:
    """The reliability that the first ANSWERS answers teach where the robber's cells are known (the
    filter's hypotheses and prior; Reliability.posterior); None for an episode with fewer answers."""
    if len(m) < ANSWERS:
        return None
    weights = reliability.posterior(np.asarray(m[:ANSWERS]), np.asarray(yes[:ANSWERS]))
    return float(weights @ reliability.accuracies(human))


def _searching(row: dict) -> np.ndarray:
    """The truth levels of the steps before the capture (every step of an episode without one)."""
    cut = row["steps"] if row["capture_step"] is None else row["capture_step"]
    return np.asarray(row["levels"][:cut], dtype=np.float64)


def capture_steps(rows: list[dict]) -> list[int | None]:
    """The episodes' capture steps counted from 1, in seed order (None: not captured)."""
    mine = sorted(rows, key=lambda r: r["seed"])
    return [steps_to_capture(r) for r in mine]


def _row(
    rows: list[dict], lone: list[int | None], model: list[int | None] | None, accuracy: float, limit: int
) -> dict:
    steps = capture_steps(rows)
    caught = [s for s in steps if s is not None]
    levels = np.concatenate([_searching(r) for r in rows])
    after = [r["reliability_after_answers"] for r in rows if r["reliability_after_answers"] is not None]
    final = [r["reliability_final"] for r in rows if r["reliability_final"] is not None]
    entry = {
        "episodes": len(rows),
        "capture_rate": round(len(caught) / len(rows), 3),
        "mean_capture_step": round(float(np.mean(caught)), 2) if caught else None,
        "mean_steps_censored": round(float(np.mean([limit if s is None else s for s in steps])), 2),
        "capture_steps": steps,
        "statistics": capture_statistics(steps),
        "coverage_50": round(coverage(levels, 0.5), 4),
        "coverage_90": round(coverage(levels, 0.9), 4),
        "coverage_steps": int(levels.size),
        "accuracy": round(accuracy, 4),
        "episodes_with_answers": len(after),
        "reliability_after_answers_median": round(float(np.median(after)), 4) if after else None,
        "reliability_error": round(abs(float(np.median(after)) - accuracy), 4) if after else None,
        "reliability_final_median": round(float(np.median(final)), 4) if final else None,
        **_reading(rows, after, accuracy),
        "vs_lone_robot": paired_comparison(steps, lone),
    }
    if model is not None:
        entry["vs_model_guard"] = paired_comparison(steps, model)
    return entry


def _reading(rows: list[dict], after: list[float], accuracy: float) -> dict:
    """What the answers themselves say of the guard, the robber's cells known: the reliability after
    ANSWERS answers (median; Reliability.posterior) and its error against the accuracy, and the
    accuracy of the guard as the filter's model reads it from every answer of these episodes
    (trust.fitted_accuracy) with the learned reliability's error against that."""
    known = [r["known_cells_after_answers"] for r in rows if r.get("known_cells_after_answers") is not None]
    m = [v for r in rows for v in r.get("answers_model_p_yes", [])]
    yes = [v for r in rows for v in r.get("answers", [])]
    model = HumanErrorModel()  # the filter's, as `_settings` leaves it
    by_model = fitted_accuracy(model, np.asarray(m), np.asarray(yes)) if m else None
    learned = float(np.median(after)) if after else None
    median = float(np.median(known)) if known else None
    return {
        "episodes_with_known_cells": len(known),
        "known_cells_after_answers_median": None if median is None else round(median, 4),
        "known_cells_error": None if median is None else round(abs(median - accuracy), 4),
        "accuracy_by_model": None if by_model is None else round(by_model, 4),
        "reliability_error_by_model": (
            None if learned is None or by_model is None else round(abs(learned - by_model), 4)
        ),
    }


def summarise(rows: list[dict], limit: int) -> dict:
    """Per learning setting and profile, the row of figures (see the module docstring); an episode
    not captured counts `limit` steps in `mean_steps_censored`."""
    lone_rows = [r for r in rows if r["guard"] == LONE]
    lone = capture_steps(lone_rows)
    out: dict = {}
    for learn, key in ((True, "profiles"), (False, "no_learning")):
        table: dict = {}
        model_rows = [r for r in rows if r["guard"] == "model" and r["learn"] == learn]
        model = capture_steps(model_rows) if model_rows else None
        for name, profile in PROFILES.items():
            mine = [r for r in rows if r["guard"] == name and r["learn"] == learn]
            if mine:
                table[name] = _row(mine, lone, None if name == "model" else model, profile.accuracy, limit)
        out[key] = table
    caught = [s for s in lone if s is not None]
    levels = np.concatenate([_searching(r) for r in lone_rows])
    out["lone_robot"] = {
        "episodes": len(lone_rows),
        "capture_rate": round(len(caught) / len(lone_rows), 3),
        "mean_capture_step": round(float(np.mean(caught)), 2) if caught else None,
        "capture_steps": lone,
        "coverage_50": round(coverage(levels, 0.5), 4),
        "coverage_90": round(coverage(levels, 0.9), 4),
    }
    return out


def timings(repeats: int = 200) -> dict:
    """Milliseconds (median) of the filter's operations on the Fleming grid, today's (one belief)
    and the learning filter's (the joint over the reliability hypotheses): an update with a
    likelihood (the camera's or an answer's), a motion prediction, the per-cell likelihoods a
    scheduler reads before each decision, and an exact VOI (depth 1) decision without and with them."""
    scene = load_scene("fleming")
    grid = Grid.for_layout(scene.layout)
    motion = motion_model(grid)
    prior = gaussian_mixture_prior(grid, scene.layout.prior or ())
    queries = Dictionary(scene.layout, grid).query_set()
    likelihood = queries[0].likelihood(True)
    plain = Belief.start(grid, motion, prior)
    trust = TrustBelief.start(grid, motion, prior).hear(queries[3].p_yes, False)
    exact = ExactVOIScheduler(queries)
    trusting = TrustingScheduler(exact, queries, lambda: trust.answer_p_yes(queries.p_yes))
    return {
        "hypotheses": len(trust.reliability.levels),
        "update_ms": median_ms(lambda: plain.update(likelihood), repeats),
        "trust_update_ms": median_ms(lambda: trust.update(likelihood), repeats),
        "trust_answer_ms": median_ms(lambda: trust.hear(queries[0].p_yes, True), repeats),
        "predict_ms": median_ms(plain.predict, max(5, repeats // 10)),
        "trust_predict_ms": median_ms(trust.predict, max(5, repeats // 10)),
        "trust_likelihoods_for_a_decision_ms": median_ms(
            lambda: with_likelihoods(queries, trust.answer_p_yes(queries.p_yes)), max(5, repeats // 10)
        ),
        "exact_voi_decision_ms": median_ms(lambda: exact.select(trust.p), max(5, repeats // 10)),
        "exact_voi_decision_trusting_ms": median_ms(lambda: trusting.select(trust.p), max(5, repeats // 10)),
    }


def run(
    quick: bool = False,
    seeds: int | None = None,
    first_seed: int = 0,
    backend: Backend | None = None,
    results: Path | None = None,
) -> dict:
    """Seeds first_seed .. first_seed + seeds - 1, every profile with the learning on and off, and the
    lone robot on the same seeds."""
    seeds = seeds or (2 if quick else SEEDS)
    steps = 60 if quick else STEPS
    jobs: list[GuardJob] = []
    for seed in range(first_seed, first_seed + seeds):
        jobs.append(GuardJob(LONE, False, seed, steps))
        for name in PROFILES:
            jobs += [GuardJob(name, True, seed, steps), GuardJob(name, False, seed, steps)]
    rows = run_sweep(
        _episode, jobs, backend, results=results, settings={"benchmark": "guards", "steps": steps}
    )
    figures: dict = {
        "seeds": seeds,
        "first_seed": first_seed,
        "steps": steps,
        "answers_for_reliability": ANSWERS,
        "coverage_over": "the steps before the capture (every step of an episode without one)",
        **summarise(rows, steps),
        "timing": timings(20 if quick else 200),
    }
    figures["episodes"] = [{k: v for k, v in r.items() if k != "levels"} for r in rows]
    return figures


def _cell(value: float | None, spec: str) -> str:
    """A table cell: the figure in `spec`, or "-" where there is none."""
    return "-" if value is None else format(value, spec)


def table(figures: dict) -> list[str]:
    """The Markdown rows of docs/guards.md, made from the benchmark's JSON: per profile, its answers
    (P(yes | the statement holds), P(yes | it does not), the balanced accuracy), the mean capture step
    with the learning on and off (captured episodes; the lone robot's on the same seeds in the
    header), the 90% region's coverage while searching on and off, and the learned reliability
    after 10 answers (median; in how many episodes the filter heard 10) and at the episode's end."""

    rows = [
        "| guard | P(yes given true) | P(yes given false) | accuracy | capture step, learning | no learning "
        "| 90% coverage, learning | no learning | learned after 10 answers (episodes) | at the end |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    lone = figures["lone_robot"]
    mean, cover = _cell(lone["mean_capture_step"], ".1f"), _cell(lone["coverage_90"], ".3f")
    rows.append(f"| lone robot | | | | {mean} | | {cover} | | | |")
    for name, on in figures["profiles"].items():
        off = figures["no_learning"][name]
        p = PROFILES[name]
        rows.append(
            f"| {name} | {p.hit_rate:g} | {p.false_alarm_rate:g} | {p.accuracy:.3f} "
            f"| {_cell(on['mean_capture_step'], '.1f')} | {_cell(off['mean_capture_step'], '.1f')} "
            f"| {_cell(on['coverage_90'], '.3f')} | {_cell(off['coverage_90'], '.3f')} "
            f"| {_cell(on['reliability_after_answers_median'], '.3f')} ({on['episodes_with_answers']}) "
            f"| {_cell(on['reliability_final_median'], '.3f')} |"
        )
    return rows


BETTER_THAN_LONE = ("careful", "careless", "yes-sayer", "fuzzy", "late")
NO_WORSE_THAN_LONE = ("coin", "liar")


def _verdict(ok: bool) -> str:
    return "met" if ok else "not met"


def targets(figures: dict) -> list[str]:
    """The issue's targets, one line each, with the figures they are judged on (from the JSON): the
    mean steps to capture with an uncaptured episode counted at the step limit, so that a guard who
    leaves episodes uncaptured is not flattered by the captured ones alone."""
    on, off, lone = figures["profiles"], figures["no_learning"], figures["lone_robot"]
    limit = figures["steps"]
    lone_mean = float(np.mean([limit if s is None else s for s in lone["capture_steps"]]))
    lines = [_model_line(on["model"], off["model"])] if "model" in on else []
    lines += _lone_lines(on, off, lone_mean)
    lines += [_reliability_line(name, row, figures["answers_for_reliability"]) for name, row in on.items()]
    t = figures["timing"]
    camera, answer = t["trust_update_ms"], t["trust_answer_ms"]
    lines.append(
        f"- an update with the learning on: {camera:.2f} ms (camera), {answer:.2f} ms (answer) against "
        f"{t['update_ms']:.2f} ms today (target 1 ms: {_verdict(max(camera, answer) <= 1.0)})"
    )
    return lines


def _model_line(on: dict, off: dict) -> str:
    """The model guard's target: learning on within 3 % of today's search (learning off)."""
    learned, today = on["mean_steps_censored"], off["mean_steps_censored"]
    ratio = learned / today
    paired = paired_comparison(on["capture_steps"], off["capture_steps"])
    low, high = paired["mean_difference_ci95"]
    return (
        f"- model guard, learning on against off (today's search): mean steps {learned:.2f}"
        f" against {today:.2f} (ratio {ratio:.3f}; target within 3 %: "
        f"{_verdict(ratio <= 1.03)}; seed by seed {paired['mean_difference']:+.2f} steps, 95 % "
        f"[{low:+.2f}, {high:+.2f}], sooner on {paired['wins']} seeds and later on "
        f"{paired['losses']}); 90 % coverage {on['coverage_90']:.3f} against "
        f"{off['coverage_90']:.3f}"
    )


def _lone_lines(on: dict, off: dict, lone_mean: float) -> list[str]:
    """The targets against the lone robot: better for the guards who help, no worse for the others."""
    lines = []
    for name in BETTER_THAN_LONE:
        if name in on:
            mean, without = on[name]["mean_steps_censored"], off[name]["mean_steps_censored"]
            lines.append(
                f"- {name}, learning on: mean steps {mean:.2f} against the lone robot's {lone_mean:.2f} "
                f"(target better: {_verdict(mean < lone_mean)}); without learning {without:.2f}"
            )
    for name in NO_WORSE_THAN_LONE:
        if name in on:
            mean, cover = on[name]["mean_steps_censored"], on[name]["coverage_90"]
            without, without_cover = off[name]["mean_steps_censored"], off[name]["coverage_90"]
            lines.append(
                f"- {name}, learning on: mean steps {mean:.2f} against the lone robot's {lone_mean:.2f} "
                f"(target within 5 %: {_verdict(mean <= 1.05 * lone_mean)}); 90 % coverage {cover:.3f} "
                f"(target 0.85: {_verdict(cover >= 0.85)}); without learning {without:.2f} steps and "
                f"coverage {without_cover:.3f}"
            )
    return lines


def _reliability_line(name: str, row: dict, answers: int) -> str:
    """A guard's learned reliability after `answers` answers against its accuracy (target within 0.1)."""
    error, n = row["reliability_error"], row["episodes_with_answers"]
    if error is None:
        return f"- {name}: no episode heard {answers} answers before it ended"
    learned, accuracy = row["reliability_after_answers_median"], row["accuracy"]
    return (
        f"- {name}: learned reliability after {answers} answers (median of {n} episodes) "
        f"{learned:.3f} against the accuracy {accuracy:.3f} (error {error:.3f}; target 0.1: "
        f"{_verdict(error <= 0.1)}){_known_clause(row)}"
    )


def _known_clause(row: dict) -> str:
    """The reliability line's second half: what the same answers teach with the cells known."""
    known = row.get("known_cells_after_answers_median")
    if known is None:
        return ""
    return (
        f"; with the robber's cells known {known:.3f} (error {row['known_cells_error']:.3f}, "
        f"{row['episodes_with_known_cells']} episodes)"
    )


def reading_table(figures: dict) -> list[str]:
    """The Markdown rows of docs/guards.md on what the answers say of each guard (the learning on):
    its accuracy; the accuracy of the guard as the filter's model reads it from all its answers at
    the robber's true cells (trust.fitted_accuracy); the reliability the filter learned after 10
    answers and the one the same hypotheses learn from those answers with the cells known (medians;
    episodes in brackets); and the learned reliability's error against the model's reading."""
    rows = [
        "| guard | accuracy | as the model reads it | learned after 10 answers | with the cells known "
        "| error against the model's reading |",
        "|---|---|---|---|---|---|",
    ]
    for name, on in figures["profiles"].items():
        known = _cell(on.get("known_cells_after_answers_median"), ".3f")
        rows.append(
            f"| {name} | {on['accuracy']:.3f} | {_cell(on.get('accuracy_by_model'), '.3f')} "
            f"| {_cell(on['reliability_after_answers_median'], '.3f')} ({on['episodes_with_answers']}) "
            f"| {known} ({on.get('episodes_with_known_cells', 0)}) "
            f"| {_cell(on.get('reliability_error_by_model'), '.3f')} |"
        )
    return rows


def hypotheses_comparison(
    adopted: dict,
    tried: dict,
    names: tuple[str, str, str, str] = ("six levels", "eight with shifts", "six", "eight"),
) -> list[str]:
    """The Markdown rows of docs/guards.md that set two runs of the benchmark on the same seeds side
    by side, the learning on: the default hypotheses' (`adopted`) and another set's or prior's
    (`tried`); `names`: the two runs' names in the first column header and in the others."""
    if (adopted["first_seed"], adopted["seeds"]) != (tried["first_seed"], tried["seeds"]):
        raise ValueError("the two runs must be on the same seeds")
    first, second, short_first, short_second = names
    rows = [
        f"| guard | capture step, {first} | {second} | 90% coverage, {short_first} | {short_second} "
        f"| reliability error, {short_first} | {short_second} |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, a in adopted["profiles"].items():
        b = tried["profiles"][name]
        errors = (_cell(a["reliability_error"], ".3f"), _cell(b["reliability_error"], ".3f"))
        rows.append(
            f"| {name} | {a['mean_steps_censored']:.1f} | {b['mean_steps_censored']:.1f} "
            f"| {a['coverage_90']:.3f} | {b['coverage_90']:.3f} | {errors[0]} | {errors[1]} |"
        )
    return rows


def page_block(figures: dict) -> str:
    """What docs/guards.md holds of one run (the block benchmarks/documents renders from its JSON): the
    seeds, the table and the targets."""
    first, seeds = figures["first_seed"], figures["seeds"]
    head = f"Seeds {first}-{first + seeds - 1} ({seeds} per row), at most {figures['steps']} steps."
    return "\n".join([head, "", *table(figures), "", *targets(figures), "", *reading_table(figures)])
