"""The hostile and careless cases of issue 20, each run as it was reported: bad checkpoints and scenes,
outputs that collide or cannot be named, planted temporary files, Ctrl-C however often it comes,
and the commands' output paths checked before their sweeps."""

from __future__ import annotations

import copy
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

import pytest
import torch

from planning.errors import ModelError
from planning.learned.model import load_checkpoint
from sim.dataset import main as dataset_main
from sim.evaluate import main as evaluate_main
from sim.experiments.__main__ import main as experiments_main
from sim.run import main as run_main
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
    first = next(iter(b["state"]))
    b["state"][first] = torch.full_like(b["state"][first], math.nan)


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        (lambda b: b.update(metadata=[1, 2]), "its metadata is a list, not an object"),
        (lambda b: b["metadata"].update(questions=5), "questions are not a list of texts"),
        (lambda b: b["metadata"].update(scene=7), "scene is not a name"),
        (_nan_weights, "weights that are not finite numbers"),
    ],
    ids=["metadata-list", "questions-number", "scene-number", "nan-weights"],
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


def test_thirty_ctrl_c_still_write_the_metrics_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status, err = run_interrupted(tmp_path, 30, 0.1, capsys)
    assert status == 130, err
    assert len(err.strip().splitlines()) <= 1 and "Traceback" not in err, err
    _check_written(tmp_path)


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
