"""The signals a supervisor sends, handled alike by every command: SIGINT (a Ctrl-C), SIGTERM (docker
stop, systemd, Slurm, Ray, a CI timeout) and SIGHUP (a closed terminal) all stop a command the way a
first Ctrl-C does, and its exit status is then 128 + the first signal's number."""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
BROKEN_PIPE_STATUS = 128 + signal.SIGPIPE  # what a shell reports of a writer whose reader left


class Interrupted(KeyboardInterrupt):
    """A stop signal where the command leaves at once (it keeps what it finished); `signum` the signal.
    A KeyboardInterrupt, so that code that cleans up after a Ctrl-C cleans up after it too."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def exit_status(signum: int | None) -> int:
    """The exit status of a command stopped by `signum` (None: a plain KeyboardInterrupt, SIGINT's)."""
    return 128 + (signal.SIGINT if signum is None else signum)


def interrupted_status(err: KeyboardInterrupt) -> int:
    """The exit status of a command that `err` stopped (a stop signal's, or a plain Ctrl-C's)."""
    return exit_status(getattr(err, "signum", None))


class Stops:
    """The stop signals over a command (a context manager; in the main thread only, elsewhere the
    process's own handlers stay). While it runs:

    - `graceful`: the first signal only asks the command to stop (`requested`, and `self()` is then
      True): it finishes its current step and writes its outputs; a second one leaves at once
      (Interrupted, raised once). Not `graceful`: the first signal leaves at once.
    - Once it has left, or once `write_phase()` was called, a signal only cuts the part run through
      `cuttable` (one that may take seconds, such as a video's encoding) and is otherwise noted and
      ignored, so what is being written is finished, however many signals come.

    `status` is the exit status the first signal gives the command (128 + its number)."""

    def __init__(self, graceful: bool = False) -> None:
        self.graceful = graceful
        self.signum: int | None = None  # the first signal that came
        self.writing = False
        self._cuttable = False
        self._previous: dict[int, object] = {}
        self._deferred: list[int] = []  # signals that came inside `signals_held`, taken as it ends

    @property
    def requested(self) -> bool:
        """Whether a stop signal came."""
        return self.signum is not None

    @property
    def status(self) -> int:
        return exit_status(self.signum)

    def __call__(self) -> bool:
        return self.requested

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        if _HELD[0]:  # inside signals_held: another thread took it; it is taken as the block ends
            self._deferred.append(signum)
            return
        self._take(signum)

    def _replay(self) -> None:
        """Take the signals deferred while held, in order (the first may raise Interrupted)."""
        deferred, self._deferred = self._deferred, []
        for signum in deferred:
            self._take(signum)

    def _take(self, signum: int) -> None:
        first = self.signum is None
        if first:
            self.signum = signum
        if not self.writing and not (first and self.graceful):
            self.writing = True  # from here on nothing is cut but a cuttable part
            raise Interrupted(self.signum or signum)
        if self._cuttable:
            self._cuttable = False
            raise Interrupted(self.signum or signum)

    def write_phase(self) -> None:
        """The work is over: from now on only a cuttable part is interrupted."""
        self.writing = True

    def cuttable(self, write: Callable[[], object]) -> None:
        """Run `write`; a signal during it that comes after the first raises Interrupted out of it,
        once."""
        self._cuttable = self.requested
        try:
            write()
        finally:
            self._cuttable = False

    def __enter__(self) -> Stops:
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in SIGNALS}
            _ACTIVE.append(self)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)  # type: ignore[arg-type]
        if self._previous:
            _ACTIVE.remove(self)
        self._previous = {}


# The process's signal handling is one per process: the Stops in force (innermost last) and how deep the
# main thread is in signals_held blocks. Only the main thread changes them, and handlers run there.
_ACTIVE: list[Stops] = []
_HELD = [0]


@contextmanager
def signals_held() -> Iterator[None]:
    """Hold the stop signals: they wait, and come once the block ends. For what a signal must not
    cut: a part file created and not yet known, a child process started (it starts with them
    blocked: a worker that ignores them, an encoder the caller must know of before a signal may cut
    it short), and a library that takes the exception a handler raises inside it for a fault of its
    own (CasADi checks for signals while it solves, and a solve that fails is no stop). They are
    blocked in the main thread; one that another thread takes is deferred by the handler. Nothing
    in a thread other than the main one."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, set(SIGNALS))
    _HELD[0] += 1
    try:
        yield
    finally:
        _HELD[0] -= 1
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a signal blocked meanwhile comes now
        if not _HELD[0] and _ACTIVE:
            _ACTIVE[-1]._replay()


def ignore_signals() -> None:
    """In a worker process that its parent stops: the stop signals are ignored (also those sent to
    the whole process group, as a terminal's Ctrl-C and systemd's SIGTERM are), then unblocked."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, set(SIGNALS))


def command(main: Callable[[], int]) -> int:
    """Run a command's `main` as `python -m` runs it, and its exit status: the stop signals are
    ignored before and after the command's own handling of them (`Stops`, inside `main`), also while
    Python shuts down (it gives a signal handler of its own back to the system's default then, and a
    late signal would kill the process with its status lost), and a standard output that was closed
    (`... | head -1`, a parent that exited) ends it quietly with status 141, as a shell reports it,
    instead of a BrokenPipeError traceback."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_IGN)
    try:
        status = main()
        sys.stdout.flush()
    except BrokenPipeError:
        # Python would try to flush again at exit and print that it could not: point the stream nowhere
        nowhere = os.open(os.devnull, os.O_WRONLY)
        os.dup2(nowhere, sys.stdout.fileno())
        os.close(nowhere)
        return BROKEN_PIPE_STATUS
    finally:
        for s in SIGNALS:
            signal.signal(s, signal.SIG_IGN)
    return status


def until_stopped(prog: str, run: Callable[[], int], lost: str | None = None) -> int:
    """`run()`'s exit status, under the stop signals' handling (`Stops`); when a stop signal or
    Ctrl-C ends it, one line (`prog: interrupted[; lost]`, `lost` saying what was not written) and the
    status that signal calls for."""
    from world.cli import note

    with Stops() as stops:
        try:
            return run()
        except KeyboardInterrupt:
            note(prog, "interrupted" + (f"; {lost}" if lost else ""))
            return stops.status


def live_in_group(group: int) -> list[int]:
    """The processes of a process group that still run (a zombie waiting to be reaped is not one)."""
    live = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[2]) == group and fields[0] != "Z":
            live.append(int(stat.parent.name))
    return live


def survivors(group: int, wait_s: float) -> list[int]:
    """The processes of a process group still running after up to `wait_s` seconds of waiting for
    them to leave (empty as soon as none is left)."""
    deadline = time.monotonic() + wait_s
    while (live := live_in_group(group)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return live
