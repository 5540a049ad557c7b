"""A person's page flooded with statements: 300 valid statements sent 32 at a time to the answer
endpoint of a real-time run (`python -m sim.run --human web`, one step a second) while the search
goes on. Figures: the decision pace (target: within 5 % of one step a second), the replies' status
codes and latency, and how many statements the filter counted (each statement once per question
period: the same words again are not new evidence). The same run without a statement, just before,
gives the pace this machine keeps anyway (`control_*`)."""

from __future__ import annotations

import json
import subprocess
import tempfile
import threading
import time
import urllib.error
import urllib.request
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from benchmarks._web_run import start_web_run

PACE_TARGET = 0.05
SEED = 11
BATCH = 32
STATEMENTS = (  # a person repeating what they see, and contradicting themselves now and then
    "The robber is inside the kitchen",
    "The robber is not inside the study",
    "The robber is near the fridge",
    "The robber is not near the bookcase",
    "The robber is inside the hallway",
    "The robber is not inside the library",
    "The robber is near the dining table",
    "The robber is not inside the kitchen",
)


def _start(metrics: Path, steps: int) -> tuple[subprocess.Popen, str]:
    return start_web_run(
        "--seed", str(SEED), "--steps", str(steps), "--continue-after-capture", "--realtime-factor", "1",
        "--answer-timeout", "3", "--metrics", str(metrics), "--quiet",
    )  # fmt: skip


def _watch(url: str, done: threading.Event) -> None:
    """The page's event stream, open for the whole run (an open page is what starts the search)."""
    base, token = url.split("/?")[0], url.split("token=")[1].split("&")[0]
    try:
        with urllib.request.urlopen(f"{base}/events?token={token}", timeout=120) as stream:
            for raw in stream:
                if raw.startswith(b"data:") and json.loads(raw[5:]).get("done"):
                    break
    except (OSError, ValueError):
        pass
    done.set()


def _post(url: str, text: str) -> tuple[int, float]:
    """Send one statement; its status code and the seconds until the reply."""
    base, token = url.split("/?")[0], url.split("token=")[1].split("&")[0]
    request = urllib.request.Request(
        f"{base}/answer?token={token}",
        data=json.dumps({"statement": text}).encode(),
        headers={"Content-Type": "application/json"},
        method="POST",
    )
    started = time.perf_counter()
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            status = response.status
    except urllib.error.HTTPError as err:
        status = err.code
    except OSError:
        status = 0  # no reply at all
    return status, time.perf_counter() - started


def _flooded_run(steps: int, count: int) -> tuple[dict, list[tuple[int, float]]]:
    """One real-time run with `count` statements sent BATCH at a time once it has begun (0: none):
    its metrics and each reply's status and seconds."""
    with tempfile.TemporaryDirectory() as folder:
        metrics_path = Path(folder) / "run.json"
        proc, url = _start(metrics_path, steps)
        done = threading.Event()
        replies: list[tuple[int, float]] = []
        try:
            threading.Thread(target=_watch, args=(url, done), daemon=True).start()
            deadline = time.monotonic() + 60
            while count and _post(url, STATEMENTS[0])[0] != 200:  # until the search has begun
                if time.monotonic() > deadline:
                    raise RuntimeError("the search did not begin")
                time.sleep(0.1)
            with ThreadPoolExecutor(BATCH) as pool:
                for first in range(0, count, BATCH):
                    texts = [STATEMENTS[i % len(STATEMENTS)] for i in range(first, min(count, first + BATCH))]
                    replies += pool.map(lambda text: _post(url, text), texts)
            _, err = proc.communicate(timeout=steps + 120)
        finally:
            if proc.poll() is None:
                proc.kill()
        if proc.returncode != 0:
            raise RuntimeError(f"the run failed (exit status {proc.returncode}): {err.strip()}")
        return json.loads(metrics_path.read_text()), replies


def run(quick: bool = False, steps: int | None = None) -> dict:
    steps = steps or (15 if quick else 40)
    count = 64 if quick else 300
    control, _ = _flooded_run(steps, 0)  # the same run without a statement: the machine's own pace
    metrics, replies = _flooded_run(steps, count)
    statuses = Counter(status for status, _ in replies)
    seconds = np.asarray([s for _, s in replies])
    pace = metrics["pace"]
    return {
        "seed": SEED,
        "steps": metrics["steps"],
        "statements_sent": len(replies) + 1,
        "batch": BATCH,
        "distinct_statements": len(STATEMENTS),
        "status_counts": {str(k): v for k, v in sorted(statuses.items())},
        "reply_ms_median": round(float(np.median(seconds)) * 1000, 1),
        "reply_ms_p95": round(float(np.percentile(seconds, 95)) * 1000, 1),
        "reply_ms_max": round(float(seconds.max()) * 1000, 1),
        "statements_counted": len(metrics["statements"]),
        "repeated_statements": metrics["repeated_statements"],
        "realtime_factor": pace["realtime_factor"],
        "target_step_s": pace["target_step_s"],
        "mean_step_s": pace["mean_step_s"],
        "max_step_s": pace["max_step_s"],
        "max_late_s": pace["max_late_s"],
        "pace_error": pace["pace_error"],
        "pace_target": PACE_TARGET,
        "control_mean_step_s": control["pace"]["mean_step_s"],
        "control_max_step_s": control["pace"]["max_step_s"],
        "control_pace_error": control["pace"]["pace_error"],
    }
