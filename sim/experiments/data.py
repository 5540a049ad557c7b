"""Stage 1, the data: grid-world episodes driven by exact VOI and by random cameras, with each camera's
false-alarm rate drawn per episode, and the belief and exact VOI of all six cameras at every step."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planning.learned.data import VOIDataset
from sim.environments.by_scenario import open_episode
from sim.environments.settings import EpisodeSettings
from sim.experiments.design import DATA_SEEDS_FROM, DEPTH, FALSE_ALARM_RANGE
from sim.experiments.study import Study
from sim.sweeps.runner import episode
from world.files import write_atomic

DATA_FILE = "gridworld_data.npz"


@dataclass(frozen=True)
class DataJob:
    scene: str
    seed: int
    scheduler: str
    steps: int


def record_data(job: DataJob) -> dict[str, np.ndarray]:
    """One data episode: at each step, the belief and the exact VOI of every camera at depths 1 and 4,
    on this episode's drawn false-alarm rates."""
    from sim.dataset import record_labels

    settings = EpisodeSettings(
        steps=job.steps, scheduler=job.scheduler, voi_depth=DEPTH, false_alarm_range=FALSE_ALARM_RANGE
    )
    env = episode(settings, job.scene)
    env.reset(job.seed)  # draws the episode's false-alarm rates: the labels are exact on them
    labels = record_labels(env, DEPTH)
    return labels | {"false_alarm": np.asarray(getattr(env, "false_alarm", ()), dtype=np.float64)}


def dataset(study: Study) -> VOIDataset:
    """The study's dataset (DATA_FILE in the work folder): reused when one made for the same seeds, steps
    and depth is there, else recorded and written."""
    from estimation.patches import patch_maps
    from planning.learned.data import FORMAT, FORMAT_VERSION, DatasetError, load_dataset
    from sim.dataset import assemble

    s = study.sizes
    drivers = ("exact", "random")
    seeds = range(DATA_SEEDS_FROM, DATA_SEEDS_FROM + s.data_episodes)
    jobs = [DataJob(study.scene, seed, drivers[i % 2], s.data_steps) for i, seed in enumerate(seeds)]
    path = study.work / DATA_FILE
    wanted = {"seeds": [jobs[0].seed, jobs[-1].seed], "steps": s.data_steps, "depth": DEPTH}
    if study.reuse and path.is_file():  # the same seeds, steps and depth give the same file
        try:
            data = load_dataset(path)
            if all(data.metadata.get(k) == v for k, v in wanted.items()):
                study.log(f"reusing {path} (made for the same seeds, steps and depth)")
                return data
        except DatasetError:
            pass
    records = study.sweep(record_data, jobs, "data")
    env = open_episode(study.scene, EpisodeSettings(steps=1, scheduler="random"))
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scene": env.scenario.name,
        "grid_shape": list(env.grid.shape),
        "questions": list(env.queries.texts),
        "depth": DEPTH,
        "question_period": env.question_period,
        "steps": s.data_steps,
        "seeds": [jobs[0].seed, jobs[-1].seed],
        "schedulers": list(drivers),
        "model": None,
        "false_alarm_range": list(FALSE_ALARM_RANGE),
        "false_alarms": [r["false_alarm"].tolist() for r in records],
    }
    maps = patch_maps(env.queries)
    env.close()
    data = assemble(jobs, records, metadata)  # type: ignore[arg-type]
    data = VOIDataset(
        beliefs=data.beliefs,
        voi_myopic=data.voi_myopic,
        voi_deep=data.voi_deep,
        episode=data.episode,
        step=data.step,
        scheduler=data.scheduler,
        metadata=metadata,
        question_maps=maps,
    )
    write_atomic(path, data.write)
    return data
