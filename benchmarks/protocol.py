"""The protocol every search result follows: choices on tuning seeds, results on report seeds, and a fresh
block run once when a default changes; each seed block kept apart from the others and from training data.

`choose` is the rule that picks the shipped default among candidate table rows on the tuning seeds.
It is written here before the tuning run it judges, and the tuning JSON records the commit that last
changed this file (`rule_commit`), so that a reader can check the rule was not written after the
figures. The rule:

1. Every candidate must catch the robber in every tuning episode; one that misses any is out.
2. A challenger must decide in at most 10 ms (its median decision time on the tuning run): the
   product asks from a network, and a rule or teacher that takes longer is a reference, not a default.
3. The incumbent (today's default) stays unless a challenger catches sooner than it, seed-paired:
   the sign test's p < 0.05 and the upper end of the paired mean difference's 95 % interval < 0.
4. Of the challengers that pass 2 and 3, the one with the lowest mean capture step is chosen.
5. The chosen challenger ships as the default only when the report seeds confirm it, and then the fresh
   block: on each, it catches sooner than the incumbent as in 3 (`confirmed`). Unconfirmed, the
   incumbent stays and the pages say so.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

from world.cli import UsageError

REPORT = range(0, 100)  # the seeds every table reports
TUNING = range(100, 200)  # the seeds every choice is made on
FRESH = range(11_000, 11_100)  # run once, when a default changes: no dataset, tuning or table used it
# Seeds that earlier datasets and studies drew their episodes from (sim.dataset, sim.experiments):
# no report, tuning or fresh seed may be among them.
DATA = (range(1000, 1100), range(2000, 2200), range(5000, 5100), range(6300, 6900), range(20_000, 30_000))
SIGNIFICANCE = 0.05
MAX_DECISION_MS = 10.0  # a challenger's median decision time


def overlapping(*blocks: range) -> bool:
    """True when two of the seed blocks share a seed."""
    seen: set[int] = set()
    for block in blocks:
        if seen & set(block):
            return True
        seen |= set(block)
    return False


def seeds_in(block: range, count: int, name: str) -> range:
    """The first `count` seeds of a block; UsageError (one line) when it holds fewer."""
    if count > len(block):
        raise UsageError(f"--seeds: the {name} block holds {len(block)} seeds, not {count}")
    return block[:count]


def sooner(paired: dict) -> bool:
    """The first row of a seed-paired comparison catches sooner: sign test p < 0.05 and the whole
    95 % interval of the mean difference below zero."""
    interval = paired.get("mean_difference_ci95")
    return (
        paired["wins"] > paired["losses"]
        and paired["sign_test_p"] < SIGNIFICANCE
        and interval is not None
        and interval[1] < 0.0
    )


def confirmed(figures: dict, chosen: str, incumbent: str) -> dict:
    """Rule 5 on one seed block's search figures (the report seeds, or the fresh block): the chosen
    row's seed-paired comparison against the incumbent, and whether it confirms the choice."""
    paired = _paired(figures["paired"], chosen, incumbent)
    return {"chosen": chosen, "incumbent": incumbent, "paired": paired, "confirmed": sooner(paired)}


def choose(figures: dict, incumbent: str, candidates: list[str]) -> dict:
    """The rule (module docstring) applied to a search benchmark's figures on the tuning seeds:
    the chosen row, and why."""
    per, paired = figures["schedulers"], figures["paired"]
    whole = [c for c in candidates if per[c]["capture_rate"] == 1.0]
    if incumbent not in whole:
        raise ValueError(f"the incumbent {incumbent!r} must be a candidate that catches in every episode")
    quick = [c for c in whole if c == incumbent or _decision_ms(per[c]) <= MAX_DECISION_MS]
    passing = [c for c in quick if c != incumbent and sooner(_paired(paired, c, incumbent))]
    chosen = min(passing, key=lambda c: per[c]["mean_capture_step"], default=incumbent)
    return {
        "incumbent": incumbent,
        "candidates": candidates,
        "left_out": [c for c in candidates if c not in whole],
        "too_slow": [c for c in whole if c not in quick],
        "sooner_than_incumbent": passing,
        "chosen": chosen,
        "kept": chosen == incumbent,
    }


def _decision_ms(entry: dict) -> float:
    """A row's median decision time (ms); infinite where it made no decision (it is then no policy
    to choose)."""
    median = entry.get("decision_ms", {}).get("median")
    return float("inf") if median is None else float(median)


def _paired(paired: dict, first: str, second: str) -> dict:
    """The comparison of `first` against `second`, whichever order the figures hold them in."""
    if f"{first} vs {second}" in paired:
        return paired[f"{first} vs {second}"]
    other = paired[f"{second} vs {first}"]
    interval = other["mean_difference_ci95"]
    return {
        **other,
        "wins": other["losses"],
        "losses": other["wins"],
        "mean_difference": None if other["mean_difference"] is None else -other["mean_difference"],
        "mean_difference_ci95": None if interval is None else [-interval[1], -interval[0]],
    }


def rule_commit() -> str | None:
    """The commit that last changed this file (the rule), where the code runs from a git checkout."""
    here = Path(__file__).resolve()
    try:
        out = subprocess.run(
            ["git", "log", "-1", "--format=%H", "--", here.name],
            cwd=here.parent,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None
