"""Episodes in worker processes, shared by the benchmarks that run many of them."""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from typing import TypeVar

from sim.episode import Episode
from sim.settings import EpisodeSettings

Job = TypeVar("Job")
Row = TypeVar("Row")

# Per worker process: one environment per settings, built on its first job and reset for the next.
_EPISODES: dict[EpisodeSettings, Episode] = {}


def _init_worker() -> None:
    # One BLAS thread per worker: two workers already keep both cores busy.
    os.environ["OPENBLAS_NUM_THREADS"] = "1"
    os.environ["OMP_NUM_THREADS"] = "1"


def episode(settings: EpisodeSettings) -> Episode:
    """This process's Fleming environment for `settings`."""
    env = _EPISODES.get(settings)
    if env is None:
        env = _EPISODES[settings] = Episode("fleming", settings)
    return env


def run_all(job: Callable[[Job], Row], jobs: Iterable[Job]) -> list[Row]:
    """`job` over `jobs` in up to two spawned worker processes, results in the order of `jobs`."""
    workers = min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_init_worker) as pool:
        return list(pool.map(job, jobs))
