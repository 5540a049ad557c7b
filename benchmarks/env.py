"""The environment's costs: first and later resets, and question periods per second (Gymnasium)."""

from __future__ import annotations

import time

import numpy as np

from sim.environments.episode import Episode, run_episode
from sim.environments.settings import EpisodeSettings
from sim.gym_env import SearchEnv

RESET_TARGET_MS = 100.0


def _metrics(result: object) -> dict:
    return {k: v for k, v in result.metrics().items() if k != "timing"}  # type: ignore[attr-defined]


def _periods_per_s(info_voi: bool, periods: int, seed: int) -> float:
    env = SearchEnv(
        "fleming",
        EpisodeSettings(steps=5 * periods, scheduler="exact", voi_depth=1, questions="paper"),
        info_voi=info_voi,
    )
    rng = np.random.default_rng(seed)
    try:
        env.reset(seed=seed)
        start, done, count = time.perf_counter(), False, 0
        while not done:
            _, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
            done, count = terminated or truncated, count + 1
            if done and count < periods:  # captured early: go on with the next seed
                env.reset(seed=seed + count)
                done = False
        return count / (time.perf_counter() - start)
    finally:
        env.close()


def run(quick: bool = False) -> dict:
    resets = 5 if quick else 20
    start = time.perf_counter()
    episode = Episode(
        "fleming",
        EpisodeSettings(
            steps=30 if quick else 100,
            scheduler="exact",
            voi_depth=1,
            questions="paper",
            continue_after_capture=True,
        ),
    )
    build_ms = 1e3 * (time.perf_counter() - start)
    start = time.perf_counter()
    episode.reset(0)
    first_reset_ms = 1e3 * (time.perf_counter() - start)
    times = []
    for seed in range(1, resets + 1):
        start = time.perf_counter()
        episode.reset(seed)
        times.append(1e3 * (time.perf_counter() - start))
    # Reset against fresh builds: the same metrics, seed by seed.
    reused = [_metrics(episode.run(seed)) for seed in range(resets)]
    episode.close()
    fresh = [_metrics(run_episode("fleming", seed, episode.settings)) for seed in range(resets)]
    # A whole exact-VOI run (going on after the capture), repeated with the same seed.
    whole = EpisodeSettings(
        steps=60 if quick else 400,
        scheduler="exact",
        voi_depth=1,
        questions="paper",
        continue_after_capture=True,
    )
    first, second = (_metrics(run_episode("fleming", 0, whole)) for _ in range(2))
    periods = 10 if quick else 40
    figures: dict = {
        "build_ms": round(build_ms, 1),
        "first_reset_ms": round(first_reset_ms, 2),
        "reset_ms": round(float(np.median(times)), 2),
        "reset_target_ms": RESET_TARGET_MS,
        "resets_match_fresh_builds": {
            "episodes": resets,
            "steps": episode.settings.steps,
            "identical": reused == fresh,
        },
        "repeated_run_identical": {"steps": whole.steps, "seed": 0, "identical": first == second},
        "env_steps_per_s": {
            "without_info_voi": round(_periods_per_s(False, periods, 100), 2),
            "with_info_voi": round(_periods_per_s(True, periods, 100), 2),
        },
        "decision_steps_per_env_step": 5,
    }
    figures["target_met"] = figures["reset_ms"] <= RESET_TARGET_MS
    return figures
