"""The fuzz pass in CI form: random option values and byte flips of a scene file, a checkpoint and a
dataset fed to the commands, and stop signals sent part way (seeded: the same cases every run); each
must end with exit status 0, 1, 2 or 128 + its signal and one line when it fails, never a traceback,
never a changed file it was not asked to write, never a lost output of a run a signal stopped.
The longer run: python -m benchmarks fuzz --json (docs/benchmarks/fuzz.json)."""

from __future__ import annotations

import pytest

from benchmarks.fuzz import CI_CASES, FULL_CASES, SIGNAL_COMMANDS, commit, fuzz, make_case, summarise
from sim.sweeps.runner import Backend


def test_the_cases_are_a_function_of_their_seed() -> None:
    assert make_case(3) == make_case(3)
    assert len({make_case(s).argv for s in range(CI_CASES)}) == CI_CASES


def test_signals_are_a_tenth_of_the_cases_across_every_command() -> None:
    plans = [make_case(s) for s in range(FULL_CASES)]
    signalled = [p for p in plans if p.signals]
    assert FULL_CASES >= 1000 and len(signalled) >= FULL_CASES / 10
    assert {p.command for p in signalled} == set(SIGNAL_COMMANDS)
    assert {s for p in signalled for s in p.signals} == {1, 2, 15}  # SIGHUP, SIGINT, SIGTERM
    assert any(p.group for p in signalled) and not all(p.group for p in signalled)
    assert any(p.signals for p in plans[:CI_CASES])  # the CI share sends some too
    assert len(commit()["commit"] or "") == 40


@pytest.mark.slow
def test_fuzzed_commands_end_cleanly_and_change_no_file() -> None:
    summary = summarise(fuzz(range(CI_CASES), Backend(1), progress=False))
    assert summary["tracebacks"] == 0 and summary["changed_files"] == 0, summary["findings"]
    assert summary["lost_outputs"] == 0 and summary["findings"] == [], summary["findings"]
    assert set(summary["by_exit"]) <= {"0", "1", "2", "129", "130", "143"}, summary["findings"]
    assert summary["signals"] >= 3
    assert summary["not_one_line"] == 0, summary["not_one_line_cases"]
    assert {"0", "2"} <= set(summary["by_exit"])  # some ran through, some were refused
