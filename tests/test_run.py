"""The command line: bad input exits 2 with one clear line; metrics, video and plots as promised."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sim.outputs.video import read_video_info
from sim.run import main

ROOT = Path(__file__).resolve().parent.parent


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sim.run", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


BAD_INPUTS = {
    "unknown-scene": (["--scene", "atlantis"], "unknown scene 'atlantis'; known scenes: fleming"),
    "missing-mjcf": (["--scene", "no/such/scene.xml"], "does not exist"),
    "malformed-mjcf": (["--scene", "tests/data/malformed.xml"], "malformed.xml"),
    "zero-steps": (["--steps", "0"], "--steps"),
    "word-steps": (["--steps", "many"], "--steps"),
    "negative-seed": (["--seed", "-3"], "--seed"),
    "unknown-scheduler": (["--scheduler", "psychic"], "unknown scheduler 'psychic'"),
    "oracle-without-a-cop": (["--scene", "gridworld", "--scheduler", "oracle"], "needs a search scenario"),
    "moves-without-a-cop": (["--scene", "gridworld", "--moves", "swift"], "has no cop"),
    "unknown-moves": (["--moves", "reckless"], "--moves"),
    "deep-horizon": (["--horizon", "9"], "--horizon of 'fleming' must be between 1 and 3"),
    "negative-cost": (["--question-cost", "-1"], "--question-cost"),
    "nan-cost": (["--question-cost", "nan"], "--question-cost"),
    "video-suffix": (["--video", "out.avi"], "must end in .mp4"),
    "video-folder-missing": (["--video", "no/such/folder/out.mp4"], "does not exist"),
    "metrics-suffix": (["--metrics", "out.txt"], "must end in .json"),
    "unknown-option": (["--speed", "3"], "unrecognized arguments"),
}


def one_line_exit_2(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """The command's main in this process (a real process: test_bad_input_leaves_existing_output_untouched):
    exit status 2, nothing on stdout, one line on stderr."""
    capsys.readouterr()
    assert main(args) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1 and out == "", err
    assert lines[0].startswith("python -m sim.run: error: ")
    return lines[0]


@pytest.mark.parametrize("case", sorted(BAD_INPUTS), ids=str)
def test_bad_input_exits_2_with_one_line(
    case: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(ROOT)
    args, expected = BAD_INPUTS[case]
    assert expected in one_line_exit_2(args, capsys)


@pytest.mark.slow
def test_bad_input_leaves_existing_output_untouched(tmp_path: Path) -> None:
    metrics = tmp_path / "metrics.json"
    metrics.write_text('{"kept": true}\n')
    result = run_cli("--steps", "-5", "--metrics", str(metrics), timeout=60)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("python -m sim.run: error: argument --steps"), (
        result.stderr
    )
    assert "Traceback" not in result.stderr and result.stdout == ""
    assert metrics.read_text() == '{"kept": true}\n'


@pytest.mark.slow
def test_help_documents_every_option() -> None:
    result = run_cli("--help", timeout=60)
    assert result.returncode == 0
    for option in (
        "--scene", "--steps", "--seed", "--scheduler", "--horizon", "--model", "--video", "--metrics",
        "--plots", "--continue-after-capture", "--question-period", "--question-cost",
    ):  # fmt: skip
        assert option in result.stdout


@pytest.mark.slow
def test_the_capture_aware_schedulers_run_with_the_same_metrics(tmp_path: Path) -> None:
    metrics = tmp_path / "decision.json"
    result = run_cli("--scheduler", "decision", "--seed", "1", "--steps", "7", "--metrics", str(metrics))
    assert result.returncode == 0, result.stderr
    assert "fleming seed 1 scheduler decision" in result.stdout
    data = json.loads(metrics.read_text())
    assert data["scheduler"] == "decision" and data["steps"] == 7
    assert [q["step"] for q in data["questions"]] == [0, 5]
    assert {q["voi_unit"] for q in data["questions"]} == {"s"}
    # The first question's value is the seconds of search it saves on the first belief, the most any
    # question saves there (the same seed in this process makes the same decision).
    from sim.environments.episode import Episode
    from sim.environments.settings import EpisodeSettings

    with Episode("fleming", EpisodeSettings(steps=7, scheduler="decision")) as env:
        env.reset(1)
        decision = env.scheduler.select(env.observation().belief)
    assert decision is not None and decision.scores is not None
    first = data["questions"][0]
    assert first["question"] == decision.query.text
    assert first["voi"] == round(float(decision.scores.max()), 6) and first["voi"] > 0.0


@pytest.mark.slow
def test_the_frame_names_the_unit_of_the_schedulers_voi() -> None:
    """The decision VOI is seconds of search saved, the entropy VOI nats: the video's question line
    and the metrics say which."""
    from sim.environments.episode import Episode
    from sim.environments.settings import EpisodeSettings
    from sim.outputs.recording import question_line

    for scheduler, unit in (("decision", "s"), ("exact", "nats")):
        with Episode("fleming", EpisodeSettings(steps=2, scheduler=scheduler, voi_depth=1)) as env:
            env.reset(1)
            _, record = env.step(env.scheduler.select(env.observation().belief))
            assert record.question is not None and record.question.voi_unit == unit
            assert question_line(record, "").endswith(f"{record.question.voi:.3f} {unit})")


@pytest.mark.slow
def test_short_run_writes_metrics_video_and_plots(tmp_path: Path) -> None:
    video, metrics, plots = tmp_path / "run.mp4", tmp_path / "run.json", tmp_path / "plots"
    steps = 12
    result = run_cli(
        "--scene", "fleming", "--seed", "3", "--steps", str(steps), "--continue-after-capture",
        "--video", str(video), "--metrics", str(metrics), "--plots", str(plots),
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "fleming seed 3 scheduler decision" in result.stdout  # the decision-theoretic VOI is the default
    data = json.loads(metrics.read_text())
    for key in (
        "scene", "seed", "scheduler", "horizon", "steps", "dt_s", "captured", "capture_step",
        "entropy", "map_error_m", "questions", "timing",
    ):  # fmt: skip
        assert key in data
    assert data["scene"] == "fleming" and data["seed"] == 3 and data["scheduler"] == "decision"
    assert data["steps"] == steps and len(data["entropy"]) == steps and len(data["map_error_m"]) == steps
    assert [q["step"] for q in data["questions"]] == [0, 5, 10]
    assert all(q["voi"] is None or q["voi"] > 0.0 for q in data["questions"])  # seconds an answer saves
    assert set(data["timing"]) == {"wall_s", "steps_per_s", "decision_ms_median"}
    assert data["timing"]["decision_ms_median"] > 0.0 and data["moves"] == "steady"
    assert data["model"] is None  # the decision VOI reads no checkpoint
    frames, width, height, codec = read_video_info(video)
    assert frames == steps
    assert codec == "h264"
    assert width % 2 == 0 and height % 2 == 0
    assert not (tmp_path / "run.mp4.part").exists()
    for name in ("entropy.png", "map_error.png", "belief_snapshots.png"):
        assert (plots / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_ctrl_c_leaves_a_playable_video(tmp_path: Path) -> None:
    video, metrics = tmp_path / "cut.mp4", tmp_path / "cut.json"
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "sim.run", "--scheduler", "none", "--steps", "400",
            "--continue-after-capture", "--video", str(video), "--metrics", str(metrics),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )  # fmt: skip
    part = tmp_path / "cut.mp4.part"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (part.exists() and part.stat().st_size > 20_000):
        time.sleep(0.2)
    assert part.exists(), "the run never started writing its video"
    os.killpg(proc.pid, signal.SIGINT)  # what a Ctrl-C in the terminal sends to the whole group
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    frames, _, _, codec = read_video_info(video)
    data = json.loads(metrics.read_text())
    assert codec == "h264"
    assert frames == data["steps"] >= 1
    assert "(interrupted)" in out


def test_bad_scene_data_and_a_missing_prior_exit_2(scene_variant, capsys) -> None:  # type: ignore[no-untyped-def]
    broken = scene_variant("near landmark_bookcase;", "near landmark_sofa;")
    bare = scene_variant('<numeric name="prior_mixture"', '<numeric name="unused"')
    for args, expected in (
        (["--scene", str(broken)], "'near landmark_sofa' must be"),
        (["--scene", str(bare), "--prior", "mixture"], "defines no mixture prior"),
    ):
        assert expected in one_line_exit_2(args, capsys)
