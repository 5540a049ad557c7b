"""VOI training data: beliefs at question times with the exact VOI of every question, in one file."""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import BinaryIO

import numpy as np

from world.files import NPZ_READ_ERRORS, input_fault

FORMAT = "deepvoi-voi-dataset"
FORMAT_VERSION = 1
ARRAYS = ("beliefs", "voi_myopic", "voi_deep", "episode", "step", "scheduler")
REQUIRED_METADATA = ("scene", "grid_shape", "questions", "depth", "schedulers")
DECISION_ARRAYS = ("voi_decision", "cop_maps", "cop_xy", "pose_sample")


class DatasetError(ValueError):
    """A dataset file that cannot be read, or that does not fit the scene or another file."""


@dataclass(frozen=True, eq=False)
class VOIDataset:
    """`beliefs[i]` (rows, cols, float32) is the belief at a question time; `voi_myopic[i, q]` and
    `voi_deep[i, q]` are the exact VOI (nats) of question q on it at depth 1 and at `depth` (each
    first question scored by its best open-loop sequence). `episode`, `step` and `scheduler` (an
    index into `metadata["schedulers"]`) say where each belief came from. `metadata` holds the
    scene, grid shape, question texts, depth, question period, seeds and format version."""

    beliefs: np.ndarray
    voi_myopic: np.ndarray
    voi_deep: np.ndarray
    episode: np.ndarray
    step: np.ndarray
    scheduler: np.ndarray
    metadata: dict
    question_maps: np.ndarray | None = None  # (n, rows, cols): each question's sensor map, where it has one
    # Decision labels (`sim.dataset --labels decision`), all three or none: the decision VOI of every
    # question (seconds the answer is expected to save the cop's search, planning/voi/decision.py) for
    # the cop at `cop_xy[i]` (m), whose reach is `cop_maps[i]` (GoalChooser.reach, float16);
    # `pose_sample[i]` is 0 where the cop stood there in the episode, k >= 1 for the k-th other place
    # drawn for the same belief.
    voi_decision: np.ndarray | None = None
    cop_maps: np.ndarray | None = None
    cop_xy: np.ndarray | None = None
    pose_sample: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.metadata, dict):
            raise DatasetError(f"its metadata must be a JSON object, got {type(self.metadata).__name__}")
        missing = [k for k in REQUIRED_METADATA if k not in self.metadata]
        if missing:
            raise DatasetError(f"its metadata lacks {', '.join(missing)}")
        depth = self.metadata["depth"]
        if not isinstance(depth, int) or isinstance(depth, bool) or depth < 1:
            raise DatasetError(f"its depth must be a positive whole number, got {depth!r}")
        n = len(self.beliefs)
        if n == 0:
            raise DatasetError("it holds no beliefs")
        shape = tuple(self.metadata.get("grid_shape", ()))
        questions = len(self.metadata.get("questions", ()))
        if self.beliefs.ndim != 3 or self.beliefs.shape[1:] != shape:
            raise DatasetError(f"beliefs of shape {self.beliefs.shape} do not fit the grid {shape}")
        for name in ("voi_myopic", "voi_deep"):
            if getattr(self, name).shape != (n, questions):
                raise DatasetError(f"{name} must be ({n}, {questions}), got {getattr(self, name).shape}")
        for name in ("episode", "step", "scheduler"):
            if getattr(self, name).shape != (n,):
                raise DatasetError(f"{name} must hold one entry per belief ({n})")
        if self.question_maps is not None and self.question_maps.shape != (questions, *shape):
            raise DatasetError(
                f"question maps must be ({questions}, *{shape}), got {self.question_maps.shape}"
            )
        decision = [getattr(self, k) is None for k in DECISION_ARRAYS]
        if any(decision) and not all(decision):
            raise DatasetError(f"decision labels need all of {', '.join(DECISION_ARRAYS)}")
        if self.voi_decision is not None:
            if self.voi_decision.shape != (n, questions):
                raise DatasetError(f"voi_decision must be ({n}, {questions}), got {self.voi_decision.shape}")
            if self.cop_maps is None or self.cop_maps.shape != (n, *shape):
                raise DatasetError(f"cop_maps must be ({n}, *{shape})")
            if self.cop_xy is None or self.cop_xy.shape != (n, 2) or not np.all(np.isfinite(self.cop_xy)):
                raise DatasetError(f"cop_xy must be ({n}, 2) and finite")
            if self.pose_sample is None or self.pose_sample.shape != (n,):
                raise DatasetError(f"pose_sample must hold one entry per belief ({n})")
            for name in ("voi_decision", "cop_maps"):
                if not np.all(np.isfinite(getattr(self, name))):
                    raise DatasetError(f"its {name} hold values that are not finite (NaN or infinite)")
        self._check_values()

    @property
    def has_decision_labels(self) -> bool:
        return self.voi_decision is not None

    def _check_values(self) -> None:
        """Finite beliefs and labels, and indices that name an episode and a scheduler of the file."""
        for name in ("beliefs", "voi_myopic", "voi_deep"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise DatasetError(f"its {name} hold values that are not finite (NaN or infinite)")
        episodes = len(self.episode_seeds())
        if self.episode.min() < 0 or self.episode.max() >= episodes:
            raise DatasetError(f"its episode indices must lie in [0, {episodes}) (the episodes' seeds)")
        schedulers = len(self.metadata["schedulers"])
        if self.scheduler.min() < 0 or self.scheduler.max() >= schedulers:
            raise DatasetError(f"its scheduler indices must lie in [0, {schedulers})")

    def __len__(self) -> int:
        return len(self.beliefs)

    @property
    def depth(self) -> int:
        return int(self.metadata["depth"])

    def episode_seeds(self) -> list[int]:
        """The seed of each episode index (0, 1, ...) of the file."""
        if "episode_seeds" in self.metadata:
            return [int(s) for s in self.metadata["episode_seeds"]]
        first, last = (int(s) for s in self.metadata["seeds"])
        return list(range(first, last + 1))

    def check_fits(self, scene: str, grid_shape: tuple[int, int], questions: tuple[str, ...]) -> None:
        """DatasetError unless the file was made for this scene, grid and question list."""
        m = self.metadata
        made_for = (m["scene"], tuple(m["grid_shape"]), tuple(m["questions"]))
        if made_for != (scene, tuple(grid_shape), tuple(questions)):
            raise DatasetError(
                f"the dataset was made for scene {made_for[0]!r} (grid {made_for[1]}, {len(made_for[2])} "
                f"questions), not for {scene!r} (grid {tuple(grid_shape)}, {len(questions)} questions)"
            )

    def write(self, stream: BinaryIO) -> None:
        """The compressed file: the arrays plus the metadata as JSON."""
        arrays = {name: getattr(self, name) for name in ARRAYS}
        if self.question_maps is not None:
            arrays["question_maps"] = self.question_maps
        for name in DECISION_ARRAYS:
            if getattr(self, name) is not None:
                arrays[name] = getattr(self, name)
        np.savez_compressed(stream, metadata=np.array(json.dumps(self.metadata)), **arrays)


def load_dataset(path: Path | str) -> VOIDataset:
    """Read a dataset file; DatasetError (one clear line) for anything that is not a whole one."""
    path = Path(path)
    fault = input_fault(path)
    if fault is not None:
        raise DatasetError(f"dataset file {path} {fault}")
    try:
        with np.load(path, allow_pickle=False) as data:
            metadata = json.loads(str(data["metadata"])) if "metadata" in data.files else {}
            if not isinstance(metadata, dict):
                raise DatasetError(
                    f"dataset file {path}: its metadata must be a JSON object, got {type(metadata).__name__}"
                )
            if metadata.get("format") != FORMAT or metadata.get("format_version") != FORMAT_VERSION:
                raise DatasetError(
                    f"dataset file {path} is not a {FORMAT} file of version {FORMAT_VERSION} "
                    f"(it says {metadata.get('format')!r}, version {metadata.get('format_version')!r})"
                )
            arrays = {name: np.asarray(data[name]) for name in ARRAYS}
            if "question_maps" in data.files:
                arrays["question_maps"] = np.asarray(data["question_maps"], dtype=np.float32)
            for name in DECISION_ARRAYS:
                if name in data.files:
                    arrays[name] = np.asarray(data[name])
    except DatasetError:
        raise
    except NPZ_READ_ERRORS as err:
        reason = " ".join(str(err).split()) or type(err).__name__
        if "pickled" in reason:  # numpy's word for any file that is neither .npy nor .npz
            reason = "not a NumPy .npz archive"
        raise DatasetError(f"cannot read dataset file {path}: {reason}") from None
    try:
        return VOIDataset(metadata=metadata, **arrays)
    except DatasetError as err:
        raise DatasetError(f"dataset file {path}: {err}") from None


FITTING_KEYS = ("scene", "grid_shape", "questions", "depth", "question_period")


def _part(data: VOIDataset, name: str) -> dict:
    return {"file": name, **{k: data.metadata.get(k) for k in ("seeds", "schedulers", "model")}}


def combine(datasets: list[VOIDataset], names: list[str]) -> VOIDataset:
    """One dataset from several files of the same scene, grid, questions, depth and question period
    (dataset aggregation); DatasetError naming the first file that does not fit the first."""
    if len(datasets) == 1:
        return datasets[0]
    first = datasets[0].metadata
    for data, name in zip(datasets[1:], names[1:], strict=True):
        wrong = [k for k in FITTING_KEYS if data.metadata.get(k) != first.get(k)]
        if wrong:
            verb = "differs" if len(wrong) == 1 else "differ"
            raise DatasetError(f"dataset file {name} does not fit {names[0]}: its {', '.join(wrong)} {verb}")
    offsets = np.cumsum([0] + [len(d.episode_seeds()) for d in datasets[:-1]])
    seeds = [s for d in datasets for s in d.episode_seeds()]
    if len(set(seeds)) != len(seeds):
        raise DatasetError(f"the dataset files {', '.join(names)} share episode seeds")
    union = sorted({s for d in datasets for s in d.metadata["schedulers"]})
    metadata = {k: first[k] for k in FITTING_KEYS} | {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "episode_seeds": seeds,
        "seeds": [min(seeds), max(seeds)],
        "parts": [
            {"file": n, **{k: d.metadata.get(k) for k in ("seeds", "schedulers", "model")}}
            for d, n in zip(datasets, names, strict=True)
        ],
        "schedulers": union,
    }
    schedulers = [  # each part's indices into its own list, as indices into the union
        np.asarray([union.index(n) for n in d.metadata["schedulers"]], dtype=np.int8)[d.scheduler]
        for d in datasets
    ]
    episodes = [d.episode + o for d, o in zip(datasets, offsets, strict=True)]
    decision = all(d.has_decision_labels for d in datasets)  # kept only where every file has them
    return VOIDataset(
        beliefs=np.concatenate([d.beliefs for d in datasets]),
        voi_myopic=np.concatenate([d.voi_myopic for d in datasets]),
        voi_deep=np.concatenate([d.voi_deep for d in datasets]),
        episode=np.concatenate(episodes).astype(np.int32),
        step=np.concatenate([d.step for d in datasets]),
        scheduler=np.concatenate(schedulers),
        metadata=metadata,
        question_maps=datasets[0].question_maps,
        **{
            name: np.concatenate([getattr(d, name) for d in datasets]) if decision else None
            for name in DECISION_ARRAYS
        },
    )


def select_questions(
    data: VOIDataset, questions: Sequence[str], question_maps: np.ndarray | None = None
) -> VOIDataset:
    """The dataset's beliefs with the labels of `questions` alone (each among its questions; in the
    given order): a smaller question set trained on the beliefs of a larger one. Only the depth-1
    labels carry over, since a question's myopic VOI (and its decision VOI) does not depend on the
    other questions, while its deep VOI is of its best sequence among all of them: the result has
    depth 1. `question_maps` are the new set's action maps (None: the node strip)."""
    known = list(data.metadata["questions"])
    missing = [q for q in questions if q not in known]
    if missing or not questions:
        raise DatasetError(
            f"the dataset does not hold the question {missing[0]!r}" if missing else "no questions to select"
        )
    if len(set(questions)) != len(questions):
        raise DatasetError("the questions to select repeat one")
    cols = np.asarray([known.index(q) for q in questions])
    if question_maps is not None and question_maps.shape != (len(cols), *data.beliefs.shape[1:]):
        raise DatasetError("the selected questions' action maps do not fit the beliefs")
    myopic = np.ascontiguousarray(data.voi_myopic[:, cols])
    metadata = data.metadata | {
        "questions": list(questions),
        "depth": 1,
        "selected_from": {"questions": len(known), "depth": data.depth},
    }
    decision = None if data.voi_decision is None else np.ascontiguousarray(data.voi_decision[:, cols])
    return replace(
        data,
        voi_myopic=myopic,
        voi_deep=myopic,
        metadata=metadata,
        question_maps=question_maps,
        voi_decision=decision,
    )
