"""The search benchmark's paragraphs (README.md and docs/search.md), from docs/benchmarks/search.json and the
runs beside it: what was run, what the rows show, and the pairings a sentence names."""

from __future__ import annotations

from benchmarks.documents.blocks import interval, prose, seeds
from benchmarks.tables import ANCHOR, LONE, paired_with
from sim.sweeps.statistics import steps_to_capture

REFERENCES = ("oracle", "all-questions", "clairvoyant")  # rows that read the truth: bounds, not policies
COMMAND = "python -m benchmarks search --json --seeds 100 --workers 2 --schedulers ROWS --results DIR"


def mean(figures: dict, row: str) -> str:
    return f"{figures['schedulers'][row]['mean_capture_step']:.1f}"


def has(figures: dict, *rows: str) -> bool:
    return all(row in figures["schedulers"] for row in rows)


def pairing(figures: dict, row: str, other: str, digits: int = 1) -> str:
    """'-4.3 steps, 95 % [-8.1, -0.8] (clear of zero), sooner on 49 seeds and later on 47 (sign test p =
    0.92)': the row's capture step minus the other's, paired by seed."""
    entry = paired_with(figures, row, other)
    if entry is None or entry["mean_difference"] is None:
        return "not paired (a row lacks captured episodes)"
    low, high = entry["mean_difference_ci95"]
    clear = "clear of zero" if low > 0 or high < 0 else "which includes zero"
    return (
        f"{entry['mean_difference']:+.{digits}f} steps, 95 % {interval((low, high), f'+.{digits}f')} "
        f"({clear}), sooner on {entry['wins']} seeds and later on {entry['losses']} "
        f"(sign test p = {entry['sign_test_p']:.2g})"
    )


def runs(figures: dict) -> str:
    """What the table was measured on."""
    first, count, steps = figures["first_seed"], figures["seeds"], figures["steps"]
    return prose(
        "Measured by `python -m benchmarks search` (`docs/benchmarks/search.json`) on "
        f"{seeds(first, count)}, "
        f"{figures['episodes_per_scheduler']} episodes a row (on a seed every row meets the same robber "
        "start "
        f"and route), at most {steps} decision steps of 1 s each, a question every 5 steps; capture steps "
        "count from 1. The default row is `python -m sim.run`'s own scheduler "
        f"(`{figures['default_scheduler']}`"
        ") with the scene's question set and moves (chosen on the tuning seeds: "
        "`docs/questions.md`); a row named `... 68` asks the testbed's 68 questions, "
        "`... swift` drives the swift moves (the others the steady ones), and the other rows ask the "
        "paper's 16."
    )


def _captured(figures: dict) -> str:
    missed = [name for name, entry in figures["schedulers"].items() if entry["capture_rate"] < 1.0]
    if not missed:
        return "Every episode of every row ended in a capture."
    return f"Rows with uncaptured episodes: {', '.join(f'`{n}`' for n in missed)}."


def _soonest(figures: dict) -> str:
    policies = [n for n in figures["schedulers"] if n not in (*REFERENCES, "default")]
    best = min(policies, key=lambda n: figures["schedulers"][n]["mean_capture_step"])
    return (
        f"Of the question policies `{best}` catches the robber soonest ({mean(figures, best)} steps on "
        f"average, against the lone robot's {mean(figures, LONE)}"
        + (f" and the oracle's {mean(figures, 'oracle')})." if has(figures, "oracle") else ").")
    )


def oracle_beaten(figures: dict) -> str:
    """How often some row catches the robber sooner than the oracle (when the JSON lists it)."""
    if "oracle_beaten_on" not in figures:
        return ""
    beaten = figures["oracle_beaten_on"]
    if not beaten:
        return "No row catches the robber sooner than the oracle on any seed."
    counts: dict[str, int] = {}
    for seed in beaten:
        for name in seed["sooner"]:
            counts[name] = counts.get(name, 0) + 1
    most = max(counts, key=lambda n: counts[n])
    return (
        f"The oracle is not a strict limit: on {len(beaten)} of the {figures['seeds']} seeds some row "
        f"catches the robber sooner than it (`{most}` on {counts[most]} of them)."
    )


def notes(figures: dict) -> str:
    """The README's sentences under the table."""
    parts = [_soonest(figures), _captured(figures), oracle_beaten(figures)]
    if has(figures, ANCHOR) and figures.get("best_baseline"):
        best = figures["best_baseline"]
        parts.append(
            f"`{ANCHOR}` against the best cheap baseline, `{best}`: {pairing(figures, ANCHOR, best)}."
        )
    return prose(" ".join(p for p in parts if p))


def method(figures: dict) -> str:
    """docs/search.md's account of the run: seeds, steps, bootstrap, timings."""
    boot = figures["bootstrap"]
    return prose(
        runs(figures),
        f"`x oracle` is the row's mean over the oracle's; intervals are {100 * boot['level']:g} % "
        f"{boot['method']} bootstraps over the episodes ({boot['resamples']:,} resamples, seeded), and the "
        "paired columns give the mean over seeds of the row's capture step minus the other's, with its "
        "bootstrap interval, the seeds it was sooner / later, and the two-sided sign test. The best "
        f"baseline is the cheap row (`uncertain`, `likely-room`, `most-mass`, `random`, with either set) of "
        f"the lowest mean: `{figures['best_baseline']}`. Decision times are wall milliseconds of the "
        "scheduler's `select` measured inside the sweep on the shared 2-core machine, so upper figures. "
        "Rows added later were run alone on the same seeds and merged by `python -m benchmarks.search "
        "A.json B.json ...`, which recomputes every paired figure over all rows.",
    )


def _pair_item(figures: dict, row: str, other: str, lead: str) -> str:
    return (
        f"- {lead}: `{row}` ({mean(figures, row)} steps) against `{other}` ({mean(figures, other)}): "
        f"{pairing(figures, row, other)}."
    )


PAIRS = (  # (row, other, what the pairing asks), each shown when both rows ran
    ("decision 68", "decision", "The testbed's 68 questions against the paper's 16, with the decision VOI"),
    ("uncertain 68", "uncertain", "The same, with the uncertainty rule"),
    ("decision", "uncertain", "The decision VOI against the best rule of the 16"),
    ("cnn-decision", "decision", "The network of the decision VOI against the decision VOI"),
    ("cnn T=1", "exact", "The paper's network at depth 1 against exact VOI at depth 1"),
    ("cnn T=3", "exact", "The paper's network at depth 3 against exact VOI at depth 1"),
    ("cnn T=1 68", "exact 68", "The 68-question network at depth 1 against exact VOI with the 68"),
    ("cnn T=2 68", "exact 68", "The 68-question network at depth 2 against exact VOI with the 68"),
    ("exact 68", "exact", "Exact VOI with the 68 against the 16"),
    ("lookahead 68 swift", "decision 68 swift", "Two questions deep against one, both with the swift moves"),
)


def findings(figures: dict) -> str:
    """docs/search.md's pairings, each between two rows of the table."""
    items = [_pair_item(figures, a, b, lead) for a, b, lead in PAIRS if has(figures, a, b)]
    best = figures.get("best_baseline")
    if best and has(figures, ANCHOR, best):
        items.append(_pair_item(figures, ANCHOR, best, "The decision VOI against the best cheap baseline"))
    touched = [e for e in figures["episodes"] if e.get("collisions")]
    where = "; ".join(f"`{e['scheduler']}` on seed {e['seed']}: {e['collisions']} contacts" for e in touched)
    items.append(
        f"- Episodes in which the cop touched a wall, furniture or the robber: {len(touched)} of "
        f"{len(figures['episodes'])}" + (f" ({where})." if touched else ".")
    )
    return prose(*items)


def oracle_seeds(figures: dict) -> str:
    """The seeds on which a row beat the oracle, each with the rows and their steps (when listed)."""
    if "oracle_beaten_on" not in figures:
        return prose("This run's JSON does not list the seeds on which a row beats the oracle.")
    lines = [oracle_beaten(figures)]
    for entry in figures["oracle_beaten_on"]:
        rows = ", ".join(f"`{name}` {step}" for name, step in entry["sooner"].items())
        lines.append(f"- seed {entry['seed']}: the oracle {entry['oracle']}; {rows}{_oracle_then(entry)}")
    return prose(*lines)


MISSED = {
    "range": "farther than the capture range",
    "view": "in range but outside the camera's view",
    "detection": "in range and in view, yet not detected (occluded, or the detector missed it)",
}


def _oracle_then(entry: dict) -> str:
    """Where the oracle's cop stood when the soonest row caught the robber (runs that record it)."""
    then = entry.get("oracle_then")
    if then is None:
        return ""
    return (
        f". At step {then['step']} the robber stood {then['distance_m']:.2f} m from the oracle's cop, "
        f"{then['bearing_deg']:+.0f} degrees off its heading: {MISSED[then['missed']]}"
    )


def _capture(figures: dict, row: str, seed: int) -> int | None:
    for episode in figures["episodes"]:
        if episode["scheduler"] == row and episode["seed"] == seed:
            return steps_to_capture(episode)
    raise KeyError(f"{row} on seed {seed}")


def _coverage(belief: dict, when: str) -> str:
    c = belief["schedulers"]["exact"][f"coverage_{when}_capture"]
    return f"{c['50']:.3f} / {c['90']:.3f}"


def keep_clear(figures: dict, turned: dict, before: dict) -> str:
    """The oracle's seed 14 now, and the belief's calibration with the held-back cop's turn."""
    return prose(
        "The held-back cop now turns its camera toward what the sensor finds; on seed 14 the oracle "
        f"catches the robber at step {_capture(figures, 'oracle', 14)}. The belief stays calibrated with it "
        f"(`python -m benchmarks belief --json --episodes {turned['episodes']}`, "
        f"`docs/benchmarks/belief_keep_clear_turn.json`, exact VOI, {seeds(0, turned['episodes'])}, "
        f"{turned['steps_per_episode']} steps going on after the capture): the truth lies inside the 50 % / "
        f"90 % regions at {_coverage(turned, 'before')} of the steps before the capture and "
        f"{_coverage(turned, 'after')} after it ({_coverage(before, 'before')} and "
        f"{_coverage(before, 'after')}"
        f" before the change, `docs/benchmarks/belief_close_range_after.json`), log score "
        f"{turned['schedulers']['exact']['log_score']:.2f} nats "
        f"({before['schedulers']['exact']['log_score']:.2f})."
    )


def _same_steps(run: dict, row: str, table_run: dict, table_row: str) -> str:
    """Whether a rerun's row caught the robber at the same steps as the table's row on the same seeds."""
    mine = {e["seed"]: e["capture_step"] for e in run["episodes"] if e["scheduler"] == row}
    theirs = {e["seed"]: e["capture_step"] for e in table_run["episodes"] if e["scheduler"] == table_row}
    same = sum(mine[s] == theirs.get(s) for s in mine)
    return f"the same capture step as the table's `{table_row}` on {same} of its {len(mine)} seeds"


def decision_timing(figures: dict, quiet: dict, quiet68: dict) -> str:
    """The decision VOI's time a decision, on the quiet machine and inside the table's sweep."""
    alone, inside = (
        quiet["schedulers"]["decision"]["decision_ms"],
        figures["schedulers"]["decision"]["decision_ms"],
    )
    alone68 = quiet68["schedulers"]["default 68"]["decision_ms"]
    inside68 = figures["schedulers"][ANCHOR]["decision_ms"]
    return prose(
        f"A decision takes a median of {alone['median']:.1f} ms (p95 {alone['p95']:.1f} ms) over the "
        f"{alone['decisions']} decisions of {seeds(quiet['first_seed'], quiet['seeds'])} on the quiet "
        "machine "
        '(`docs/benchmarks/search_decision_quiet.json`, `--schedulers "default,decision"`; '
        f"{_same_steps(quiet, 'decision', figures, 'decision')}), and {inside['median']:.1f} ms (p95 "
        f"{inside['p95']:.1f} ms) inside the table's sweep on the busy machine. With the testbed's 68 "
        f"questions: {alone68['median']:.1f} ms (p95 {alone68['p95']:.1f} ms) on the quiet machine "
        f"({seeds(quiet68['first_seed'], quiet68['seeds'])}, `docs/benchmarks/search_decision68_quiet.json`, "
        f"the row then named `default 68`; {_same_steps(quiet68, 'default 68', figures, ANCHOR)}), and "
        f"{inside68['median']:.0f} ms (p95 {inside68['p95']:.0f} ms) inside the table's sweep."
    )


def cnn_decision_data(network: dict) -> str:
    """docs/search.md's account of the decision network's data and training (decision_cnn.json)."""
    data, split, runs_ = network["data"], network["split"], network["runs"]
    first, last = data["seeds"]
    held = len(split["validation_seeds"]) + len(split["test_seeds"])
    soft = next(r for r in runs_.values() if r["label_temperature"] > 0)
    chosen = runs_[network["chosen"]]
    return prose(
        f"- Data: `python -m sim.dataset --episodes {last - first + 1} --steps 400 --depth 1 --seed {first} "
        f"--workers 2 --labels decision --cop-samples {data['cop_samples']} --schedulers "
        f"{','.join(data['schedulers'])}` (not committed): each episode until its capture, every question "
        "time's belief with the decision VOI of all 16 questions where the cop stood and at "
        f"{data['cop_samples']} reachable goal cells drawn for it ({data['beliefs_where_the_cop_stood']:,} "
        f"beliefs, {data['rows']:,} rows). A test checks the labels against `tour_values` at the stored "
        "places "
        "and the cop maps against `GoalChooser.reach`.",
        "- Training: `python -m benchmarks decision_cnn --data decision.npz --json` "
        f"(`docs/benchmarks/decision_cnn.json`): split by episode (seeded; {last - first + 1 - held} "
        "training, "
        f"{len(split['validation_seeds'])} validation, {len(split['test_seeds'])} test episodes), early "
        "stopping on the validation seconds lost (the best question's decision VOI minus the pick's, on the "
        "beliefs where the cop stood); hard labels, soft labels (a softmax over "
        f"{soft['label_temperature']:g} s) and the vector regression were tried, `{network['chosen']}` "
        "chosen "
        f"on validation ({chosen['validation']['seconds_lost']:.3f} s lost).",
        cnn_decision_test(network),
    )


def cnn_decision_test(network: dict) -> str:
    test, base = network["test"], network["baselines"]
    others = "; ".join(
        f"{name}{' (' + repr(network['constant_question']) + ')' if name == 'constant' else ''} "
        f"{b['seconds_lost']:.2f} s (top-1 {b['top1_agreement']:.2f})"
        for name, b in base.items()
    )
    return (
        f"- On the {test['decisions']} distinct held-out beliefs it picks the best question at "
        f"{test['top1_agreement']:.2f} (top 3: {test['top3_agreement']:.2f}) and loses "
        f"{test['seconds_lost']:.2f} s a decision; the baselines on the same beliefs: {others}. "
        f"{network['decision_ms_median']:.1f} ms a decision alone."
    )


def cnn_decision_loop(figures: dict) -> str:
    row = figures["schedulers"]["cnn-decision"]
    return prose(
        f"- Closed loop (the table): {row['decision_ms']['median']:.1f} ms a decision in the sweep; "
        f"against `decision`: {pairing(figures, 'cnn-decision', 'decision')}; against `uncertain`: "
        f"{pairing(figures, 'cnn-decision', 'uncertain')}."
    )


def _beats(figures: dict, row: str, other: str) -> bool:
    entry = paired_with(figures, row, other)
    return bool(entry and entry["mean_difference_ci95"] and entry["mean_difference_ci95"][1] < 0)


def plan_results(figures: dict, plan: dict) -> str:
    """The POMCP planner in the table, its timings, and the runs that chose its settings (plan.json)."""
    verdict = "beats" if _beats(figures, "plan", "uncertain") else "does not beat"
    ms, budget = figures["schedulers"]["plan"]["decision_ms"], plan["decision_ms_budget_0_5_s"]
    simulations = budget["simulations_last_decision"]
    tuning = plan["tuning_seeds_100_119_500_simulations"]
    chosen = next(v for k, v in tuning.items() if "(the default)" in k)
    sixty = plan["schedulers"]
    return prose(
        "Measured on the search's seeds (500 simulations a decision; `docs/benchmarks/search_plan.json`, "
        "the planner's episodes with the rows it is paired with, kept when the planner left the table): "
        f"**the planner {verdict} the strongest cheap baseline of the 16.** `plan` against `uncertain`: "
        f"{pairing(figures, 'plan', 'uncertain')}; "
        f"`decision` takes {mean(figures, 'decision')}; against the lone robot: "
        f"{pairing(figures, 'plan', 'none')}.",
        f"Its decisions took {ms['median']:.0f} ms (median; p95 {ms['p95']:.0f} ms) with 500 simulations on "
        f"the busy machine; with the default 0.5 s budget the search stops in time (median "
        f"{budget['median']:.0f} ms, p95 {budget['p95']:.0f} ms on seeds 0-4, {min(simulations):,}-"
        f"{max(simulations):,} simulations at the last decision: `docs/benchmarks/plan.json`), but a "
        "wall-time budget makes the run depend on the machine. Its settings were chosen on seeds 100-119 "
        f"({chosen['mean_capture_step']:.1f} against `uncertain`'s "
        f"{tuning['uncertain']['mean_capture_step']:.1f}"
        " there), except that the standard-error test was added after the margin alone lost on seeds 0-19; "
        "the planner's own 60-seed run before the keep-clear fix is kept in the same file "
        f"({sixty['plan (500 simulations)']['mean_capture_step']:.1f} steps against `uncertain`'s "
        f"{sixty['uncertain']['mean_capture_step']:.1f}).",
    )


def summary_line(figures: dict) -> str:
    """The main command's summary for the default row's seed 0, as `python -m sim.run` prints it (the
    speed, which the benchmark does not keep, as S)."""
    episode = next(e for e in figures["episodes"] if e["scheduler"] == "default" and e["seed"] == 0)
    caught = f"captured at step {episode['capture_step']}" if episode["captured"] else "not captured"
    return (
        "```\n"
        f"fleming seed 0 scheduler {episode['scheduler_used']}: {caught}; {episode['steps']} steps, "
        f"{episode['questions']} questions, mean entropy {episode['mean_entropy']:.3f} nats, mean MAP error "
        f"{episode['mean_map_error_m']:.2f} m, S steps/s\n```"
    )
