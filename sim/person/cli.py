"""`python -m sim.run --human terminal|web`: the command line's side of a person in the loop (its
options, the interface it opens, the run)."""

from __future__ import annotations

import argparse
import math
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

from world.cli import UsageError

if TYPE_CHECKING:  # the person's modules load only when a person takes part
    from sim.environments.by_scenario import Environment
    from sim.environments.episode import Episode
    from sim.environments.task import EpisodeResult, StepRecord
    from sim.person.guard import Desk, Guard, GuardSettings

HUMANS = ("simulated", "terminal", "web")
VIEWS = ("guard", "supervisor")
LINGER_S = 0.5  # the page gets the episode's last view before the server goes


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port between 0 (any free one) and 65535, got {value}")
    return value


def add_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--human",
        choices=HUMANS,
        default="simulated",
        help="who answers the questions: the simulated human (default), a person on this terminal, or a "
        "person on a local web page (security cameras, Yes / No / I can't tell, free statements)",
    )
    p.add_argument(
        "--realtime-factor",
        type=_positive,
        help="with a person: simulated seconds per wall-clock second (default 1: one step a second)",
    )
    p.add_argument(
        "--answer-timeout",
        type=_positive,
        help="with a person: seconds to answer a question; none in time is no update (default 15)",
    )
    p.add_argument("--port", type=_port, help="--human web: the port on 127.0.0.1 (default or 0: a free one)")
    p.add_argument(
        "--view",
        choices=VIEWS,
        default="guard",
        help="--human web: the page printed first: the guard's cameras, or the supervisor's with the "
        "overhead view and the belief too (both pages are served; default guard)",
    )


def guard_settings(args: argparse.Namespace) -> GuardSettings | None:
    """The person's settings from the command line (None for the simulated human); UsageError for
    options that do not fit."""
    if args.human != "web" and (args.port is not None or args.view != "guard"):
        raise UsageError("--port and --view belong to --human web")
    if args.human == "simulated":
        if args.realtime_factor is not None or args.answer_timeout is not None:
            raise UsageError("--realtime-factor and --answer-timeout pace a person: --human terminal or web")
        return None
    from sim.person.guard import GuardSettings

    paced = {"realtime_factor": args.realtime_factor, "answer_timeout_s": args.answer_timeout}
    try:
        return GuardSettings(
            supervisor=args.human == "web", **{k: v for k, v in paced.items() if v is not None}
        )
    except ValueError as err:
        raise UsageError(str(err)) from None


@contextmanager
def open_guard(
    args: argparse.Namespace, episode: Episode, stdin: TextIO, stdout: TextIO, stop: Callable[[], bool]
) -> Iterator[tuple[Guard, Desk]]:
    """The person's interface, open for the run: the terminal, or the web page (its addresses
    printed; the search starts once a page is open, or at once after a first Ctrl-C)."""
    from sim.person.guard import Desk, security_cameras

    web = "the search has not begun: it starts when the page is open"
    desk = Desk(web) if args.human == "web" else Desk()
    cameras = security_cameras(episode.scene.layout)
    if not cameras:
        raise UsageError(f"scene {episode.scenario.name!r} has no security cameras for a person to watch")
    if args.human == "terminal":
        from sim.person.terminal import TerminalGuard

        folder = Path(tempfile.mkdtemp(prefix="guard-snapshots-"))
        try:
            terminal = TerminalGuard(desk, cameras, folder, stdin, stdout, episode.settings.learn_guard)
            terminal.start()
            yield terminal, desk
        finally:  # the snapshots served the questions of this run only
            shutil.rmtree(folder, ignore_errors=True)
        return
    try:
        from sim.person.web.server import Hub, WebGuard, WebServer
    except ImportError as err:
        raise UsageError(f"--human web needs the web extra (pip install -e '.[web]'): {err}") from None

    hub = Hub(
        cameras,
        supervisor=True,
        statements=episode.dictionary.sentences(),
        learns=episode.settings.learn_guard,
    )
    try:
        server = WebServer(hub, desk, args.port or 0)
        server.start()
    except OSError as err:
        raise UsageError(f"cannot serve the page on 127.0.0.1 port {args.port or 'any'}: {err}") from None
    try:
        first, second = ("supervisor", "guard") if args.view == "supervisor" else ("guard", "supervisor")
        print(f"security desk ({first}): {server.url(first)}", file=stdout, flush=True)
        print(f"second tab ({second}): {server.url(second)}", file=stdout, flush=True)
        print("the search starts when the page is open", file=stdout, flush=True)
        while hub.watchers == 0 and not stop():
            time.sleep(0.02)
        yield WebGuard(hub), desk
        time.sleep(LINGER_S)
    finally:
        server.close()


def run_with_person(
    args: argparse.Namespace,
    episode: Environment,
    on_step: Callable[[StepRecord], None],
    stop: Callable[[], bool],
) -> tuple[EpisodeResult, dict]:
    """The episode with a person answering, in real time; the result and the metrics it adds (the
    person's interface and the real-time pace)."""
    from sim.environments.episode import Episode
    from sim.person.guard import GuardLoop

    if not isinstance(episode, Episode):
        raise UsageError(f"--human {args.human} needs a search scenario, not {episode.scenario.name!r}")
    settings = guard_settings(args)
    assert settings is not None
    with open_guard(args, episode, sys.stdin, sys.stdout, stop) as (guard, desk):
        loop = GuardLoop(episode, guard, desk, settings)
        result = loop.run(args.seed, on_step, stop)
    extra = {"human": args.human, "pace": loop.pace().metrics(), "repeated_statements": loop.repeated}
    return result, extra
