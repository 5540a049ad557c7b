"""The environment of a scenario: the search episode, or the grid world's, by the scenario's kind."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planning.voi.exact import VOIResult
from planning.voi.schedulers import exact_kernel
from sim.environments.episode import Episode
from sim.environments.gridworld import GridworldEpisode
from sim.environments.scenarios import Scenario, scenario
from sim.environments.settings import EpisodeSettings

Environment = Episode | GridworldEpisode


def open_episode(
    scenario_: Scenario | str,
    settings: EpisodeSettings | None = None,
    *,
    overhead_size: tuple[int, int] | None = None,
) -> Environment:
    """The environment that runs `scenario_` (built once; `reset(seed)` per episode)."""
    chosen = scenario(scenario_) if isinstance(scenario_, str) else scenario_
    if chosen.kind == "gridworld":
        return GridworldEpisode(chosen, settings, overhead_size=overhead_size)
    return Episode(chosen, settings, overhead_size=overhead_size)


def exact_voi(env: Environment, depth: int) -> Callable[[np.ndarray], VOIResult]:
    """Exact VOI of every question of `env` at `depth`, the environment's motion model between two
    questions (planning.voi.schedulers.exact_kernel: the batched kernel past the paper's 16)."""
    return exact_kernel(env.queries, env.predict_period, env.motion, env.question_period, depth)
