"""The commands fuzzed: random option values, random byte flips of a scene file, a checkpoint and a
dataset, and stop signals sent mid-run, fed to `sim.run`, `sim.dataset`, `sim.evaluate`, `sim.train`,
`sim.opening`, `sim.experiments` and a benchmark's sweep. Every case must end with exit status 0, 1, 2
or 128 + the signal it was sent (130, 143, 129), print no traceback, and leave every file it was not asked to
write as it was (bad input, exit 2: no file at all created or changed, MuJoCo's log included); a run
stopped by one signal must still have written every output it was asked for.

A case is a pure function of its seed (`make_case`): one in SIGNAL_EVERY (an eighth) sends SIGTERM,
SIGHUP or SIGINT (now and then a second one) to the command a few seconds into its work, run as
`python -m` runs it, in a process of its own (its workers in its process group, as a supervisor
signals a job); the others call the command's `main` in a process of the sweep runner, its error
output caught at the file-descriptor level. Each runs in a fresh working folder. Figures: `cases`,
`by_exit` (exit status -> count), `by_command`, `signals` (cases sent one), `tracebacks`,
`changed_files`, `lost_outputs`, `signal_faults` (a signal ignored, a process that outlived its
command; all 0 when all is well), the first `findings` (a case's seed and command), and the
`commit` it ran on (`dirty`: with changes not committed)."""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.sweeps.runner import Backend, run_sweep
from world.stopping import survivors

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "assets" / "scenes"
MODEL = ROOT / "assets" / "models" / "fleming_depth1.pt"
TINY = (15, 18)  # the grid of the small dataset sim.train is given (the grid world's)
OLD = b'{"old": true}\n'
COMMANDS = ("sim.run", "sim.run", "sim.run", "sim.dataset", "sim.evaluate", "sim.train", "sim.opening")
SIGNAL_COMMANDS = (
    "sim.run", "sim.dataset", "sim.train", "sim.evaluate", "sim.run", "sim.experiments", "benchmarks",
    "sim.opening",
)  # fmt: skip
SIGNALS = (signal.SIGTERM, signal.SIGHUP, signal.SIGINT)
SIGNAL_EVERY = 8  # one case in 8 is sent a signal (seeds 3, 11, 19, ...)
SIGNAL_WAIT_S = 300.0  # a case sent a signal that has not ended by then is a finding (it hung)
IGNORED_AFTER_S = 5.0  # exit 0 this long after a stop signal: the signal was lost
# A signal comes 0.5-10 s after the command began its work (its first part file): before, it is still
# importing its libraries and has nothing to keep (a SIGTERM then ends it at once, as any program).
CI_CASES = 24  # the test's share (tests/test_fuzz.py)
FULL_CASES = 1000

BAD_NUMBERS = ("0", "-1", "-0.5", "nan", "inf", "-inf", "1e309", "x", "", " ", "2**8", "0x10", "1_0",
               str(2**64), "9" * 40, "½", "3.7")  # fmt: skip
SCHEDULERS = ("none", "random", "uncertain", "exact", "cnn", "likely-room", "most-mass", "oracle", "amdp",
              "decision", "opening")  # fmt: skip
MODELS = ("FOLDER/model.pt", str(MODEL), "FOLDER/a_file", "FOLDER/old.json")
BAD_TEXT = ("", " ", "-", "--", "--steps", "é" * 40, "a" * 300, "../../etc/passwd", "\x7f", "None")


@dataclass(frozen=True)
class FuzzCase:
    """One fuzz case: its seed (everything else follows from it)."""

    seed: int


@dataclass(frozen=True)
class Plan:
    """What a case runs: the command, its arguments (FOLDER stands for the case's folder), the files it
    may write (relative to the folder), which input files are flipped, and the stop signals sent to
    it (`signals`, the first after `delay_s` seconds, a second 0.3 s later; none: run in process)."""

    command: str
    argv: tuple[str, ...]
    outputs: tuple[str, ...]
    flip_scene: bool
    flip_model: bool
    flip_data: bool
    signals: tuple[int, ...] = ()
    delay_s: float = 0.0
    group: bool = False  # the signals go to the command's whole process group (its workers too)


def _pick(
    rng: np.random.Generator, good: tuple[str, ...], bad: tuple[str, ...] = BAD_NUMBERS, p_bad: float = 0.3
) -> str:
    """A good value, or with probability `p_bad` a bad one."""
    pool = bad if rng.random() < p_bad else good
    return str(pool[int(rng.integers(len(pool)))])


PATHS = ("FOLDER/out", "FOLDER/old.json", "FOLDER/a_file", "FOLDER/plots", "/proc/x", "FOLDER/no/such/dir/f",
         "FOLDER/" + "n" * 256, "FOLDER/a_file/sub", "FOLDER/link.part", "")  # fmt: skip


def _output(rng: np.random.Generator, suffix: str) -> str:
    if rng.random() < 0.6:
        return f"FOLDER/{['old', 'new', 'plots/entropy'][int(rng.integers(3))]}{suffix}"
    return str(PATHS[int(rng.integers(len(PATHS)))]) + (suffix if rng.random() < 0.5 else "")


def _run_argv(rng: np.random.Generator) -> tuple[list[str], list[str], bool, bool]:
    argv = ["--steps", _pick(rng, ("1", "2", "3"), p_bad=0.1), "--quiet"]
    outputs: list[str] = []
    flip_scene = flip_model = False
    options: dict[str, Callable[[], list[str]]] = {
        "--scene": lambda: [_pick(rng, ("fleming", "gridworld", "FOLDER/scene/fleming.xml"), BAD_TEXT)],
        "--seed": lambda: [_pick(rng, ("0", "7", str(2**63 - 1)))],
        "--scheduler": lambda: [_pick(rng, SCHEDULERS, BAD_TEXT)],
        "--horizon": lambda: [_pick(rng, ("1", "2", "3", "4", "9"))],
        "--model": lambda: [_pick(rng, MODELS, PATHS)],
        "--question-period": lambda: [_pick(rng, ("1", "2", "5"))],
        "--question-cost": lambda: [_pick(rng, ("0", "0.01", "5"))],
        "--prior": lambda: [_pick(rng, ("mixture", "uniform"), BAD_TEXT)],
        "--fps": lambda: [_pick(rng, ("0.5", "4", "60", "61"))],
        "--continue-after-capture": lambda: [],
        "--plan-budget": lambda: [_pick(rng, ("0.05", "0.1"))],
        "--plan-simulations": lambda: [_pick(rng, ("5", "20"))],
        "--human": lambda: [_pick(rng, ("simulated",), BAD_TEXT)],
        "--port": lambda: [_pick(rng, ("0", "80", "65536"))],
        "--view": lambda: [_pick(rng, ("guard", "supervisor"), BAD_TEXT)],
        "--video": lambda: [_output(rng, ".mp4")],
        "--metrics": lambda: [_output(rng, ".json")],
        "--plots": lambda: [_output(rng, "")],
        "--bogus": lambda: [],
    }
    names = sorted(options)
    for index in rng.choice(len(names), size=int(rng.integers(1, 5)), replace=False):
        flag = names[int(index)]
        values = options[flag]()
        argv += [flag, *values]
        if flag in ("--video", "--metrics", "--plots"):
            outputs += values
        flip_scene |= "FOLDER/scene/fleming.xml" in values
        flip_model |= "FOLDER/model.pt" in values
    if "--plan-budget" in argv or "--plan-simulations" in argv:
        argv += ["--scheduler", "plan", "--plan-simulations", "10"]
    return argv, outputs, flip_scene, flip_model


def _signal_argv(command: str, rng: np.random.Generator) -> tuple[list[str], list[str]]:
    """Arguments of a command that runs long enough to be stopped part way, and the outputs it writes."""
    if command == "sim.run":
        scheduler = _pick(rng, ("none", "random", "exact", "plan", "decision"), (), 0.0)
        argv = ["--steps", "60", "--continue-after-capture", "--scheduler", scheduler, "--quiet"]
        argv += ["--plan-budget", "0.2"] if scheduler == "plan" else []
        # the metrics always (their steps tell whether a video was due: a run stopped before its first
        # step has no frame), the video and the plots or not
        named = [("--video", "FOLDER/new.mp4"), ("--plots", "FOLDER/plots")]
        chosen = [("--metrics", "FOLDER/new.json")] + [pair for pair in named if rng.random() < 0.6]
        return argv + [a for pair in chosen for a in pair], [path for _, path in chosen]
    workers = _pick(rng, ("1", "2"), (), 0.0)
    runs: dict[str, tuple[list[str], list[str]]] = {
        "sim.dataset": (
            ["--episodes", "4", "--steps", "15", "--depth", "1", "--out", "FOLDER/new.npz"],
            ["FOLDER/new.npz", "FOLDER/new.npz.episodes"],
        ),
        "sim.evaluate": (
            ["--trials", "3", "--steps", "15", "--horizon", "1", "--out", "FOLDER/new.json"],
            ["FOLDER/new.json", "FOLDER/res"],
        ),
        "sim.train": (
            ["--data", "FOLDER/data.npz", "--epochs", "2000", "--patience", "2000", "--hidden", "8"],
            ["FOLDER/new.pt"],
        ),
        "sim.experiments": (
            ["gridworld", "--quick", "--work", "FOLDER/work", "--out", "FOLDER/study"],
            ["FOLDER/work", "FOLDER/study"],
        ),
        "sim.opening": (  # a book of two questions on six rollout seeds, its rollouts kept when stopped
            [
                "--seeds",
                "6",
                "--first-seed",
                "5000",
                "--steps",
                "20",
                "--candidates",
                "3",
                "--depth",
                "2",
                "--min-seeds",
                "1",
                "--out",
                "FOLDER/new.json",
            ],
            ["FOLDER/new.json", "FOLDER/new.json.rollouts"],
        ),
        "benchmarks": (  # a benchmark's sweep, its finished episodes kept
            ["search", "--quick", "--seeds", "3", "--schedulers", "none,random", "--results", "FOLDER/res"],
            ["FOLDER/res"],
        ),
    }
    argv, outputs = runs[command]
    if command == "sim.train":
        return [*argv, "--out", "FOLDER/new.pt"], outputs
    extra = ["--results", "FOLDER/res"] if command == "sim.evaluate" else []
    return [*argv, "--workers", workers, *extra], outputs


def _signal_case(seed: int) -> Plan:
    rng = np.random.default_rng(np.random.SeedSequence([22, seed]))
    command = SIGNAL_COMMANDS[(seed // SIGNAL_EVERY) % len(SIGNAL_COMMANDS)]
    argv, outputs = _signal_argv(command, rng)
    first = SIGNALS[int(rng.integers(len(SIGNALS)))]
    sent = (first, SIGNALS[int(rng.integers(len(SIGNALS)))]) if rng.random() < 0.2 else (first,)
    delay = float(np.round(rng.uniform(0.5, 10.0), 2))
    sent_to_group = bool(rng.random() < 0.5)  # systemd and Slurm signal every process; docker stop one
    signals = tuple(int(s) for s in sent)
    return Plan(command, tuple(argv), tuple(outputs), False, False, False, signals, delay, sent_to_group)


def _opening_argv(rng: np.random.Generator) -> tuple[list[str], list[str]]:
    """The book builder on two rollout seeds of a few steps, some options bad."""
    out = _output(rng, ".json")
    argv = ["--seeds", _pick(rng, ("2",), p_bad=0.1), "--first-seed", _pick(rng, ("5000", "100"), p_bad=0.1),
            "--steps", _pick(rng, ("5",), p_bad=0.1), "--candidates", _pick(rng, ("1", "2"), p_bad=0.1),
            "--depth", _pick(rng, ("1", "2", "5"), p_bad=0.1),
            "--min-seeds", _pick(rng, ("1", "3"), p_bad=0.1), "--workers", "1", "--out", out]  # fmt: skip
    if rng.random() < 0.3:
        argv += ["--base", _pick(rng, ("localize", "decision", "uncertain"), BAD_TEXT)]
    if rng.random() < 0.3:
        argv += ["--moves", _pick(rng, ("swift", "steady"), BAD_TEXT)]
    if rng.random() < 0.2:
        argv += ["--questions", _pick(rng, ("testbed", "paper"), BAD_TEXT)]
    return argv, [out, out + ".rollouts"]


def make_case(seed: int) -> Plan:
    """The case of `seed`: a command and its arguments, drawn from value pools of good and bad values;
    one seed in SIGNAL_EVERY, a command stopped part way by a signal."""
    if seed % SIGNAL_EVERY == 3:
        return _signal_case(seed)
    rng = np.random.default_rng(np.random.SeedSequence([20, seed]))
    command = COMMANDS[int(rng.integers(len(COMMANDS)))]
    flip_scene = flip_model = flip_data = False
    if command == "sim.run":
        argv, outputs, flip_scene, flip_model = _run_argv(rng)
    elif command == "sim.dataset":
        out = _output(rng, ".npz")
        argv = ["--episodes", _pick(rng, ("1",), p_bad=0.1), "--steps", _pick(rng, ("5",), p_bad=0.1),
                "--depth", _pick(rng, ("1", "3")), "--workers", "1", "--out", out]  # fmt: skip
        if rng.random() < 0.4:
            argv += [
                "--schedulers",
                _pick(rng, ("cnn", "exact,none"), BAD_TEXT),
                "--model",
                "FOLDER/model.pt",
            ]
            flip_model = True
        outputs = [out, out + ".episodes"]
    elif command == "sim.evaluate":
        out = _output(rng, ".json")
        argv = ["--trials", _pick(rng, ("1",), p_bad=0.1), "--steps", _pick(rng, ("2",), p_bad=0.1),
                "--horizon", _pick(rng, ("1", "3")), "--out", out, "--workers", "1"]  # fmt: skip
        if rng.random() < 0.5:
            argv += ["--model", _pick(rng, ("FOLDER/model.pt", str(MODEL)), PATHS)]
            flip_model = "FOLDER/model.pt" in argv
        if rng.random() < 0.3:
            argv += ["--scheduler", _pick(rng, ("cnn", "exact"), BAD_TEXT)]
        outputs = [out]
    elif command == "sim.opening":
        argv, outputs = _opening_argv(rng)
    else:
        out = _output(rng, ".pt")
        data = _pick(rng, ("FOLDER/data.npz", "FOLDER/data.npz", "FOLDER/old.json"), PATHS)
        argv = ["--data", data, "--epochs", _pick(rng, ("1",), p_bad=0.1), "--hidden", _pick(rng, ("8",)),
                "--batch", _pick(rng, ("32", "64")), "--out", out, "--quiet"]  # fmt: skip
        if rng.random() < 0.3:
            argv += ["--depth", _pick(rng, ("1", "4"))]
        flip_data = data == "FOLDER/data.npz" and rng.random() < 0.5
        outputs = [out]
    return Plan(command, tuple(argv), tuple(outputs), flip_scene, flip_model, flip_data)


def write_tiny_dataset(path: Path, beliefs: int = 24, episodes: int = 8) -> None:
    """A small dataset as sim.dataset writes one (random beliefs and labels on a 15 x 18 grid, three
    questions), for sim.train to train on in a second."""
    from planning.learned.data import FORMAT, FORMAT_VERSION, VOIDataset

    rng = np.random.default_rng(0)
    b = rng.random((beliefs, *TINY)).astype(np.float32)
    metadata = {
        "format": FORMAT, "format_version": FORMAT_VERSION, "scene": "tiny", "grid_shape": list(TINY),
        "questions": ["q0", "q1", "q2"], "depth": 1, "question_period": 5, "schedulers": ["exact"],
        "seeds": [0, episodes - 1],
    }  # fmt: skip
    data = VOIDataset(
        beliefs=b / b.sum(axis=(1, 2), keepdims=True),
        voi_myopic=rng.random((beliefs, 3)).astype(np.float32),
        voi_deep=rng.random((beliefs, 3)).astype(np.float32),
        episode=(np.arange(beliefs) % episodes).astype(np.int32),
        step=np.zeros(beliefs, dtype=np.int32),
        scheduler=np.zeros(beliefs, dtype=np.int8),
        metadata=metadata,
    )
    with path.open("wb") as f:
        data.write(f)


def _flip(path: Path, rng: np.random.Generator) -> None:
    """Flip a few random bits of the file (in its second half for a large file, where a mistake of the
    reader is likelier than a refused archive header)."""
    data = bytearray(path.read_bytes())
    for _ in range(int(rng.integers(1, 9))):
        i = int(rng.integers(len(data)))
        data[i] ^= 1 << int(rng.integers(8))
    path.write_bytes(bytes(data))


def _prepare(folder: Path, plan: Plan, seed: int) -> None:
    """The case's folder: old outputs to protect, a file, and the inputs, flipped as the plan says."""
    rng = np.random.default_rng(np.random.SeedSequence([21, seed]))
    (folder / "old.json").write_bytes(OLD)
    (folder / "old.mp4").write_bytes(b"an old video\n")
    (folder / "a_file").write_text("a file, not a folder\n")
    (folder / "plots").mkdir()
    (folder / "plots" / "entropy.png").write_bytes(b"an old plot\n")
    (folder / "link.part").symlink_to(folder / "link-target")
    shutil.copytree(SCENES, folder / "scene")
    if plan.flip_scene:
        _flip(folder / "scene" / "fleming.xml", rng)
    shutil.copyfile(MODEL, folder / "model.pt")
    if plan.flip_model:
        _flip(folder / "model.pt", rng)
    write_tiny_dataset(folder / "data.npz")
    if plan.flip_data:
        _flip(folder / "data.npz", rng)


def _snapshot(folder: Path) -> dict[str, str]:
    """Every file under the folder (links as their targets' names) with a digest of its content."""
    seen = {}
    for path in sorted(folder.rglob("*")):
        key = str(path.relative_to(folder))
        if path.is_symlink():
            seen[key] = "link:" + os.readlink(path)
        elif path.is_file():
            seen[key] = hashlib.sha256(path.read_bytes()).hexdigest()
    return seen


@contextlib.contextmanager
def _output_caught() -> Iterator[list[str]]:
    """The command's error output at the file-descriptor level (Python's, and any library's own), as
    text at the end; its standard output (a summary, a report) goes nowhere. Python's own streams are
    pointed there too, wherever they pointed before (a test harness replaces them)."""
    caught: list[str] = []
    streams = sys.stdout, sys.stderr
    for stream in streams:
        stream.flush()
    saved = os.dup(1), os.dup(2)
    with tempfile.TemporaryFile() as sink, open(os.devnull, "wb") as nowhere:
        os.dup2(nowhere.fileno(), 1)
        os.dup2(sink.fileno(), 2)
        sys.stdout = open(1, "w", closefd=False)
        sys.stderr = open(2, "w", closefd=False)
        try:
            yield caught
        finally:
            for mine in (sys.stdout, sys.stderr):
                mine.close()
            sys.stdout, sys.stderr = streams
            for fd, copy in zip((1, 2), saved, strict=True):
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            caught.append(sink.read().decode(errors="replace"))


def _main_of(command: str) -> Callable[[list[str]], int]:
    return importlib.import_module(command).main


def run_case(case: FuzzCase) -> dict:
    """Run one case; what came of it."""
    plan = make_case(case.seed)
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        folder = Path(tmp) / "case"
        work = Path(tmp) / "cwd"  # the working folder: must stay empty (MuJoCo's log file)
        folder.mkdir()
        work.mkdir()
        _prepare(folder, plan, case.seed)
        before = _snapshot(folder)
        argv = [a.replace("FOLDER", str(folder)) for a in plan.argv]
        faults: list[str] = []
        if plan.signals:
            status, err, faults = _run_signalled(plan, argv, work, folder)
        else:
            status, err = _run_in_process(plan, argv, work)
        after = _snapshot(folder)
        stray = sorted(p.name for p in work.iterdir())
        lost = _lost_outputs(plan, status, folder)
    outputs = {o.replace("FOLDER/", "") for o in plan.outputs if o.startswith("FOLDER/")}
    stopped = {128 + s for s in plan.signals[:1]}

    def may_change(name: str) -> bool:
        return status in {0, 1, 130} | stopped and any(name == o or name.startswith(o + "/") for o in outputs)

    changed = sorted(
        name for name in {*before, *after} if before.get(name) != after.get(name) and not may_change(name)
    )
    return {
        "seed": case.seed,
        "command": " ".join(["python -m", plan.command, *plan.argv])[:400],
        "signals": [signal.Signals(s).name for s in plan.signals],
        "status": status,
        "traceback": "Traceback" in err,
        "lines": len(err.strip().splitlines()),
        "changed": changed + [f"cwd/{name}" for name in stray],
        "lost": lost,
        "faults": faults,
        "first_line": (err.strip().splitlines() or [""])[0][:300],
    }


def _run_in_process(plan: Plan, argv: list[str], work: Path) -> tuple[int, str]:
    """The command's `main` in this process, in the working folder `work`: its exit status and error
    output (a traceback of what escaped it included)."""
    import traceback

    crashed = ""
    previous = os.getcwd()
    os.chdir(work)
    try:
        with _output_caught() as said:
            try:
                status = _main_of(plan.command)(argv)
            except SystemExit as exit_:
                status = exit_.code if isinstance(exit_.code, int) else 1
            except BaseException:
                crashed = traceback.format_exc()
                status = -1
    finally:
        os.chdir(previous)
    return status, said[0] + crashed


def _under_way(proc: subprocess.Popen, folder: Path) -> bool:
    """Wait until the command has begun its work (its first output's part file is there: it handles
    the signals from then on); False when it ended first."""
    deadline = time.monotonic() + SIGNAL_WAIT_S
    while proc.poll() is None and time.monotonic() < deadline:
        if any(p.name != "link.part" for p in folder.rglob("*.part")):  # the planted link is no part
            return True
        if (folder / "res").is_dir():  # a sweep's results folder: its episodes are under way
            return True
        time.sleep(0.05)
    return proc.poll() is None


def _run_signalled(plan: Plan, argv: list[str], work: Path, folder: Path) -> tuple[int, str, list[str]]:
    """`python -m COMMAND` in a session of its own, sent the plan's signals `delay_s` after its work
    began (to its process group or to it alone): its exit status (-9: it had not ended SIGNAL_WAIT_S
    after the signal, and was killed), its error output, and what went wrong besides (the signal
    ignored: exit 0 long after it; a process of its group still running after it ended)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}  # this project's code, whatever the working folder
    faults = []
    with tempfile.TemporaryFile() as said:
        proc = subprocess.Popen(
            [sys.executable, "-m", plan.command, *argv],
            cwd=work,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=said,
            start_new_session=True,
        )
        sent = _send_signals(proc, plan, folder)
        try:
            status = proc.wait(timeout=SIGNAL_WAIT_S)
        except subprocess.TimeoutExpired:
            status = -9
        if sent is not None and status == 0 and time.monotonic() - sent > IGNORED_AFTER_S:
            faults.append(f"exit 0 {time.monotonic() - sent:.1f} s after the signal: it was ignored")
        left = survivors(proc.pid, 10.0)  # workers leave within seconds of their sweep
        if left:
            faults.append(f"processes {left} outlived the command")
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        said.seek(0)
        return status, said.read().decode(errors="replace"), faults


def _send_signals(proc: subprocess.Popen, plan: Plan, folder: Path) -> float | None:
    """Send the plan's signals once the command's work is under way; when the first went (None: the
    command ended before)."""
    if not _under_way(proc, folder):
        return None
    try:
        proc.wait(timeout=plan.delay_s)
        return None
    except subprocess.TimeoutExpired:
        pass
    sent = time.monotonic()
    for i, signum in enumerate(plan.signals):
        if i:
            time.sleep(0.3)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signum) if plan.group else proc.send_signal(signum)
    return sent


def _lost_outputs(plan: Plan, status: int, folder: Path) -> list[str]:
    """The outputs a run stopped by one signal (or run through) was asked for and did not write."""
    if plan.command != "sim.run" or not plan.signals or status not in (0, 128 + plan.signals[0]):
        return []
    if len(plan.signals) > 1:  # a second signal may cut the video short: the old one stays
        return []
    from sim.outputs.plots import PLOT_NAMES

    metrics = folder / "new.json"
    try:
        steps = json.loads(metrics.read_text())["steps"]
    except (OSError, ValueError, KeyError):
        return ["new.json"]
    lost = []
    for output in plan.outputs:
        path = Path(output.replace("FOLDER", str(folder)))
        whole = all((path / n).is_file() for n in PLOT_NAMES) if output.endswith("plots") else path.is_file()
        if not whole and not (output.endswith(".mp4") and steps == 0):  # no frame, no video
            lost.append(output.replace("FOLDER/", ""))
    return lost


def fuzz(
    seeds: range, backend: Backend | None = None, progress: bool | None = None, results: Path | None = None
) -> list[dict]:
    """Every case of `seeds` through the sweep runner, in seed order (`results`: a folder that keeps
    each finished case; a rerun resumes)."""
    jobs = [FuzzCase(s) for s in seeds]
    settings = {"benchmark": "fuzz"}
    return run_sweep(
        run_case, jobs, backend or Backend(1), progress=progress, results=results, settings=settings
    )


def _expected_status(row: dict) -> bool:
    """0, 1 or 2, and for a case sent a signal 128 + the first signal's number (130 too, Ctrl-C's)."""
    stopped = {128 + signal.Signals[row["signals"][0]].value} if row.get("signals") else set()
    return row["status"] in {0, 1, 2, 130} | stopped


def _one_line_expected(row: dict) -> bool:
    """A failure says one line; a stopped run says at most one (none when it was --quiet)."""
    if row["status"] == 0:
        return True
    return row["lines"] <= 1 if row.get("signals") and row["status"] >= 128 else row["lines"] == 1


def summarise(rows: list[dict]) -> dict:
    bad = [
        r
        for r in rows
        if r["traceback"] or r["changed"] or r.get("lost") or r.get("faults") or not _expected_status(r)
    ]
    noisy = [r for r in rows if not _one_line_expected(r)]
    keys = ("seed", "command", "signals", "status", "changed", "lost", "faults", "first_line")
    return {
        "cases": len(rows),
        "seeds": [rows[0]["seed"], rows[-1]["seed"]] if rows else [],
        "by_exit": {str(k): v for k, v in sorted(Counter(r["status"] for r in rows).items())},
        "by_command": dict(sorted(Counter(r["command"].split()[2] for r in rows).items())),
        "signals": sum(bool(r.get("signals")) for r in rows),
        "signals_by_command": dict(
            sorted(Counter(r["command"].split()[2] for r in rows if r.get("signals")).items())
        ),
        "tracebacks": sum(r["traceback"] for r in rows),
        "changed_files": sum(len(r["changed"]) for r in rows),
        "lost_outputs": sum(len(r.get("lost", [])) for r in rows),
        "signal_faults": sum(len(r.get("faults", [])) for r in rows),
        "not_one_line": len(noisy),
        "findings": [{k: r.get(k) for k in keys} for r in bad][:20],
        "not_one_line_cases": [{k: r[k] for k in ("seed", "command", "lines")} for r in noisy][:10],
    }


def commit() -> dict:
    """The commit the fuzzer runs on, and whether the tree holds changes not committed (None: no git)."""
    try:
        head = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "dirty": None}
    return {"commit": head, "dirty": bool(status.strip())}


def run(
    quick: bool = False,
    seeds: int | None = None,
    first_seed: int | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
) -> dict:
    count = seeds or (CI_CASES if quick else FULL_CASES)
    start = first_seed or 0
    return commit() | summarise(fuzz(range(start, start + count), backend, results=results))
