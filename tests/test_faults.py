"""Faults and bad input, tried for real: unusable output paths, a full disk (a tmpfs filled with dd,
in a private mount namespace), a crashed or interrupted encoder, runs killed with SIGKILL, broken
scenes, OpenGL backends that do not work here, and nonsense commands to the world."""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from sim.outputs.video import VideoError, VideoWriter, read_video_info, verify_video
from world import names
from world.errors import SceneError
from world.files import OutputError, PendingFile, write_json_atomic
from world.scenes import load_scene_file
from world.simulation import World
from world.stopping import Interrupted, Stops, survivors

ROOT = Path(__file__).resolve().parent.parent
PROG = "python -m sim.run: error: "


def run_cli(
    *args: str, env: dict[str, str] | None = None, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "sim.run", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )


def one_line(result: subprocess.CompletedProcess[str]) -> str:
    """The single stderr line of a failed command (and no traceback)."""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(PROG), result.stderr
    assert "Traceback" not in result.stderr
    return lines[0]


def no_parts(folder: Path) -> list[Path]:
    return sorted(folder.rglob("*.part"))


def old_video(path: Path, frames: int = 3) -> bytes:
    """A small good MP4 at `path`; returns its bytes."""
    with VideoWriter(path, fps=2) as video:
        for i in range(frames):
            video.write(np.full((32, 48, 3), 60 * i, np.uint8))
    return path.read_bytes()


# --- unusable output paths: one line, exit 2, before the run --------------------------------------


@pytest.fixture
def a_file(tmp_path: Path) -> Path:
    path = tmp_path / "a_file"
    path.write_text("not a folder\n")
    return path


@pytest.mark.parametrize(
    ("option", "target", "expected"),
    [
        ("--video", "/proc/x.mp4", "cannot write /proc/x.mp4"),
        ("--metrics", "/proc/x.json", "cannot write /proc/x.json"),
        ("--plots", "/proc/plots", "cannot make the plots folder /proc/plots"),
        ("--plots", "FILE/sub", "Not a directory"),
    ],
    ids=["video-proc", "metrics-proc", "plots-proc", "plots-under-a-file"],
)
@pytest.mark.slow
def test_unusable_output_paths_exit_2_before_the_run(
    tmp_path: Path, a_file: Path, option: str, target: str, expected: str
) -> None:
    metrics, plots = tmp_path / "kept.json", tmp_path / "plots"
    metrics.write_text('{"kept": true}\n')
    target = target.replace("FILE", str(a_file))
    # The other outputs show that the refusal came before the run: a run would have written them.
    others = ["--plots", str(plots)] if option == "--metrics" else ["--metrics", str(metrics)]
    result = run_cli("--steps", "3", option, target, *others, timeout=120)
    assert result.returncode == 2, result.stderr
    assert expected in one_line(result)
    assert metrics.read_text() == '{"kept": true}\n'
    assert not plots.exists()
    assert no_parts(tmp_path) == []
    assert a_file.read_text() == "not a folder\n"


def test_a_second_writer_of_the_same_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "m.json"
    with PendingFile(path), pytest.raises(OutputError, match="another process is writing it"):
        PendingFile(path)
    with pytest.raises(OutputError, match="is a folder"):
        PendingFile(tmp_path)


# --- a full disk ----------------------------------------------------------------------------------


def _private_tmpfs_works() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(
        ["unshare", "-rm", "sh", "-c", "mount -t tmpfs -o size=1m tmpfs /mnt && touch /mnt/x"],
        capture_output=True,
        timeout=30,
        check=False,
    )
    return probe.returncode == 0


needs_tmpfs = pytest.mark.skipif(
    not _private_tmpfs_works(), reason="needs unshare -rm and mount -t tmpfs (a private mount namespace)"
)


def on_full_disk(tmp_path: Path, setup: str, command: str) -> None:
    """Run `command` (a shell line) with `tmp_path/disk` a 4 MB tmpfs, filled with dd after `setup`
    ran, in a private mount namespace; afterwards tmp_path/after holds a copy of the disk, and
    tmp_path/rc, tmp_path/stderr the command's exit status and error output."""
    disk, after = tmp_path / "disk", tmp_path / "after"
    disk.mkdir()
    script = (
        f"set -e; mount -t tmpfs -o size=4m tmpfs {disk}; cd {disk}; {setup}; "
        f"dd if=/dev/zero of={disk}/fill bs=64k 2>/dev/null || true; "
        f"set +e; (cd {ROOT} && {command}) 2> {tmp_path}/stderr; echo $? > {tmp_path}/rc; "
        f"rm -f {disk}/fill; cp -a {disk} {after}"
    )
    subprocess.run(["unshare", "-rm", "sh", "-c", script], check=True, timeout=300)


@pytest.mark.slow
@needs_tmpfs
def test_a_full_disk_leaves_the_old_video_and_metrics_untouched(tmp_path: Path) -> None:
    good = old_video(tmp_path / "good.mp4")
    (tmp_path / "good.json").write_text('{"old": true}\n')
    python = f"{sys.executable} -m sim.run --steps 3 --quiet"
    on_full_disk(
        tmp_path,
        f"cp {tmp_path}/good.mp4 run.mp4; cp {tmp_path}/good.json run.json",
        f"{python} --video {tmp_path}/disk/run.mp4 --metrics {tmp_path}/disk/run.json",
    )
    status = int((tmp_path / "rc").read_text())
    lines = (tmp_path / "stderr").read_text().strip().splitlines()
    assert status == 1, lines  # a fault during the run, not bad input
    assert len(lines) == 1 and lines[0].startswith(PROG) and "No space left on device" in lines[0], lines
    after = tmp_path / "after"
    assert (after / "run.mp4").read_bytes() == good
    assert (after / "run.json").read_text() == '{"old": true}\n'
    assert no_parts(after) == []


@pytest.mark.slow
@needs_tmpfs
def test_metrics_are_written_before_the_plots_fail_on_a_full_disk(tmp_path: Path) -> None:
    metrics = tmp_path / "run.json"
    python = f"{sys.executable} -m sim.run --steps 3 --quiet"
    on_full_disk(tmp_path, "mkdir plots", f"{python} --metrics {metrics} --plots {tmp_path}/disk/plots")
    lines = (tmp_path / "stderr").read_text().strip().splitlines()
    assert int((tmp_path / "rc").read_text()) == 1, lines
    assert len(lines) == 1 and "entropy.png" in lines[0] and "No space left on device" in lines[0], lines
    assert json.loads(metrics.read_text())["steps"] == 3  # written first, so the late failure lost nothing
    assert list((tmp_path / "after" / "plots").iterdir()) == []


def test_a_write_error_leaves_the_old_file_and_no_part(tmp_path: Path) -> None:
    """Without root: the file size limit (RLIMIT_FSIZE) makes the write fail, as a full disk would."""
    path = tmp_path / "m.json"
    path.write_text('{"old": true}\n')
    code = (
        "import resource, signal, sys\n"
        "from pathlib import Path\n"
        "from world.files import OutputError, write_json_atomic\n"
        "signal.signal(signal.SIGXFSZ, signal.SIG_IGN)\n"
        "resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))\n"
        "try:\n"
        f"    write_json_atomic(Path({str(path)!r}), {{'data': [0.5] * 10000}})\n"
        "except OutputError as err:\n"
        "    print(err)\n"
        "    sys.exit(3)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert result.returncode == 3, result.stderr
    assert result.stdout.strip() == f"cannot write {path}: File too large"
    assert path.read_text() == '{"old": true}\n'
    assert no_parts(tmp_path) == []
    write_json_atomic(path, {"new": True})
    assert json.loads(path.read_text()) == {"new": True}


# --- the video writer: only a finished, verified file replaces the old one ------------------------


def test_a_crashed_encoder_leaves_the_old_video(tmp_path: Path) -> None:
    path = tmp_path / "keep.mp4"
    good = old_video(path)
    video = VideoWriter(path)
    video.write(np.zeros((64, 64, 3), np.uint8))
    assert video.ffmpeg_pid is not None
    os.kill(video.ffmpeg_pid, signal.SIGKILL)
    errors = []
    for _ in range(200):  # the broken pipe shows at a write, or at the latest when closing
        try:
            video.write(np.zeros((64, 64, 3), np.uint8))
        except VideoError as err:
            errors.append(err)
            break
    try:
        video.close()
    except VideoError as err:
        errors.append(err)
    assert errors and all("ffmpeg stopped" in str(e) or "ffmpeg failed" in str(e) for e in errors), errors
    video.close()  # idempotent
    assert path.read_bytes() == good
    assert no_parts(tmp_path) == []


class _Interrupt(BaseException):
    """What our SIGINT handler raises in the test (a stand-in for KeyboardInterrupt)."""


def test_an_interrupt_while_a_frame_is_piped_leaves_the_old_video(tmp_path: Path) -> None:
    """A second Ctrl-C lands while a frame is half-way down the pipe (ffmpeg is stopped, so the
    write blocks until the signal comes): the stream is spoiled, so the old file stays."""
    path = tmp_path / "keep.mp4"
    good = old_video(path)
    frame = np.zeros((1024, 1024, 3), np.uint8)  # far more than a pipe holds

    def interrupt(signum: int, stack: object) -> None:
        raise _Interrupt

    previous = signal.signal(signal.SIGINT, interrupt)
    video = VideoWriter(path)
    try:
        video.write(frame)
        assert video.ffmpeg_pid is not None
        os.kill(video.ffmpeg_pid, signal.SIGSTOP)
        timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
        timer.start()
        with pytest.raises(_Interrupt):
            video.write(frame)
        timer.join()
    finally:
        signal.signal(signal.SIGINT, previous)
    with pytest.raises(VideoError, match="cut short"):
        video.close()
    assert path.read_bytes() == good
    assert no_parts(tmp_path) == []


def test_verification_refuses_a_file_with_missing_frames(tmp_path: Path) -> None:
    path = tmp_path / "clip.mp4"
    old_video(path, frames=4)
    assert verify_video(path, 4) is None
    assert verify_video(path, 5) == "the encoded file holds 4 frames, not 5"
    (tmp_path / "junk.mp4").write_bytes(b"\0" * 4096)
    assert verify_video(tmp_path / "junk.mp4", 4) == "the encoded file does not open"


# --- stale temporary files from runs killed with SIGKILL --------------------------------------------


@pytest.mark.slow
def test_parts_left_by_a_killed_run_are_replaced_by_the_next_run(tmp_path: Path) -> None:
    video, metrics, plots = tmp_path / "run.mp4", tmp_path / "run.json", tmp_path / "plots"
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "sim.run", "--scheduler", "none", "--steps", "400",
            "--continue-after-capture", "--video", str(video), "--metrics", str(metrics),
            "--plots", str(plots), "--quiet",
        ],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )  # fmt: skip
    part = tmp_path / "run.mp4.part"
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and not (part.exists() and part.stat().st_size > 20_000):
        time.sleep(0.2)
    proc.kill()
    proc.wait(timeout=60)
    stale = no_parts(tmp_path)
    assert part in stale and tmp_path / "run.json.part" in stale and plots / "entropy.png.part" in stale
    assert not video.exists() and not metrics.exists()
    result = run_cli(
        "--steps", "3", "--video", str(video), "--metrics", str(metrics), "--plots", str(plots), "--quiet"
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert no_parts(tmp_path) == []
    assert read_video_info(video)[0] == 3
    assert json.loads(metrics.read_text())["steps"] == 3
    assert sorted(p.name for p in plots.iterdir()) == ["belief_snapshots.png", "entropy.png", "map_error.png"]


# --- broken scenes: one line, exit 2 --------------------------------------------------------------


@pytest.mark.slow
def test_a_video_of_a_scene_without_an_overhead_camera_is_refused(tmp_path: Path, scene_variant) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant('<camera name="overhead"', '<camera name="ceiling"')
    video = tmp_path / "run.mp4"
    result = run_cli("--scene", str(path), "--steps", "3", "--video", str(video), timeout=120)
    assert result.returncode == 2
    assert "has no camera named 'overhead'" in one_line(result)
    assert not video.exists() and no_parts(tmp_path) == []
    assert run_cli("--scene", str(path), "--steps", "3", "--quiet", timeout=120).returncode == 0


@pytest.mark.slow
def test_a_timestep_that_does_not_divide_the_control_period_is_a_scene_error(scene_variant) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant('timestep="0.01"', 'timestep="0.03"')
    with pytest.raises(SceneError, match=r"timestep 0.03 s must divide the control period 0.1 s"):
        World(load_scene_file(path))
    result = run_cli("--scene", str(path), "--steps", "3", timeout=120)
    assert result.returncode == 2
    assert str(path) in one_line(result)


def test_a_belief_grid_that_covers_only_part_of_the_map_is_refused(scene_variant) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant('data="72 136 0.1"', 'data="60 136 0.1"')
    with pytest.raises(SceneError, match=r"covers 13.6 x 6 m, less than the map bounds' 13.5 x 7.01 m"):
        load_scene_file(path)
    assert load_scene_file(scene_variant('data="72 136 0.1"', 'data="80 140 0.1"')).layout.grid_shape == (
        80,
        140,
    )


# --- OpenGL backends that do not work here --------------------------------------------------------


@pytest.mark.parametrize(
    "backend", ["glfw", "osmesa", "", "bogus"], ids=["glfw", "osmesa", "empty", "unknown"]
)
@pytest.mark.slow
def test_a_backend_that_cannot_render_here_is_named_with_those_that_can(backend: str) -> None:
    # as a user's shell starts it: no PYOPENGL_PLATFORM (MuJoCo's egl backend set it in this process)
    env = {
        k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")
    }
    env["MUJOCO_GL"] = backend
    result = run_cli("--steps", "3", env=env, timeout=300)
    assert result.returncode == 2, result.stderr
    line = one_line(result)
    assert f"MuJoCo cannot render with MUJOCO_GL {backend!r}" in line
    assert "backends that work here: egl" in line  # EGL is how this project renders headless


# --- nonsense commands to the world -----------------------------------------------------------------


@pytest.fixture(scope="module")
def world() -> World:
    w = World("fleming", seed=0)
    yield w
    w.close()


@pytest.mark.parametrize("size", [(0, 0), (320, 0), (-4, 240), (32.5, 24)], ids=str)
def test_a_frame_of_no_pixels_is_refused(world: World, size: tuple[float, float]) -> None:
    with pytest.raises(ValueError, match="whole numbers of pixels"):
        world.render(names.COP_CAMERA, *size)  # type: ignore[arg-type]


def test_a_stop_signal_that_comes_mid_frame_is_a_stop_not_a_ctypes_fault(world: World) -> None:
    """The EGL calls of a frame go through ctypes, which converts each argument in Python
    (PyOpenGL's from_param): a signal whose handler ran there raised Interrupted inside ctypes, which
    gave it back as ctypes.ArgumentError, a traceback (seen once in CI: sim.evaluate under SIGTERM).
    The signal is sent from inside that conversion, so it comes exactly there: the frame finishes and
    the stop comes as it ends."""
    world.render(names.COP_CAMERA, 64, 48)  # the renderer exists: the next frame only converts and draws
    sent: list[str] = []

    def send_inside_conversion(frame, event, arg):  # type: ignore[no-untyped-def]
        if event == "call" and frame.f_code.co_name == "from_param" and not sent:
            sent.append(frame.f_code.co_filename)
            os.kill(os.getpid(), signal.SIGTERM)

    with Stops() as stops, pytest.raises(Interrupted):
        sys.setprofile(send_inside_conversion)
        try:
            world.render(names.COP_CAMERA, 64, 48)
        finally:
            sys.setprofile(None)
    assert sent, "no argument conversion ran in Python during the frame"
    assert stops.signum == signal.SIGTERM
    assert world.render(names.COP_CAMERA, 64, 48).shape == (48, 64, 3)  # the renderer still works


def test_a_stop_signal_inside_the_predictors_locks_leaves_none_held() -> None:
    """An episode step hands the belief's motion prediction to a worker thread and takes it back through
    the executor's locks. A stop whose handler ran just after `with` took one of them (the return of
    threading.Condition.__enter__ in the executor's submit) raised before the block was entered, so the
    lock stayed held: the worker, and the interpreter's exit that joins it, then waited forever (found
    by sending a signal at the first call of every library function a question period runs). The
    signal is sent exactly there; the stop comes after the hand-over, and no lock is left held."""
    from sim.environments.episode import Episode
    from sim.environments.settings import EpisodeSettings

    sent: list[int] = []

    def send_inside_the_lock(frame, event, arg):  # type: ignore[no-untyped-def]
        caller = frame.f_back
        if (
            event == "return"
            and frame.f_code.co_name == "__enter__"
            and caller is not None
            and caller.f_back is not None
            and caller.f_back.f_code.co_name == "_adjust_thread_count"
            and not sent
        ):
            sent.append(1)
            os.kill(os.getpid(), signal.SIGTERM)

    with Episode("fleming", EpisodeSettings(steps=6, scheduler="none")) as env:
        env.reset(3)
        with Stops(), pytest.raises(Interrupted):
            sys.setprofile(send_inside_the_lock)
            try:
                env.step(None)
            finally:
                sys.setprofile(None)
        assert sent, "the executor's submit took no lock in Python"
        idle = env._predictor._idle_semaphore._cond  # type: ignore[attr-defined]
        assert idle.acquire(timeout=5.0), "a stop left the executor's lock held"
        idle.release()
    # leaving the block shut the executor down and joined its worker: the worker was not stuck


@pytest.mark.parametrize("command", [(math.nan, 0.0), (0.2, math.inf), (-math.inf, math.nan)], ids=str)
def test_a_drive_command_that_is_not_finite_is_refused(world: World, command: tuple[float, float]) -> None:
    world.reset(cop_pose=(0.0, 0.0, 0.0), robber_pose=(-8.5, 0.0, 0.0))
    before = world.cop_pose()
    with pytest.raises(ValueError, match="must be finite"):
        world.step(command)
    assert world.cop_pose() == before and world.time == 0.0
    with pytest.raises(ValueError, match="must be finite"):
        world.step(lambda pose: command)


# --- the signals a supervisor sends (issue 31): each stops a command as the first Ctrl-C does ---------


def _started(command: str, *args: str, group: bool = False) -> subprocess.Popen[str]:
    """`python -m command args` as a supervisor starts a job (a session of its own)."""
    return subprocess.Popen(
        [sys.executable, "-m", command, *args],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=group,
    )


def _when(ready: Callable[[], bool], proc: subprocess.Popen[str], timeout: float = 240) -> None:
    deadline = time.monotonic() + timeout
    while not ready():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()[1]
        time.sleep(0.1)


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_supervisors_signal_writes_every_output_of_a_run(tmp_path: Path, signum: int) -> None:
    """docker stop, systemd, Slurm, Ray and CI timeouts send SIGTERM; a closed terminal SIGHUP: the run
    stops after its step and writes the metrics, the video and the plots, and exits 128 + the signal."""
    video, metrics, plots = tmp_path / "v.mp4", tmp_path / "m.json", tmp_path / "p"
    proc = _started(
        "sim.run", "--scheduler", "none", "--steps", "400", "--continue-after-capture", "--quiet",
        "--video", str(video), "--metrics", str(metrics), "--plots", str(plots),
    )  # fmt: skip
    part = tmp_path / "v.mp4.part"
    _when(lambda: part.exists() and part.stat().st_size > 20_000, proc)  # frames are being encoded
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, err
    assert err.strip() == ""  # --quiet: nothing to say, and no traceback
    steps = json.loads(metrics.read_text())["steps"]
    assert 1 <= steps < 400
    assert read_video_info(video)[0] == steps
    assert sorted(p.name for p in plots.iterdir()) == ["belief_snapshots.png", "entropy.png", "map_error.png"]
    assert no_parts(tmp_path) == []


# A sweep command, its --out's name, the folder (beside --out) that keeps what finished, and its line.
SWEEPS_STOPPED = {
    "sim.dataset": (
        ("--episodes", "6", "--steps", "15", "--depth", "1", "--schedulers", "none", "--quiet"),
        "d.npz",
        ".episodes",
        "finished episodes",
    ),
    "sim.opening": (  # stopped mid-rollouts it keeps what finished for a rerun and leaves no half book
        ("--seeds", "8", "--first-seed", "5000", "--steps", "30", "--candidates", "3", "--depth", "1",
         "--min-seeds", "1"),
        "book.json",
        ".rollouts",
        "finished rollouts",
    ),
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(SWEEPS_STOPPED))
def test_sigterm_to_a_sweeps_whole_group_keeps_the_finished_episodes(tmp_path: Path, command: str) -> None:
    """systemd and Slurm signal every process of the job: the workers leave the stopping to the
    sweep, which keeps the finished episodes and writes no half output (no empty --out.part)."""
    args, name, kept, what = SWEEPS_STOPPED[command]
    out = tmp_path / name
    proc = _started(command, *args, "--workers", "2", "--out", str(out), group=True)
    episodes = tmp_path / (name + kept) / "episodes"

    def finished() -> list[Path]:
        return [p for p in episodes.iterdir() if not p.name.endswith(".part")] if episodes.is_dir() else []

    _when(lambda: bool(finished()), proc)
    os.killpg(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert err.strip().splitlines() == [
        f"python -m {command}: interrupted; {out} not written; {what} are kept in {out}{kept}"
    ]
    assert not out.exists() and no_parts(tmp_path) == [] and finished()
    assert survivors(proc.pid, 30.0) == []  # no worker outlived the sweep


@pytest.mark.slow
@pytest.mark.parametrize("command", ["sim.train", "sim.evaluate"])
def test_sigterm_stops_training_and_evaluation_and_leaves_no_part(tmp_path: Path, command: str) -> None:
    from benchmarks.fuzz import write_tiny_dataset

    if command == "sim.train":
        write_tiny_dataset(tmp_path / "data.npz")
        out = tmp_path / "m.pt"
        args = ["--data", str(tmp_path / "data.npz"), "--epochs", "10000", "--patience", "10000"]
    else:
        out = tmp_path / "e.json"
        args = ["--trials", "20", "--steps", "30", "--horizon", "1"]
    proc = _started(command, *args, "--out", str(out))
    _when(lambda: (tmp_path / (out.name + ".part")).exists(), proc)  # its work has begun
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err and "Traceback" not in err
    assert not out.exists() and no_parts(tmp_path) == []


@pytest.mark.parametrize(
    "args",
    [
        ("sim.run", "--steps", "2", "--scheduler", "none"),
        ("sim.evaluate", "--trials", "1", "--steps", "1", "--horizon", "1", "--json"),
    ],
    ids=["sim.run", "sim.evaluate"],
)
@pytest.mark.slow
def test_a_closed_standard_output_ends_quietly(args: tuple[str, ...]) -> None:
    """`... | true`, or a parent that exited: no BrokenPipeError traceback, exit status 141 as a shell
    reports a writer whose reader left."""
    read, write = os.pipe()
    os.close(read)
    try:
        done = subprocess.run(
            [sys.executable, "-m", *args],
            cwd=ROOT,
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
        )
    finally:
        os.close(write)
    assert done.returncode == 141, done.stderr
    assert done.stderr.strip() == ""


@pytest.mark.slow
def test_a_pyopengl_platform_that_contradicts_mujoco_gl_is_named() -> None:
    env = {**os.environ, "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "osmesa"}
    result = run_cli("--steps", "2", env=env, timeout=300)
    assert result.returncode == 2
    line = one_line(result)
    assert "PYOPENGL_PLATFORM is 'osmesa'" in line and "{!r}" not in line
