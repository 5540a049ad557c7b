"""The hostile and careless cases of issue 20, each run as it was reported: bad checkpoints and scenes,
outputs that collide or cannot be named, planted temporary files, Ctrl-C however often it comes,
and the commands' output paths checked before their sweeps."""

from __future__ import annotations

import copy
import json
import math
import os
import signal
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import torch

from benchmarks.__main__ import main as bench_main
from planning.errors import ModelError
from planning.learned.model import CHECKPOINT_VERSION, DIGEST_KEY, load_checkpoint, weights_digest
from planning.problems.capture import PlanSettings
from planning.voi.exact import ExactVOI
from sim.dataset import main as dataset_main
from sim.environments.settings import EpisodeSettings
from sim.evaluate import main as evaluate_main
from sim.experiments.__main__ import main as experiments_main
from sim.run import main as run_main
from sim.train import main as train_main
from world.errors import SceneError
from world.scenes import load_scene_file

ROOT = Path(__file__).resolve().parent.parent
MODEL = ROOT / "assets" / "models" / "fleming_depth1.pt"
Main = Callable[[Sequence[str]], int]


def one_line_exit(
    main: Main, argv: Sequence[str], capsys: pytest.CaptureFixture[str], status: int = 2
) -> str:
    """Run a command in this process: `status`, and one line on stderr (no traceback)."""
    capsys.readouterr()
    assert main(list(argv)) == status
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    return err


def files_in(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# --- checkpoints ------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def blob() -> dict:
    return torch.load(MODEL, map_location="cpu", weights_only=True)


def _checkpoint(tmp_path: Path, blob: dict, change: Callable[[dict], None], name: str) -> Path:
    edited = copy.deepcopy(blob)
    change(edited)
    path = tmp_path / f"{name}.pt"
    torch.save(edited, path)
    return path


def _nan_weights(b: dict) -> None:
    """Weights that are not finite, saved as a checkpoint of them would be: with their own digest."""
    first = next(iter(b["state"]))
    b["state"][first] = torch.full_like(b["state"][first], math.nan)
    b["metadata"][DIGEST_KEY] = weights_digest(b["state"])


def _one_weight_changed(b: dict) -> None:
    """One weight changed in a whole archive (its checksums right), the digest of the old weights kept."""
    first = next(iter(b["state"]))
    b["state"][first].view(-1)[0] += 1.0


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda b: b.update(metadata=[1, 2]), "its metadata is a list, not an object"),
        (lambda b: b["metadata"].update(questions=5), "questions are not a list of texts"),
        (lambda b: b["metadata"].update(scene=7), "scene is not a name"),
        (_nan_weights, "weights that are not finite numbers"),
        (_one_weight_changed, "its weights do not match the digest stored when it was saved"),
        (lambda b: b["metadata"].pop(DIGEST_KEY), "carries no digest of its weights"),
    ],
    ids=["metadata-list", "questions-number", "scene-number", "nan-weights", "weight-changed", "no-digest"],
)
def test_a_checkpoint_with_bad_contents_is_one_line(
    tmp_path: Path,
    blob: dict,
    change: Callable[[dict], None],
    expected: str,
    capsys: pytest.CaptureFixture[str],
) -> None:
    path = _checkpoint(tmp_path, blob, change, "bad")
    argv = ["--steps", "1", "--scheduler", "cnn", "--horizon", "1", "--model", str(path), "--quiet"]
    assert expected in one_line_exit(run_main, argv, capsys)


def test_a_text_file_as_the_model_is_one_line_in_every_command(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = tmp_path / "notes.pt"
    text.write_text("hello world\n")  # torch's pickle reader made this a KeyError
    cnn = ["--scheduler", "cnn", "--horizon", "1", "--model", str(text)]
    said = "it is not a checkpoint"
    assert said in one_line_exit(run_main, ["--steps", "1", *cnn], capsys)
    assert said in one_line_exit(evaluate_main, ["--trials", "1", "--steps", "1", *cnn[2:]], capsys)
    argv = ["--episodes", "1", "--steps", "5", "--depth", "1", "--schedulers", "cnn", "--model", str(text)]
    assert said in one_line_exit(dataset_main, [*argv, "--out", str(tmp_path / "d.npz")], capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.pt"]
    with warnings.catch_warnings(record=True) as warned:  # torch's pickle advice printed two lines
        warnings.simplefilter("always")
        with pytest.raises(ModelError, match=said):
            load_checkpoint(text)
    assert warned == []


def _damaged(tmp_path: Path) -> Path:
    """The shipped depth-1 checkpoint with 64 bytes inside its largest tensor XOR 0xFF: torch reads it
    (and the network then chose other questions), only the archive's CRC-32 tells."""
    data = bytearray(MODEL.read_bytes())
    for i in range(1_000_000, 1_000_064):
        data[i] ^= 0xFF
    path = tmp_path / "damaged.pt"
    path.write_bytes(bytes(data))
    return path


def test_a_damaged_checkpoint_is_refused_by_every_command(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from benchmarks.fuzz import write_tiny_dataset
    from sim.train import main as train_main

    path = _damaged(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert torch.load(path, map_location="cpu", weights_only=True)["format"] == "deepvoi-cnn"
    said = f"model file {path} is damaged: its member archive/data/4 fails its checksum (CRC-32)"
    cnn = ["--scheduler", "cnn", "--horizon", "1", "--model", str(path)]
    assert said in one_line_exit(run_main, ["--steps", "1", "--questions", "paper", *cnn, "--quiet"], capsys)
    assert said in one_line_exit(evaluate_main, ["--trials", "1", "--steps", "1", *cnn[2:]], capsys)
    argv = ["--episodes", "1", "--steps", "5", "--depth", "1", "--schedulers", "cnn", "--model", str(path)]
    assert said in one_line_exit(dataset_main, [*argv, "--out", str(tmp_path / "d.npz")], capsys)
    write_tiny_dataset(tmp_path / "data.npz")
    argv = ["--data", str(tmp_path / "data.npz"), "--init", str(path), "--out", str(tmp_path / "m.pt")]
    assert said in one_line_exit(train_main, argv, capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["damaged.pt", "data.npz"]


@pytest.mark.parametrize("path", sorted((ROOT / "assets" / "models").glob("*.pt")), ids=lambda p: p.name)
def test_the_shipped_checkpoints_carry_the_digest_of_their_weights(path: Path) -> None:
    blob = torch.load(path, map_location="cpu", weights_only=True)
    assert blob["version"] == CHECKPOINT_VERSION
    assert blob["metadata"][DIGEST_KEY] == weights_digest(blob["state"])
    assert load_checkpoint(path).metadata[DIGEST_KEY] == blob["metadata"][DIGEST_KEY]


def test_amdp_on_fleming_names_the_grid_world(capsys: pytest.CaptureFixture[str]) -> None:
    err = one_line_exit(run_main, ["--steps", "1", "--scheduler", "amdp"], capsys)
    assert "amdp is the grid world's scheduler" in err and "SchedulerInputs" not in err


# --- scenes ---------------------------------------------------------------------------------------


def test_a_nan_in_the_prior_is_refused_without_mujocos_log(
    scene_variant, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant('data="32 -5.5 2.0', 'data="nan -5.5 2.0')
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    err = one_line_exit(run_main, ["--scene", str(path), "--steps", "1"], capsys)
    assert "MuJoCo warns: XML contains a 'NaN'" in err
    assert list(work.iterdir()) == []  # no MUJOCO_LOG.TXT


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ('data="72 136 0.1"', 'data="720 1360 0.01"', "979,200 cells; at most 40,000"),
        ('data="72 136 0.1"', 'data="72000 136000 0.0001"', "at most 40,000"),
        ('name="prior_mixture"', 'name="prior_mixture"', None),
        ('name="cop_start" data="0 0 90"', 'name="cop_start" data="40 0 90"', "cop's start (40, 0)"),
        ('name="cop_start" data="0 0 90"', 'name="cop_start" data="0 -1.2 90"', "too close to a wall"),
    ],
    ids=["grid-720x1360", "grid-72000x136000", "prior-outside", "cop-outside", "cop-in-the-bookcase"],
)
def test_a_scene_that_would_run_wrong_or_for_ever_is_refused(
    scene_variant, old: str, new: str, expected: str | None
) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant(old, new)
    if expected is None:  # the prior's other components are inside: move all of them out
        text = path.read_text()
        start = text.index('name="prior_mixture" data="') + len('name="prior_mixture" data="')
        end = text.index('"', start)
        numbers = text[start:end].split()
        for i in range(1, len(numbers), 5):
            numbers[i] = str(float(numbers[i]) + 100.0)
        path.write_text(text[:start] + " ".join(numbers) + text[end:])
        expected = "of its mass inside the map bounds"
    started = time.perf_counter()
    with pytest.raises(SceneError, match=expected.replace("(", r"\(").replace(")", r"\)")):
        load_scene_file(path)
    assert time.perf_counter() - started < 30  # refused, not built for minutes


# --- outputs --------------------------------------------------------------------------------------


def test_outputs_that_are_one_path_are_refused_before_the_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    same = tmp_path / "X.json"
    err = one_line_exit(run_main, ["--steps", "400", "--metrics", str(same), "--plots", str(same)], capsys)
    assert "are one path" in err
    inside = tmp_path / "v.mp4"
    err = one_line_exit(run_main, ["--video", str(inside), "--plots", str(inside / "plots")], capsys)
    assert "are one path" in err
    assert list(tmp_path.iterdir()) == []


def test_a_name_too_long_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    long = tmp_path / ("a" * 252 + ".json")  # 257 characters
    err = one_line_exit(run_main, ["--steps", "1", "--metrics", str(long)], capsys)
    assert "File name too long" in err
    err = one_line_exit(run_main, ["--steps", "1", "--plots", str(tmp_path / ("p" * 256))], capsys)
    assert "File name too long" in err  # found by the fuzzer (seed 180): a traceback
    from sim.train import main as train_main

    err = one_line_exit(train_main, ["--data", str(long), "--out", str(tmp_path / "m.pt")], capsys)
    assert "does not exist" in err  # found by the fuzzer (seed 409): a traceback
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_planted_part_symlink_is_not_followed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = tmp_path / "elsewhere.txt"
    (tmp_path / "m.json.part").symlink_to(target)  # dangling: following it would create the target
    capsys.readouterr()
    assert (
        run_main(["--steps", "1", "--scheduler", "none", "--metrics", str(tmp_path / "m.json"), "--quiet"])
        == 0
    )
    assert not target.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]


# --- Ctrl-C ---------------------------------------------------------------------------------------


@contextmanager
def sigint_ignored_outside(raising: bool = False) -> Iterator[None]:
    """While a test sends SIGINT to its own process: outside the command's own handler, a stray one
    is ignored instead of stopping pytest (`raising`: inside the block it is a KeyboardInterrupt, as
    Python's default handler makes it)."""
    inside = [raising]

    def handle(signum: int, frame: object) -> None:
        if inside[0]:
            raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, handle)
    try:
        yield
    finally:
        inside[0] = False
        signal.signal(signal.SIGINT, previous)


def _interrupt_when(ready: Callable[[], bool], times: int, gap_s: float, stop: threading.Event) -> None:
    deadline = time.monotonic() + 300
    while not ready() and not stop.is_set() and time.monotonic() < deadline:
        time.sleep(0.02)
    for _ in range(times):
        if stop.is_set():
            return
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(gap_s)


def _encoding() -> bool:
    """Whether this process runs an encoder (ffmpeg starts with the video's first frame)."""
    me = str(os.getpid())
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if fields[1] == me and "ffmpeg" in stat.read_text():
                return True
        except (OSError, IndexError):
            continue
    return False


def run_interrupted(
    tmp_path: Path, times: int, gap_s: float, capsys: pytest.CaptureFixture[str]
) -> tuple[int, str]:
    """sim.run with a video, metrics and plots; once its first frame is encoding, `times` Ctrl-C
    `gap_s` apart. Its exit status and stderr."""
    stop = threading.Event()
    sender = threading.Thread(target=_interrupt_when, args=(_encoding, times, gap_s, stop), daemon=True)
    argv = [
        "--scheduler", "none", "--steps", "400", "--continue-after-capture", "--quiet",
        "--video", str(tmp_path / "v.mp4"), "--metrics", str(tmp_path / "m.json"),
        "--plots", str(tmp_path / "p"),
    ]  # fmt: skip
    capsys.readouterr()
    with sigint_ignored_outside():
        sender.start()
        try:
            status = run_main(argv)
        finally:
            stop.set()
            sender.join()
    return status, capsys.readouterr().err


def _check_written(tmp_path: Path) -> None:
    import json

    metrics = json.loads((tmp_path / "m.json").read_text())
    assert metrics["steps"] >= 1
    plots = sorted(p.name for p in (tmp_path / "p").iterdir())
    assert plots == ["belief_snapshots.png", "entropy.png", "map_error.png"]
    assert (tmp_path / "m.json").stat().st_mtime <= (tmp_path / "p" / "entropy.png").stat().st_mtime
    assert sorted(tmp_path.rglob("*.part")) == []


@pytest.mark.slow
def test_thirty_ctrl_c_still_write_the_metrics_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, err = run_interrupted(tmp_path, 30, 0.1, capsys)
    assert status == 130, err
    assert len(err.strip().splitlines()) <= 1 and "Traceback" not in err, err
    _check_written(tmp_path)


@pytest.mark.slow
def test_a_second_ctrl_c_while_writing_keeps_the_metrics_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, err = run_interrupted(tmp_path, 2, 0.6, capsys)
    assert status == 130, err
    assert len(err.strip().splitlines()) <= 1 and "Traceback" not in err, err
    _check_written(tmp_path)


def test_two_ctrl_c_before_the_run_leave_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    stop = threading.Event()
    reserved = (tmp_path / "m.json.part").exists  # the command's own Ctrl-C handling has begun
    sender = threading.Thread(target=_interrupt_when, args=(reserved, 2, 0.05, stop), daemon=True)
    capsys.readouterr()
    with sigint_ignored_outside():
        sender.start()
        try:
            status = run_main(
                ["--steps", "5", "--metrics", str(tmp_path / "m.json"), "--plots", str(tmp_path / "p")]
            )
        finally:
            stop.set()
            sender.join()
    err = capsys.readouterr().err
    assert status == 130 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "interrupted" in err and list(tmp_path.iterdir()) == []  # nothing ran: nothing written, no part


# --- the other commands' outputs, checked before their sweeps ------------------------------------------
DATASET = ["--episodes", "1", "--steps", "5", "--depth", "1"]
EVALUATE = ["--trials", "1", "--steps", "1", "--horizon", "1"]


@pytest.mark.parametrize(
    ("main", "argv", "expected"),
    [
        (dataset_main, [*DATASET, "--out", "/proc/d.npz"], "cannot write"),
        (dataset_main, [*DATASET, "--out", "FOLDER"], "is a folder"),
        (evaluate_main, [*EVALUATE, "--out", "/proc/e.json"], "cannot write"),
        (evaluate_main, [*EVALUATE, "--out", "FOLDER"], "is a folder"),
        (experiments_main, ["gridworld", "--quick", "--work", "/proc/xyz"], "cannot make the folder"),
        (experiments_main, ["gridworld", "--quick", "--work", "WORK", "--out", "/proc/out"], "cannot make"),
    ],
    ids=["dataset-proc", "dataset-folder", "evaluate-proc", "evaluate-folder", "experiments-work-proc",
         "experiments-out-proc"],
)  # fmt: skip
def test_an_unusable_out_fails_before_the_sweep(
    tmp_path: Path, main: Main, argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / ("x.npz" if main is dataset_main else "x.json")
    folder.mkdir()
    names = {"FOLDER": str(folder), "WORK": str(tmp_path / "work")}
    started = time.perf_counter()
    err = one_line_exit(main, [names.get(a, a) for a in argv], capsys)
    assert expected in err
    assert time.perf_counter() - started < 60  # before any episode ran
    assert list(folder.iterdir()) == [] and sorted(tmp_path.rglob("*.part")) == []


def test_ctrl_c_in_the_experiments_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    stop = threading.Event()
    work = tmp_path / "work"
    sender = threading.Thread(target=_interrupt_when, args=(work.exists, 3, 0.3, stop), daemon=True)
    capsys.readouterr()
    with sigint_ignored_outside(raising=True):
        sender.start()
        try:
            status = experiments_main(["gridworld", "--quick", "--workers", "1", "--work", str(work)])
        finally:
            stop.set()
            sender.join()
    err = capsys.readouterr().err
    assert status == 130, err
    assert (
        err.strip().splitlines()[-1].endswith("interrupted; results.json not written")
        and "Traceback" not in err
    )
    assert not (work / "results.json").exists() and sorted(tmp_path.rglob("*.part")) == []


# --- sweeps ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Job:
    seed: int


def test_an_episode_file_without_keys_is_one_line(tmp_path: Path) -> None:
    import json

    import numpy as np

    from sim.sweeps.results import ResultsError, ResultsFolder

    folder = ResultsFolder(tmp_path / "sweep", {"test": "keys"})
    folder.save(_Job(1), {"steps": 3, "entropy": np.ones(3)})
    assert folder.load(_Job(1))["steps"] == 3
    path = folder.path(_Job(1))
    with np.load(path) as data:
        members = {k: data[k] for k in data.files}
    record = json.loads(str(members["record"]))
    del record["keys"]  # the checksums stay valid: the file is rewritten whole
    members["record"] = np.array(json.dumps(record))
    with path.open("wb") as f:
        np.savez(f, **members)
    with pytest.raises(ResultsError, match="does not hold a whole result"):
        folder.load(_Job(1))


@pytest.mark.slow
def test_ray_at_an_address_that_is_no_cluster_is_one_line_and_quick(
    capfd: pytest.CaptureFixture[str],
) -> None:
    pytest.importorskip("ray")
    import socket

    from sim.sweeps.runner import SweepError, _start_ray

    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(8)
    address = f"127.0.0.1:{listener.getsockname()[1]}"

    def answer_wrongly() -> None:  # it takes each connection and answers no Ray
        while True:
            try:
                conn, _ = listener.accept()
            except OSError:
                return
            conn.sendall(b"HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\n\r\n")
            conn.close()

    threading.Thread(target=answer_wrongly, daemon=True).start()
    started = time.perf_counter()
    try:
        with pytest.raises(SweepError, match=f"cannot join Ray at {address}: what answers there is no Ray"):
            _start_ray(address)
        with pytest.raises(SweepError, match="Connection refused"):
            _start_ray("127.0.0.1:1")
    finally:
        listener.close()
    assert time.perf_counter() - started < 30  # Ray itself kept trying for minutes
    assert capfd.readouterr().err == ""  # none of Ray's warning lines


# --- sim.train's checkpoint on a full disk ------------------------------------------------------


@pytest.mark.slow
def test_a_checkpoint_that_cannot_be_written_is_one_line_and_exit_1(tmp_path: Path) -> None:
    """Without root: the file size limit (RLIMIT_FSIZE) makes the write fail after the training, as a
    full disk would; the old checkpoint stays and no part is left."""
    import subprocess
    import sys

    out = tmp_path / "model.pt"
    out.write_bytes(b"the old checkpoint\n")
    from benchmarks.fuzz import write_tiny_dataset

    data = tmp_path / "data.npz"
    write_tiny_dataset(data)
    code = (
        "import resource, signal, sys\n"
        "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))\n"
        "from sim.train import main\n"
        f"sys.exit(main(['--data', {str(data)!r}, '--epochs', '1', '--hidden', '8', '--out', {str(out)!r}, "
        "'--quiet']))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 1, done.stderr
    assert done.stderr.strip().splitlines() == [
        f"python -m sim.train: error: cannot write {out}: File too large"
    ]
    assert out.read_bytes() == b"the old checkpoint\n" and sorted(tmp_path.iterdir()) == [data, out]


@pytest.mark.parametrize(
    ("main", "argv", "expected"),
    [
        (run_main, ["--steps", "2", "--question-period", str(2**64)], "between 1 and 1,000 steps"),
        (dataset_main, ["--episodes", str(2**64), "--out", "OUT.npz"], "at most 100,000"),
        (evaluate_main, ["--trials", str(2**64)], "at most 100,000"),
    ],
    ids=["question-period", "dataset-episodes", "evaluate-trials"],
)
def test_counts_that_would_hang_are_refused(
    tmp_path: Path, main: Main, argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Found by the fuzzer (seeds 333 and 267): 2**64 jobs listed up front, or a motion prediction of
    2**64 steps for every question, hung the command."""
    argv = [a.replace("OUT", str(tmp_path / "d")) for a in argv]
    assert expected in one_line_exit(main, argv, capsys)
    assert list(tmp_path.iterdir()) == []


# --- issue 31: long decisions, bounds, training that diverges, options that do not apply --------------


@pytest.mark.parametrize(
    ("settings", "gives"),
    [
        (EpisodeSettings(steps=5, scheduler="plan", plan=PlanSettings(budget_s=60.0)), "decision"),
        (EpisodeSettings(steps=5, scheduler="exact", voi_depth=3, questions="paper"), "stopped"),
        (EpisodeSettings(steps=5, scheduler="exact", voi_depth=3, questions="testbed"), "stopped"),
    ],
    ids=["plan-60s", "exact-T3-16-questions", "exact-T3-68-questions"],
)
def test_a_long_decision_answers_a_stop_within_a_second(settings: EpisodeSettings, gives: str) -> None:
    """The plan scheduler's search ends with what it has; an exact VOI of depth 3 (4-9 s here) gives
    up. Either answers within a second, so the run stops after the steps it finished."""
    from planning.errors import Stopped
    from planning.questions.interface import Decision
    from sim.environments.episode import Episode

    asked = threading.Event()
    stamp: list[float] = []

    def ask() -> None:
        stamp.append(time.monotonic())
        asked.set()

    with Episode("fleming", settings) as episode:
        episode.reset(0)
        belief = episode.observation().belief
        timer = threading.Timer(0.5, ask)
        with episode.stopping(asked.is_set):
            timer.start()
            try:
                outcome: object = episode.scheduler.select(belief)
            except Stopped as err:
                outcome = err
            answered = time.monotonic()
        timer.join()
    assert stamp, "the decision ended before the stop: the check could not fail"
    assert answered - stamp[0] < 1.0
    assert isinstance(outcome, Decision if gives == "decision" else Stopped), outcome


def test_a_stop_check_changes_no_number_of_the_exact_voi() -> None:
    """The exact VOI polls its stop check between blocks of rows: the same numbers, bit for bit."""
    from sim.environments.episode import Episode

    with Episode("fleming", EpisodeSettings(steps=1, scheduler="none", questions="paper")) as episode:
        episode.reset(3)
        belief = episode.observation().belief
        plain = ExactVOI(episode.queries, episode.predict_period, 2)(belief)
        polled = ExactVOI(episode.queries, episode.predict_period, 2, stop=lambda: False)(belief)
    assert np.array_equal(plain.sequences, polled.sequences)
    assert np.array_equal(plain.per_question, polled.per_question)


@pytest.mark.parametrize(
    ("main", "argv", "expected"),
    [
        (run_main, ["--scheduler", "plan", "--plan-budget", "1e308"], "at most 60 s a decision"),
        (run_main, ["--scheduler", "plan", "--plan-simulations", str(2**63)], "at most 100,000 simulations"),
        (run_main, ["--steps", str(10**23)], "between 1 and 100,000 (a search that long runs for hours"),
        (dataset_main, ["--steps", str(10**6), "--out", "OUT.npz"], "at most 100,000 (a search that long"),
        (evaluate_main, ["--steps", str(10**6)], "at most 100,000 (a search that long"),
        (bench_main, ["soak", "--steps", "100000000000000000000000"], "--steps must be at most 100,000"),
        (bench_main, ["search", "--seeds", str(10**9)], "at most 100,000 (a sweep lists its jobs"),
        (train_main, ["--data", "DATA", "--epochs", str(10**9), "--out", "OUT.pt"], "at most 10,000"),
    ],
    ids=["plan-budget", "plan-simulations", "run-steps", "dataset-steps", "evaluate-steps", "soak-steps",
         "search-seeds", "train-epochs"],
)  # fmt: skip
def test_budgets_and_counts_have_bounds_that_say_why(
    tmp_path: Path, main: Main, argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from benchmarks.fuzz import write_tiny_dataset

    write_tiny_dataset(tmp_path / "data.npz")
    names = {
        "OUT.npz": str(tmp_path / "d.npz"),
        "OUT.pt": str(tmp_path / "m.pt"),
        "DATA": str(tmp_path / "data.npz"),
    }
    started = time.perf_counter()
    assert expected in one_line_exit(main, [names.get(a, a) for a in argv], capsys)
    assert time.perf_counter() - started < 60
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.npz"]


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--plan-budget", "0.5"], "--plan-budget limits the plan scheduler's search; --scheduler decision"),
        (["--scheduler", "exact", "--plan-simulations", "50"], "--plan-simulations limits the plan"),
        (["--scheduler", "oracle", "--question-cost", "0.1"], "oracle weighs no cost"),
        (["--scheduler", "random", "--horizon", "2"], "random looks at none"),
        (["--fps", "10"], "--fps is the frame rate of --video"),
        (["--realtime-factor", "2"], "--realtime-factor and --answer-timeout pace a person"),
        (["--answer-timeout", "5"], "--realtime-factor and --answer-timeout pace a person"),
    ],
    ids=["plan-budget", "plan-simulations", "question-cost-oracle", "horizon-random", "fps", "realtime",
         "timeout"],
)  # fmt: skip
def test_options_that_do_not_apply_are_refused(
    argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert expected in one_line_exit(run_main, ["--steps", "1", *argv], capsys)


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (
            ["--formulation", "reward", "--voi-top", "-1e308"],
            "the top VOI class edge must be a positive number",
        ),
        (["--voi-top", "1"], "--voi-top belongs to --formulation reward, not regression"),
        (["--formulation", "reward", "--label-temperature", "1"], "belongs to --formulation policy"),
        (["--formulation", "policy", "--rank-weight", "1"], "--rank-weight belongs to --formulation"),
        (["--lr", "inf"], "learning rate must be a positive number"),
    ],
    ids=["voi-top-negative", "voi-top-regression", "temperature-reward", "rank-policy", "lr-inf"],
)
def test_training_options_are_read_as_numbers_and_refused_where_they_do_not_apply(
    tmp_path: Path, argv: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    from benchmarks.fuzz import write_tiny_dataset

    write_tiny_dataset(tmp_path / "data.npz")
    base = ["--data", str(tmp_path / "data.npz"), "--epochs", "1", "--out", str(tmp_path / "m.pt")]
    assert expected in one_line_exit(train_main, [*base, *argv], capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["data.npz"]


@pytest.mark.slow
def test_training_that_diverges_stops_in_one_line_and_writes_no_checkpoint(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from benchmarks.fuzz import write_tiny_dataset

    write_tiny_dataset(tmp_path / "data.npz")
    out = tmp_path / "m.pt"
    base = ["--data", str(tmp_path / "data.npz"), "--hidden", "8", "--out", str(out)]
    err = one_line_exit(train_main, [*base, "--epochs", "3", "--lr", "1e308"], capsys, status=1)
    assert "training diverged at epoch 1, batch 1" in err and "no model was kept" in err
    assert not out.exists() and sorted(tmp_path.rglob("*.part")) == []
    capsys.readouterr()
    assert train_main([*base, "--epochs", "1"]) == 0  # the same training, converging: valid JSON
    printed = capsys.readouterr().out

    def no_nan(token: str) -> None:
        raise AssertionError(f"{token} is not JSON")

    assert json.loads(printed, parse_constant=no_nan)["out"] == str(out) and load_checkpoint(out)


def test_dataset_and_its_results_on_one_path_are_refused_before_the_sweep(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "d.npz"
    for results in (out, tmp_path / "d.npz.part"):
        argv = [*DATASET, "--out", str(out), "--results", str(results)]
        assert "and the --results folder" in one_line_exit(dataset_main, argv, capsys)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_checkpoint_of_the_papers_questions_drives_a_dataset_of_its_own_questions(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The fuzzer's six tracebacks: a 16-question network driving under the 68-question default made
    the labels of 68 questions and the episodes of 16; the dataset now takes the network's set."""
    from planning.learned.data import load_dataset

    out = tmp_path / "d.npz"
    argv = [*DATASET, "--schedulers", "cnn", "--model", str(MODEL), "--workers", "1", "--out", str(out)]
    assert dataset_main([*argv, "--quiet"]) == 0, capsys.readouterr().err
    data = load_dataset(out)
    assert len(data.metadata["questions"]) == 16 and data.voi_myopic.shape[1] == 16
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.npz"]  # the episodes folder went


def test_the_experiments_make_no_folder_before_refusing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    work, out = tmp_path / "a" / "work", tmp_path / "b" / "out"
    for extra in (["--stages", "bogus"], ["--stages", "agreement"]):
        argv = ["gridworld", "--quick", "--work", str(work), "--out", str(out), *extra]
        one_line_exit(experiments_main, argv, capsys)
        assert list(tmp_path.iterdir()) == []


def test_a_folder_or_a_fifo_as_an_input_is_named_for_what_it_is(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "scene.xml"
    folder.mkdir()
    fifo = tmp_path / "fifo.xml"
    os.mkfifo(fifo)
    model_folder, model_fifo = tmp_path / "m.pt", tmp_path / "f.pt"
    model_folder.mkdir()
    os.mkfifo(model_fifo)
    started = time.perf_counter()
    assert "is a folder, not a file" in one_line_exit(run_main, ["--scene", str(folder)], capsys)
    assert "is a fifo, not a regular file" in one_line_exit(run_main, ["--scene", str(fifo)], capsys)
    cnn = ["--steps", "1", "--scheduler", "cnn", "--horizon", "1", "--model"]
    assert "is a folder, not a file" in one_line_exit(run_main, [*cnn, str(model_folder)], capsys)
    assert "is a fifo, not a regular file" in one_line_exit(run_main, [*cnn, str(model_fifo)], capsys)
    assert time.perf_counter() - started < 60  # none opened: a fifo would have blocked


def test_a_fifo_at_an_output_is_refused_and_left(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import stat

    fifo = tmp_path / "m.json"
    os.mkfifo(fifo)
    err = one_line_exit(run_main, ["--steps", "1", "--metrics", str(fifo)], capsys)
    assert f"cannot write {fifo}: it is a fifo, not a regular file" in err
    assert stat.S_ISFIFO(fifo.stat().st_mode) and sorted(tmp_path.iterdir()) == [fifo]


def test_every_command_takes_the_seeds_sim_run_takes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    last = str(2**63 - 1)
    capsys.readouterr()
    assert evaluate_main(["--seed", last, "--trials", "1", "--steps", "1", "--horizon", "1"]) == 0
    err = one_line_exit(evaluate_main, ["--seed", last, "--trials", "2"], capsys)
    assert "--seed must be between 0 and 2**63 - 2 (the last of 2 seeds at most 2**63 - 1)" in err
    err = one_line_exit(
        dataset_main, ["--seed", last, "--episodes", "3", "--out", str(tmp_path / "d.npz")], capsys
    )
    assert "2**63 - 3" in err and list(tmp_path.iterdir()) == []


def test_control_characters_in_a_path_stay_on_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "new\nline\x1b[31m" / "m.json"
    err = one_line_exit(run_main, ["--steps", "1", "--metrics", str(path)], capsys)
    assert "new\\nline\\x1b[31m" in err and "\x1b" not in err


@pytest.mark.slow
def test_an_answer_to_a_question_never_asked_says_so() -> None:
    from sim.environments.episode import Episode
    from sim.person.guard import Desk, GuardLoop, GuardSettings, GuardView, Reply

    class Guard:
        source = "web"

        def __init__(self, desk: Desk) -> None:
            self.desk, self.outcomes = desk, []

        def show(self, view: GuardView) -> None:
            if view.question is not None and not self.outcomes:  # question 1 is open
                self.outcomes = [self.desk.submit(Reply("web", question_id=q, answer=True)) for q in (7, 1)]

    settings = EpisodeSettings(steps=3, continue_after_capture=True, scheduler="uncertain")
    with Episode("fleming", settings) as episode:
        desk = Desk()
        guard = Guard(desk)
        GuardLoop(episode, guard, desk, GuardSettings(realtime_factor=200.0, supervisor=False)).run(seed=0)
    never, first = (o.result() for o in guard.outcomes)
    assert not never.ok and never.message == "no question 7 was asked (the questions asked so far: 1 to 1)"
    assert first.ok  # question 1 was open: taken
    assert Desk().submit(Reply("terminal", statement="x")).result().message == "the search has not begun yet"


def test_malformed_requests_to_the_page_put_no_warning_on_the_runs_stderr() -> None:
    import logging
    import socket

    pytest.importorskip("uvicorn")
    from sim.person.guard import Desk
    from sim.person.web.server import Hub, WebServer

    heard: list[logging.LogRecord] = []

    class Listener(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            heard.append(record)

    listener = Listener(logging.DEBUG)
    with WebServer(Hub((), supervisor=False), Desk()) as server:
        logging.getLogger("uvicorn.error").addHandler(listener)
        try:
            for junk in (b"NOT HTTP AT ALL\r\n\r\n", b"GET / HTTP/1.1\r\nHost: \x00\x01\r\n\r\n"):
                with socket.create_connection(("127.0.0.1", server.port), timeout=5) as client:
                    client.sendall(junk)
                    client.recv(1024)
        finally:
            logging.getLogger("uvicorn.error").removeHandler(listener)
    assert [r.getMessage() for r in heard if r.levelno >= logging.WARNING] == []


def test_with_a_person_the_filter_learns_the_guard_by_default() -> None:
    from sim.run import build_parser, learns_guard

    parser = build_parser()
    assert learns_guard(parser.parse_args(["--human", "web"]))
    assert learns_guard(parser.parse_args(["--human", "terminal"]))
    assert not learns_guard(parser.parse_args(["--human", "web", "--no-learn-guard"]))
    assert not learns_guard(parser.parse_args([]))
    assert learns_guard(parser.parse_args(["--learn-guard"]))
    assert "on with a person" in " ".join(parser.format_help().split())
