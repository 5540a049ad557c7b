"""The signal probe (benchmarks/signal_sites.py): a SIGTERM sent at a chosen profile event of a run, and
what it reports of the run's handling of it; checked on small runs whose handling is known."""

from __future__ import annotations

import time

import pytest

from benchmarks.signal_sites import outcome_at, run, sites_of


def _work() -> None:
    total = 0
    for i in range(200):
        total += len(str(i))


def test_the_sites_of_a_run_are_its_distinct_calls_in_the_order_they_first_come() -> None:
    sites = sites_of(_work)
    names = [(event, function, called) for (event, _, function, called), _ in sites]
    # range and str are types, whose calls the profiler does not report; len is a C function
    assert names == [("call", "_work", ""), ("c_call", "_work", "len"), ("c_return", "_work", "len"),
                     ("return", "_work", "")]  # fmt: skip
    events = [event for _, event in sites]
    assert events == sorted(events) and len(set(names)) == len(names)  # each site once, at its first event


def test_a_run_that_takes_the_stop_is_stopped() -> None:
    assert outcome_at(_work, 5) == "stopped"


def test_a_library_that_turns_the_stop_into_its_own_fault_is_a_fault() -> None:
    def converts() -> None:
        try:
            _work()
        except KeyboardInterrupt:
            raise ValueError("argument 1: Interrupted: SIGTERM") from None

    assert outcome_at(converts, 5) == "fault: builtins.ValueError: argument 1: Interrupted: SIGTERM"


def test_a_run_that_swallows_the_stop_ran_on_and_one_that_never_reaches_the_site_says_so() -> None:
    def swallows() -> None:
        try:
            _work()
        except KeyboardInterrupt:
            pass

    assert outcome_at(swallows, 5) == "ran on"
    assert outcome_at(_work, 10**9) == "not reached"


@pytest.mark.slow
def test_the_first_sites_of_the_default_search_all_stop() -> None:
    start = time.monotonic()
    figures = run(quick=True)
    row = figures["rows"]["default"]
    assert row["sites"] == 30 and row["by_outcome"] == {"stopped": 30}
    assert figures["faults"] == figures["hung"] == figures["ran_on"] == 0
    assert time.monotonic() - start < 600
