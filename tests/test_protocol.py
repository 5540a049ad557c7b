"""The protocol: seed blocks kept apart, and the rule that picks the default on the tuning seeds, checked on
hand-made tables."""

from __future__ import annotations

import pytest

from benchmarks import protocol
from benchmarks.search import figures_from


def test_the_seed_blocks_are_apart_from_each_other_and_from_training_data() -> None:
    assert not protocol.overlapping(protocol.REPORT, protocol.TUNING, protocol.FRESH, *protocol.DATA)
    assert protocol.overlapping(range(0, 10), range(9, 20))  # the check can fail


def rows(steps: dict[str, list[int | None]], first_seed: int = 100) -> list[dict]:
    """Search benchmark rows from capture steps counted from 1 (None: not caught in 400)."""
    return [
        {
            "scheduler": name,
            "seed": first_seed + i,
            "captured": s is not None,
            "capture_step": (s - 1) if s is not None else None,
            "steps": s or 400,
            "mean_entropy": 1.0,
            "mean_map_error_m": 1.0,
            "questions": 1,
            "collisions": 0,
            "decision_ms": [1.0],
            "scheduler_used": name,
            "horizon": 1,
        }
        for name, column in steps.items()
        for i, s in enumerate(column)
    ]


def table(steps: dict[str, list[int | None]]) -> dict:
    names = list(steps)
    return figures_from(rows(steps), names, len(next(iter(steps.values()))), 100, 400)


def test_the_incumbent_stays_unless_a_challenger_is_sooner_seed_by_seed() -> None:
    incumbent = [20, 22, 18, 30, 25, 21, 19, 24, 26, 23] * 3
    close = [s - 1 if i % 2 else s + 1 for i, s in enumerate(incumbent)]  # sooner on half, later on half
    figures = table({"decision 68": incumbent, "uncertain 68": close})
    choice = protocol.choose(figures, "decision 68", ["decision 68", "uncertain 68"])
    assert choice["chosen"] == "decision 68" and choice["kept"] and choice["sooner_than_incumbent"] == []


def test_a_challenger_sooner_on_almost_every_seed_is_chosen_and_the_lowest_mean_wins() -> None:
    incumbent = [20, 22, 18, 30, 25, 21, 19, 24, 26, 23] * 3
    better = [s - 3 for s in incumbent]
    best = [s - 5 for s in incumbent]
    missing = [5] * 29 + [None]  # soonest of all, but it misses one robber
    names = ["decision 68", "exact 68", "cnn T=1 68", "random 68"]  # rows of the search table
    figures = table(dict(zip(names, [incumbent, better, best, missing], strict=True)))
    choice = protocol.choose(figures, "decision 68", names)
    assert choice["left_out"] == ["random 68"]
    assert set(choice["sooner_than_incumbent"]) == {"exact 68", "cnn T=1 68"}
    assert choice["chosen"] == "cnn T=1 68" and not choice["kept"]


def test_a_challenger_slower_than_10_ms_a_decision_is_not_chosen() -> None:
    incumbent = [20, 22, 18, 30, 25, 21, 19, 24, 26, 23] * 3
    figures = table({"decision 68": incumbent, "lookahead 68": [s - 5 for s in incumbent]})
    figures["schedulers"]["lookahead 68"]["decision_ms"]["median"] = 1600.0  # a teacher, not a policy
    choice = protocol.choose(figures, "decision 68", ["decision 68", "lookahead 68"])
    assert choice["chosen"] == "decision 68" and choice["too_slow"] == ["lookahead 68"]


def test_a_comparison_stored_the_other_way_round_reads_the_same() -> None:
    incumbent = [20, 22, 18, 30, 25, 21, 19, 24, 26, 23] * 3
    figures = table({"decision 68": incumbent, "exact 68": [s - 3 for s in incumbent]})
    assert "decision 68 vs exact 68" in figures["paired"]  # stored with the incumbent first
    assert protocol.choose(figures, "decision 68", ["decision 68", "exact 68"])["chosen"] == "exact 68"
    with pytest.raises(ValueError, match="incumbent"):
        protocol.choose(
            table({"decision 68": [None] * 5, "exact 68": [3] * 5}), "decision 68", ["decision 68"]
        )


def test_a_choice_sooner_on_most_seeds_but_later_on_average_is_not_confirmed() -> None:
    incumbent = [20, 22, 18, 30, 25, 21, 19, 24, 26, 23] * 3
    # sooner by 2 steps on 27 seeds, 60 steps later on 3: the sign test passes, the mean does not
    tail = [s + 60 if i % 10 == 0 else s - 2 for i, s in enumerate(incumbent)]
    figures = table({"decision 68": incumbent, "cnn-decision 68 swift": tail})
    check = protocol.confirmed(figures, "cnn-decision 68 swift", "decision 68")
    assert check["paired"]["wins"] == 27 and check["paired"]["sign_test_p"] < 0.05
    assert check["paired"]["mean_difference"] == 4.2 and not check["confirmed"]
    steady = table({"decision 68": incumbent, "cnn-decision 68 swift": [s - 2 for s in incumbent]})
    assert protocol.confirmed(steady, "cnn-decision 68 swift", "decision 68")["confirmed"]


def test_the_rule_commit_is_the_last_commit_that_changed_the_rule() -> None:
    import subprocess
    from pathlib import Path

    root = Path(protocol.__file__).resolve().parent.parent
    log = subprocess.run(
        ["git", "log", "--format=%H", "--", "benchmarks/protocol.py"],
        cwd=root,
        capture_output=True,
        text=True,
    ).stdout.split()
    assert log and protocol.rule_commit() == log[0]
