"""VOI training data: the labels are exact VOI of the stored beliefs, runs are reproducible, and bad
input or a bad file gives one clear line."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from planning.learned.data import DatasetError, VOIDataset, load_dataset
from planning.voi.exact import ExactVOI
from sim.dataset import main
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings

ARGS = ["--episodes", "2", "--steps", "10", "--depth", "2", "--schedulers", "exact,none", "--workers", "1"]
ARGS += ["--questions", "paper"]


def assert_labels_are_plain_voi(data: VOIDataset, env: Episode) -> None:
    """Each stored belief's labels against planning.voi.exact's plain enumeration at depths 1 and 2 (the
    oracle; float32 rounding apart)."""
    myopic = ExactVOI(env.queries)
    deep = ExactVOI(env.queries, env.predict_period, 2)
    for i in range(len(data)):
        belief = data.beliefs[i].astype(np.float64)
        assert np.allclose(data.voi_myopic[i], myopic(belief).per_question, atol=2e-5)
        assert np.allclose(data.voi_deep[i], deep(belief).per_question, atol=2e-5)


@pytest.fixture(scope="module")
def dataset_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("data") / "voi.npz"
    assert main([*ARGS, "--out", str(out), "--quiet"]) == 0
    return out


@pytest.mark.slow
def test_labels_are_the_exact_voi_of_the_stored_beliefs(dataset_file: Path) -> None:
    data = load_dataset(dataset_file)
    m = data.metadata
    assert (m["scene"], m["depth"], m["seeds"], m["schedulers"]) == (
        "fleming",
        2,
        [1000, 1001],
        ["exact", "none"],
    )
    assert len(m["questions"]) == 16 and tuple(m["grid_shape"]) == (72, 136)
    assert data.question_maps is None  # 16 nodes fit the reward network's strip
    assert len(data) == 4  # a question time every 5 steps: steps 0 and 5 of each episode
    assert data.step.tolist() == [0, 5, 0, 5] and data.episode.tolist() == [0, 0, 1, 1]
    assert data.scheduler.tolist() == [0, 0, 1, 1]
    with Episode("fleming", EpisodeSettings(steps=10, questions="paper")) as env:
        data.check_fits("fleming", env.grid.shape, env.queries.texts)
        assert_labels_are_plain_voi(data, env)
    assert np.allclose(data.beliefs.sum(axis=(1, 2)), 1.0, atol=1e-5)


@pytest.mark.slow
def test_testbed_labels_are_the_plain_kernels_voi_of_all_68(tmp_path: Path) -> None:
    """The default question set in Fleming, the testbed's 68: every one labelled by the batched kernel;
    planning.voi.exact's plain enumeration of the same beliefs is the oracle (float32 rounding apart)."""
    out = tmp_path / "voi68.npz"
    args = ["--episodes", "1", "--steps", "6", "--depth", "2", "--schedulers", "exact", "--workers", "1"]
    assert main([*args, "--out", str(out), "--quiet"]) == 0
    data = load_dataset(out)
    assert len(data.metadata["questions"]) == 68 and data.voi_deep.shape == (2, 68)
    with Episode("fleming", EpisodeSettings(steps=6, questions="testbed")) as env:
        data.check_fits("fleming", env.grid.shape, env.queries.texts)
        assert data.question_maps is not None  # 68 nodes do not fit the strip: the reward network's maps
        assert np.allclose(data.question_maps, env.queries.p_yes, atol=1e-6)
        assert_labels_are_plain_voi(data, env)
        assert (data.voi_deep.max(axis=1) > data.voi_myopic.max(axis=1)).all() and (
            data.voi_myopic.max(axis=1) > 0.0
        ).all()


@pytest.mark.slow
def test_the_papers_16_selected_from_the_testbeds_68_are_their_plain_voi(
    tmp_path: Path, dataset_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """`--from`: the paper's 16 are among the testbed's 68, and a question's myopic VOI does not
    depend on the others, so the 16's labels are the 68's columns: planning.voi.exact's plain enumeration
    with the 16's own likelihoods is the oracle. The result is depth 1 (a deep label is of a
    sequence among all 68) with the node strip's action maps (no sensor maps)."""
    wide, narrow = tmp_path / "voi68.npz", tmp_path / "voi16.npz"
    args = ["--episodes", "1", "--steps", "6", "--depth", "2", "--schedulers", "random", "--workers", "1"]
    assert main([*args, "--out", str(wide), "--quiet"]) == 0
    assert main(["--from", str(wide), "--questions", "paper", "--out", str(narrow), "--quiet"]) == 0
    data = load_dataset(narrow)
    assert data.metadata["depth"] == 1 and data.question_maps is None
    assert data.metadata["selected_from"] == {"questions": 68, "depth": 2}
    with Episode("fleming", EpisodeSettings(steps=6, questions="paper")) as env:
        data.check_fits("fleming", env.grid.shape, env.queries.texts)  # the 16 in the paper's order
        myopic = ExactVOI(env.queries)
        for i in range(len(data)):
            per_question = myopic(data.beliefs[i].astype(np.float64)).per_question
            assert np.allclose(data.voi_myopic[i], per_question, atol=2e-5)
    assert np.array_equal(data.voi_deep, data.voi_myopic)
    assert np.array_equal(data.beliefs, load_dataset(wide).beliefs)
    # the 16's file holds none of the 68's other questions: one line, exit 2, nothing written
    capsys.readouterr()
    assert (
        main(["--from", str(dataset_file), "--questions", "testbed", "--out", str(tmp_path / "x.npz")]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "does not hold the question" in err[0]
    assert not (tmp_path / "x.npz").exists()


@pytest.mark.slow
def test_same_seeds_same_data(dataset_file: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.npz"
    assert main([*ARGS, "--out", str(again), "--quiet"]) == 0
    a, b = load_dataset(dataset_file), load_dataset(again)
    assert not (tmp_path / "again.npz.episodes").exists()  # the episodes' folder goes once it is written
    kept = tmp_path / "kept"
    assert main([*ARGS, "--out", str(tmp_path / "third.npz"), "--results", str(kept), "--quiet"]) == 0
    assert len(list((kept / "episodes").glob("*.npz"))) == 2  # kept when named; a rerun would resume
    assert a.metadata == b.metadata == load_dataset(tmp_path / "third.npz").metadata
    for name in ("beliefs", "voi_myopic", "voi_deep", "episode", "step", "scheduler"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--schedulers", "psychic"], "unknown psychic"), (["--depth", "4"], "--depth"),
     (["--episodes", "0"], "--episodes"), (["--scene", "atlantis"], "unknown scene"),
     (["--out", "data.txt"], ".npz"), (["--from", "voi68.npz"], "--from needs --questions")],
    ids=["scheduler", "depth", "episodes", "scene", "suffix", "from-without-set"],
)  # fmt: skip
def test_bad_input_exits_2_with_one_line(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "kept.npz"
    out.write_bytes(b"an older file")
    full = ["--out", str(out), *args] if "--out" not in args else args
    assert main(full) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("python -m sim.dataset: error: ") and message in err[0]
    assert out.read_bytes() == b"an older file"


@pytest.mark.slow
def test_a_bad_file_is_refused_with_one_clear_line(dataset_file: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.npz"
    cut.write_bytes(dataset_file.read_bytes()[:1000])
    with pytest.raises(DatasetError, match="cannot read dataset file"):
        load_dataset(cut)
    other = tmp_path / "other.npz"
    np.savez(other, metadata=np.array('{"format": "something else"}'), beliefs=np.zeros((1, 2, 2)))
    with pytest.raises(DatasetError, match="is not a deepvoi-voi-dataset file"):
        load_dataset(other)
    with pytest.raises(DatasetError, match="does not exist"):
        load_dataset(tmp_path / "missing.npz")
    data = load_dataset(dataset_file)
    with pytest.raises(DatasetError, match="made for scene 'fleming'"):
        data.check_fits("fleming", (72, 136), data.metadata["questions"][:15])
    assert zipfile.is_zipfile(dataset_file)
    with pytest.raises(DatasetError, match="do not fit the grid"):
        VOIDataset(
            beliefs=np.zeros((1, 3, 3), np.float32),
            voi_myopic=np.zeros((1, 16)),
            voi_deep=np.zeros((1, 16)),
            episode=np.zeros(1),
            step=np.zeros(1),
            scheduler=np.zeros(1),
            metadata=data.metadata,
        )
