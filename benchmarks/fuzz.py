"""The commands fuzzed: random option values, and random byte flips of a scene file, a checkpoint and
a dataset, fed to `sim.run`, `sim.dataset`, `sim.evaluate` and `sim.train`. Every case must end
with exit status 0, 1, 2 or 130, print no traceback, and leave every file it was not asked to
write as it was (bad input, exit 2: no file at all created or changed, MuJoCo's log included).

A case is a pure function of its seed (`make_case`); it runs in a process of the sweep runner, the
command's `main` called in that process with its error output caught at the file-descriptor level,
in a fresh working folder. Figures: `cases`, `by_exit` (exit status -> count), `tracebacks`,
`changed_files` (both 0 when all is well) and the first `findings` (a case's seed and command)."""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import os
import shutil
import sys
import tempfile
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.sweeps.runner import Backend, run_sweep

ROOT = Path(__file__).resolve().parent.parent
SCENES = ROOT / "assets" / "scenes"
MODEL = ROOT / "assets" / "models" / "fleming_depth1.pt"
TINY = (15, 18)  # the grid of the small dataset sim.train is given (the grid world's)
OLD = b'{"old": true}\n'
COMMANDS = ("sim.run", "sim.run", "sim.run", "sim.dataset", "sim.evaluate", "sim.train")
CI_CASES = 24  # the test's share (tests/test_fuzz.py)
FULL_CASES = 500

BAD_NUMBERS = ("0", "-1", "-0.5", "nan", "inf", "-inf", "1e309", "x", "", " ", "2**8", "0x10", "1_0",
               str(2**64), "9" * 40, "½", "3.7")  # fmt: skip
SCHEDULERS = ("none", "random", "uncertain", "exact", "cnn", "likely-room", "most-mass", "oracle", "amdp",
              "decision")  # fmt: skip
MODELS = ("FOLDER/model.pt", str(MODEL), "FOLDER/a_file", "FOLDER/old.json")
SCHEDULERS = ("none", "random", "uncertain", "exact", "cnn", "likely-room", "most-mass", "oracle", "amdp",
              "decision")  # fmt: skip
MODELS = ("FOLDER/model.pt", str(MODEL), "FOLDER/a_file", "FOLDER/old.json")
BAD_TEXT = ("", " ", "-", "--", "--steps", "é" * 40, "a" * 300, "../../etc/passwd", "\x7f", "None")


@dataclass(frozen=True)
class FuzzCase:
    """One fuzz case: its seed (everything else follows from it)."""

    seed: int


@dataclass(frozen=True)
class Plan:
    """What a case runs: the command, its arguments (FOLDER stands for the case's folder), the files it
    may write (relative to the folder), and which input files are flipped."""

    command: str
    argv: tuple[str, ...]
    outputs: tuple[str, ...]
    flip_scene: bool
    flip_model: bool
    flip_data: bool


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


def make_case(seed: int) -> Plan:
    """The case of `seed`: a command and its arguments, drawn from value pools of good and bad values."""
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
    """Run one case in this process; what came of it."""
    import traceback

    plan = make_case(case.seed)
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        folder = Path(tmp) / "case"
        work = Path(tmp) / "cwd"  # the working folder: must stay empty (MuJoCo's log file)
        folder.mkdir()
        work.mkdir()
        _prepare(folder, plan, case.seed)
        before = _snapshot(folder)
        argv = [a.replace("FOLDER", str(folder)) for a in plan.argv]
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
        after = _snapshot(folder)
        stray = sorted(p.name for p in work.iterdir())
    err = said[0] + crashed
    outputs = {o.replace("FOLDER/", "") for o in plan.outputs if o.startswith("FOLDER/")}

    def may_change(name: str) -> bool:
        return status in (0, 1, 130) and any(name == o or name.startswith(o + "/") for o in outputs)

    changed = sorted(
        name for name in {*before, *after} if before.get(name) != after.get(name) and not may_change(name)
    )
    return {
        "seed": case.seed,
        "command": " ".join(["python -m", plan.command, *plan.argv])[:400],
        "status": status,
        "traceback": "Traceback" in err,
        "lines": len(err.strip().splitlines()),
        "changed": changed + [f"cwd/{name}" for name in stray],
        "first_line": (err.strip().splitlines() or [""])[0][:300],
    }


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


def summarise(rows: list[dict]) -> dict:
    bad = [r for r in rows if r["traceback"] or r["changed"] or r["status"] not in (0, 1, 2, 130)]
    noisy = [r for r in rows if r["status"] != 0 and r["lines"] != 1]
    return {
        "cases": len(rows),
        "seeds": [rows[0]["seed"], rows[-1]["seed"]] if rows else [],
        "by_exit": {str(k): v for k, v in sorted(Counter(r["status"] for r in rows).items())},
        "by_command": dict(sorted(Counter(r["command"].split()[2] for r in rows).items())),
        "tracebacks": sum(r["traceback"] for r in rows),
        "changed_files": sum(len(r["changed"]) for r in rows),
        "not_one_line": len(noisy),
        "findings": [{k: r[k] for k in ("seed", "command", "status", "changed", "first_line")} for r in bad][
            :20
        ],
        "not_one_line_cases": [{k: r[k] for k in ("seed", "command", "lines")} for r in noisy][:10],
    }


def run(
    quick: bool = False,
    seeds: int | None = None,
    first_seed: int | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
) -> dict:
    count = seeds or (CI_CASES if quick else FULL_CASES)
    start = first_seed or 0
    return summarise(fuzz(range(start, start + count), backend, results=results))
