"""The sweep runner: many episodes, each a pure function of its job, on local worker processes or Ray.

`run_sweep(fn, jobs, backend, results=...)` returns `fn(job)` for every job, in job order. With a
results folder (sim/sweeps/results.py) every finished episode is written at once, a rerun skips what is
there, and a stop signal (Ctrl-C, SIGTERM, SIGHUP) keeps it. A local worker that dies (killed, out of
memory) loses only the episode it was running, which runs again in a fresh worker; Ray retries a lost
task itself.

Backends: local worker processes (`--workers N`, spawned, one BLAS/torch thread each; 1: in this
process) or Ray (`--ray auto` to start or join a local Ray, `--ray ADDRESS` for a cluster); Ray is the
optional extra `pip install -e ".[ray]"`, imported only when asked for.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import logging
import multiprocessing as mp
import os
import socket
import sys
import tempfile
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from multiprocessing import resource_tracker
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sim.sweeps.results import ResultsFolder, normalised
from world.cli import UsageError
from world.stopping import ignore_signals, signals_held

if TYPE_CHECKING:
    from multiprocessing.process import BaseProcess

    from sim.environments.by_scenario import Environment
    from sim.environments.settings import EpisodeSettings

ROOT = Path(__file__).resolve().parents[2]  # the project: what a Ray cluster's workers run
MAX_TRIES = 3  # an episode whose worker dies this many times stops the sweep
ONE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

Fn = Callable[[Any], dict]
Dispatched = Callable[[int, int], None]  # (job index, worker pid), when a job goes to a local worker


class SweepError(Exception):
    """A sweep that cannot run (a backend that cannot start, an episode that keeps killing its
    worker): reported in one line, exit status 2."""


class EpisodeFailed(Exception):
    """An episode raised in a worker; the message carries the worker's traceback."""


@dataclass(frozen=True)
class Backend:
    """Where the episodes run: `workers` local processes (0: one per core, at most two), or Ray at
    `ray` ('auto' or a cluster address)."""

    workers: int = 0
    ray: str | None = None

    @property
    def processes(self) -> int:
        return self.workers or min(2, os.cpu_count() or 1)


def add_backend_arguments(parser: argparse.ArgumentParser, workers: int | None = None) -> None:
    default = f"default {workers}" if workers else "default: one per core, at most two"
    parser.add_argument(
        "--workers",
        type=int,
        default=workers,
        help=f"local worker processes ({default}; 1: in this process)",
    )
    parser.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run the episodes on Ray: 'auto' starts or joins a local Ray, else a cluster's address",
    )


def backend_from(args: argparse.Namespace) -> Backend:
    """The backend the command line names; UsageError (one line) for nonsense."""
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.ray is not None and not args.ray.strip():
        raise UsageError("--ray needs 'auto' or a cluster address")
    return Backend(args.workers or 0, args.ray)


# --- per worker process: environments built once, reset per job ---------------------------------
_EPISODES: dict[tuple[str, EpisodeSettings], Environment] = {}


def episode(settings: EpisodeSettings, scenario: str = "fleming") -> Environment:
    """This process's environment of `scenario` with `settings` (built on its first job): the search
    episode, or the grid world's for a grid-world scenario."""
    from sim.environments.by_scenario import open_episode

    env = _EPISODES.get((scenario, settings))
    if env is None:
        env = _EPISODES[scenario, settings] = open_episode(scenario, settings)
    return env


def run_sweep(
    fn: Fn,
    jobs: Sequence[Any],
    backend: Backend | None = None,
    *,
    results: Path | None = None,
    settings: dict | None = None,
    progress: bool | None = None,
    on_dispatch: Dispatched | None = None,
) -> list[dict]:
    """`fn(job)` for every job, in job order (jobs: frozen dataclasses; results: dicts of JSON values
    and top-level numpy arrays). `results`: the folder that keeps them, for the sweep's `settings`.
    `progress`: a progress bar (default: when stderr is a terminal)."""
    from tqdm import tqdm

    backend = backend or Backend()
    folder = ResultsFolder(results, settings or {}) if results is not None else None
    out: list[dict | None] = [folder.load(job) if folder else None for job in jobs]
    todo = [i for i, r in enumerate(out) if r is None]
    show = sys.stderr.isatty() if progress is None else progress
    with tqdm(
        total=len(jobs), initial=len(jobs) - len(todo), unit="episode", disable=not show, dynamic_ncols=True
    ) as bar:

        def done(index: int, result: dict) -> None:
            if folder is not None:
                folder.save(jobs[index], result)
            out[index] = normalised(result)
            bar.update(1)

        size = min(backend.processes, len(todo))
        if todo and backend.ray is not None:
            _run_ray(fn, jobs, todo, backend.ray, done)
        elif size == 1:
            for i in todo:
                done(i, fn(jobs[i]))
        elif todo:
            say = functools.partial(tqdm.write, file=sys.stderr)
            _run_local(fn, jobs, todo, size, done, say, on_dispatch)
    return [r for r in out if r is not None]


# --- local worker processes ------------------------------------------------------------------------
ORPHAN_CHECK_S = 0.5  # how often a worker looks whether its parent is still there


def _exit_when_orphaned(parent: int) -> None:
    """A worker's watch: when the sweep's process is gone (killed), leave at once and quietly,
    instead of finishing an episode nobody will receive."""
    while os.getppid() == parent:
        time.sleep(ORPHAN_CHECK_S)
    os._exit(0)


def _worker(conn: Connection) -> None:
    """A worker process: one BLAS/torch thread, the stop signals left to the parent (a Ctrl-C or a
    SIGTERM sent to the whole process group included); jobs in, results out. It exits quietly when its
    parent is gone (see `_exit_when_orphaned`)."""
    ignore_signals()
    threading.Thread(target=_exit_when_orphaned, args=(os.getppid(),), daemon=True).start()
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):  # the parent closed the pipe or is gone
            return
        if message is None:
            return
        fn, job = message
        try:
            reply = ("ok", fn(job))
        except Exception as err:
            reply = ("error", f"{err!r}\n{traceback.format_exc()}")
        try:
            conn.send(reply)
        except (BrokenPipeError, EOFError, OSError):
            return


class _Pool:
    """Spawned worker processes, one job at a time each; a dead worker is replaced."""

    def __init__(self, size: int) -> None:
        self.context = mp.get_context("spawn")
        self.workers: dict[Connection, tuple[BaseProcess, int | None]] = {}
        # The first spawned process starts multiprocessing's resource tracker, which unblocks SIGINT
        # and SIGTERM in the starting thread when it is up: inside `add`'s held block that would let a
        # worker start with them unblocked, and a stop while it imports its modules (before it ignores
        # them) would print a KeyboardInterrupt traceback from it. Started here, before any block.
        resource_tracker.ensure_running()
        try:
            for _ in range(size):
                self.add()
        except BaseException:  # a stop signal while the workers start: none is left running
            self.close(kill=True)
            raise

    def add(self) -> None:
        parent, child = self.context.Pipe()
        process = self.context.Process(target=_worker, args=(child,), daemon=True)
        # Inherited at the start: one thread before the worker imports numpy, and the stop signals
        # blocked from its first instruction until it ignores them (the parent stops the workers
        # itself); in the parent they wait meanwhile, none is lost.
        saved = {k: os.environ.get(k) for k in ONE_THREAD}
        os.environ.update(ONE_THREAD)
        try:
            with signals_held():  # a signal held meanwhile comes as the block ends: the worker is known
                process.start()
                self.workers[parent] = (process, None)
        finally:
            child.close()
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    def idle(self) -> list[Connection]:
        return [c for c, (_, job) in self.workers.items() if job is None]

    def send(self, conn: Connection, fn: Fn, job: Any, index: int) -> int:
        process, _ = self.workers[conn]
        conn.send((fn, job))
        self.workers[conn] = (process, index)
        return process.pid or 0

    def drop(self, conn: Connection) -> int | None:
        """Forget a dead worker; the index of the job it held."""
        process, index = self.workers.pop(conn)
        conn.close()
        process.join(timeout=5)
        return index

    def close(self, kill: bool) -> None:
        for conn, (process, _) in list(self.workers.items()):
            if kill:
                process.kill()
            else:
                try:
                    conn.send(None)
                except OSError:
                    process.kill()
        for conn, (process, _) in list(self.workers.items()):
            process.join(timeout=10)
            if process.is_alive():
                process.kill()
                process.join()
            conn.close()
        self.workers.clear()


def _run_local(
    fn: Fn,
    jobs: Sequence[Any],
    todo: list[int],
    size: int,
    done: Callable[[int, dict], None],
    say: Callable[[str], None],
    on_dispatch: Dispatched | None,
) -> None:
    pending, tries = deque(todo), dict.fromkeys(todo, 0)
    pool = _Pool(size)
    clean = False
    try:
        while pending or any(job is not None for _, job in pool.workers.values()):
            for conn in pool.idle():
                if pending:
                    index = pending.popleft()
                    try:
                        pid = pool.send(conn, fn, jobs[index], index)
                    except OSError:  # the worker died idle: replace it, keep the job
                        pool.drop(conn)
                        pool.add()
                        pending.appendleft(index)
                        continue
                    if on_dispatch is not None:
                        on_dispatch(index, pid)
            for ready in wait(list(pool.workers)):
                assert isinstance(ready, Connection)
                _receive(pool, ready, jobs, pending, tries, done, say)
        clean = True
    finally:
        pool.close(kill=not clean)


def _receive(
    pool: _Pool,
    conn: Connection,
    jobs: Sequence[Any],
    pending: deque[int],
    tries: dict[int, int],
    done: Callable[[int, dict], None],
    say: Callable[[str], None],
) -> None:
    """Take a worker's message, or replace it when it died and run its episode again."""
    try:
        status, payload = conn.recv()
    except (EOFError, OSError):
        index = pool.drop(conn)
        pool.add()
        if index is None:
            return
        tries[index] += 1
        if tries[index] >= MAX_TRIES:
            raise SweepError(f"episode {jobs[index]} killed its worker {MAX_TRIES} times") from None
        say(f"a worker died during episode {jobs[index]}; running that episode again")
        pending.appendleft(index)
        return
    process, index = pool.workers[conn]
    pool.workers[conn] = (process, None)
    assert index is not None
    if status == "error":
        raise EpisodeFailed(f"episode {jobs[index]} failed in a worker: {payload}")
    done(index, payload)


# --- Ray -------------------------------------------------------------------------------------------
def _ray_call(fn: Fn, job: Any) -> dict:
    return fn(job)


RAY_PORTS = {"ray://": 10001, "": 6379}  # Ray Client's port, and the cluster's (GCS) port
REACH_S = 3.0  # seconds to wait for a Ray cluster's address to answer
H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n"  # how an HTTP/2 (gRPC) client opens a connection
H2_EMPTY_SETTINGS = b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"  # a SETTINGS frame without settings
H2_SETTINGS = 0x04  # the frame type a server's first frame has
RAY_WAIT = "RAY_gcs_server_port_wait_time_s"  # Ray's own setting: tries (about a second each) to join
RAY_TRIES = 3


def _check_reachable(address: str) -> None:
    """SweepError at once when a cluster address does not take a connection (Ray itself would retry
    for many seconds, printing its warnings); 'auto' is left to Ray."""
    if address == "auto":
        return
    scheme = "ray://" if address.startswith("ray://") else ""
    rest = address.removeprefix(scheme)
    host, _, port_text = rest.rpartition(":") if ":" in rest else (rest, "", "")
    try:
        port = int(port_text) if port_text else RAY_PORTS[scheme]
    except ValueError:
        raise SweepError(f"cannot join Ray at {address}: {port_text!r} is not a port") from None
    if not host or not 0 < port < 65536:
        raise SweepError(f"cannot join Ray at {address}: expected HOST:PORT, ray://HOST:PORT or auto")
    try:
        with socket.create_connection((host, port), timeout=REACH_S) as probe:
            # Ray speaks gRPC: HTTP/2, whose server answers the client's preface with a SETTINGS frame.
            probe.sendall(H2_PREFACE + H2_EMPTY_SETTINGS)
            head = probe.recv(9)
    except OSError as err:
        why = "no answer" if isinstance(err, TimeoutError) else (err.strerror or type(err).__name__)
        raise SweepError(f"cannot join Ray at {address}: {why}") from None
    if len(head) < 9 or head[3] != H2_SETTINGS:
        raise SweepError(f"cannot join Ray at {address}: what answers there is no Ray (no gRPC)")


@contextlib.contextmanager
def _ray_quiet(address: str) -> Iterator[None]:
    """While Ray starts or joins: its C++ warnings (a line a second while it retries an address
    that does not answer as a cluster) go nowhere, and a cluster address is tried for RAY_TRIES
    seconds instead of Ray's twenty, unless RAY_gcs_server_port_wait_time_s says otherwise."""
    sys.stderr.flush()
    saved_fd = os.dup(2)
    override = address != "auto" and RAY_WAIT not in os.environ
    if override:
        os.environ[RAY_WAIT] = str(RAY_TRIES)
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                yield
            finally:
                os.dup2(saved_fd, 2)
    finally:
        os.close(saved_fd)
        if override:
            os.environ.pop(RAY_WAIT, None)


def _start_ray(address: str) -> Any:
    """The ray module, connected: to the Ray this process already joined, else `address`."""
    try:
        import ray
    except ImportError:
        raise SweepError('--ray needs Ray: pip install -e ".[ray]"') from None
    if not ray.is_initialized():
        _check_reachable(address)
        excludes = [".venv", "docs", "tests", "*.npz", "*.mp4", "*.part"]
        try:
            with _ray_quiet(address):
                ray.init(
                    address=None if address == "auto" else address,
                    runtime_env={"working_dir": str(ROOT), "excludes": excludes, "env_vars": ONE_THREAD},
                    include_dashboard=False,
                    logging_level=logging.WARNING,
                    log_to_driver=False,
                )
        except (ConnectionError, ValueError, RuntimeError) as err:
            first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            raise SweepError(f"cannot join Ray at {address}: {first}") from None
    return ray


def _run_ray(
    fn: Fn,
    jobs: Sequence[Any],
    todo: list[int],
    address: str,
    done: Callable[[int, dict], None],
) -> None:
    ray = _start_ray(address)
    call = ray.remote(num_cpus=1, max_retries=MAX_TRIES)(_ray_call)
    refs = {call.remote(fn, jobs[i]): i for i in todo}
    try:
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            for ref in ready:
                index = refs.pop(ref)
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayTaskError as err:
                    raise EpisodeFailed(f"episode {jobs[index]} failed on Ray: {err}") from None
                except ray.exceptions.RayError as err:
                    raise SweepError(f"episode {jobs[index]} was lost on Ray: {type(err).__name__}") from None
                done(index, result)
    finally:
        for ref in refs:
            ray.cancel(ref, force=True)
