"""Held-out beliefs with exact VOI labels for the science tests (tests/test_science.py).

    python -m tests.data.make_science_set            # every set
    python -m tests.data.make_science_set fleming_depth3

Each set: closed-loop episodes on evaluation seeds (below 1000; the shipped networks were trained
on seeds from 1000 up) driven by the shipped network of its scene and depth, ending at the capture
as `python -m sim.evaluate` does; every distinct belief once (the prior that starts every episode
once); `size` of them drawn with a fixed seed; each stored as the float16 logarithm of its values
(so the file stays small; `belief_of` reads it back) and labelled by exact VOI, at the network's
depth, on the belief as read back. The seeds
are not those of the documented evaluation (`python -m sim.evaluate --seed 0 --trials 40`), so a
set checks a documented figure on beliefs it was not measured on.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planning.learned.scoreboard import belief_key
from sim.environments.by_scenario import exact_voi
from sim.environments.scenarios import scenario
from sim.environments.settings import EpisodeSettings
from sim.sweeps.runner import episode
from world.files import write_atomic

HERE = Path(__file__).parent


@dataclass(frozen=True)
class SetSpec:
    scene: str
    depth: int
    seeds: tuple[int, int]  # first, last (inclusive)
    steps: int  # decision steps per episode at most
    size: int  # beliefs kept
    questions: str = "paper"  # the scene's question set the network was trained on


SETS = {
    "fleming_depth1": SetSpec("fleming", 1, (100, 139), 400, 80),
    "fleming_depth3": SetSpec("fleming", 3, (100, 119), 400, 60),
    "gridworld_depth4": SetSpec("gridworld", 4, (100, 103), 100, 300),
    "fleming68_depth1": SetSpec("fleming", 1, (100, 129), 400, 30, "testbed"),
    "fleming68_depth2": SetSpec("fleming", 2, (100, 129), 400, 30, "testbed"),
}


def path_of(name: str) -> Path:
    return HERE / f"science_{name}.npz"


def stored(belief: np.ndarray) -> np.ndarray:
    """The belief as the file keeps it: the float16 logarithm of each value (-inf for zero)."""
    with np.errstate(divide="ignore"):
        return np.log(np.asarray(belief, dtype=np.float64)).astype(np.float16)


def belief_of(kept: np.ndarray) -> np.ndarray:
    """The belief(s) a file's float16 logarithms stand for, normalised (float64)."""
    b = np.exp(np.asarray(kept, dtype=np.float64))
    return b / b.sum(axis=(-2, -1), keepdims=True)


def distinct_beliefs(spec: SetSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every distinct belief at the question times of the set's episodes, with its seed and step."""
    model = str(scenario(spec.scene).model_for(spec.depth, spec.questions))
    settings = EpisodeSettings(
        steps=spec.steps, scheduler="cnn", voi_depth=spec.depth, model=model, questions=spec.questions
    )
    env = episode(settings, spec.scene)
    beliefs, seeds, steps, seen = [], [], [], set()
    for seed in range(spec.seeds[0], spec.seeds[1] + 1):
        env.reset(seed)
        while not env.done:
            kept = stored(env.observation().belief)
            key = belief_key(kept)
            if key not in seen:
                seen.add(key)
                beliefs.append(kept)
                seeds.append(seed)
                steps.append(env.step_index)
            for _ in env.period(env.scheduler.select(env.observation().belief)):
                pass
    return np.stack(beliefs), np.asarray(seeds, dtype=np.int32), np.asarray(steps, dtype=np.int32)


def make(name: str) -> Path:
    spec = SETS[name]
    beliefs, seeds, steps = distinct_beliefs(spec)
    keep = np.sort(np.random.default_rng(len(name)).permutation(len(beliefs))[: spec.size])
    env = episode(
        EpisodeSettings(steps=1, scheduler="none", voi_depth=spec.depth, questions=spec.questions), spec.scene
    )
    exact = exact_voi(env, spec.depth)
    voi = np.stack([exact(belief_of(beliefs[i])).per_question for i in keep])
    metadata = {
        "scene": spec.scene,
        "depth": spec.depth,
        "question_set": spec.questions,
        "seeds": list(spec.seeds),
        "steps": spec.steps,
        "distinct_beliefs": len(beliefs),
        "questions": list(env.queries.texts),
        "command": f"python -m tests.data.make_science_set {name}",
    }
    path = path_of(name)
    write_atomic(
        path,
        lambda f: np.savez_compressed(
            f,
            log_beliefs=beliefs[keep],
            voi=voi,
            seed=seeds[keep],
            step=steps[keep],
            metadata=np.array(json.dumps(metadata)),
        ),
    )
    return path


def main(argv: list[str]) -> int:
    names = argv or list(SETS)
    unknown = [n for n in names if n not in SETS]
    if unknown:
        known = ", ".join(SETS)
        print(f"make_science_set: error: unknown set {unknown[0]!r}; known: {known}", file=sys.stderr)
        return 2
    for name in names:
        path = make(name)
        print(f"{path}: {path.stat().st_size / 1024:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
