"""The measured tables of README.md and docs/*.md, each made from the JSON a named command wrote (the
registry that places them is benchmarks/documents/registry.py); `python -m benchmarks tables [--check]`
rewrites them, or fails where one differs from its JSON."""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

DASH = "\u2014"  # a figure the JSON does not hold (an em dash)
LABELS = {
    "oracle": "oracle (reference: the truth at every step)",
    "all-questions": "all-questions (reference: every question answered every period)",
    "clairvoyant": "clairvoyant (reference: the question the truth says is best)",
    "none": "none (the lone robot)",
    "random": "random question",
    "lookahead 68 swift": "lookahead, 68 questions, swift moves",
    "decision 68 swift": "decision, 68 questions, swift moves",
    "localize 68 swift": "localize, 68 questions, swift moves",
    "localize 68": "localize, 68 questions",
    "lookahead 68": "lookahead, 68 questions",
    "decision 68": "decision, the testbed's 68 questions",
    "exact 68": "exact, 68 questions",
    "cnn T=1 68": "cnn T=1, 68 questions (fleming68_depth1.pt)",
    "cnn T=2 68": "cnn T=2, 68 questions (fleming68_depth2.pt)",
    "uncertain 68": "uncertain, 68 questions",
    "likely-room 68": "likely-room, 68 questions",
    "random 68": "random, 68 questions",
    "cnn-decision": "cnn-decision (a network of the decision VOI)",
}
LONE = "none"  # the search table's rows are paired against the lone robot ...
ANCHOR = "decision 68"  # ... and against the decision VOI asking the testbed's 68


def _interval(values: list[float] | None, digits: int) -> str:
    return "" if values is None else f" [{values[0]:.{digits}f}, {values[1]:.{digits}f}]"


def _paired(entry: dict | None) -> str:
    if not entry or entry.get("mean_difference") is None:
        return "-"
    return (
        f"{entry['mean_difference']:+.1f}{_interval(entry['mean_difference_ci95'], 1)} "
        f"({entry['wins']}/{entry['losses']}, p = {entry['sign_test_p']:.2g})"
    )


def paired_with(figures: dict, row: str, other: str) -> dict | None:
    """The seed-paired comparison of `row` against `other` (row minus other), whichever order the JSON
    holds the pair in; None for a row against itself or a pair the JSON lacks."""
    pairs = figures["paired"]
    if f"{row} vs {other}" in pairs:
        return pairs[f"{row} vs {other}"]
    entry = pairs.get(f"{other} vs {row}")
    if entry is None:
        return None
    ci = entry["mean_difference_ci95"]
    turned = None if ci is None else [-ci[1], -ci[0]]
    difference = None if entry["mean_difference"] is None else -entry["mean_difference"]
    return {**entry, "first": row, "second": other, "wins": entry["losses"], "losses": entry["wins"],
            "mean_difference": difference, "mean_difference_ci95": turned}  # fmt: skip


def _short_paired(entry: dict | None) -> str:
    if not entry or entry.get("mean_difference") is None:
        return DASH
    return f"{entry['mean_difference']:+.1f}{_interval(entry['mean_difference_ci95'], 1)}"


def _counted(entry: dict | None) -> str:
    """'-30.7 (57/19)': the paired mean difference and the seeds sooner / later."""
    if not entry or entry.get("mean_difference") is None:
        return DASH
    return f"{entry['mean_difference']:+.1f} ({entry['wins']}/{entry['losses']})"


def _ms(value: float | None) -> str:
    return DASH if value is None else f"{value:.0f}" if value >= 10 else f"{value:.1f}"


def _share(entry: dict) -> str:
    share = entry.get("share_of_gap")
    return DASH if share is None else f"{share:.2f}"


def _label(figures: dict, name: str, labels: dict[str, str]) -> str:
    if name == "default":
        return "**default**" if not labels else f"**default ({figures.get('default_scheduler')})**"
    return labels.get(name, name)


def search_summary_table(figures: dict) -> str:
    """The README's search table, one row per scheduler in the benchmark's order (the default first):
    the mean capture step with its 95 % interval, the median, the capture rate, the share of the gap
    from the lone robot to the clairvoyant it closes, the seed-paired mean difference against the lone
    robot (with the seeds sooner / later) and against `decision 68` (with its interval), and the median
    decision time."""
    head = (
        "| row | mean step [95 %] | median | caught | gap closed "
        f"| vs {LONE} (won/lost) | vs {ANCHOR} [95 %] | ms |\n|---|---|---|---|---|---|---|---|"
    )
    rows = []
    for name, entry in figures["schedulers"].items():
        ms = entry["decision_ms"]["median"]
        rows.append(
            f"| {_label(figures, name, {})} | {entry['mean_capture_step']:.1f}"
            f"{_interval(entry['mean_capture_step_ci95'], 1)} | {entry['median_capture_step']:g} "
            f"| {entry['capture_rate']:.2f} | {_share(entry)} "
            f"| {_counted(paired_with(figures, name, LONE))} "
            f"| {_short_paired(paired_with(figures, name, ANCHOR))} | {_ms(ms)} |"
        )
    return "\n".join([head, *rows])


def search_table(figures: dict) -> str:
    """docs/search.md's search table: every figure of a row, the paired columns with their seeds won and
    lost and the sign test."""
    best = figures.get("best_baseline")
    head = (
        "| scheduler | mean capture step [95 %] | x oracle | median | capture rate | gap closed "
        f"| decision ms (median / p95) | vs {LONE}: mean difference [95 %] (wins/losses, sign test) "
        f"| vs {ANCHOR} | vs best baseline ({best}) | questions per episode |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|"
    )
    rows = []
    for name, entry in figures["schedulers"].items():
        times = entry["decision_ms"]
        ms = "-" if times["median"] is None else f"{times['median']:.1f} / {times['p95']:.1f}"
        ratio = "-" if entry["ratio_to_oracle"] is None else f"{entry['ratio_to_oracle']:.2f}"
        rows.append(
            f"| {_label(figures, name, LABELS)} | {entry['mean_capture_step']:.1f}"
            f"{_interval(entry['mean_capture_step_ci95'], 1)} | {ratio} | {entry['median_capture_step']:.1f} "
            f"| {entry['capture_rate']:.2f} | {_share(entry)} | {ms} "
            f"| {_paired(paired_with(figures, name, LONE))} | {_paired(paired_with(figures, name, ANCHOR))} "
            f"| {_paired(entry.get('vs_best_baseline'))} "
            f"| {figures['table'][name]['questions_per_episode']:.1f} |"
        )
    return "\n".join([head, *rows])


# The Fleming formulation study (`python -m benchmarks cnn --data fleming_d3.npz --json`, cnn.json)
FORMULATION_LABELS = {
    (3, "policy adam"): "**policy adam max** (shipped)",
    (3, "reward adam"): "reward adam max (62 classes)",
    (3, "policy sgd"): "policy sgd max (the paper's optimiser)",
}


def _run_name(run: str) -> str:
    """'policy adam' -> 'policy adam max': the encoding named, max where the run names none."""
    return run if run.split()[-1] in ("max", "density", "log") else f"{run} max"


def formulations_table(figures: dict) -> str:
    head = (
        "| T | formulation, optimiser, encoding | epochs (best) | val top-1 | test top-1 | test top-3 "
        "| test within 1 % | test regret | ms per decision | train s | MB |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|"
    )
    rows = []
    for r in (r for r in figures["runs"] if r["fraction"] == 1.0):
        label = FORMULATION_LABELS.get((r["depth"], r["run"]), _run_name(r["run"]))
        v, t = r["validation"], r["test"]
        rows.append(
            f"| {r['depth']} | {label} | {r['epochs_run']} ({r['best_epoch']}) | {v['top1_agreement']:.3f} "
            f"| {t['top1_agreement']:.3f} | {t['top3_agreement']:.3f} | {t['within_1pct']:.3f} "
            f"| {t['regret']:.4f} | {r['cnn_ms']:.2f} | {r['train_s']:.0f} | {r['checkpoint_mb']:g} |"
        )
    return "\n".join([head, *rows])


def datasize_table(figures: dict) -> str:
    """The run chosen on validation at each depth, on every fraction of the data (depth 1 first)."""
    head = (
        "| T | run | fraction | training beliefs | test top-1 | test top-3 | test within 1 % "
        "| test regret |\n|---|---|---|---|---|---|---|---|"
    )
    rows = []
    for depth in sorted(figures["depths"]):
        best = figures["best_on_validation"][str(depth)]
        runs = [r for r in figures["runs"] if r["depth"] == depth and r["run"] == best]
        for r in sorted(runs, key=lambda r: r["fraction"]):
            t = r["test"]
            rows.append(
                f"| {depth} | {_run_name(best)} | {r['fraction']} | {r['train_beliefs']} "
                f"| {t['top1_agreement']:.3f} | {t['top3_agreement']:.3f} | {t['within_1pct']:.3f} "
                f"| {t['regret']:.4f} |"
            )
    return "\n".join([head, *rows])


# The closed-loop evaluation (`python -m sim.evaluate ... --json`, evaluate_depth{1,3}.json)
def evaluation_table(*runs: dict) -> str:
    head = (
        "| depth | decisions | distinct beliefs | top-1 | regret | normalised regret | top-1, every decision "
        "| regret, every decision |\n|---|---|---|---|---|---|---|---|"
    )
    rows = [
        f"| depth {r['horizon']} | {r['decisions']} | {r['unique_decisions']} | {r['top1_agreement']:.3f} "
        f"| {r['regret']:.4f} | {r['normalised_regret']:.4f} | {r['all_decisions']['top1_agreement']:.3f} "
        f"| {r['all_decisions']['regret']:.4f} |"
        for r in runs
    ]
    return "\n".join([head, *rows])


def evaluation_baselines_table(*runs: dict) -> str:
    head = "| T | baseline | top-1 | regret | normalised regret |\n|---|---|---|---|---|"
    rows = [
        f"| depth {r['horizon']} | {name} | {b['top1_agreement']:.3f} | {b['regret']:.4f} "
        f"| {b['normalised_regret']:.4f} |"
        for r in runs
        for name, b in r["baselines"].items()
    ]
    return "\n".join([head, *rows])


# The grid-world study (`python -m sim.experiments gridworld --json`, docs/gridworld/results.json)
GRID_LABELS = {
    "cnn_policy": "CNN, policy learning (shipped)",
    "cnn_reward": "CNN, reward learning",
    "amdp": "AMDP, the paper's (MAP cell and entropy bin)",
    "amdp_mass": "stronger AMDP (patch masses, entropy decrease, own beliefs)",
    "most_mass": "most-mass (the most belief mass on a camera's patch)",
    "uncertain": "uncertain (the report nearest an even chance)",
    "constant": "constant (the camera most often best in training)",
    "exact": "exact VOI, 4 steps ahead",
    "random": "random camera",
}


def _kept(entry: dict) -> str:
    """A row kept from an earlier run than the rest of its table says so (`measured`: its date)."""
    return f" (the run of {entry['measured']})" if "measured" in entry else ""


def _ci(entry: dict, digits: int) -> str:
    low, high = entry["ci95"]
    return f"{entry['mean']:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def grid_heldout_table(figures: dict) -> str:
    head = (
        f"| held out ({figures['policy_test']['decisions']:,} steps) | best-camera accuracy "
        "| pick within 1 % of the best | best among the top 3 | regret |\n|---|---|---|---|---|"
    )
    rows = [
        f"| {label} | {t['accuracy']:.3f} | {t['within_1pct']:.3f} | {t['top3']:.3f} | {t['regret']:.4f} |"
        for label, t in (
            ("policy learning (shipped, `gridworld_depth4.pt`)", figures["policy_test"]),
            ("reward learning", figures["reward_test"]),
        )
    ]
    return "\n".join([head, *rows])


def grid_datasize_table(figures: dict) -> str:
    fractions = list(figures["degradation"]["policy"])
    head = f"| fraction | {' | '.join(fractions)} |\n|---|{'---|' * len(fractions)}"
    rows = [
        f"| {formulation} learning | "
        + " | ".join(f"{figures['degradation'][formulation][f]['accuracy']:.3f}" for f in fractions)
        + " |"
        for formulation in ("policy", "reward")
    ]
    return "\n".join([head, *rows])


def grid_agreement_table(figures: dict) -> str:
    a = figures["agreement"]
    head = (
        f"| {a['beliefs']:,} distinct held-out beliefs | top-1 | pick within 1 % of the best | regret "
        "| normalised regret |\n|---|---|---|---|---|"
    )
    rows = []
    for name, r in a["rows"].items():
        label = GRID_LABELS[name] + (f": camera {a['constant_camera']}" if name == "constant" else "")
        label += " (expected)" if name == "random" else ""
        rows.append(
            f"| {label} | {r['top1_agreement']:.3f} | {r['within_1pct']:.3f} | {r['regret']:.4f} "
            f"| {r['normalised_regret']:.4f} |"
        )
    return "\n".join([head, *rows])


def grid_loop_table(figures: dict) -> str:
    head = (
        "| scheduler | mean entropy (nats) [95 %] | mean MAP error (m) [95 %] | ms per decision |\n"
        "|---|---|---|---|"
    )
    rows = [
        f"| {GRID_LABELS[name]}{_kept(r)} | {_ci(r['mean_entropy'], 3)} | {_ci(r['mean_map_error'], 2)} "
        f"| {r['decision_ms']:.2f} |"
        for name, r in figures["schedulers"].items()
    ]
    return "\n".join([head, *rows])


def _pair_cell(entry: dict) -> str:
    d = entry["difference"]
    low, high = d["ci95"]
    text = f"{d['mean']:+.3f} [{low:+.3f}, {high:+.3f}] ({100 * entry['relative']:+.1f} %), {entry['wins']}"
    if "losses" in entry:
        text += f"/{entry['losses']}, p = {entry['sign_test_p']:.2g}"
    return text


def grid_paired_table(figures: dict) -> str:
    signs = all("losses" in row["entropy"] for row in figures["paired"].values())  # runs before: wins only
    seeds = "seeds lower/higher, sign test" if signs else "seeds lower"
    head = (
        f"| first - second | entropy (nats) [95 %] (relative), {seeds} "
        f"| MAP error (m) [95 %] (relative), {seeds} |\n|---|---|---|"
    )
    rows = []
    for pair, row in figures["paired"].items():
        first, second = pair.split(" - ")
        cells = f"{_pair_cell(row['entropy'])} | {_pair_cell(row['map_error'])}"
        rows.append(f"| {first} - {second}{_kept(row)} | {cells} |")
    return "\n".join([head, *rows])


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


def fleming_closed_loop_table(*runs: dict) -> str:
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


def main(argv: list[str] | None = None, root: Path = ROOT) -> int:
    """`python -m benchmarks tables [--check]` (benchmarks.documents.command.main)."""
    from benchmarks.documents.command import main as documents_main

    return documents_main(argv, root)


if __name__ == "__main__":
    sys.exit(main())
