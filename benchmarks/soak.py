"""Soak: one long episode (going on after the capture) with the main command's default scheduler:
non-finite numbers, memory growth, speed drift, MPC fallbacks and collisions over N decision steps."""

from __future__ import annotations

import os
import resource
import time
from typing import Any

import numpy as np

from planning.motion.mpc import MPC, MPCSolution
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings

SEED = 0
WINDOW = 1_000  # decision steps of the first and last speed windows, and the first memory reading
TARGET_RSS_GROWTH_MB = 50.0
TARGET_SPEED_RATIO = 0.8  # the last window at least this fraction of the first one's speed


def rss_mb() -> float:
    """The process's resident memory now (MB), from /proc; the peak where /proc is missing."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _count_nonfinite(values: Any) -> int:
    return int(np.size(values) - np.count_nonzero(np.isfinite(values)))


def _watch_the_mpc(mpc: MPC, nan: dict[str, int]) -> None:
    """Count the non-finite numbers of every MPC solution into nan["mpc"]."""
    solve = mpc.solve

    def checked_solve(*args: Any, **kwargs: Any) -> MPCSolution:
        solution = solve(*args, **kwargs)
        nan["mpc"] += _count_nonfinite(solution.command) + _count_nonfinite(solution.controls)
        return solution

    mpc.solve = checked_solve  # type: ignore[method-assign]


def _watched_loop(episode: Episode, window: int, nan: dict[str, int]) -> tuple[list[float], float, dict]:
    """The closed loop of Episode.run, one question period at a time, watched at every step: the clock at
    the start and after every step, the resident memory after `window` steps, and the collisions."""
    collisions = {"obstacle": 0, "robber": 0}
    clock = [time.perf_counter()]
    rss_at_window = rss_mb()
    while not episode.done:
        decision = episode.scheduler.select(episode.observation().belief)
        if decision is not None and decision.scores is not None:  # its score of every question
            nan["voi"] += _count_nonfinite(decision.scores)
        for _, record in episode.period(decision):
            clock.append(time.perf_counter())
            nan["belief"] += _count_nonfinite(record.belief)
            nan["entropy"] += _count_nonfinite(record.entropy)
            report = episode.world.last_report
            collisions["obstacle"] += report.cop_collisions
            collisions["robber"] += report.robot_collisions
            if record.step + 1 == window:
                rss_at_window = rss_mb()
    return clock, rss_at_window, collisions


def run(quick: bool = False, steps: int | None = None) -> dict:
    steps = steps or (300 if quick else 10_000)
    window = min(WINDOW, steps // 2)
    settings = EpisodeSettings(steps=steps, continue_after_capture=True)  # the scene's scheduler and depth
    nan = {"belief": 0, "entropy": 0, "voi": 0, "mpc": 0}
    with Episode("fleming", settings) as episode:
        mpc = episode.cop.navigator.mpc
        _watch_the_mpc(mpc, nan)
        episode.reset(SEED)
        clock, rss_at_window, by_kind = _watched_loop(episode, window, nan)
        rss_end = rss_mb()
        result = episode.result()
        fallbacks = dict(mpc.fallbacks)
        replans = episode.cop.navigator.replans
        held_back = episode.cop.held_back
        scheduler, depth = episode.scheduler_name, episode.voi_depth
    t = np.asarray(clock)
    first = float(window / (t[window] - t[0]))
    last = float(window / (t[-1] - t[-1 - window]))
    growth, collisions = rss_end - rss_at_window, by_kind["obstacle"] + by_kind["robber"]
    figures: dict[str, Any] = {
        "steps": result.steps,
        "seed": SEED,
        "scheduler": scheduler,
        "horizon": depth,
        "captured_at": result.capture_step,
        "nan_count": sum(nan.values()),
        "nan_by_kind": nan,
        "window_steps": window,
        f"rss_mb_at_{window}": round(rss_at_window, 1),
        f"rss_mb_at_{result.steps}": round(rss_end, 1),
        "rss_growth_mb": round(growth, 1),
        f"steps_per_s_first_{window}": round(first, 2),
        f"steps_per_s_last_{window}": round(last, 2),
        "speed_ratio_last_to_first": round(last / first, 3),
        "mpc_fallbacks": fallbacks,
        "replans": replans,
        "forward_commands_held_back": held_back,
        "collisions": collisions,
        "collisions_by_kind": by_kind,
        "wall_s": round(float(t[-1] - t[0]), 1),
    }
    figures["targets_met"] = {
        "nan_count_0": sum(nan.values()) == 0,
        f"rss_growth_at_most_{TARGET_RSS_GROWTH_MB:g}_mb": growth <= TARGET_RSS_GROWTH_MB,
        "last_speed_within_20_percent": last >= TARGET_SPEED_RATIO * first,
        "zero_collisions": collisions == 0,
    }
    return figures
