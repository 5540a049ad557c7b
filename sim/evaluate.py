"""`python -m sim.evaluate`: the deep VOI estimator against exact VOI, in the closed loop.

Episodes on seeds S .. S+N-1 are driven by the named scheduler; at every question time the CNN's
choice is compared with exact VOI of depth T on the same belief, and both are timed there. The
choice figures count each distinct belief once (every episode starts from the same prior) and stand
beside the cheap baselines' on the same beliefs (`planning.learned.scoreboard`).
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from planning.errors import ModelError
from planning.learned.scoreboard import (
    baseline_board,
    belief_key,
    choice_quality,
    first_of_each,
    most_often_best,
)
from planning.questions.baselines import most_mass_scores, uncertain_scores
from planning.registry import SCHEDULERS
from sim.environments.by_scenario import exact_voi
from sim.environments.episode import network_question_set, scenario_question_set
from sim.environments.scenarios import scenario, scenario_names
from sim.environments.settings import MAX_STEPS, MAX_VOI_DEPTH, QUESTION_SETS, STEPS_WHY, EpisodeSettings
from sim.sweeps.runner import (
    Backend,
    add_backend_arguments,
    backend_from,
    episode,
    run_sweep,
)
from sim.sweeps.statistics import steps_to_capture
from sim.sweeps.stops import SWEEP_ERRORS, sweep_stopped
from world.cli import Parser, UsageError, check_seeds, error
from world.errors import SceneError
from world.files import OutputError, PendingFile, is_folder, json_writer
from world.layout import DEFAULT_QUESTIONS
from world.stopping import command, until_stopped

if TYPE_CHECKING:
    from planning.learned.model import CNNVOI

MAX_TRIALS = 100_000  # a sweep's jobs are listed up front


@dataclass(frozen=True)
class Trial:
    """One evaluation episode."""

    scene: str
    seed: int
    scheduler: str
    depth: int
    steps: int
    model: str  # the checkpoint compared with exact VOI (and driving, for the cnn scheduler)
    questions: str = "paper"  # the scene's question set (the model's, unless --questions names one)


def _settings(trial: Trial) -> EpisodeSettings:
    model = trial.model if trial.scheduler == "cnn" else None
    return EpisodeSettings(
        steps=trial.steps,
        scheduler=trial.scheduler,
        voi_depth=trial.depth,
        model=model,
        questions=trial.questions,
    )


@functools.cache
def _comparer(path: str) -> CNNVOI:
    """This process's network from `path`, read once for all its trials."""
    from planning.learned.model import CNNVOI, load_checkpoint

    return CNNVOI(load_checkpoint(path))


def run_trial(trial: Trial) -> dict:
    """Run one episode; per decision the CNN's scores, the exact VOI and the time each took, the
    baselines' scores and a digest of the belief."""
    env = episode(_settings(trial), trial.scene)
    cnn = _comparer(trial.model)
    exact = exact_voi(env, trial.depth)
    env.reset(trial.seed)
    scores, voi, cnn_s, exact_s, keys, mass, uncertain = [], [], [], [], [], [], []
    while not env.done:
        belief = env.observation().belief
        keys.append(belief_key(belief))
        mass.append(most_mass_scores(belief, env.queries))
        uncertain.append(uncertain_scores(belief, env.queries))
        started = time.perf_counter()
        scores.append(cnn.scores(belief))
        cnn_s.append(time.perf_counter() - started)
        started = time.perf_counter()
        voi.append(exact(belief).per_question)
        exact_s.append(time.perf_counter() - started)
        for _ in env.period(env.scheduler.select(belief)):
            pass
    result = env.result()
    return {
        "seed": trial.seed,
        "scores": np.asarray(scores),
        "voi": np.asarray(voi),
        "cnn_s": cnn_s,
        "exact_s": exact_s,
        "belief_keys": keys,
        "most_mass": np.asarray(mass),
        "uncertain": np.asarray(uncertain),
        "questions": list(env.queries.texts),
        "captured": result.captured,
        "capture_step": result.capture_step,
        "steps": result.steps,
    }


def choice_figures(rows: Sequence[dict]) -> dict:
    """The choice figures of the evaluation JSON: on each distinct belief once, the network's
    agreement with exact VOI and the baselines' (`constant`: the question most often best on these
    same beliefs, in-sample, so no fixed question does better here); `all_decisions`: the network's
    top-1 and regret counting every decision, a shared prior once per episode."""
    scores = np.concatenate([r["scores"] for r in rows])
    voi = np.concatenate([r["voi"] for r in rows])
    unique = first_of_each([k for r in rows for k in r["belief_keys"]])
    quality = choice_quality(scores[unique], voi[unique])
    everything = choice_quality(scores, voi)
    constant = most_often_best(voi[unique])
    mass = np.concatenate([r["most_mass"] for r in rows])[unique]
    uncertain = np.concatenate([r["uncertain"] for r in rows])[unique]
    return {
        "decisions": len(voi),
        "unique_decisions": len(unique),
        **{k: v for k, v in quality.items() if k != "decisions"},
        "all_decisions": {k: everything[k] for k in ("top1_agreement", "regret", "normalised_regret")},
        "baselines": baseline_board(voi[unique], {"most-mass": mass, "uncertain": uncertain}, constant),
        "constant_question": rows[0]["questions"][constant],
    }


def summarise(trials: Sequence[Trial], rows: Sequence[dict]) -> dict:
    """The evaluation JSON: choice quality, timings, and the episodes' captures."""
    quality = choice_figures(rows)
    cnn_ms = 1000.0 * float(np.median([t for r in rows for t in r["cnn_s"]]))
    exact_ms = 1000.0 * float(np.median([t for r in rows for t in r["exact_s"]]))
    steps = [steps_to_capture(r) for r in rows]
    caught = [s for s in steps if s is not None]
    censored = [r["steps"] if s is None else s for r, s in zip(rows, steps, strict=True)]
    first = trials[0]
    return {
        "scene": first.scene,
        "scheduler": first.scheduler,
        "horizon": first.depth,
        "question_set": first.questions,
        "model": first.model,
        "seeds": [first.seed, trials[-1].seed],
        "trials": len(rows),
        "steps": first.steps,
        **quality,
        "cnn_ms": round(cnn_ms, 3),
        "exact_ms": round(exact_ms, 3),
        "speedup": round(exact_ms / cnn_ms, 1) if cnn_ms > 0 else None,
        "capture_rate": round(len(caught) / len(rows), 3),
        "mean_capture_step": round(float(np.mean(caught)), 2) if caught else None,
        "mean_steps_censored": round(float(np.mean(censored)), 2),  # a miss counts as the steps run
    }


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="python -m sim.evaluate", description=__doc__)
    p.add_argument("--scene", default="fleming", help=f"scene name (known: {', '.join(scenario_names())})")
    p.add_argument("--seed", type=int, default=0, help="first episode seed (default 0)")
    p.add_argument("--trials", type=int, default=40, help="episodes (default 40)")
    p.add_argument("--horizon", type=int, default=None, help="depth T (default: the scene's)")
    p.add_argument("--scheduler", default="cnn", help="who drives the episodes (default cnn)")
    p.add_argument("--model", type=Path, help="the checkpoint (default: the scene's shipped one for T)")
    p.add_argument("--steps", type=int, default=400, help="decision steps per episode at most (default 400)")
    p.add_argument(
        "--questions",
        choices=QUESTION_SETS,
        help="the scene's question set (default: the one the model was trained on)",
    )
    add_backend_arguments(p, workers=1)  # one worker by default: timings unshared
    p.add_argument("--results", type=Path, help="keep each finished episode in this folder; a rerun resumes")
    p.add_argument("--json", action="store_true", help="print the evaluation JSON (else a summary line)")
    p.add_argument("--out", type=Path, help="also write the JSON to this file")
    return p


def trials_from(args: argparse.Namespace) -> list[Trial]:
    if args.scheduler not in SCHEDULERS:
        raise UsageError(f"unknown scheduler {args.scheduler!r}; known: {', '.join(sorted(SCHEDULERS))}")
    for flag, value in (("--trials", args.trials), ("--steps", args.steps)):
        if value < 1:
            raise UsageError(f"{flag} must be at least 1, got {value}")
    if args.trials > MAX_TRIALS:
        raise UsageError(f"--trials must be at most {MAX_TRIALS:,}, got {args.trials}")
    if args.steps > MAX_STEPS:
        raise UsageError(f"--steps must be at most {MAX_STEPS:,} ({STEPS_WHY}), got {args.steps}")
    check_seeds("--seed", args.seed, args.trials)
    if args.out is not None and (args.out.suffix != ".json" or not is_folder(args.out.parent)):
        raise UsageError(f"--out {args.out} must be a .json file in an existing folder")
    chosen = scenario(args.scene)
    depth = args.horizon or chosen.horizon
    limit = min(MAX_VOI_DEPTH, chosen.max_horizon)  # the scene's own limit (Fleming: 3)
    if not 1 <= depth <= limit:
        raise UsageError(f"--horizon must be between 1 and {limit} for scene {args.scene}, got {depth}")
    questions = args.questions
    if args.model is not None:
        model = str(args.model)
        if questions is None:  # the set the checkpoint was trained on
            layout = chosen.load().layout
            questions = network_question_set(layout, model) or scenario_question_set(chosen, layout)
    else:  # the shipped network of the named set, else the paper's
        questions = questions or DEFAULT_QUESTIONS
        model = str(chosen.model_for(depth, questions))
    return [
        Trial(args.scene, s, args.scheduler, depth, args.steps, model, questions)
        for s in range(args.seed, args.seed + args.trials)
    ]


def check_model(trial: Trial) -> None:
    """ModelError (one line) unless the checkpoint reads and fits the scene and depth."""
    from planning.learned.model import load_checkpoint

    settings = EpisodeSettings(steps=1, scheduler="none", voi_depth=trial.depth, questions=trial.questions)
    env = episode(settings, trial.scene)
    load_checkpoint(trial.model).check_fits(
        env.scenario.name, env.grid.shape, tuple(env.queries.texts), trial.depth
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    return until_stopped(parser.prog, lambda: _main(parser, argv), "no report written")


def _main(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    try:
        args = parser.parse_args(argv)
        trials = trials_from(args)
        backend = backend_from(args)
        check_model(trials[0])
        out = PendingFile(args.out) if args.out is not None else None  # unusable: fails now
    except (UsageError, SceneError, ModelError, OutputError) as err:
        error(parser.prog, err)
        return 2
    try:
        return _evaluate(parser.prog, args, trials, backend, out)
    finally:
        if out is not None:
            out.discard()  # nothing, once the report is written


def _evaluate(
    prog: str, args: argparse.Namespace, trials: list[Trial], backend: Backend, out: PendingFile | None
) -> int:
    """Run the trials, then print the report and write it into `out`; the command's exit status."""
    first = trials[0]
    settings = {"command": "sim.evaluate", "scene": first.scene, "steps": first.steps, "model": first.model}
    if first.questions != "paper":  # a resumed folder of the other question set is refused
        settings["questions"] = first.questions
    try:
        rows = run_sweep(run_trial, trials, backend, results=args.results, settings=settings)
    except (*SWEEP_ERRORS, KeyboardInterrupt) as err:
        return sweep_stopped(prog, err, args.results)
    report = summarise(trials, rows)
    if out is not None:
        try:
            out.commit(json_writer(report))
        except OutputError as err:
            error(prog, err)
            return 1
    if args.json:
        print(json.dumps(report))
    else:
        print(
            f"{report['scheduler']} T={report['horizon']}: {report['decisions']} decisions, top-1 "
            f"{report['top1_agreement']:.3f}, top-3 {report['top3_agreement']:.3f}, "
            f"regret {report['regret']:.4f}, normalised regret {report['normalised_regret']:.4f} "
            f"({report['unique_decisions']} distinct beliefs), "
            f"cnn {report['cnn_ms']} ms, exact {report['exact_ms']} ms ({report['speedup']}x), "
            f"capture rate {report['capture_rate']}, mean capture step {report['mean_capture_step']}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(command(main))
