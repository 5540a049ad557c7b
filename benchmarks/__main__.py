"""`python -m benchmarks NAME [--json]`: run one benchmark module of this package and print its figures."""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import pkgutil
import sys

import benchmarks


def available() -> list[str]:
    return sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if not m.name.startswith("_"))


def main(argv: list[str] | None = None) -> int:
    names = available()
    parser = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    parser.add_argument("name", help=f"one of: {', '.join(names)}")
    parser.add_argument("--json", action="store_true", help="print one JSON object of figures")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run)")
    parser.add_argument(
        "--episodes", type=int, help="episodes per scheduler, for benchmarks that run episodes"
    )
    parser.add_argument("--data", help="a dataset file, for benchmarks that train on one (cnn)")
    parser.add_argument("--steps", type=int, help="decision steps, for benchmarks that run one long episode")
    args = parser.parse_args(argv)
    if args.name not in names:
        print(f"error: unknown benchmark {args.name!r}; known: {', '.join(names)}", file=sys.stderr)
        return 2
    module = importlib.import_module(f"benchmarks.{args.name}")
    options = {"quick": args.quick}
    if args.episodes is not None:
        if "episodes" not in inspect.signature(module.run).parameters:
            print(f"error: benchmark {args.name!r} takes no --episodes", file=sys.stderr)
            return 2
        if args.episodes < 2:
            print("error: --episodes must be at least 2", file=sys.stderr)
            return 2
        options["episodes"] = args.episodes
    if args.data is not None:
        if "data" not in inspect.signature(module.run).parameters:
            print(f"error: benchmark {args.name!r} takes no --data", file=sys.stderr)
            return 2
        options["data"] = args.data
    if args.steps is not None:
        if "steps" not in inspect.signature(module.run).parameters:
            print(f"error: benchmark {args.name!r} takes no --steps", file=sys.stderr)
            return 2
        if args.steps < 2:
            print("error: --steps must be at least 2", file=sys.stderr)
            return 2
        options["steps"] = args.steps
    figures = module.run(**options)
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(f"{key}: {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
