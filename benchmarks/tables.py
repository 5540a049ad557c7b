"""`python -m benchmarks.tables [--check]`: write the README's measured tables from their JSON in docs/.

Each table sits in README.md between `<!-- table:NAME -->` and `<!-- /table:NAME -->`; its rows are
made here from the JSON a named benchmark command wrote, so the text cannot drift from the
measurement. `--check` changes nothing and exits 1 when a table differs from its JSON (the test
suite runs the same check).
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs" / "benchmarks"

LABELS = {
    "oracle": "oracle (the truth at every step: the limit)",
    "none": "none (the lone robot)",
    "random": "random question",
    "default 68": "decision, the testbed's 68 questions",
    "uncertain 68": "uncertain, 68 questions",
    "likely-room 68": "likely-room, 68 questions",
    "random 68": "random, 68 questions",
    "cnn-decision": "cnn-decision (a network of the decision VOI)",
}


def _interval(values: list[float] | None, digits: int) -> str:
    return "" if values is None else f" [{values[0]:.{digits}f}, {values[1]:.{digits}f}]"


def _paired(entry: dict | None) -> str:
    if not entry or entry.get("mean_difference") is None:
        return "-"
    return (
        f"{entry['mean_difference']:+.1f}{_interval(entry['mean_difference_ci95'], 1)} "
        f"({entry['wins']}/{entry['losses']}, p = {entry['sign_test_p']:.2g})"
    )


def search_table(figures: dict) -> str:
    """The search table: one row per scheduler, in the benchmark's order, the default first."""
    default = figures.get("default_scheduler")
    best = figures.get("best_baseline")
    head = (
        "| scheduler | mean capture step [95 %] | x oracle | median | capture rate | decision ms "
        "(median / p95) | vs none: mean difference [95 %] (wins/losses, sign test) | vs best baseline"
        f" ({best}) | questions per episode |\n|---|---|---|---|---|---|---|---|---|"
    )
    rows = []
    for name, entry in figures["schedulers"].items():
        label = LABELS.get(name, name)
        if name == "default":
            label = f"**default ({default})**"
        times = entry["decision_ms"]
        ms = "-" if times["median"] is None else f"{times['median']:.1f} / {times['p95']:.1f}"
        table = figures["table"][name]
        ratio = "-" if entry["ratio_to_oracle"] is None else f"{entry['ratio_to_oracle']:.2f}"
        rows.append(
            f"| {label} | {entry['mean_capture_step']:.1f}{_interval(entry['mean_capture_step_ci95'], 1)} "
            f"| {ratio} | {entry['median_capture_step']:.1f} | {entry['capture_rate']:.2f} | {ms} "
            f"| {_paired(entry.get('vs_none'))} | {_paired(entry.get('vs_best_baseline'))} "
            f"| {table['questions_per_episode']:.1f} |"
        )
    return "\n".join([head, *rows])


# name -> (the JSON it is made from, relative to docs/benchmarks, and its renderer)
TABLES: dict[str, tuple[str, Callable[[dict], str]]] = {
    "search": ("search.json", search_table),
}


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(rf"(<!-- table:{name} -->\n)(.*?)(<!-- /table:{name} -->)", re.S)


def _replacement(table: str) -> Callable[[re.Match[str]], str]:
    return lambda match: match.group(1) + table + "\n" + match.group(3)


def render(text: str) -> str:
    """`text` with every table replaced by the one made from its JSON."""
    for name, (source, make) in TABLES.items():
        figures = json.loads((DOCS / source).read_text())
        table = make(figures)
        text, count = _pattern(name).subn(_replacement(table), text)
        if count != 1:
            raise ValueError(f"README.md must hold the table {name!r} once between its markers, not {count}")
    return text


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    text = README.read_text()
    try:
        new = render(text)
    except (OSError, ValueError, KeyError) as err:  # a missing or malformed JSON, a marker lost
        print(f"python -m benchmarks.tables: error: {err}", file=sys.stderr)
        return 2
    if "--check" in args:
        if new != text:
            message = "the README's tables differ from their JSON: run python -m benchmarks.tables"
            print(message, file=sys.stderr)
            return 1
        return 0
    if new != text:
        README.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
