"""Episodes in worker processes: one environment per (scenario, settings) in each, reset per job."""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import TypeVar

from sim.episode import Episode
from sim.settings import EpisodeSettings

Job = TypeVar("Job")
Row = TypeVar("Row")

# Per worker process: one environment per (scenario, settings), built on its first job, then reset.
_EPISODES: dict[tuple[str, EpisodeSettings], Episode] = {}


def _init_worker() -> None:
    # One BLAS thread per worker: two workers already keep both cores busy.
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"


def episode(settings: EpisodeSettings, scenario: str = "fleming") -> Episode:
    """This process's environment of `scenario` with `settings`."""
    env = _EPISODES.get((scenario, settings))
    if env is None:
        env = _EPISODES[scenario, settings] = Episode(scenario, settings)
    return env


def run_all(
    job: Callable[[Job], Row],
    jobs: Sequence[Job],
    workers: int | None = None,
    on_done: Callable[[], None] | None = None,
) -> list[Row]:
    """`job` over `jobs` in `workers` spawned processes (default: one per core, at most two; 1: in
    this process), results in the order of `jobs`; `on_done()` after each finished job."""
    workers = workers or min(2, os.cpu_count() or 1)
    if workers == 1:
        out = []
        for item in jobs:
            out.append(job(item))
            if on_done is not None:
                on_done()
        return out
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_init_worker) as pool:
        futures = [pool.submit(job, item) for item in jobs]
        if on_done is not None:
            for future in futures:
                future.add_done_callback(lambda _: on_done())
        return [future.result() for future in futures]
