"""`python -m sim.experiments gridworld --json`: the study's command line; its stages in order and the
results JSON they make."""

from __future__ import annotations

import argparse
import json
import shutil
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import sim.experiments
from sim.experiments.amdp import amdp
from sim.experiments.closed_loop import paired, schedulers
from sim.experiments.data import dataset
from sim.experiments.design import DEPTH, PAPER, QUICK, Sizes
from sim.experiments.figures import figures
from sim.experiments.learning import learning
from sim.experiments.study import Study
from sim.sweeps.runner import EpisodeFailed, SweepError, add_backend_arguments, backend_from
from world.cli import Parser, UsageError
from world.files import OutputError, PendingFile, exists, json_writer, reason


def run(study: Study) -> dict:
    """Every stage in order (data, learning, AMDP, closed loop, figures): the results JSON."""
    started = time.perf_counter()
    study.work.mkdir(parents=True, exist_ok=True)
    data = dataset(study)
    study.log(f"dataset: {len(data)} beliefs")
    results: dict = {"scene": study.scene, "depth": DEPTH, "sizes": study.sizes.__dict__.copy()}
    results |= learning(study)
    results["amdp"] = amdp(study)
    results["schedulers"], curves = schedulers(study)
    results["paired"] = paired(curves)
    s = results["schedulers"]
    results["cnn_ms"] = s["cnn_policy"]["decision_ms"]
    results["exact_ms"] = s["exact"]["decision_ms"]
    results["figures"] = figures(study.out, curves, results, study.sizes.loop_seeds)
    results["paper"] = PAPER
    study.timing["total"] = round(time.perf_counter() - started, 1)
    results["timing_s"] = study.timing
    return results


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
        "--ship", action="store_true", help="copy the trained policy CNN and AMDP policy to assets/models"
    )
    return p


def _usable_folder(folder: Path, flag: str) -> None:
    """Make the folder (with its parents) now, so that one that cannot be made fails before the study."""
    if exists(folder) and not folder.is_dir():
        raise UsageError(f"{flag} {folder} exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise UsageError(f"{flag} {folder}: cannot make the folder: {reason(err)}") from None


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        backend = backend_from(args)
        work = args.work or Path("build") / (args.study + ("_quick" if args.quick else ""))
        out = args.out or (work if args.quick else Path("docs") / args.study)
        for folder, flag in ((work, "--work"), (out, "--out")):
            _usable_folder(folder, flag)
        pending = PendingFile(out / "results.json")  # the results can be written: checked now
    except (UsageError, OutputError) as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2
    sizes = QUICK if args.quick else Sizes()
    study = Study(args.study, sizes, work, out, backend, sys.stderr.isatty(), reuse=not args.fresh)
    try:
        results = run(study)
        pending.commit(json_writer(results))
    except SweepError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2
    except OutputError as err:  # a full disk: what was written before stays
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 1
    except EpisodeFailed as err:
        print(f"{parser.prog}: error: {str(err).splitlines()[0]}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # one more changes nothing now
        print(f"{parser.prog}: interrupted; results.json not written", file=sys.stderr)
        signal.signal(signal.SIGINT, previous)
        return 130
    finally:
        pending.discard()
    if args.ship:
        from sim.environments.scenarios import SCENARIOS

        scenario = SCENARIOS[args.study]
        shutil.copyfile(work / "gridworld_policy.pt", scenario.model_for(DEPTH))
        assert scenario.amdp is not None
        shutil.copyfile(work / "gridworld_amdp.npz", scenario.amdp)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
