"""`python -m sim.experiments gridworld --json`: the study's command line; its stages in order and the
results JSON they make."""

from __future__ import annotations

import argparse
import contextlib
import json
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import sim.experiments
from sim.experiments.agreement import agreement
from sim.experiments.amdp import amdp, amdp_mass
from sim.experiments.closed_loop import paired, schedulers
from sim.experiments.data import dataset
from sim.experiments.design import DEPTH, PAPER, QUICK, SCHEDULERS, Sizes
from sim.experiments.figures import figures
from sim.experiments.learning import learning
from sim.experiments.study import Study
from sim.sweeps.runner import add_backend_arguments, backend_from
from sim.sweeps.stops import SWEEP_ERRORS, sweep_stopped
from world.cli import Parser, UsageError, error, note
from world.files import OutputError, PendingFile, exists, is_file, is_folder, json_writer, reason
from world.stopping import command, interrupted_status, until_stopped

# the stages `--stages` may name, in order, and the keys of the results JSON each one writes
STAGES: dict[str, tuple[str, ...]] = {
    "learning": ("degradation", "policy_accuracy", "policy_test", "reward_accuracy", "reward_test"),
    "amdp": ("amdp", "amdp_mass"),
    "agreement": ("agreement",),
    "closed-loop": ("schedulers", "paired", "left_out", "cnn_ms", "exact_ms", "figures"),
}


def run(study: Study, stages: Sequence[str] = tuple(STAGES), previous: dict | None = None) -> dict:
    """The chosen stages in order (the dataset first where learning or agreement needs it; the figures
    with the closed loop): the results JSON, the other stages' entries kept from `previous`."""
    started = time.perf_counter()
    study.work.mkdir(parents=True, exist_ok=True)
    results: dict = {"scene": study.scene, "depth": DEPTH, "sizes": study.sizes.__dict__.copy()}
    previous = previous or {}
    skipped = [stage for stage in STAGES if stage not in stages]
    results |= {k: previous[k] for stage in skipped for k in STAGES[stage] if k in previous}
    made = {stage: day for stage, day in previous.get("stages_made", {}).items() if stage in skipped}
    if "learning" in stages or "agreement" in stages:
        data = dataset(study)
        study.log(f"dataset: {len(data)} beliefs")
    if "learning" in stages:
        results |= learning(study)
    if "amdp" in stages:
        results["amdp"] = amdp(study)
        results["amdp_mass"] = amdp_mass(study)
    if "agreement" in stages:
        results["agreement"] = agreement(study)
    if "closed-loop" in stages:
        results["schedulers"], curves = schedulers(study)
        results["paired"] = paired(curves)
        results["left_out"] = [name for name in SCHEDULERS if name not in results["schedulers"]]
        s = results["schedulers"]
        results["cnn_ms"] = s["cnn_policy"]["decision_ms"]
        results["exact_ms"] = s["exact"]["decision_ms"]
        results["figures"] = figures(study.out, curves, results, study.sizes.loop_seeds)
    today = time.strftime("%Y-%m-%d", time.gmtime())
    results["stages_made"] = made | {stage: today for stage in stages}
    results["paper"] = PAPER
    study.timing["total"] = round(time.perf_counter() - started, 1)
    results["timing_s"] = study.timing
    if skipped and "timing_s" in previous:  # the seconds of the commands that made the kept stages
        results["timing_s_earlier"] = [*previous.get("timing_s_earlier", []), previous["timing_s"]]
    return results


def stage_list(text: str) -> tuple[str, ...]:
    """`--stages learning,amdp` -> the stages in the study's order; UsageError for an unknown one."""
    named = [t.strip() for t in text.split(",") if t.strip()]
    unknown = [t for t in named if t not in STAGES]
    if unknown or not named:
        raise UsageError(f"--stages takes a comma-separated list of {', '.join(STAGES)}, got {text!r}")
    return tuple(stage for stage in STAGES if stage in named)


def previous_results(path: Path, stages: Sequence[str]) -> dict | None:
    """The results JSON the stages not run are kept from; None when every stage runs."""
    if set(stages) == set(STAGES):
        return None
    try:
        previous = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        message = f"--stages keeps the other stages' results from {path}: cannot read it: {err}"
        raise UsageError(message) from None
    if not isinstance(previous, dict):
        raise UsageError(f"{path} is not a results JSON object")
    return previous


def build_parser() -> argparse.ArgumentParser:
    description = (sim.experiments.__doc__ or "").split("\n\n")[0]
    p = Parser(prog="python -m sim.experiments", description=description)
    p.add_argument("study", choices=("gridworld",), help="the study to run (the paper's grid world)")
    p.add_argument("--quick", action="store_true", help="a smoke run of every stage at a small size")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    add_backend_arguments(p)
    p.add_argument(
        "--work",
        type=Path,
        help="folder for the dataset, the models and the AMDP policy (default build/<study>)",
    )
    p.add_argument(
        "--out",
        type=Path,
        help="folder for the figures and results.json (default docs/<study>; quick: the work folder)",
    )
    p.add_argument(
        "--fresh", action="store_true", help="generate the dataset again even if the work folder holds one"
    )
    p.add_argument(
        "--stages",
        default=",".join(STAGES),
        help=f"the stages to run, comma-separated (default all: {','.join(STAGES)}); the others' results "
        "are kept from the results.json in --out, and the stages they need (the dataset, the networks, "
        "the AMDP policies) are read from --work",
    )
    p.add_argument(
        "--ship",
        action="store_true",
        help="copy the trained policy CNN and both AMDP policies to assets/models",
    )
    return p


def _not_a_folder(folder: Path, flag: str) -> None:
    """UsageError for a path that exists and is no folder (checked before any folder is made)."""
    if exists(folder) and not is_folder(folder):
        raise UsageError(f"{flag} {folder} exists and is not a folder")


def _make_folders(folders: Sequence[tuple[Path, str]]) -> None:
    """Make the folders (with their parents) now, so that one that cannot be made fails before the
    study; UsageError then, and the folders this call made are removed again."""
    made: list[Path] = []
    try:
        for folder, flag in folders:
            made += [p for p in (folder, *folder.parents) if not exists(p)]
            try:
                folder.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise UsageError(f"{flag} {folder}: cannot make the folder: {reason(err)}") from None
    except UsageError:
        for path in sorted(made, key=lambda p: len(p.parts), reverse=True):  # a folder before its parent
            with contextlib.suppress(OSError):
                path.rmdir()
        raise


def _needed(work: Path, stages: Sequence[str]) -> None:
    """UsageError for a stage whose inputs are neither in the work folder nor made by another stage."""
    # what a stage needs from the work folder (without the reward network its rows are left out)
    models = ("gridworld_policy.pt", "gridworld_amdp.npz", "gridworld_amdp_mass.npz")
    needed = {"agreement": models, "closed-loop": models}
    made_here = {"learning": ("gridworld_policy.pt", "gridworld_reward.pt"),
                 "amdp": ("gridworld_amdp.npz", "gridworld_amdp_mass.npz")}  # fmt: skip
    for stage in stages:
        for name in needed.get(stage, ()):
            if not is_file(work / name) and not any(name in made_here.get(s, ()) for s in stages):
                raise UsageError(f"the {stage} stage needs {work / name}: run the stage that makes it")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    return until_stopped(parser.prog, lambda: _main(parser, argv), "results.json not written")


def _main(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    try:
        args = parser.parse_args(argv)
        backend = backend_from(args)
        work = args.work or Path("build") / (args.study + ("_quick" if args.quick else ""))
        out = args.out or (work if args.quick else Path("docs") / args.study)
        for folder, flag in ((work, "--work"), (out, "--out")):
            _not_a_folder(folder, flag)
        stages = stage_list(args.stages)  # every check of the input before a folder is made
        previous = previous_results(out / "results.json", stages)
        _needed(work, stages)
        _make_folders(((work, "--work"), (out, "--out")))
        pending = PendingFile(out / "results.json")  # the results can be written: checked now
    except (UsageError, OutputError) as err:
        error(parser.prog, err)
        return 2
    sizes = QUICK if args.quick else Sizes()
    study = Study(args.study, sizes, work, out, backend, sys.stderr.isatty(), reuse=not args.fresh)
    try:
        results = run(study, stages, previous)
        pending.commit(json_writer(results))
    except SWEEP_ERRORS as err:
        return sweep_stopped(parser.prog, err)
    except OutputError as err:  # a full disk: what was written before stays
        error(parser.prog, err)
        return 1
    except KeyboardInterrupt as err:  # a signal more changes nothing now (world.stopping.Stops)
        note(parser.prog, "interrupted; results.json not written")
        return interrupted_status(err)
    finally:
        pending.discard()
    if args.ship:
        from sim.environments.scenarios import SCENARIOS

        scenario = SCENARIOS[args.study]
        shutil.copyfile(work / "gridworld_policy.pt", scenario.model_for(DEPTH))
        assert scenario.amdp is not None
        shutil.copyfile(work / "gridworld_amdp.npz", scenario.amdp)
        shutil.copyfile(work / "gridworld_amdp_mass.npz", scenario.amdp.with_name("gridworld_amdp_mass.npz"))
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(command(main))
