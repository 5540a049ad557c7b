"""Stage 4, decision agreement on the held-out episodes: the networks, both AMDPs and the cheap baselines
against exact VOI 4 steps ahead, each distinct belief counted once.

The baselines: `constant` (the one camera most often best on the training episodes), `most-mass` (the
camera with the most belief mass on its patch), `uncertain` (the camera whose report is nearest an even
chance) and `random` (a camera drawn uniformly: its expected figures, computed exactly).
"""

from __future__ import annotations

import numpy as np

from sim.experiments.data import DATA_FILE
from sim.experiments.design import SPLIT_SEED, TEST, VALIDATION
from sim.experiments.study import Study

METRICS = ("top1_agreement", "within_1pct", "regret", "normalised_regret")


def random_quality(exact: np.ndarray) -> dict[str, float | int]:
    """The expected figures of a camera drawn uniformly on each belief (as `choice_quality` counts)."""
    from planning.learned.scoreboard import TIE_TOLERANCE

    exact = np.asarray(exact, dtype=np.float64)
    best, worst = exact.max(axis=1), exact.min(axis=1)
    positive, spread = best > 0.0, best - worst
    mean = exact.mean(axis=1)
    return {
        "decisions": len(exact),
        "top1_agreement": float(np.mean(exact >= (best - TIE_TOLERANCE * np.abs(best))[:, None])),
        "within_1pct": float(np.mean(exact >= 0.99 * best[:, None])),
        "regret": float(np.mean((best - mean)[positive] / best[positive])) if positive.any() else 0.0,
        "normalised_regret": float(np.mean((best - mean)[spread > 0] / spread[spread > 0]))
        if (spread > 0).any()
        else 0.0,
    }


def one_hot(picks: np.ndarray, n: int) -> np.ndarray:
    scores = np.zeros((len(picks), n))
    scores[np.arange(len(picks)), picks] = 1.0
    return scores


def agreement(study: Study) -> dict:
    """`{decisions, beliefs, constant_camera, rows: {name: {top1_agreement, within_1pct, regret,
    normalised_regret}}}` on the distinct beliefs of the held-out episodes."""
    from planning.learned.data import load_dataset
    from planning.learned.model import CNNVOI, load_checkpoint
    from planning.learned.scoreboard import belief_key, choice_quality, first_of_each, most_often_best
    from planning.learned.training import TrainSettings, split_episodes
    from planning.planners.amdp import load_policy
    from planning.questions.baselines import most_mass_scores, uncertain_scores
    from sim.environments.by_scenario import open_episode
    from sim.environments.settings import EpisodeSettings

    data = load_dataset(study.work / DATA_FILE)
    split = TrainSettings(validation=VALIDATION, test=TEST, seed=SPLIT_SEED)
    train, _, test = split_episodes(data, split)
    keep = test[first_of_each([belief_key(b) for b in data.beliefs[test]])]
    beliefs, exact = data.beliefs[keep].astype(np.float64), data.voi_deep[keep].astype(np.float64)
    env = open_episode(study.scene, EpisodeSettings(steps=1, scheduler="random"))  # the scene's cameras
    queries, n_cells = env.queries, env.grid.size
    env.close()
    n = len(queries)
    constant = most_often_best(data.voi_deep[train])
    scores: dict[str, np.ndarray] = {}
    for name in ("policy", "reward"):
        path = study.work / f"gridworld_{name}.pt"
        if name == "reward" and not path.is_file():  # the reward network is optional: its row left out
            study.log(f"agreement: no {path}, the cnn_reward row is left out")
            continue
        scores[f"cnn_{name}"] = CNNVOI(load_checkpoint(path)).scores(beliefs)
    for name, file in (("amdp", "gridworld_amdp.npz"), ("amdp_mass", "gridworld_amdp_mass.npz")):
        policy = load_policy(study.work / file, n_cells, n, queries.subject_maps())
        scores[name] = one_hot(np.array([policy.action(b) for b in beliefs]), n)
    scores["constant"] = one_hot(np.full(len(beliefs), constant), n)
    scores["most_mass"] = np.stack([most_mass_scores(b, queries) for b in beliefs])
    scores["uncertain"] = np.stack([uncertain_scores(b, queries) for b in beliefs])
    rows = {name: {k: choice_quality(s, exact)[k] for k in METRICS} for name, s in scores.items()}
    rows["random"] = {k: random_quality(exact)[k] for k in METRICS}
    return {
        "decisions": len(test),
        "beliefs": len(keep),
        "constant_camera": constant + 1,  # numbered from 1, as the paper's cameras
        "rows": rows,
        "labels": label_statistics(data.voi_myopic, data.voi_deep),
    }


def label_statistics(myopic: np.ndarray, deep: np.ndarray) -> dict[str, float | int]:
    """Over every step of the data: the share whose best and second-best camera (4 steps ahead) lie
    within 1 % of each other, and the share whose best camera differs between depth 1 and depth 4."""
    deep, myopic = np.asarray(deep, dtype=np.float64), np.asarray(myopic, dtype=np.float64)
    ordered = np.sort(deep, axis=1)
    best, second = ordered[:, -1], ordered[:, -2]
    return {
        "steps": len(deep),
        "near_ties": float(np.mean(second >= 0.99 * best)),
        "myopic_best_differs": float(np.mean(myopic.argmax(axis=1) != deep.argmax(axis=1))),
    }
