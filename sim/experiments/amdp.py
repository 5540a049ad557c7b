"""Stage 3, the AMDPs: the paper's, an MDP over (MAP cell, entropy bin) learned from random-camera
episodes under the scene's rates; and the stronger one, over the belief mass on each camera's patch with
the entropy decrease as its reward, explored on its own policy's beliefs. Both solved by value
iteration."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from sim.environments.by_scenario import open_episode
from sim.environments.settings import EpisodeSettings
from sim.experiments.data import DataJob
from sim.experiments.design import AMDP_SEEDS_FROM, MASS_DISCOUNT, MASS_EDGES, MASS_EPSILON
from sim.experiments.study import Study
from sim.sweeps.runner import episode
from world.files import write_atomic


def record_transitions(job: DataJob) -> dict[str, np.ndarray]:
    """One AMDP exploration episode (random cameras, the scene's rates): the feature state of the belief
    each camera was chosen on, the camera, and the feature state after the step."""
    from planning.planners.amdp import BeliefFeatures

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
    from planning.planners.amdp import BeliefFeatures, solve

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


@dataclass(frozen=True)
class ExploreJob:
    scene: str
    seed: int
    steps: int
    policy: str | None  # the stronger AMDP of the round before, whose beliefs are explored; None: random
    epsilon: float  # the share of steps that query a random camera instead


def record_mass_steps(job: ExploreJob) -> dict[str, np.ndarray]:
    """One exploration episode of the stronger AMDP (the scene's rates): the subject-mass state of the
    belief each camera was queried on, the camera, the state after the step and the entropy decrease
    the step brought. A camera is the policy's, or with probability `epsilon` (every step without a
    policy) a random one, drawn from the job's own seeded generator."""
    from estimation.belief import entropy
    from planning.planners.amdp import MassFeatures, load_policy

    env = episode(EpisodeSettings(steps=job.steps, scheduler="random"), job.scene)
    maps = env.queries.subject_maps()
    features = MassFeatures(maps, MASS_EDGES)
    n = len(env.queries)
    policy = None if job.policy is None else load_policy(job.policy, env.grid.size, n, maps)
    rng = np.random.default_rng([job.seed, 7])
    env.reset(job.seed)
    beliefs, actions = [env.observation().belief], []
    while not env.done:
        explore = policy is None or rng.random() < job.epsilon
        camera = int(rng.integers(n)) if explore else policy.action(beliefs[-1])  # type: ignore[union-attr]
        actions.append(camera)
        for _ in env.period(camera):
            pass
        beliefs.append(env.observation().belief)
    b = np.stack(beliefs)
    s, h = features.states(b), np.asarray(entropy(b), dtype=np.float64)
    return {
        "states": s[:-1],
        "actions": np.asarray(actions, dtype=np.int64),
        "next": s[1:],
        "decrease": h[:-1] - h[1:],
    }


def amdp_mass(study: Study) -> dict:
    """The stronger AMDP (gridworld_amdp_mass.npz in the work folder): rounds of exploration, the first
    with random cameras, each later one on the beliefs of the policy solved on every step so far
    (epsilon-greedy); the same exploration budget and seeds as the paper's AMDP."""
    from planning.planners.amdp import AMDPSettings, MassFeatures, solve

    s = study.sizes
    env = open_episode(study.scene, EpisodeSettings(steps=1, scheduler="random"))
    features = MassFeatures(env.queries.subject_maps(), MASS_EDGES)
    n_actions = len(env.queries)
    env.close()
    settings = AMDPSettings(discount=MASS_DISCOUNT, reward="entropy-decrease")
    per_round = max(1, s.amdp_episodes // s.amdp_rounds)
    path = study.work / "gridworld_amdp_mass.npz"
    records: list[dict[str, np.ndarray]] = []
    rounds = []
    policy = None
    for k in range(s.amdp_rounds):
        seeds = [AMDP_SEEDS_FROM + k * per_round + i for i in range(per_round)]
        previous = None if k == 0 else str(path)
        jobs = [ExploreJob(study.scene, seed, s.amdp_steps, previous, MASS_EPSILON) for seed in seeds]
        explored = study.sweep(record_mass_steps, jobs, f"stronger amdp, round {k + 1}")
        records += explored
        steps = {key: np.concatenate([r[key] for r in records]) for key in records[0]}
        policy = solve(
            steps["states"],
            steps["actions"],
            steps["next"],
            features,
            n_actions,
            settings,
            metadata={
                "scene": study.scene,
                "seeds": [AMDP_SEEDS_FROM, seeds[-1]],
                "steps": s.amdp_steps,
                "rounds": k + 1,
                "epsilon": MASS_EPSILON,
            },
            decrease=steps["decrease"],
        )
        write_atomic(path, policy.write)
        rounds.append(_round_summary(k, seeds, explored, policy.metadata["learned_states"]))
    assert policy is not None
    meta = policy.metadata
    return {
        "feature_states": features.n_states,
        "mass_edges": list(MASS_EDGES),
        "transitions": meta["transitions"],
        "learned_states": meta["learned_states"],
        "value_iterations": meta["iterations"],
        "discount": MASS_DISCOUNT,
        "rounds": rounds,
        "policy_bytes": path.stat().st_size,
    }


def _round_summary(k: int, seeds: list[int], explored: list[dict[str, np.ndarray]], learned: int) -> dict:
    """What one exploration round of the stronger AMDP saw: its seeds, who chose the cameras, the mean
    entropy decrease of its steps, and the feature states learned after it."""
    return {
        "seeds": [seeds[0], seeds[-1]],
        "explored_by": "random cameras" if k == 0 else f"round {k}'s policy, epsilon {MASS_EPSILON}",
        "mean_entropy_decrease": float(np.mean(np.concatenate([r["decrease"] for r in explored]))),
        "learned_states": learned,
    }
