"""A person's page, driven by headless Chromium: from a click on an answer to the belief update and
the next overhead frame on the page (median, p95), and the real-time pace of the decision steps
while the answers come; with `--figure PATH`, the page's screenshot (docs/web_page.png is the one
docs/person.md shows)."""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from benchmarks._web_run import start_web_run
from world.files import bytes_writer, write_atomic

if TYPE_CHECKING:
    from playwright.sync_api import Page

LATENCY_TARGET_MS = 200.0
PACE_TARGET = 0.05
THINK_S = 0.4  # the person looks at the cameras this long before answering
SEED = 11


def _start(metrics: Path, steps: int) -> tuple[subprocess.Popen, str]:
    return start_web_run(
        "--view", "supervisor", "--seed", str(SEED), "--steps", str(steps), "--continue-after-capture",
        "--question-period", "2", "--realtime-factor", "1", "--metrics", str(metrics), "--quiet",
    )  # fmt: skip


def _play(page: Page, answers: int, screenshot: Path | None) -> None:
    """Answer `answers` questions as they come (yes, no in turn); at the third, the page's screenshot
    to `screenshot` (through a part file) when given."""
    seen = 0
    while seen < answers:
        asked = f"guard.state.question && guard.state.question.id > {seen}"
        page.wait_for_function(f"() => guard.state && (({asked}) || guard.state.done)", timeout=60_000)
        state = page.evaluate("() => guard.state")
        if state["done"]:
            return
        seen = state["question"]["id"]
        time.sleep(THINK_S)
        if seen == 3 and screenshot is not None:
            page.fill("#statement", "The robber is inside the kitchen")
            page.wait_for_function("() => guard.supervisorVersion >= guard.state.version")
            write_atomic(screenshot, bytes_writer(page.screenshot(full_page=True)))
            page.fill("#statement", "")
        before = page.evaluate("() => guard.latencies.length")
        page.click("#yes" if seen % 2 else "#no")
        page.wait_for_function(f"() => guard.latencies.length > {before} || guard.pending === null")


def run(quick: bool = False, figure: Path | None = None) -> dict:
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or "/usr/bin/chromium"
    steps, answers = (16, 5) if quick else (60, 25)
    with tempfile.TemporaryDirectory() as folder:
        metrics_path = Path(folder) / "run.json"
        proc, url = _start(metrics_path, steps)
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
                page = browser.new_page(viewport={"width": 1440, "height": 900})
                page.goto(url)
                _play(page, answers, figure)
                latencies = np.asarray(page.evaluate("() => guard.latencies"), dtype=float)
                browser.close()
            proc.communicate(timeout=steps + 60)
        finally:
            if proc.poll() is None:
                proc.kill()
        metrics = json.loads(metrics_path.read_text())
    pace = metrics["pace"]
    answered = [q for q in metrics["questions"] if q["answer"] is not None]
    return {
        "seed": SEED,
        "steps": metrics["steps"],
        "answers": len(latencies),
        "answers_in_metrics": len(answered),
        "click_to_frame_ms_median": round(float(np.median(latencies)), 1) if len(latencies) else None,
        "click_to_frame_ms_p95": round(float(np.percentile(latencies, 95)), 1) if len(latencies) else None,
        "click_to_frame_ms_max": round(float(latencies.max()), 1) if len(latencies) else None,
        "latency_target_ms": LATENCY_TARGET_MS,
        "realtime_factor": pace["realtime_factor"],
        "target_step_s": pace["target_step_s"],
        "mean_step_s": pace["mean_step_s"],
        "max_step_s": pace["max_step_s"],
        "max_late_s": pace["max_late_s"],
        "pace_error": pace["pace_error"],
        "pace_target": PACE_TARGET,
        "screenshot": None if figure is None else str(figure),
    }
