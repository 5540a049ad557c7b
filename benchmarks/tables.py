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


def _figures(entry: dict, keys: tuple[str, ...]) -> str:
    return " | ".join(f"{entry[k]:.3f}" if k != "regret" else f"{entry[k]:.4f}" for k in keys)


def fleming_reward_table(figures: dict) -> str:
    """The paper's Fleming comparison on the held-out episodes (`python -m benchmarks fleming_reward`):
    the best reward and policy runs on validation, the paper's reward settings, the shipped network
    and the baselines, each on the same distinct validation and test beliefs."""
    split = figures["split"]
    val, test = split["validation"], split["test"]
    keys = ("top1_agreement", "top3_agreement", "within_1pct", "regret", "normalised_regret")
    head = (
        f"| scored on the same beliefs | validation top-1 ({val['beliefs']}) "
        f"| test top-1 ({test['beliefs']}) | test top-3 | test within 1 % | test regret "
        "| test normalised regret |\n|---|---|---|---|---|---|---|"
    )
    paper = next(r for r in figures["reward_runs"] if r["run"] == PAPER_REWARD_RUN)
    rows = [
        (
            f"**reward learning, best on validation** ({figures['best_reward']['run']})",
            figures["best_reward"],
        ),
        (f"reward learning, the paper's settings ({paper['run']})", paper),
        (
            f"**policy learning, best on validation** ({figures['best_policy']['run']})",
            figures["best_policy"],
        ),
    ]
    lines = [head]
    for label, entry in rows:
        lines.append(
            f"| {label} | {entry['validation']['top1_agreement']:.3f} | {_figures(entry['test'], keys)} |"
        )
    if "shipped" in test and "shipped" in val:
        lines.append(
            f"| the shipped `fleming_depth1.pt` | {val['shipped']['top1_agreement']:.3f} "
            f"| {_figures(test['shipped'], keys)} |"
        )
    for name, entry in test["baselines"].items():
        label = f'{name} ("{split["constant_question"]}")' if name == "constant" else name
        v = val["baselines"][name]["top1_agreement"]
        lines.append(f"| baseline: {label} | {v:.3f} | {_figures(entry, keys)} |")
    return "\n".join(lines)


PAPER_REWARD_RUN = "reward adam max h64 square nll"


def fleming_reward_runs_table(figures: dict) -> str:
    """Every run of the study: what reward learning was given, and policy learning beside it."""
    head = (
        "| run | training beliefs | epochs (best) | validation top-1 | validation regret "
        "| test top-1 | train s |\n|---|---|---|---|---|---|---|"
    )
    rows = [
        f"| {r['run']} | {r['train_beliefs']} | {r['epochs_run']} ({r['best_epoch']}) "
        f"| {r['validation']['top1_agreement']:.3f} | {r['validation']['regret']:.4f} "
        f"| {r['test']['top1_agreement']:.3f} | {r['train_s']:.0f} |"
        for r in [*figures["reward_runs"], *figures["policy_runs"]]
    ]
    return "\n".join([head, *rows])


def closed_loop_table(runs: list[dict]) -> str:
    """`python -m sim.evaluate` runs side by side: each network's agreement on the distinct beliefs of
    its own episodes, beside the baselines' on the same beliefs, and its captures."""
    head = (
        "| driven and scored | depth | seeds | decisions | distinct beliefs | top-1 | constant | most-mass "
        "| uncertain | normalised regret | best baseline's | capture rate | mean capture step |"
        "\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    )
    rows = []
    for r in runs:
        board = r["baselines"]
        best = min(board, key=lambda name: board[name]["normalised_regret"])
        step = "-" if r["mean_capture_step"] is None else f"{r['mean_capture_step']:.1f}"
        rows.append(
            f"| `{Path(r['model']).name}` | {r['horizon']} | {r['seeds'][0]}-{r['seeds'][1]} "
            f"| {r['decisions']} "
            f"| {r['unique_decisions']} | {r['top1_agreement']:.3f} | "
            + " | ".join(f"{board[n]['top1_agreement']:.3f}" for n in ("constant", "most-mass", "uncertain"))
            + f" | {r['normalised_regret']:.4f} | {board[best]['normalised_regret']:.4f} ({best}) "
            f"| {r['capture_rate']:.2f} | {step} |"
        )
    return "\n".join([head, *rows])


RESULTS = ROOT / "docs" / "RESULTS.md"
# docs/RESULTS.md's tables of the paper's Fleming comparison: name -> (JSON files, renderer of their list)
FLEMING_REWARD_TABLES: dict[str, tuple[tuple[str, ...], Callable[[list[dict]], str]]] = {
    "fleming-reward": (("fleming_reward.json",), lambda f: fleming_reward_table(f[0])),
    "fleming-reward-runs": (("fleming_reward.json",), lambda f: fleming_reward_runs_table(f[0])),
    "fleming-reward-closed-loop": (
        (
            "evaluate_depth1_reward.json",
            "evaluate_depth1_shipped_seeds0-30.json",
            "evaluate_depth1_shipped_rerun.json",
        ),
        closed_loop_table,
    ),
}


def render_fleming_reward(text: str) -> str:
    """docs/RESULTS.md's text with the Fleming comparison's tables made from their JSON."""
    for name, (sources, make) in FLEMING_REWARD_TABLES.items():
        table = make([json.loads((DOCS / source).read_text()) for source in sources])
        text, count = _pattern(name).subn(_replacement(table), text)
        if count != 1:
            raise ValueError(
                f"docs/RESULTS.md must hold the table {name!r} once between its markers, not {count}"
            )
    return text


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
    text, results = README.read_text(), RESULTS.read_text()
    try:
        new = render(text)
        new_results = render_fleming_reward(results)
    except (OSError, ValueError, KeyError) as err:  # a missing or malformed JSON, a marker lost
        print(f"python -m benchmarks.tables: error: {err}", file=sys.stderr)
        return 2
    if "--check" in args:
        if new != text or new_results != results:
            message = (
                "the README's or RESULTS.md's tables differ from their JSON: run python -m benchmarks.tables"
            )
            print(message, file=sys.stderr)
            return 1
        return 0
    if new != text:
        README.write_text(new)
    if new_results != results:
        RESULTS.write_text(new_results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
