"""How a command reports a sweep that stopped: one line on stderr, and the command's exit status."""

from __future__ import annotations

from pathlib import Path

from sim.sweeps.results import ResultsError
from sim.sweeps.runner import EpisodeFailed, SweepError
from world.cli import error, note
from world.stopping import interrupted_status

SWEEP_ERRORS = (ResultsError, SweepError, EpisodeFailed)  # what a sweep stops with, besides Ctrl-C


def sweep_stopped(prog: str, err: BaseException, kept: Path | str | None = None) -> int:
    """Report `err` (one of SWEEP_ERRORS, or the KeyboardInterrupt of Ctrl-C) as `prog`'s one line and
    return the exit status: 128 + the stop signal (130 for Ctrl-C; naming `kept`, the folder that
    keeps the finished episodes, where there is one), 1 for an episode that raised (the first line of
    its message: the worker's traceback follows), 2 for a sweep that cannot run (a results folder of
    other settings, a backend that cannot start)."""
    if isinstance(err, KeyboardInterrupt):
        where = "" if kept is None else f"; finished episodes are kept in {kept}"
        note(prog, f"interrupted{where}")
        return interrupted_status(err)
    if isinstance(err, EpisodeFailed):
        error(prog, str(err).splitlines()[0])
        return 1
    error(prog, err)
    return 2
