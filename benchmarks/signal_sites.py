"""A stop signal at every place a question period runs: where the fuzzer sends its signals at random
moments from outside, this sends SIGTERM from inside, at the first call (and return) of every distinct
function, Python's and C's, that two question periods of a search episode run, one site a trial.

Each trial resets the episode on one seed, installs the stop handling every command runs under
(`world.stopping.Stops`), lets the period run until the site's turn comes (counted by a profile hook,
which sends the signal there) and sees what comes of it:

- `stopped`: the Interrupted of a stop came out, as every command's handling expects;
- `fault`: another exception came out instead (a library that took the Interrupted for a fault of its
  own: the ctypes.ArgumentError of a stop mid-frame was one), which a command would end on with a
  traceback;
- `ran on`: the signal was sent and the period ended as if none had come (a stop lost);
- `hung`: nothing came back in SITE_TIMEOUT_S (a lock a stop left held: the belief predictor's was one);
- `not reached`: this trial's run never came to the site (a path that differs between runs).

A row's trials run in a process of their own, in a session of its own (a terminal's Ctrl-C does not
reach it), one trial after another; a trial that hangs costs that process, and the next one goes on
from the site after it. Figures, per row: `sites`, `by_outcome` (outcome -> count) and the `findings`
(site and outcome of every trial that did not stop); over all: `sites`, `faults`, `hung`, `ran_on`
(all 0 when all is well), and the `commit` it ran on."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from types import FrameType

from benchmarks.fuzz import commit

ROOT = Path(__file__).resolve().parent.parent
ROWS = ("default", "localize 68 swift", "cnn-decision 68 swift")  # the default, the cheap rule, the network
QUICK_SITES = 30  # the first sites of the first row, for a smoke run
SEED = 1
PERIODS = 2  # question periods a trial runs
STEPS = 60
SITE_TIMEOUT_S = 60.0  # a trial that has not ended by then hung
OUTCOMES = ("stopped", "fault", "ran on", "hung", "not reached")

Site = tuple[str, str, str, str]  # event, file, function, the C function called (or "")


def _site(frame: FrameType, event: str, arg: object) -> Site:
    name = frame.f_code.co_filename
    for root in (str(ROOT) + os.sep, "site-packages" + os.sep):
        if root in name:
            name = name.split(root, 1)[1]
    called = getattr(arg, "__name__", "") if event.startswith("c_") else ""
    return event, name, frame.f_code.co_name, str(called)


def sites_of(period: Callable[[], None]) -> list[tuple[Site, int]]:
    """The distinct sites a run of `period` passes, each with the number of the profile event at which
    it first comes, in the order they come. `period` runs once before, so that what is built on first
    use (a renderer, a tour) is built and the count is the one every later run has."""
    period()
    first: dict[Site, int] = {}
    count = 0

    def hook(frame: FrameType, event: str, arg: object) -> None:
        nonlocal count
        count += 1
        if frame.f_code is not own:  # the probe's own call that ends the count
            first.setdefault(_site(frame, event, arg), count)

    own = sites_of.__code__

    sys.setprofile(hook)
    try:
        period()
    finally:
        sys.setprofile(None)
    return sorted(first.items(), key=lambda item: item[1])


def outcome_at(period: Callable[[], None], event: int) -> str:
    """Run `period` with SIGTERM sent at its `event`-th profile event, under `Stops`: what came of it
    (OUTCOMES, a fault with its exception's type and message)."""
    from world.stopping import Interrupted, Stops

    count, sent = 0, False

    def hook(frame: FrameType, what: str, arg: object) -> None:
        nonlocal count, sent
        count += 1
        if count == event and not sent:
            sent = True
            sys.setprofile(None)
            os.kill(os.getpid(), signal.SIGTERM)

    with Stops():
        try:
            sys.setprofile(hook)
            period()
        except Interrupted:
            return "stopped"
        except Exception as err:
            return f"fault: {type(err).__module__}.{type(err).__name__}: {str(err)[:160]}"
        finally:
            sys.setprofile(None)
    return "ran on" if sent else "not reached"


def _search_period(row: str) -> Callable[[], None]:
    from benchmarks.search import row_settings
    from sim.sweeps.runner import episode

    env = episode(row_settings(row, STEPS))

    def period() -> None:
        env.reset(SEED)
        for _ in range(PERIODS):
            if env.done:
                return
            for _ in env.period(env.scheduler.select(env.observation().belief)):
                pass

    return period


def _child(row: str, start: int, limit: int | None) -> int:
    """The probe of one row from its `start`-th site, a JSON line a trial on standard output."""
    from world.stopping import SIGNALS

    for s in SIGNALS:  # as world.stopping.command: outside a trial's Stops a late signal is ignored
        signal.signal(s, signal.SIG_IGN)
    period = _search_period(row)
    sites = sites_of(period)
    chosen = sites[: limit or len(sites)]
    print(json.dumps({"sites": len(chosen)}), flush=True)
    for i in range(start, len(chosen)):
        site, event = chosen[i]
        print(json.dumps({"begin": i, "site": list(site)}), flush=True)
        print(json.dumps({"i": i, "outcome": outcome_at(period, event)}), flush=True)
    return 0


def _started(row: str, start: int, limit: int | None) -> subprocess.Popen:
    argv = [sys.executable, "-m", "benchmarks.signal_sites", "--child", row, str(start), str(limit or 0)]
    return subprocess.Popen(
        argv, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, start_new_session=True
    )


def _stop(child: subprocess.Popen) -> None:
    if child.poll() is None:
        os.killpg(child.pid, signal.SIGKILL)
    child.wait()


def probe_row(row: str, limit: int | None = None, timeout_s: float = SITE_TIMEOUT_S) -> dict:
    """Every site of a row's two question periods (the first `limit`), one trial each."""
    outcomes: dict[int, tuple[list[str], str]] = {}
    names: dict[int, list[str]] = {}
    total: int | None = None
    start, began = 0, time.perf_counter()
    while total is None or start < total:
        child = _started(row, start, limit)
        try:
            assert child.stdout is not None
            while True:
                # the first line waits for the episode's build and the count of its sites
                wait = timeout_s * (3 if total is None or not outcomes else 1)
                ready, _, _ = select.select([child.stdout], [], [], wait)
                line = child.stdout.readline() if ready else None
                if line is None:  # nothing came in time: this trial hung
                    outcomes[start] = (names.get(start, ["?"]), "hung")
                    start += 1
                    break
                if not line:  # the process ended
                    if total is None:
                        raise RuntimeError(f"the signal probe of row {row!r} ended before it began")
                    if start < total:  # inside a trial: the stop killed it
                        outcomes[start] = (
                            names.get(start, ["?"]),
                            f"fault: the process ended ({child.wait()})",
                        )
                        start += 1
                    break
                said = json.loads(line)
                if "sites" in said:
                    total = said["sites"]
                elif "begin" in said:
                    names[said["begin"]] = said["site"]
                else:
                    outcomes[said["i"]] = (names[said["i"]], said["outcome"])
                    start = said["i"] + 1
        finally:
            _stop(child)
    kinds = Counter(outcome.split(":")[0] for _, outcome in outcomes.values())
    findings = [
        {"site": " ".join(s for s in site if s), "outcome": outcome}
        for _, (site, outcome) in sorted(outcomes.items())
        if outcome not in ("stopped", "not reached")
    ]
    return {
        "sites": total,
        "by_outcome": {k: kinds[k] for k in OUTCOMES if kinds[k]},
        "findings": findings,
        "seconds": round(time.perf_counter() - began, 1),
    }


def run(quick: bool = False, schedulers: str | None = None) -> dict:
    from benchmarks.search import parse_schedulers

    rows = parse_schedulers(schedulers) if schedulers else list(ROWS[:1] if quick else ROWS)
    per = {row: probe_row(row, QUICK_SITES if quick else None) for row in rows}
    count = Counter[str]()
    for figures in per.values():
        count.update(figures["by_outcome"])
    return {
        **commit(),
        "seed": SEED,
        "periods": PERIODS,
        "rows": per,
        "sites": sum(f["sites"] or 0 for f in per.values()),
        "faults": count["fault"],
        "hung": count["hung"],
        "ran_on": count["ran on"],
    }


if __name__ == "__main__":
    if sys.argv[1:2] == ["--child"]:
        row, first, most = sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
        sys.exit(_child(row, first, most or None))
    sys.exit("run it as python -m benchmarks signal_sites")
