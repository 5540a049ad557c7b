"""docs/questions.md's blocks: the look-ahead teacher, the network that learned it, and the default's choice
on the tuning seeds (docs/benchmarks/tuning.json), with the measurements that explain it (driving.json,
seconds_saved.json, questions_networks.json) and the report seeds' confirmation (search.json)."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy import stats

from benchmarks import protocol
from benchmarks.documents.blocks import image, interval, prose, seeds, table
from benchmarks.documents.search_page import pairing
from benchmarks.search import steps_by_seed
from benchmarks.tables import paired_with
from planning.questions.opening import OpeningBook
from sim.sweeps.statistics import capture_statistics, detectable, paired_comparison

PAGE = "docs/questions.md"
TEACHER = "lookahead 68 swift"
RULE = "decision 68 swift"  # the depth-1 rule with the same moves and questions as the teacher
NETWORK = "cnn-decision 68 swift"
INCUMBENT = "decision 68"
TUNING_COMMAND = (
    "python -m benchmarks tuning --json --workers 2 --results DIR --schedulers "
    "'decision 68,cnn-decision 68 swift,decision 68 swift,lookahead 68 swift,uncertain 68,exact 68,"
    "cnn T=1 68,decision,cnn-decision'"
)


def _ms(entry: dict) -> str:
    median = entry["decision_ms"]["median"]
    return "-" if median is None else f"{median:.1f}"


def _versus(entry: dict | None) -> str:
    if entry is None or entry["mean_difference"] is None:
        return "-"
    return (
        f"{entry['mean_difference']:+.1f} {interval(entry['mean_difference_ci95'], '+.1f')} "
        f"({entry['wins']}/{entry['losses']}, p = {entry['sign_test_p']:.2g})"
    )


def tuning_table(figures: dict) -> str:
    """One row per candidate: the mean capture step with its interval, the median, the capture rate, the
    median decision time, the paired comparison against the incumbent, and what the rule made of it."""
    choice = figures["choice"]
    incumbent = choice["incumbent"]

    def verdict(name: str) -> str:
        if name == choice["chosen"]:
            return "**chosen**" if not choice["kept"] else "**kept** (the incumbent)"
        if name == incumbent:
            return "the incumbent, replaced"
        if name in choice["left_out"]:
            return "out: missed a capture"
        if name in choice["too_slow"]:
            return "out: decides in more than 10 ms"
        if name in choice["sooner_than_incumbent"]:
            return "sooner, not the soonest"
        return "not sooner than the incumbent"

    rows = []
    for name, entry in figures["schedulers"].items():
        rows.append(
            [
                f"`{name}`",
                f"{entry['mean_capture_step']:.1f} {interval(entry['mean_capture_step_ci95'])}",
                f"{entry['median_capture_step']:g}",
                f"{entry['capture_rate']:.2f}",
                _ms(entry),
                "-" if name == incumbent else _versus(paired_with(figures, name, incumbent)),
                verdict(name),
            ]
        )
    head = [
        "row",
        "mean step [95 %]",
        "median",
        "caught",
        "decision ms",
        f"vs `{incumbent}` (won/lost)",
        "rule",
    ]
    return table(head, rows)


def tuning_runs(figures: dict) -> str:
    """What the tuning table was measured on, and the rule that judged it."""
    first, last = figures["first_seed"], figures["first_seed"] + figures["seeds"] - 1
    commit = figures["choice"]["rule_commit"]
    return prose(
        f"`{TUNING_COMMAND}` (`docs/benchmarks/tuning.json`): the candidates on the tuning seeds "
        f"{first}-{last}, "
        f"at most {figures['steps']} steps, the same robber on a seed for every row. The rule "
        "(`benchmarks/protocol.py`, "
        + (f"as of commit `{commit[:10]}`, " if commit else "")
        + "written before this run): a candidate catches in every episode; a challenger decides in at most "
        "10 ms (median); it is chosen over the incumbent only when it catches sooner, seed-paired, with "
        "the sign test's p < 0.05 and the paired interval below zero; the soonest such challenger is "
        "chosen, and it ships only when the report seeds and then the fresh block confirm it (rule 5, "
        "added after this run from the same criterion: below)."
    )


def _steps(entry: dict, medians: bool) -> str:
    said = f"{entry['mean_capture_step']:.1f}"
    return f"{said}, median {entry['median_capture_step']:g}" if medians else said


def _pair_items(figures: dict, pairs: tuple[tuple[str, str, str], ...], medians: bool = False) -> list[str]:
    """A bullet per (row, other, what it asks) whose two rows ran: the means (and medians) and the
    seed-paired comparison."""
    per = figures["schedulers"]
    return [
        f"- {lead}: `{row}` ({_steps(per[row], medians)} steps) against `{other}` "
        f"({_steps(per[other], medians)}): {pairing(figures, row, other)}."
        for row, other, lead in pairs
        if row in per and other in per
    ]


def _verdict(figures: dict) -> str:
    """The tuning run's choice in one sentence: the incumbent kept, or the challenger chosen and how."""
    choice = figures["choice"]
    if choice["kept"]:
        return f"The rule keeps `{choice['incumbent']}`: no challenger passed it."
    return (
        f"The rule chooses `{choice['chosen']}` over `{choice['incumbent']}` on the tuning seeds: "
        f"{pairing(figures, choice['chosen'], choice['incumbent'])}."
    )


def tuning_reading(figures: dict) -> str:
    """What the tuning run says about the teacher, the network and the moves."""
    per = figures["schedulers"]
    items = _pair_items(
        figures,
        (
            (TEACHER, RULE, "The teacher against the depth-1 rule, both with the swift moves"),
            (TEACHER, INCUMBENT, "The teacher against the incumbent"),
            (NETWORK, RULE, "The network against the depth-1 rule it is to beat, the same moves"),
            (NETWORK, TEACHER, "The network against its teacher"),
            (RULE, INCUMBENT, "The swift moves alone: the depth-1 rule with them against without"),
        ),
    )
    if TEACHER in per and NETWORK in per:
        items.append(
            f"- Decision time (median): the teacher {_ms(per[TEACHER])} ms, "
            f"the network {_ms(per[NETWORK])} ms"
            + (f", the depth-1 rule {_ms(per[RULE])} ms." if RULE in per else ".")
        )
    return prose(_verdict(figures), *items)


def networks_table(figures: dict) -> str:
    """The networks trained on the teacher's labels: their data, their validation figures and their
    closed-loop capture steps on tuning seeds, against the depth-1 rule with the same moves."""
    loop = figures["closed_loop"]["rows"]
    rule = loop[RULE]["capture_steps"]
    rows = []
    for name, net in figures["networks"].items():
        v = net["validation"]
        label = f"`{name}`" + (" (shipped)" if net["shipped"] else "")
        row = [
            label,
            str(net["beliefs"]),
            f"{v['mean_loss']:.3f}",
            f"{v['top1_agreement']:.2f}",
            f"{v['regret']:.3f}",
        ]
        closed = loop.get(name)
        if closed is None:
            row += ["-", "-", "-"]
        else:
            steps = closed["capture_steps"]
            mean = capture_statistics([s for s in steps if s is not None])["mean_capture_step"]
            row += [
                f"{mean:.1f}",
                _versus(paired_comparison(steps, rule)),
                f"{closed['decision_ms_median']:.1f}",
            ]
        rows.append(row)
    head = [
        "network",
        "beliefs",
        "validation loss",
        "top-1 agreement",
        "regret",
        "mean step",
        f"vs `{RULE}` (won/lost)",
        "decision ms",
    ]
    return table(head, rows)


def networks_reading(figures: dict) -> str:
    loop, data = figures["closed_loop"], figures["datasets"]
    first, last = loop["seeds"]
    rule = loop["rows"][RULE]["capture_steps"]
    teacher = loop["rows"][TEACHER]["capture_steps"]
    said = []
    for name, entry in data.items():
        said.append(
            f"`{name}`: {entry['episodes']} episodes, {entry['beliefs']} beliefs, `{entry['command']}`"
        )
    shipped = next(n for n, net in figures["networks"].items() if net["shipped"])
    return prose(
        "`docs/benchmarks/questions_networks.json`. The datasets (seed block 20000-29999, apart from "
        "every table's seeds): " + "; ".join(said) + ". "
        "The second holds the beliefs the first network visits when it chooses (one round of DAgger), each "
        "labelled with the teacher's values. Each network: "
        f"`{figures['networks'][shipped]['command']}` and its variants; the vector formulation gives all 68 "
        "values in one forward pass. Validation figures are those of the last epoch on the held-out "
        "episodes; regret is the teacher's value lost by the network's choice, as a share of the best "
        f"question's. The closed loop: {loop['how']}. The shipped network is the one of the lowest "
        "validation "
        "loss. On the same seeds the teacher itself caught in "
        f"{capture_statistics([s for s in teacher if s is not None])['mean_capture_step']:.1f} steps and the "
        f"depth-1 rule in {capture_statistics([s for s in rule if s is not None])['mean_capture_step']:.1f} "
        f"(seeds {first}-{last})."
    )


def driving_table(figures: dict) -> str:
    rows = []
    for name, entry in figures["variants"].items():
        settings = {**entry["settings"]["navigator"], **entry["settings"]["search"]}
        said = ", ".join(f"{k} {v:g}" for k, v in settings.items()) or "the defaults"
        rows.append(
            [
                f"`{name}`",
                said,
                f"{entry['mean_capture_step']:.1f} {interval(entry['mean_capture_step_ci95'])}",
                f"{entry['median_capture_step']:g}",
                str(entry["collisions"]),
                _versus(entry.get("vs_steady")),
            ]
        )
    return table(
        ["moves", "settings", "mean step [95 %]", "median", "contacts", "vs `steady` (won/lost)"], rows
    )


def driving_reading(figures: dict) -> str:
    first, last = figures["seeds"]
    return prose(
        "`python -m benchmarks driving --json --workers 2` (`docs/benchmarks/driving.json`): the depth-1 "
        "rule "
        f"with the 68 questions, every variant of the cop's driving on the tuning seeds {first}-{last}, "
        f"at most {figures['steps']} steps. The swift moves (`--moves swift`: cruise 0.5 m/s, corners "
        "0.25 m/s) were chosen from these on these seeds; the steady moves are the ones every older row "
        "of the search table was measured with."
    )


def driving_all_reading(figures: dict) -> str:
    """The variants rerun on the whole tuning block, after the choice made on its first 40 seeds."""
    first, last = figures["seeds"]
    v = figures["variants"]
    best = min(v, key=lambda n: v[n]["mean_capture_step"])
    lowest = (
        "the lowest mean"
        if best == "swift"
        else f"the lowest mean is `{best}`'s, {v[best]['mean_capture_step']:.1f} ({_contacts(v[best])})"
    )
    return prose(
        f"The same variants on all {last - first + 1} tuning seeds, {first}-{last} "
        "(`python -m benchmarks driving --json --workers 2 --seeds 100`, "
        "`docs/benchmarks/driving_all_tuning.json`), run after the choice: `swift` "
        f"{v['swift']['mean_capture_step']:.1f} steps ({_contacts(v['swift'])}) against "
        f"`steady` {v['steady']['mean_capture_step']:.1f}; {lowest}. The moves were not chosen again: "
        "every swift row of the tables drives `swift` as chosen on the first 40 seeds."
    )


def _contacts(entry: dict) -> str:
    n = entry["collisions"]
    return f"{n} contact" + ("" if n == 1 else "s")


def seconds_saved_figure(figures: dict) -> str:
    return image(figures["plot"], PAGE, "Predicted against actual seconds saved")


def seconds_saved_reading(figures: dict) -> str:
    first, last = figures["seeds"]
    items = []
    for row, entry in figures["rows"].items():
        if not entry.get("pairs"):
            continue
        r = "-" if entry["correlation"] is None else f"{entry['correlation']:.2f}"
        items.append(
            f"- `{row}`: {entry['pairs']} questions, predicted {entry['mean_predicted_s']:.1f} s saved on "
            f"average, {entry['mean_saved_s']:.1f} s actually lost without them (correlation {r})."
        )
    return prose(
        "`python -m benchmarks seconds_saved --json --workers 2 --seeds "
        f"{last - first + 1} --figure {figures['plot']}` (`docs/benchmarks/seconds_saved.json`), tuning "
        f"seeds {first}-{last}: each "
        f"episode once as it is and once with each of its first {figures['skipped_decisions']} questions "
        "left unasked; a question's actual seconds saved are the capture time without it less the capture "
        "time with it. One pair is noisy (the runs part after the question), so the plot bins them by the "
        "predicted seconds.",
        *items,
    )


def _confirmation(figures: dict, tuning: dict) -> str:
    """Rule 5 on the report seeds for one tuning run's choice."""
    chosen, incumbent = tuning["choice"]["chosen"], tuning["choice"]["incumbent"]
    first, count = figures["first_seed"], figures["seeds"]
    block = f"the report seeds {first}-{first + count - 1}"
    if tuning["choice"]["kept"]:
        return f"The tuning run kept `{incumbent}`; on {block} nothing is to confirm."
    check = protocol.confirmed(figures, chosen, incumbent)
    return (
        f"On {block} (`docs/benchmarks/search.json`, the table on [the search](search.md)), never used "
        f"for a choice, the tuning run's choice `{chosen}` against `{incumbent}`: "
        f"{pairing(figures, chosen, incumbent)}. "
        + (
            "That confirms it (rule 5)."
            if check["confirmed"]
            else "That does not confirm it (rule 5 asks for the sign test and the whole interval "
            f"below zero), so `{incumbent}` stays the default and the fresh block was not run."
        )
    )


def report_reading(figures: dict, tuning: dict) -> str:
    """The report seeds' check of the tuning run's choice (the protocol's rule 5) and of its findings
    (search.json)."""
    verdict = _confirmation(figures, tuning)
    items = _pair_items(
        figures,
        (
            (NETWORK, RULE, "The network against the depth-1 rule with the same moves"),
            (TEACHER, RULE, "The teacher against the depth-1 rule, both swift"),
            (TEACHER, INCUMBENT, "The teacher against the default"),
            (RULE, INCUMBENT, "The swift moves alone"),
        ),
        medians=True,
    )
    return prose(verdict, *items)


LOCALIZE = "localize 68 swift"
LOCALIZE_STEADY = "localize 68"
LOCALIZE_COMMAND = (
    "python -m benchmarks tuning --json --workers 2 --results DIR --schedulers "
    "'decision 68,decision 68 swift,localize 68,localize 68 swift'"
)


def localize_runs(figures: dict) -> str:
    """The second candidate run: the localize rule on the tuning seeds, judged by the same rule."""
    first, last = figures["first_seed"], figures["first_seed"] + figures["seeds"] - 1
    commit = figures["choice"]["rule_commit"]
    return prose(
        f"`{LOCALIZE_COMMAND}` (`docs/benchmarks/tuning_localize.json`): the tuning seeds {first}-{last}, "
        f"at most {figures['steps']} steps, judged by the same rule"
        + (
            f" (`benchmarks/protocol.py` as of commit `{commit[:10]}`, unchanged since the first run)"
            if commit
            else ""
        )
        + ". The `decision` rows repeat the first run's episodes exactly (the same seeds, the same code)."
    )


def localize_report(figures: dict, tuning: dict) -> str:
    """Rule 5 for the localize run's choice, and the rule against the others with the same moves."""
    items = _pair_items(
        figures,
        (
            (LOCALIZE, RULE, "Against the depth-1 rule with the same moves"),
            (LOCALIZE, TEACHER, "Against the two-question teacher, the same moves"),
            (LOCALIZE, NETWORK, "Against the network, the same moves"),
            (LOCALIZE_STEADY, INCUMBENT, "With the steady moves, against the default"),
        ),
        medians=True,
    )
    per = figures["schedulers"]
    if LOCALIZE in per:
        items.append(f"- Decision time (median): {_ms(per[LOCALIZE])} ms.")
    return prose(_confirmation(figures, tuning), *items)


CLAIRVOYANT = "clairvoyant"


def answers_table(figures: dict) -> str:
    """Per row: its mean capture step on these seeds, and what its answers did to the belief."""
    rows = []
    for name, entry in figures["rows"].items():
        rows.append(
            [
                f"`{name}`",
                f"{entry['mean_capture_step']:.1f}",
                str(entry["answers"]),
                f"{entry['mean_bits']:.2f}",
                f"{entry['mean_expected_bits']:.2f}",
                f"{entry['mean_near_gain']:.3f} {interval(entry['near_gain_ci95'], '.3f')}",
                f"{entry['share_nearer']:.2f}",
            ]
        )
    head = ["row", "mean step", "answers", "bits moved", "bits expected", "belief brought near", "nearer"]
    return table(head, rows)


def answers_reading(figures: dict) -> str:
    """What the answers say about the clairvoyant's lead over the rules that read only the belief."""
    first, last = figures["seeds"]
    per = figures["rows"]
    others = {n: e for n, e in per.items() if n != CLAIRVOYANT}
    said = (
        "`python -m benchmarks answers --json --workers 2` (`docs/benchmarks/answers.json`): every answer "
        f"of each row on the report seeds {first}-{last} (at most {figures['steps']} steps), measured alone: "
        "the belief the question was chosen on against that belief times the answer's likelihood. Bits "
        "moved: how far the answer moved the belief (the KL divergence of the posterior from the prior); "
        "bits expected: what the question's answer was worth to a reader of the belief alone (its mutual "
        "information with the robber's cell, at most 1); belief brought near: the posterior's mass within "
        f"{figures['near_m']:g} m of the robber less the prior's; nearer: the share of answers that "
        "raised it."
    )
    if CLAIRVOYANT not in per or not others:
        return prose(said)
    c = per[CLAIRVOYANT]
    best = max(others, key=lambda n: others[n]["mean_near_gain"])
    low = min(e["mean_bits"] for e in others.values())
    high = max(e["mean_bits"] for e in others.values())
    return prose(
        said,
        f"The clairvoyant's answers move the belief about as far as the others' ({c['mean_bits']:.2f} bits "
        f"an answer against {low:.2f}-{high:.2f}) but bring {c['mean_near_gain']:.3f} of belief near the "
        f"robber, against {others[best]['mean_near_gain']:.3f} for the best of the rules that read only "
        f"the belief (`{best}`): its lead is where its answers move the belief, by a choice made from where "
        "the robber is, which no rule of the belief alone can copy. `localize` maximises the expected "
        "belief near the robber after one answer, so on the beliefs it meets no question of the set can be "
        "expected to bring more." + _near_is_not_capture(others),
    )


def _near_is_not_capture(others: dict) -> str:
    """A sentence when the belief brought near does not order the belief-only rows as their capture does."""
    by_near = sorted(others, key=lambda n: -others[n]["mean_near_gain"])
    by_step = sorted(others, key=lambda n: others[n]["mean_capture_step"])
    if by_near == by_step:
        return ""
    first, second = next((a, b) for a, b in zip(by_step, by_near, strict=True) if a != b)
    return (
        f" Among those rules the belief brought near is not the whole story: `{first}` catches sooner here "
        f"({others[first]['mean_capture_step']:.1f} steps) than `{second}` "
        f"({others[second]['mean_capture_step']:.1f}), whose answers bring more belief near the robber."
    )


# What 100 seeds can show: each challenger against the incumbent, and each swift row against the depth-1
# rule with the same moves, on the tuning block (both tuning runs) and on the report seeds.
POWER_PAIRS = (
    (NETWORK, INCUMBENT),
    (TEACHER, INCUMBENT),
    (LOCALIZE, INCUMBENT),
    (LOCALIZE_STEADY, INCUMBENT),
    (RULE, INCUMBENT),
    (NETWORK, RULE),
    (TEACHER, RULE),
    (LOCALIZE, RULE),
)


def _capture_steps(*runs: dict) -> dict[str, dict[int, int | None]]:
    """Per row, per seed, the capture step of the runs' episodes (a row two runs share has the same
    episodes in both: the tuning runs repeat the incumbent's)."""
    rows = [episode for run in runs for episode in run["episodes"]]
    return {name: steps_by_seed(rows, name) for name in {row["scheduler"] for row in rows}}


def _differences(steps: dict[str, dict[int, int | None]], row: str, other: str) -> list[float] | None:
    """`row`'s capture step less `other`'s on each seed both ran and caught on, in seed order; None
    when a row did not run."""
    if row not in steps or other not in steps:
        return None
    first, second = steps[row], steps[other]
    return [
        float(a - b)
        for s in sorted(first)
        if s in second and (a := first[s]) is not None and (b := second[s]) is not None
    ]


def _detectable(steps: dict[str, dict[int, int | None]], row: str, other: str) -> dict | None:
    """`detectable` over the seeds both rows ran and caught on; None when a row did not run."""
    differences = _differences(steps, row, other)
    return None if differences is None else detectable(differences)


def power_rows(search: dict, tuning: dict, localize: dict) -> list[tuple[str, str, dict | None, dict | None]]:
    """(row, other, on the tuning seeds, on the report seeds) for every pair of POWER_PAIRS."""
    tuned, reported = _capture_steps(tuning, localize), _capture_steps(search)
    return [
        (row, other, _detectable(tuned, row, other), _detectable(reported, row, other))
        for row, other in POWER_PAIRS
    ]


def _seeds_needed(entry: dict | None) -> str:
    if entry is None:
        return "-"
    needed = entry["seeds_to_clear"]
    if needed is None:
        return "none suffice"
    if entry["mean_difference"] > 0:
        return f"{needed} (later)"
    return str(needed)


def power_table(search: dict, tuning: dict, localize: dict) -> str:
    """Per pair: the mean difference and paired s.d. on each block, the half-width of its 95 % interval
    on the block's seeds, and the seeds the report seeds' difference would need to clear zero."""
    rows = []
    for row, other, tuned, reported in power_rows(search, tuning, localize):
        cells = [f"`{row}` vs `{other}`"]
        for entry in (tuned, reported):
            if entry is None:
                cells += ["-", "-"]
            else:
                difference = f"{entry['mean_difference']:+.1f} ± {entry['half_width']:.1f}"
                cells += [difference, f"{entry['paired_sd']:.1f}"]
        cells.append(_seeds_needed(reported))
        rows.append(cells)
    head = [
        "comparison",
        "tuning: difference ± half-width",
        "s.d.",
        "report: difference ± half-width",
        "s.d.",
        "seeds to show the report's difference",
    ]
    return table(head, rows)


def power_reading(search: dict, tuning: dict, localize: dict) -> str:
    """What the spread of the paired differences lets 100 seeds show, and how the tuning seeds' gains
    fared on the report seeds."""
    measured = [(row, other, t, r) for row, other, t, r in power_rows(search, tuning, localize) if t and r]
    if not measured:
        return prose("No pair of rows ran on both blocks.")
    widths = [e["half_width"] for _, _, t, r in measured for e in (t, r)]
    sds = [e["paired_sd"] for _, _, t, r in measured for e in (t, r)]
    chosen = [(row, t, r) for row, other, t, r in measured if other == INCUMBENT and row != RULE]
    shrank = "; ".join(
        f"`{row}` {t['mean_difference']:+.1f} on the tuning seeds, {r['mean_difference']:+.1f} on the "
        "report seeds"
        for row, t, r in chosen
    )
    same = [(row, r) for row, other, _, r in measured if other == RULE]
    needed = ", ".join(f"`{row}` {_seeds_needed(r)}" for row, r in same)
    return prose(
        "Each pair below is the same seeds run by two rows; the difference is one row's capture step "
        "minus the other's, seed by seed (`sim.sweeps.statistics.detectable`, a normal interval beside "
        "the tables' bootstrap ones). Its spread, not the number of episodes a machine can run, is "
        f"what limits the protocol: the paired s.d. is {min(sds):.0f}-{max(sds):.0f} steps, so on a "
        f"block of 100 seeds an interval clears zero only for a mean gain of about "
        f"{min(widths):.1f}-{max(widths):.1f} steps.",
        "The gains the tuning seeds showed against the incumbent shrank on the report seeds: "
        f"{shrank}. A row chosen as the best of several on the same 100 seeds carries the luck of those "
        "seeds with it, which is why the choice is confirmed on seeds no one chose on (rule 5).",
        "At the report seeds' differences with the same moves, a paired comparison would need about "
        f"these many seeds to clear zero: {needed}; the protocol's blocks hold 100 each, fixed before "
        "any of these runs.",
    )


# The wide block: the rows the power section reads, run on 600 more seeds to measure, never to choose.
WIDE_COMMAND = (
    "python -m benchmarks search --json --workers 2 --seeds 600 --first-seed 200 --schedulers "
    "'decision 68,localize 68 swift,decision 68 swift,cnn-decision 68 swift'"
)
WIDE_PAIRS = (
    (LOCALIZE, INCUMBENT),
    (NETWORK, INCUMBENT),
    (RULE, INCUMBENT),
    (LOCALIZE, RULE),
    (NETWORK, RULE),
)


def _wide_pairs(wide: dict) -> list[tuple[str, str, dict, dict]]:
    """(row, other, the bootstrap comparison, `detectable`) for the pairs of WIDE_PAIRS that ran."""
    steps = _capture_steps(wide)
    out = []
    for row, other in WIDE_PAIRS:
        entry, spread = paired_with(wide, row, other), _detectable(steps, row, other)
        if entry is not None and spread is not None and entry["mean_difference"] is not None:
            out.append((row, other, entry, spread))
    return out


def wide_table(wide: dict) -> str:
    """Per row its mean capture step on the wide block; per pair the seed-paired comparison, the paired
    s.d., and whether rule 3's criterion (sign test and interval) would call the first row sooner."""
    per = wide["schedulers"]
    rows = [
        [
            f"`{name}`",
            f"{e['mean_capture_step']:.1f} {interval(e['mean_capture_step_ci95'])}",
            f"{e['median_capture_step']:g}",
            f"{e['capture_rate']:.2f}",
            _ms(e),
        ]
        for name, e in per.items()
    ]
    first = table(["row", "mean step [95 %]", "median", "caught", "decision ms"], rows)
    pairs = []
    for row, other, entry, spread in _wide_pairs(wide):
        sooner = protocol.sooner(entry)
        reverse = paired_with(wide, other, row)
        later = reverse is not None and protocol.sooner(reverse)
        pairs.append(
            [
                f"`{row}` vs `{other}`",
                _versus(entry),
                f"{spread['paired_sd']:.1f}",
                "sooner" if sooner else "later" if later else "neither",
            ]
        )
    second = table(["comparison", "difference [95 %] (won/lost)", "s.d.", "rule 3's criterion"], pairs)
    return first + "\n\n" + second


def wide_reading(wide: dict) -> str:
    """What the wide block says of the differences the 100-seed blocks could not tell."""
    first, count = wide["first_seed"], wide["seeds"]
    measured = _wide_pairs(wide)
    items = [
        f"- `{row}` against `{other}`: {pairing(wide, row, other)}"
        + (
            "; rule 3's criterion would call it sooner."
            if protocol.sooner(entry)
            else "; rule 3's criterion would not call it sooner."
        )
        for row, other, entry, _ in measured
    ]
    widths = [spread["half_width"] for *_, spread in measured]
    return prose(
        f"`{WIDE_COMMAND}` (`docs/benchmarks/search_wide.json`): the incumbent, the best question policy "
        f"of the report table, the depth-1 rule with the swift moves and the network, on {count} more seeds "
        f"({seeds(first, count)}; no dataset, tuning run or table has used them, and the protocol's blocks "
        "lie outside them), at most "
        f"{wide['steps']} steps. A measurement, not a choice: the protocol chooses on the tuning seeds and "
        "confirms on the report seeds and the fresh block, and this block changes neither. "
        + (
            f"Here an interval is {min(widths):.1f}-{max(widths):.1f} steps either side of its mean."
            if widths
            else ""
        ),
        *items,
    )


OPENING = "opening 68 swift"  # the opening book's row: the book, then localize, with the swift moves

# Capture steps by where the robber starts (docs/benchmarks/starts.json joined with a search run).
ROOM_ROWS = (
    "oracle",
    "clairvoyant",
    INCUMBENT,
    RULE,
    LOCALIZE,
    NETWORK,
    OPENING,
)
ROOM_ORDER = ("Hallway east", "Billiard Room", "Library", "Hallway", "Kitchen", "Study", "Dining Room")


def _rooms_of(starts: dict) -> dict[int, str]:
    return {s["seed"]: s["room"] for s in starts["starts"]}


def _grouped_table(
    column: str, figures: dict, group: Callable[[list[int]], list[tuple[str, list[int]]]]
) -> str:
    """Each row of ROOM_ROWS that ran, its mean capture step on each group of seeds (`group` parts the
    run's seeds into labelled groups, an empty group left out), then on all of them."""
    names = [n for n in ROOM_ROWS if n in figures["schedulers"]]
    steps = {n: steps_by_seed(figures["episodes"], n) for n in names}
    seeds_run = sorted(steps[names[0]]) if names else []
    rows = [
        [label, str(len(mine)), *(_mean_cell(steps[n], mine) for n in names)]
        for label, mine in group(seeds_run)
        if mine
    ]
    rows.append(["all", str(len(seeds_run)), *(_mean_cell(steps[n], seeds_run) for n in names)])
    return table([column, "seeds", *(f"`{n}`" for n in names)], rows)


def start_rooms_table(starts: dict, figures: dict) -> str:
    """Per start room (its seeds in this run), each row's mean capture step on those seeds."""
    room_of = _rooms_of(starts)

    def rooms(seeds_run: list[int]) -> list[tuple[str, list[int]]]:
        missing = [s for s in seeds_run if s not in room_of]
        if missing:
            raise ValueError(f"starts.json holds no start for seeds {missing[:3]}...; rerun it on more seeds")
        found = sorted({room_of[s] for s in seeds_run} - set(ROOM_ORDER))
        return [(room, [s for s in seeds_run if room_of[s] == room]) for room in (*ROOM_ORDER, *found)]

    return _grouped_table("start room", figures, rooms)


OPENING_BOOK = "assets/models/fleming68_opening.json"
OPENING_COMMAND = (
    "python -m benchmarks tuning --json --workers 2 --results DIR --schedulers "
    "'decision 68,decision 68 swift,localize 68 swift,opening 68 swift'"
)


def opening_book_table(book: dict) -> str:
    """The book node by node: the seeds that reached it, the question chosen and its rollouts' mean
    capture step, the base rule's own choice there and the runner-up."""
    rows = []
    for key, node in sorted(book["built"]["nodes"].items(), key=lambda kv: (len(kv[0]), kv[0])):
        after = " then ".join("yes" if a == "1" else "no" for a in key) or "(the first question)"
        if node["chosen"] is None:
            rows.append([after, str(node["seeds"]), "- (the base rule)", "-", "-", "-"])
            continue
        tried = {c["question"]: c["mean_capture_step"] for c in node["candidates"]}
        others = [c for c in node["candidates"] if c["question"] != node["chosen"]]
        runner = f"{others[0]['question']} {others[0]['mean_capture_step']:.1f}" if others else "-"
        rows.append(
            [
                after,
                str(node["seeds"]),
                node["chosen"],
                f"{tried[node['chosen']]:.1f}",
                f"{node['base_choice']} {tried[node['base_choice']]:.1f}",
                runner,
            ]
        )
    head = ["after", "seeds", "asks", "mean step", "the base rule's own choice", "runner-up"]
    return table(head, rows)


def opening_runs(book: dict, figures: dict, localize: dict) -> str:
    """How the book was built, and the tuning run that judged it (by the localize run's rule text?)."""
    built = book["built"]
    first, last = built["rollout_seeds"]
    commit = figures["choice"]["rule_commit"]
    same = figures["choice"]["rule"] == localize["choice"]["rule"]
    return prose(
        f"`{built['command']}` (`{OPENING_BOOK}`, {built['minutes']:g} minutes on this machine): the "
        f"rollout seeds {first}-{last} (apart from every table's and dataset's), each rollout cut at "
        f"{built['steps']} steps, the base rule `{book['base']}` with the {book['moves']} moves after the "
        "book. The table gives each node of the book; a node with fewer seeds than the builder's minimum "
        "is left to the base rule.",
        f"Then `{OPENING_COMMAND}` (`docs/benchmarks/tuning_opening.json`): the tuning seeds "
        f"{figures['first_seed']}-{figures['first_seed'] + figures['seeds'] - 1}, at most "
        f"{figures['steps']} steps, judged by the same rule"
        + (f" (`benchmarks/protocol.py` as of commit `{commit[:10]}`" if commit else " (")
        + (
            ", its rule word for word the localize run's)."
            if same
            else "; its rule differs from the localize run's)."
        ),
    )


def _after_book_ms(figures: dict, depth: int) -> float | None:
    """The median time of the opening row's decisions after the book's first `depth` (the base rule's
    alone: the book asks at most that many)."""
    times = [ms for e in figures["episodes"] if e["scheduler"] == OPENING for ms in e["decision_ms"][depth:]]
    return float(np.median(times)) if times else None


def opening_reading(figures: dict, book: dict) -> str:
    """The tuning run's verdict on the book, and the book against its own base rule."""
    items = _pair_items(
        figures,
        (
            (OPENING, LOCALIZE, "The book against its base rule alone, the same moves"),
            (OPENING, RULE, "Against the depth-1 rule with the same moves"),
            (OPENING, INCUMBENT, "Against the incumbent"),
        ),
    )
    per = figures["schedulers"]
    depth = OpeningBook.from_json(book).depth
    after = _after_book_ms(figures, depth)
    if OPENING in per and after is not None:
        items.append(
            f"- Decision time (median): {_ms(per[OPENING])} ms over all its decisions, the book's "
            f"included (they take next to none); {after:.1f} ms over the decisions after the first "
            f"{depth} of each episode, the base rule's alone."
        )
    return prose(_verdict(figures), *items)


OPENING_ROLLOUT_COMMAND = (
    "python -m benchmarks search --json --workers 2 --seeds 200 --first-seed 40000 --schedulers "
    "'opening 68 swift,localize 68 swift'"
)


def opening_report(figures: dict, tuning: dict, rollout: dict) -> str:
    """Rule 5 for the opening run's choice on the report seeds, and the book against its base rule on
    the three blocks: the rollout seeds it was chosen on, the tuning seeds and the report seeds."""
    blocks = (
        (rollout, f"on the rollout seeds the book was chosen on (`{OPENING_ROLLOUT_COMMAND}`, "
         "`docs/benchmarks/search_opening_rollout_seeds.json`)"),
        (tuning, "on the tuning seeds"),
        (figures, "on the report seeds"),
    )  # fmt: skip
    items = [
        f"- The book against its base rule alone, the same moves, {where}: `{OPENING}` "
        f"({_steps(run['schedulers'][OPENING], True)} steps) against `{LOCALIZE}` "
        f"({_steps(run['schedulers'][LOCALIZE], True)}): {pairing(run, OPENING, LOCALIZE)}."
        for run, where in blocks
        if OPENING in run["schedulers"] and LOCALIZE in run["schedulers"]
    ]
    return prose(_confirmation(figures, tuning), *items)


BEHIND = ("Hallway east", "Billiard Room")  # east of the cop's start: its first moves lead away from them


def _room_mean(steps: dict[int, int | None], seeds_in: list[int]) -> float | None:
    """The mean capture step on these seeds; None unless every one of them ended in a capture."""
    caught = [steps.get(s) for s in seeds_in]
    done = [c for c in caught if c is not None]
    return sum(done) / len(done) if done and len(done) == len(caught) else None


def _mean_cell(steps: dict[int, int | None], seeds_in: list[int]) -> str:
    mean = _room_mean(steps, seeds_in)
    return "-" if mean is None else f"{mean:.1f}"


def _two_groups(
    search: dict,
    wide: dict,
    first: Callable[[int], bool],
    names: tuple[str, ...],
    second: Callable[[int], bool] | None = None,
) -> list[tuple[str, list[int], list[int], list[int], list[tuple[str, float, float]]]]:
    """For the report seeds' run and the wide one (where the incumbent ran): the block's name, its
    seeds, the seeds `first` picks and those `second` picks (default: the rest), and each of `names`
    that ran with its mean capture step on both (a row that missed a capture in either left out)."""
    out = []
    for figures, block in ((search, "the report seeds"), (wide, "the 600 more seeds")):
        steps = {n: steps_by_seed(figures["episodes"], n) for n in figures["schedulers"]}
        if INCUMBENT not in steps:
            continue
        run = sorted(steps[INCUMBENT])
        one = [s for s in run if first(s)]
        other = [s for s in run if (second(s) if second is not None else not first(s))]
        means = []
        for name in names:
            if name in steps:
                a, b = _room_mean(steps[name], one), _room_mean(steps[name], other)
                if a is not None and b is not None:
                    means.append((name, a, b))
        out.append((block, run, one, other, means))
    return out


def start_rooms_reading(starts: dict, search: dict, wide: dict) -> str:
    """Where the robber starts, and each row's mean on the starts east of the cop and elsewhere."""
    room_of = _rooms_of(starts)
    first, last = starts["seeds"]
    said = [
        f"`python -m benchmarks starts --json` (`docs/benchmarks/starts.json`): where the robber starts "
        f"on each seed {first}-{last} (drawn from the prior, the same for every row of a seed), by room; "
        "'Hallway east' is the hallway beyond the cop's start, which no room question tells apart from "
        "the rest of the hallway. The first table joins it with the report seeds' search, the second "
        "with the 600 seeds of the section above."
    ]
    items = [
        f"- On {block}, {len(behind)} of {len(run)} robbers start east of the cop, where its first "
        f"moves lead away from ({' or '.join(BEHIND)}; 'there' below): "
        + "; ".join(f"`{name}` {b:.1f} steps there, {a:.1f} elsewhere" for name, b, a in means)
        + "."
        for block, run, behind, _, means in _two_groups(
            search,
            wide,
            lambda s: room_of.get(s) in BEHIND,
            (INCUMBENT, LOCALIZE, NETWORK, "clairvoyant", "oracle"),
        )
    ]
    return prose(*said, *items)


# The wide block cut into blocks of the protocol's size: how often one block of 100 would confirm what
# the 600 seeds tell (rule 5, and the fallback for a network no worse than the incumbent).
BLOCK = 100  # seeds: the size of the protocol's tuning, report and fresh blocks
NO_WORSE = 1.0  # steps: the fallback's bound on the upper end of the paired interval
BLOCK_ROWS = (NETWORK, LOCALIZE, RULE)  # each against the incumbent


def _blocks(steps: dict[str, dict[int, int | None]]) -> list[tuple[str, list[tuple[int, dict]]]]:
    """Per row of BLOCK_ROWS that ran: each whole block of BLOCK seeds of the wide run (`steps`, its
    capture steps by row and seed), with the row's seed-paired comparison against the incumbent on
    that block alone."""
    if INCUMBENT not in steps:
        return []
    seeds_run = sorted(steps[INCUMBENT])
    firsts = seeds_run[::BLOCK][: len(seeds_run) // BLOCK]
    out = []
    for row in BLOCK_ROWS:
        if row not in steps:
            continue
        per = []
        for first in firsts:
            block = [s for s in seeds_run if first <= s < first + BLOCK]
            mine, theirs = [steps[row][s] for s in block], [steps[INCUMBENT][s] for s in block]
            per.append((first, paired_comparison(mine, theirs)))
        out.append((row, per))
    return out


TAIL = 0.05  # the share of seeds of the largest paired differences


def _tail_share(steps: dict[str, dict[int, int | None]], row: str) -> float | None:
    """The share of the paired differences' variance (row minus the incumbent, over the seeds both
    caught on) that the TAIL of seeds with the largest squared deviations give."""
    differences = _differences(steps, row, INCUMBENT)
    if differences is None or len(differences) < 2:
        return None
    d = np.asarray(differences)
    squares = np.sort((d - d.mean()) ** 2)
    total = float(squares.sum())
    top = max(1, int(TAIL * len(d)))
    return float(squares[-top:].sum()) / total if total > 0 else None


def _even_odds_gain(per: list[tuple[int, dict]]) -> float | None:
    """The mean gain (steps) at which three blocks of BLOCK seeds would each have the whole 95 %
    interval of the paired mean below zero with joint probability 1/2, the interval's half-width taken
    as the blocks' mean half-width (a normal model; the sign test passes first at these sizes)."""
    widths = [
        (e["mean_difference_ci95"][1] - e["mean_difference_ci95"][0]) / 2
        for _, e in per
        if e["mean_difference_ci95"] is not None
    ]
    if not widths:
        return None
    half = float(np.mean(widths))
    # P(one block) = Phi(g / se - 1.96) with se = half / 1.96; three blocks: that cubed = 1/2.
    z = float(stats.norm.ppf(0.5 ** (1 / 3)))
    return (z + 1.96) * half / 1.96


def _percent(share: float) -> str:
    return f"about {100 * share:.0f} %" if share >= 0.01 else "under 1 %"


def _no_worse(entry: dict) -> bool:
    interval_ = entry["mean_difference_ci95"]
    return interval_ is not None and interval_[1] <= NO_WORSE


def wide_blocks_table(wide: dict) -> str:
    """Each row against the incumbent on each block of 100 seeds of the wide run: the difference, and
    whether that block alone would confirm it (rule 5) or call it no worse (the fallback's bound)."""
    made = _blocks(_capture_steps(wide))
    if not made:
        return table(["seeds"], [])
    head = ["seeds", *(f"`{row}` vs `{INCUMBENT}`" for row, _ in made)]
    rows = []
    for i, (first, _) in enumerate(made[0][1]):
        cells = [f"{first}-{first + BLOCK - 1}"]
        for _, per in made:
            entry = per[i][1]
            mark = "sooner" if protocol.sooner(entry) else "no worse" if _no_worse(entry) else "neither"
            cells.append(f"{_versus(entry)}: {mark}")
        rows.append(cells)
    count = len(made[0][1])
    rows.append(
        [
            "blocks sooner / no worse (of them)",
            *(
                f"{sum(protocol.sooner(e) for _, e in per)} / {sum(_no_worse(e) for _, e in per)} of {count}"
                for _, per in made
            ),
        ]
    )
    return table(head, rows)


def wide_blocks_reading(wide: dict) -> str:
    """How often a block of the protocol's size tells what the whole wide run tells."""
    steps = _capture_steps(wide)
    made = _blocks(steps)
    items = []
    for row, per in made:
        whole = paired_with(wide, row, INCUMBENT)
        if whole is None or whole["mean_difference"] is None:
            continue
        sooner_n = sum(protocol.sooner(e) for _, e in per)
        worse_n = sum(_no_worse(e) for _, e in per)
        said = (
            f"- `{row}` against `{INCUMBENT}`: {whole['mean_difference']:+.1f} steps on all "
            f"{wide['seeds']} seeds ({'sooner' if protocol.sooner(whole) else 'not sooner'} by rule 3's "
            f"criterion); sooner on {sooner_n} of its {len(per)} blocks alone, no worse on {worse_n}"
        )
        if sooner_n:
            said += (
                f". At that share two more blocks would both confirm a choice (rule 5: the report "
                f"seeds, then the fresh block) {_percent((sooner_n / len(per)) ** 2)} of the time"
            )
        if worse_n:
            all_three = _percent((worse_n / len(per)) ** 3)
            said += f", and three blocks would all find it no worse {all_three} of the time"
        signs = [e["sign_test_p"] for _, e in per if e["wins"] > e["losses"]]
        if len(signs) == len(per):
            said += (
                f". Seed by seed it is sooner on every block (sign test p {max(signs):.2g} at most): the "
                "blocks that fail, fail on the interval of the mean"
            )
            tail = _tail_share(steps, row)
            if tail is not None:
                said += (
                    f", and the {100 * TAIL:.0f} % of the seeds with the largest differences give "
                    f"{100 * tail:.0f} % of its paired variance"
                )
        needed = _even_odds_gain(per)
        if needed is not None:
            said += (
                f". At this pair's spread, three blocks of {BLOCK} would all confirm a gain with even odds "
                f"only if it were about {needed:.1f} steps or more (a normal model of the interval)"
            )
        items.append(said + ".")
    return prose(
        f"The same {wide['seeds']} seeds cut into blocks of {BLOCK}, the size of the protocol's tuning, "
        "report and fresh blocks, each judged alone: `sooner` where the block would confirm the row as "
        f"rule 5 asks (sign test and the whole interval below zero), `no worse` where the upper end of the "
        f"interval is at most +{NO_WORSE:g} step (the issue's bound for a network that imitates the best "
        "online rule; a block that is sooner is no worse too). The shares are the blocks' own, not a "
        f"model of them: {len(made[0][1]) if made else 0} blocks tell them roughly.",
        *items,
    )


# Capture steps by how far the robber starts from the cop (starts.json's path lengths).
DISTANCE_BANDS = ((0.0, 3.0), (3.0, 5.0), (5.0, 7.0), (7.0, math.inf))  # m along the shortest path


def _band_name(low: float, high: float) -> str:
    return f"{low:g} m and more" if math.isinf(high) else f"{low:g}-{high:g} m"


def _paths_of(starts: dict) -> dict[int, float]:
    missing = [s["seed"] for s in starts["starts"] if "path_m" not in s]
    if missing:
        raise ValueError("starts.json holds no path lengths; rerun `python -m benchmarks starts --json`")
    return {s["seed"]: s["path_m"] for s in starts["starts"]}


def start_distance_table(starts: dict, figures: dict) -> str:
    """Per band of the robber's start distance from the cop (its seeds in this run), each row's mean
    capture step on those seeds."""
    path_of = _paths_of(starts)

    def bands(seeds_run: list[int]) -> list[tuple[str, list[int]]]:
        if any(s not in path_of for s in seeds_run):
            raise ValueError("starts.json holds no start for some seeds of this run; rerun it on more seeds")
        return [
            (_band_name(low, high), [s for s in seeds_run if low <= path_of[s] < high])
            for low, high in DISTANCE_BANDS
        ]

    return _grouped_table("start path from the cop", figures, bands)


def start_distance_reading(starts: dict, search: dict, wide: dict) -> str:
    """Whether a row's capture step grows with the robber's start distance, as the oracle's does."""
    path_of = _paths_of(starts)
    (near_low, near_high), (far_low, far_high) = DISTANCE_BANDS[0], DISTANCE_BANDS[-1]
    near_all = [s for s, p in path_of.items() if near_low <= p < near_high]
    far_all = [s for s, p in path_of.items() if far_low <= p < far_high]
    items = [
        f"- On {block} ({len(near)} starts within {near_high:g} m, {len(far)} from {far_low:g} m on), the "
        "mean capture step of the near starts against the far ones: "
        + "; ".join(f"`{name}` {n:.1f} against {f:.1f}" for name, n, f in means)
        + "."
        for block, _, near, far, means in _two_groups(
            search,
            wide,
            lambda s: near_low <= path_of[s] < near_high,
            ("oracle", "clairvoyant", INCUMBENT, LOCALIZE, NETWORK),
            lambda s: far_low <= path_of[s] < far_high,
        )
    ]
    return prose(
        "`path_m` in `docs/benchmarks/starts.json` is the length of the shortest path over the grid's "
        "feasible cells from the cop's start to the robber's start cell (walls count, clearance does "
        f"not); {len(near_all)} of the {len(path_of)} starts lie within {near_high:g} m of the cop's "
        f"start and {len(far_all)} at {far_low:g} m or more. Each item gives a row's mean capture "
        "step on the near starts against the far ones.",
        *items,
    )
