"""The search as a Gymnasium environment: one env step is one question period. Importing this module
registers "deepvoi/FlemingSearch-v0" and one id per scenario ("deepvoi/<Name>Search-v0")."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from estimation.belief import entropy
from planning.voi.exact import ExactVOI
from sim.environments.by_scenario import open_episode
from sim.environments.episode import Observation
from sim.environments.scenarios import SCENARIOS, Scenario
from sim.environments.settings import EpisodeSettings
from sim.environments.task import StepRecord
from sim.outputs.recording import OVERHEAD_SIZE, FrameContext, compose_frame, question_line

REWARDS = ("information", "capture")
NAMESPACE = "deepvoi"


class SearchEnv(gym.Env[dict[str, Any], np.int64]):
    """The cop's question scheduling as a Gymnasium environment over the search episode.

    One step is one question period (n_q decision steps): the action is asked at its first decision
    step, `Discrete(n_questions + 1)`, the last action meaning 'ask nothing'. The observation is a
    Dict of `belief` (float32, the grid's shape), `cop` (x, y, yaw) and `step` (decision steps run).
    Reward "information": the entropy reduction over the period (nats, the paper's objective);
    "capture": -1 per decision step run before the capture. `terminated` at the capture, `truncated`
    at the step limit. `info` holds the question asked, the answer and the capture flag, and with
    `info_voi=True` the exact VOI (the episode's depth `voi_depth`) of every question on the belief the
    action was chosen on. A seed given to `reset` is the episode seed of `python -m sim.run --seed`.
    `guard` names the simulated guard's profile and `learn_guard` turns on the filter that learns its
    reliability (`python -m sim.run --guard PROFILE --learn-guard`); `info["guard_reliability"]` is the
    filter's trust in the guard's answers after the period.
    In the grid world (no cop) the observation has no `cop` and a question is a camera.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012 (Gymnasium's API)

    def __init__(
        self,
        scenario: Scenario | str = "fleming",
        settings: EpisodeSettings | None = None,
        reward: str = "information",
        info_voi: bool = False,
        render_mode: str | None = None,
        guard: str | None = None,
        learn_guard: bool | None = None,
    ) -> None:
        if reward not in REWARDS:
            raise ValueError(f"unknown reward {reward!r}; known: {', '.join(REWARDS)}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"unknown render mode {render_mode!r}; known: rgb_array")
        settings = dataclasses.replace(settings or EpisodeSettings(), continue_after_capture=False)
        if guard is not None:
            settings = dataclasses.replace(settings, guard=guard)
        if learn_guard is not None:
            settings = dataclasses.replace(settings, learn_guard=learn_guard)
        self.reward_kind = reward
        self.info_voi = info_voi
        self.render_mode = render_mode
        overhead = OVERHEAD_SIZE if render_mode == "rgb_array" else None
        self.episode = episode = open_episode(scenario, settings, overhead_size=overhead)
        self.has_cop = episode.scenario.kind == "search"
        self._voi = ExactVOI(episode.queries, episode.predict_period, episode.voi_depth) if info_voi else None
        self.n_questions = len(episode.queries)
        self.action_space: spaces.Discrete = spaces.Discrete(self.n_questions + 1)
        xmin, xmax, ymin, ymax = episode.scene.layout.bounds
        parts: dict[str, spaces.Space] = {
            "belief": spaces.Box(0.0, 1.0, shape=episode.grid.shape, dtype=np.float32),
            "step": spaces.Discrete(settings.steps + 1),
        }
        if self.has_cop:
            parts["cop"] = spaces.Box(
                np.array([xmin, ymin, -math.pi], dtype=np.float32),
                np.array([xmax, ymax, math.pi], dtype=np.float32),
                dtype=np.float32,
            )
        self.observation_space = spaces.Dict(parts)
        context = FrameContext.of(episode) if render_mode is not None else None
        # the frame's header names who chose the questions: the agent stepping this environment
        self._context = dataclasses.replace(context, scheduler="agent") if context is not None else None
        self._last: StepRecord | None = None
        self._question = "(no question yet)"

    def _observation(self, observation: Observation) -> dict[str, Any]:
        out = {"belief": observation.belief.astype(np.float32), "step": int(observation.step)}
        if self.has_cop:
            out["cop"] = np.array(observation.cop_pose, dtype=np.float32)
        return out

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        if seed is not None and not 0 <= seed < 2**63:
            raise ValueError(f"seed must lie in [0, 2**63), as python -m sim.run --seed, got {seed}")
        super().reset(seed=seed)
        episode_seed = seed if seed is not None else int(self.np_random.integers(2**62))
        observation = self.episode.reset(episode_seed)
        self._last, self._question = None, "(no question yet)"
        return self._observation(observation), {"episode_seed": episode_seed, "captured": False}

    def step(self, action: np.int64 | int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(f"action must be an integer in [0, {self.n_questions}], got {action!r}")
        episode = self.episode
        if episode.seed is None:
            raise gym.error.ResetNeeded("call reset before step")
        before = episode.belief.p
        info: dict[str, Any] = {}
        if self._voi is not None:
            info["voi"] = self._voi(before).per_question.astype(np.float64)
        question = None if int(action) == self.n_questions else int(action)
        if episode.done:
            raise RuntimeError("the episode is over; reset the environment")
        records = [record for _, record in episode.period(question)]
        asked = records[0].question
        if self._voi is not None and asked is not None:
            asked = dataclasses.replace(asked, voi=float(info["voi"][question]))
        if self.reward_kind == "information":
            reward = float(entropy(before) - entropy(episode.belief.p))
        else:  # the period ends at the capture, so every step in it was spent searching
            reward = -float(len(records))
        terminated = episode.captured
        truncated = not terminated and episode.step_index >= episode.settings.steps
        info |= {
            "question": asked.question if asked is not None else None,
            "answer": asked.answer if asked is not None else None,
            "captured": episode.captured,
            "capture_step": episode.capture_step,
            "steps": len(records),
        }
        if self.has_cop:
            info["guard_reliability"] = records[-1].guard_reliability
        self._question = question_line(dataclasses.replace(records[0], question=asked), self._question)
        self._last = records[-1]
        return self._observation(episode.observation()), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        if self.render_mode is None or self._context is None:
            return None
        record = self._last if self._last is not None else self.episode.current_record()
        return compose_frame(record, self._context, self._question)

    def close(self) -> None:
        self.episode.close()


def env_id(name: str) -> str:
    """The Gymnasium id of a scenario: 'fleming' -> 'deepvoi/FlemingSearch-v0'."""
    title = "".join(part.capitalize() for part in name.replace("-", "_").split("_"))
    return f"{NAMESPACE}/{title}Search-v0"


def register_scenarios() -> None:
    """Register one Gymnasium id per scenario of the registry (idempotent)."""
    for name in SCENARIOS:
        if env_id(name) not in gym.registry:
            gym.register(env_id(name), entry_point="sim.gym_env:SearchEnv", kwargs={"scenario": name})


register_scenarios()
