"""The sweep runner: the same episodes in this process, in local workers and on a real local Ray; a
killed worker loses only its episode; a rerun resumes; Ctrl-C keeps what finished; a bad results
folder gives one line and exit 2."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from benchmarks.__main__ import main as benchmarks_main
from benchmarks.search import SearchJob, _episode
from benchmarks.search import sweep_settings as search_sweep_settings
from sim.sweeps.results import FORMAT, ResultsError, ResultsFolder
from sim.sweeps.runner import Backend, run_sweep

ROOT = Path(__file__).resolve().parent.parent
STEPS = 25
JOBS = [SearchJob("none", 0, STEPS), SearchJob("random", 0, STEPS), SearchJob("none", 1, STEPS)]
SETTINGS = {"test": "sweep", "steps": STEPS}
CALLS: list[SearchJob] = []


def outcome(rows: list[dict]) -> list[dict]:
    """The rows without their wall-clock decision times, which no two runs share."""
    return [{k: v for k, v in r.items() if k != "decision_ms"} for r in rows]


def counted(job: SearchJob) -> dict:
    CALLS.append(job)
    return _episode(job)


@pytest.fixture(scope="module")
def reference() -> list[dict]:
    """The episodes run one after another in this process."""
    return run_sweep(_episode, JOBS, Backend(workers=1))


@pytest.mark.slow
def test_results_are_per_job_and_in_job_order(reference: list[dict]) -> None:
    assert [(r["scheduler"], r["seed"], r["steps"] <= STEPS) for r in reference] == [
        ("none", 0, True),
        ("random", 0, True),
        ("none", 1, True),
    ]
    assert reference[1]["questions"] > 0 and reference[0]["questions"] == 0


@pytest.mark.slow
def test_ray_and_local_processes_give_identical_results(reference: list[dict]) -> None:
    ray = pytest.importorskip("ray")
    local = run_sweep(_episode, JOBS, Backend(workers=2))
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)  # a new local Ray
    try:
        on_ray = run_sweep(_episode, JOBS, Backend(ray="auto"))
    finally:
        ray.shutdown()
    assert outcome(local) == outcome(reference)
    assert outcome(on_ray) == outcome(reference)


@pytest.mark.slow
def test_a_killed_worker_loses_only_its_episode(
    reference: list[dict], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    dispatched: list[tuple[int, int]] = []
    killed: list[int] = []

    def on_dispatch(index: int, pid: int) -> None:
        dispatched.append((index, pid))
        if index == 1 and not killed:  # mid-episode: the worker is still building its environment
            killed.append(pid)
            threading.Timer(1.0, os.kill, (pid, signal.SIGKILL)).start()

    results = run_sweep(
        _episode, JOBS, Backend(workers=2), results=tmp_path, settings=SETTINGS, on_dispatch=on_dispatch
    )
    assert outcome(results) == outcome(reference)
    assert [i for i, _ in dispatched].count(1) == 2  # job 1 ran again, in another worker
    assert [pid for i, pid in dispatched if i == 1][1] != killed[0]
    assert "a worker died during episode" in capsys.readouterr().err
    assert len(list((tmp_path / "episodes").glob("*.npz"))) == len(JOBS)


@pytest.mark.slow
def test_a_rerun_skips_what_is_finished(reference: list[dict], tmp_path: Path) -> None:
    CALLS.clear()
    first = run_sweep(counted, JOBS[:2], Backend(workers=1), results=tmp_path, settings=SETTINGS)
    assert outcome(first) == outcome(reference[:2]) and len(CALLS) == 2
    again = run_sweep(counted, JOBS, Backend(workers=1), results=tmp_path, settings=SETTINGS)
    assert again[:2] == first  # read back as written, timings included
    assert outcome(again) == outcome(reference) and CALLS[2:] == [JOBS[2]]  # only the new episode ran
    arrays = run_sweep(lambda job: {"a": np.arange(3.0)}, JOBS[:1], results=tmp_path / "arrays")
    assert np.array_equal(arrays[0]["a"], np.arange(3.0))


def _episode_file(folder: Path) -> Path:
    return sorted((folder / "episodes").glob("*.npz"))[0]


def test_bad_results_folders_are_refused(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    run_sweep(_episode, JOBS[:1], Backend(workers=1), results=folder, settings=SETTINGS)
    with pytest.raises(ResultsError, match=r"other settings \(differing: steps\)"):
        ResultsFolder(folder, {**SETTINGS, "steps": 26})
    header = json.loads((folder / "sweep.json").read_text())
    (folder / "sweep.json").write_text(json.dumps({**header, "format_version": 99}))
    with pytest.raises(ResultsError, match="format version 99; this program reads version 1"):
        ResultsFolder(folder, SETTINGS)
    (folder / "sweep.json").write_text(json.dumps({**header, "format": "something else"}))
    with pytest.raises(ResultsError, match=f"is not a {FORMAT} file"):
        ResultsFolder(folder, SETTINGS)
    (folder / "sweep.json").write_text('{"format": "deepvoi-sw')
    with pytest.raises(ResultsError, match="is corrupted"):
        ResultsFolder(folder, SETTINGS)
    (folder / "sweep.json").write_text(json.dumps(header))
    good = _episode_file(folder).read_bytes()
    _episode_file(folder).write_bytes(good[: len(good) // 2])
    with pytest.raises(ResultsError, match="is corrupted; remove it"):
        run_sweep(_episode, JOBS[:1], results=folder, settings=SETTINGS)
    (tmp_path / "mine.txt").write_text("not a sweep")
    with pytest.raises(ResultsError, match="nor a sweep's results folder"):
        ResultsFolder(tmp_path, SETTINGS)
    assert not (tmp_path / "episodes").exists() and not (tmp_path / "sweep.json").exists()  # untouched


def test_an_episode_file_of_another_sweep_is_refused(tmp_path: Path) -> None:
    run_sweep(_episode, JOBS[:1], Backend(workers=1), results=tmp_path / "a", settings=SETTINGS)
    other = ResultsFolder(tmp_path / "b", {**SETTINGS, "steps": 99})
    other.path(JOBS[0]).write_bytes(_episode_file(tmp_path / "a").read_bytes())
    with pytest.raises(ResultsError, match="belongs to another sweep"):
        other.load(JOBS[0])


@pytest.mark.parametrize(
    ("args", "message"),
    [(["--results", "{tmp}/missing/sweep"], "does not exist"), (["--results", "/proc/sweep"], "not writable"),
     (["--results", "{tmp}/file.txt/sub"], "does not exist"), (["--workers", "0"], "--workers must be"),
     (["--schedulers", "psychic"], "unknown 'psychic'"), (["--ray", ""], "--ray needs")],
    ids=["missing", "unwritable", "file-parent", "workers", "scheduler", "ray"],
)  # fmt: skip
def test_bad_sweep_input_exits_2_with_one_line(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "file.txt").write_text("a file")
    full = ["search", "--seeds", "2", "--quick", *[a.format(tmp=tmp_path) for a in args]]
    assert benchmarks_main(full) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("python -m benchmarks: error: ") and message in err[0]


@pytest.mark.slow
def test_ctrl_c_stops_cleanly_and_keeps_what_finished(tmp_path: Path) -> None:
    folder = tmp_path / "sweep"
    command = [sys.executable, "-m", "benchmarks", "search", "--quick", "--seeds", "12"]
    command += ["--schedulers", "none", "--workers", "2", "--results", str(folder)]
    proc = subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    deadline = time.monotonic() + 120
    while not list((folder / "episodes").glob("*.npz")) and time.monotonic() < deadline:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the command and its workers
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines() == [
        f"python -m benchmarks: interrupted; finished episodes are kept in {folder}"
    ]
    kept = list((folder / "episodes").glob("*.npz"))
    assert 1 <= len(kept) < 12 and not list((folder / "episodes").glob(".*"))
    folder_results = ResultsFolder(folder, search_sweep_settings(100))
    assert sum(folder_results.load(SearchJob("none", s, 100)) is not None for s in range(12)) == len(kept)


def threads(job: SearchJob) -> dict:
    import torch

    return {"omp": os.environ.get("OMP_NUM_THREADS"), "torch": torch.get_num_threads(), "pid": os.getpid()}


@pytest.mark.slow
def test_local_workers_run_one_thread_each() -> None:
    jobs = [SearchJob("none", s, 1) for s in range(4)]
    out = run_sweep(threads, jobs, Backend(workers=2))
    assert {(r["omp"], r["torch"]) for r in out} == {("1", 1)}
    assert os.getpid() not in {r["pid"] for r in out}


def _session_members(sid: int) -> list[int]:
    """The live processes of session `sid` (from /proc: the session is field 6 of each stat line)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:  # the process ended while we looked
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


@pytest.mark.slow
def test_workers_leave_quietly_when_the_sweep_is_killed(tmp_path: Path) -> None:
    folder, log = tmp_path / "sweep", tmp_path / "stderr.txt"
    command = [sys.executable, "-m", "benchmarks", "search", "--quick", "--seeds", "12"]
    command += ["--schedulers", "none", "--workers", "2", "--results", str(folder)]
    with log.open("w") as err:
        proc = subprocess.Popen(
            command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=err, start_new_session=True
        )
    deadline = time.monotonic() + 120
    while not list((folder / "episodes").glob("*.npz")) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert len(_session_members(proc.pid)) >= 3  # the sweep and its two workers, mid-episode
    proc.kill()  # SIGKILL: the sweep cannot stop its workers itself
    proc.wait(timeout=30)
    deadline = time.monotonic() + 20
    while _session_members(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert _session_members(proc.pid) == []  # the workers noticed and left
    assert "Traceback" not in log.read_text() and "BrokenPipeError" not in log.read_text()


SLOW_MAIN = """
import multiprocessing as mp
import os
import signal
import sys
import time

if __name__ == "__mp_main__":
    time.sleep(2.0)  # a worker re-imports the main module as it starts: here a slow import
elif __name__ == "__main__":
    from sim.sweeps.runner import _Pool

    pool = _Pool(1)
    (process, _), = pool.workers.values()
    time.sleep(0.5)
    os.kill(process.pid, signal.SIGINT)  # a Ctrl-C that reaches the worker while it imports
    pool.close(kill=False)
    print(process.exitcode)
"""


def test_a_stop_signal_that_reaches_a_starting_worker_is_ignored(tmp_path: Path) -> None:
    # The first worker of a fresh interpreter starts multiprocessing's resource tracker, which unblocked
    # SIGINT and SIGTERM in the parent's held block: the worker started with them unblocked and died of
    # a KeyboardInterrupt traceback in its imports (fuzz case 651).
    (tmp_path / "slow_main.py").write_text(SLOW_MAIN)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, "-m", "slow_main"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and "KeyboardInterrupt" not in done.stderr, done.stderr
    assert done.stdout.strip() == "0"  # the worker took its stop from the parent and left cleanly
