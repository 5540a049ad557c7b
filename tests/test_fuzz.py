"""The fuzz pass in CI form: random option values and byte flips of a scene file, a checkpoint and a
dataset fed to the commands (seeded: the same cases every run); each must end with exit status 0, 1, 2
or 130 and one line when it fails, never a traceback, never a changed file it was not asked to write.
The longer run: python -m benchmarks fuzz --json (docs/benchmarks/fuzz.json)."""

from __future__ import annotations

from benchmarks.fuzz import CI_CASES, fuzz, make_case, summarise
from sim.sweeps.runner import Backend


def test_the_cases_are_a_function_of_their_seed() -> None:
    assert make_case(3) == make_case(3)
    assert len({make_case(s).argv for s in range(CI_CASES)}) == CI_CASES


def test_fuzzed_commands_end_cleanly_and_change_no_file() -> None:
    summary = summarise(fuzz(range(CI_CASES), Backend(1), progress=False))
    assert summary["tracebacks"] == 0 and summary["changed_files"] == 0, summary["findings"]
    assert set(summary["by_exit"]) <= {"0", "1", "2", "130"}, summary["findings"]
    assert summary["not_one_line"] == 0, summary["not_one_line_cases"]
    assert {"0", "2"} <= set(summary["by_exit"])  # some ran through, some were refused
