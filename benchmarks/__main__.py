"""`python -m benchmarks NAME [--json]`: run one benchmark module of this package and print its figures;
`python -m benchmarks tables [--check]`: render the documents' tables from their JSON (--check: fail where a
document differs)."""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from benchmarks import BENCHMARKS
from planning.learned.data import DatasetError
from sim.environments.settings import MAX_STEPS, STEPS_WHY
from sim.sweeps.runner import add_backend_arguments, backend_from
from sim.sweeps.stops import SWEEP_ERRORS, sweep_stopped
from world.cli import Parser, UsageError, check_seeds, error
from world.files import OutputError, PendingFile
from world.stopping import command, until_stopped

MAX_JOBS = 100_000  # episodes or seeds of a sweep: its jobs are listed up front
TABLES = "tables"  # not a benchmark: the command that renders the documents' tables (benchmarks.tables.main)


def build_parser(names: Sequence[str]) -> argparse.ArgumentParser:
    parser = Parser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("name", help=f"one of: {', '.join(names)}; or {TABLES} [--check]")
    parser.add_argument("--json", action="store_true", help="print one JSON object of figures")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    parser.add_argument(
        "--episodes", type=int, help="episodes per scheduler, for benchmarks that run episodes"
    )
    parser.add_argument("--seeds", type=int, help="seeds 0..N-1 per scheduler (search; default 100)")
    parser.add_argument("--first-seed", type=int, help="the first seed (search; default 0)")
    parser.add_argument("--schedulers", help="comma-separated table rows to run (search)")
    parser.add_argument(
        "--results", type=Path, help="keep each finished episode in this folder; a rerun resumes (sweeps)"
    )
    add_backend_arguments(parser)
    parser.add_argument("--data", help="a dataset file, for benchmarks that train on one (cnn)")
    parser.add_argument("--steps", type=int, help="decision steps, for benchmarks that run one long episode")
    parser.add_argument(
        "--questions",
        choices=("paper", "testbed"),
        help="the Fleming question set (voi, belief; default paper)",
    )
    parser.add_argument(
        "--figure",
        type=Path,
        help="draw the benchmark's figure to this PNG file, e.g. the one docs/ shows (belief, cnn, "
        "scaling, seconds_saved, web's screenshot; without it none is drawn)",
    )
    return parser


def _check_figure(path: Path) -> None:
    """Before any work: `--figure` names a PNG file this run can write (UsageError, one line)."""
    if path.suffix.lower() != ".png":
        raise UsageError(f"--figure must name a .png file, got {str(path)!r}")
    try:
        PendingFile(path).discard()  # the folder exists and takes a file, the path is no folder
    except OutputError as err:
        raise UsageError(f"--figure: {err}") from None


def options_from(args: argparse.Namespace, module: object) -> dict:
    """The keyword arguments of the module's `run`; UsageError for an option it does not take."""
    takes = inspect.signature(module.run).parameters  # type: ignore[attr-defined]
    options: dict = {"quick": args.quick}
    given = {
        "episodes": args.episodes,
        "seeds": args.seeds,
        "schedulers": args.schedulers,
        "results": args.results,
        "data": args.data,
        "steps": args.steps,
        "first_seed": args.first_seed,
        "questions": args.questions,
        "figure": args.figure,
    }
    for name, value in given.items():
        if value is None:
            continue
        flag = name.replace("_", "-")
        if name not in takes:
            raise UsageError(f"benchmark {args.name!r} takes no --{flag}")
        if name == "figure":
            _check_figure(value)
        if name in ("episodes", "seeds", "steps") and value < 2:
            raise UsageError(f"--{name} must be at least 2")
        if name in ("episodes", "seeds") and value > MAX_JOBS:
            raise UsageError(f"--{name} must be at most {MAX_JOBS:,} (a sweep lists its jobs up front)")
        if name == "steps" and value > MAX_STEPS:
            raise UsageError(f"--steps must be at most {MAX_STEPS:,} ({STEPS_WHY}), got {value}")
        options[name] = value
    check_seeds("--first-seed", args.first_seed or 0, args.seeds or 1)
    backend = backend_from(args)
    if "backend" in takes:
        options["backend"] = backend
    elif args.workers is not None or args.ray is not None:
        raise UsageError(f"benchmark {args.name!r} runs no sweep: it takes no --workers or --ray")
    return options


def main(argv: Sequence[str] | None = None) -> int:
    given = sys.argv[1:] if argv is None else list(argv)
    if given[:1] == [TABLES]:
        from benchmarks.tables import main as tables_main

        return tables_main(given[1:])
    # A stop signal (Ctrl-C, SIGTERM, SIGHUP) stops a sweep and keeps what finished, also when the
    # command was started with SIGINT ignored (a shell's background job, a harness): Stops takes it.
    parser = build_parser(BENCHMARKS)
    return until_stopped(parser.prog, lambda: _main(parser, given))


def _main(parser: argparse.ArgumentParser, argv: list[str]) -> int:
    args = None
    try:
        args = parser.parse_args(argv)
        if args.name not in BENCHMARKS:
            raise UsageError(f"unknown benchmark {args.name!r}; known: {', '.join(BENCHMARKS)}")
        module = importlib.import_module(f"benchmarks.{args.name}")
        figures = module.run(**options_from(args, module))
    except (UsageError, DatasetError) as err:
        error(parser.prog, err)
        return 2
    except OutputError as err:  # the figure could not be written at the end (a full disk): no part left
        error(parser.prog, err)
        return 1
    except (*SWEEP_ERRORS, KeyboardInterrupt) as err:
        return sweep_stopped(parser.prog, err, None if args is None else args.results)
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key}: {value}")
    return 0


if __name__ == "__main__":
    sys.exit(command(main))
