"""Stage 3, the AMDP: an MDP over (MAP cell, entropy bin) learned from random-camera episodes under the
scene's rates, solved by value iteration."""

from __future__ import annotations

import time

import numpy as np

from sim.environments.by_scenario import open_episode
from sim.environments.settings import EpisodeSettings
from sim.experiments.data import DataJob
from sim.experiments.design import AMDP_SEEDS_FROM
from sim.experiments.study import Study
from sim.sweeps.runner import episode
from world.files import write_atomic


def record_transitions(job: DataJob) -> dict[str, np.ndarray]:
    """One AMDP exploration episode (random cameras, the scene's rates): the feature state of the belief
    each camera was chosen on, the camera, and the feature state after the step."""
    from planning.amdp import BeliefFeatures

    env = episode(EpisodeSettings(steps=job.steps, scheduler=job.scheduler), job.scene)
    features = BeliefFeatures(env.grid.size)
    env.reset(job.seed)
    states, actions = [features.state(env.observation().belief)], []
    while not env.done:
        decision = env.scheduler.select(env.observation().belief)
        assert decision is not None
        actions.append(decision.index)
        for _ in env.period(decision):
            pass
        states.append(features.state(env.observation().belief))
    s = np.asarray(states, dtype=np.int64)
    return {"states": s[:-1], "actions": np.asarray(actions, dtype=np.int64), "next": s[1:]}


def amdp(study: Study) -> dict:
    """The AMDP policy learned and solved (gridworld_amdp.npz in the work folder), and its sizes."""
    from planning.amdp import BeliefFeatures, solve

    s = study.sizes
    jobs = [DataJob(study.scene, AMDP_SEEDS_FROM + i, "random", s.amdp_steps) for i in range(s.amdp_episodes)]
    records = study.sweep(record_transitions, jobs, "amdp")
    started = time.perf_counter()
    env = open_episode(study.scene, EpisodeSettings(steps=1, scheduler="random"))
    features = BeliefFeatures(env.grid.size)
    n_actions = len(env.queries)
    env.close()
    policy = solve(
        np.concatenate([r["states"] for r in records]),
        np.concatenate([r["actions"] for r in records]),
        np.concatenate([r["next"] for r in records]),
        features,
        n_actions,
        metadata={"scene": study.scene, "seeds": [jobs[0].seed, jobs[-1].seed], "steps": s.amdp_steps},
    )
    write_atomic(study.work / "gridworld_amdp.npz", policy.write)
    study.timing["amdp_solve"] = round(time.perf_counter() - started, 1)
    meta = policy.metadata
    return {
        "feature_states": features.n_states,
        "transitions": meta["transitions"],
        "learned_states": meta["learned_states"],
        "value_iterations": meta["iterations"],
        "discount": meta["settings"]["discount"],
    }
