"""A person plays the guard in a real headless Chromium (Playwright): the page shows the question and
the security cameras, a click on Yes updates the belief as the simulated human's yes would, a free
statement is parsed, a question times out, and requests without the token are refused."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from benchmarks._web_run import start_web_run
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.outputs.video import read_video_info
from tests.replay import replay

if TYPE_CHECKING:
    from playwright.sync_api import Browser

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
pytestmark = pytest.mark.skipif(
    not Path(CHROMIUM).exists(), reason="needs Debian's chromium (.ci/run installs it)"
)
playwright = pytest.importorskip("playwright.sync_api")

STEPS = 400  # 100 s at 4x: the test ends the run with Ctrl-C, never races its last step


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with playwright.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield chromium
        chromium.close()


def start_run(tmp_path: Path, *extra: str) -> tuple[subprocess.Popen, str]:
    """`python -m sim.run --human web` in real time (4x); returns the process and its page address."""
    return start_web_run(
        "--seed", "5", "--steps", str(STEPS), "--continue-after-capture", "--realtime-factor", "4",
        "--answer-timeout", "4", "--metrics", str(tmp_path / "run.json"),
        "--video", str(tmp_path / "run.mp4"),
        *extra,
    )  # fmt: skip


def status_of(url: str, body: bytes | None = None, headers: dict | None = None) -> int:
    request = urllib.request.Request(url, data=body, headers=headers or {}, method="POST" if body else "GET")
    try:
        with urllib.request.urlopen(request, timeout=10) as response:
            return response.status
    except urllib.error.HTTPError as err:
        return err.code


def check_refusals(url: str) -> None:
    base, token = url.split("/?")[0], url.split("token=")[1].split("&")[0]
    assert status_of(base + "/") == 403  # no token
    assert status_of(base + "/?token=" + "x" * len(token)) == 403
    assert status_of(base + f"/frames/security_kitchen.jpg?token={token}") == 200
    assert status_of(base + "/frames/security_kitchen.jpg") == 403
    assert status_of(base + f"/frames/cop_camera.jpg?token={token}") == 404  # only the guard's frames
    assert status_of(base + f"/run.json?token={token}") == 404
    json_headers = {"Content-Type": "application/json"}
    statement = json.dumps({"statement": "The robber is inside the study"}).encode()
    evil = {**json_headers, "Origin": "http://example.com"}
    assert status_of(base + f"/answer?token={token}", statement, evil) == 403
    big = json.dumps({"statement": "The robber is inside the study" + " " * 2000}).encode()
    assert status_of(base + f"/answer?token={token}", big, json_headers) == 413
    assert status_of(base + f"/answer?token={token}", b'{"question": 1}', json_headers) == 400
    assert status_of(base + "/answer", statement, json_headers) == 403


def test_a_person_plays_the_guard_in_a_real_browser(browser: Browser, tmp_path: Path) -> None:
    proc, url = start_run(tmp_path, "--view", "supervisor")
    try:
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(url)
        page.wait_for_function("() => guard.state && guard.state.question && guard.frameVersion > 0")
        question = page.evaluate("() => guard.state.question")
        assert page.inner_text("#question") == question["text"]
        # the known statements are suggested as the person types; the page says the cop learns the trust
        assert page.get_attribute("#statement", "list") == "known"
        assert page.evaluate("() => document.querySelectorAll('#known option').length") == 68
        assert "learns how far to trust your answers" in page.inner_text("#trust-note")
        assert page.locator("figure.asked").get_attribute("data-camera") == question["camera"]
        cameras = "[...document.querySelectorAll('#cameras img')]"
        assert page.evaluate(f"() => {cameras}.length") == 6
        page.wait_for_function(f"() => {cameras}.every(i => i.complete && i.naturalWidth === 320)")
        page.click("#yes")
        page.wait_for_function("() => guard.latencies.length === 1")  # the overhead belief frame came back
        assert "yes" in page.inner_text("#said")
        answered = page.evaluate("() => guard.state.steps_run")
        page.wait_for_function(
            f"() => guard.state.steps_run > {answered}"
        )  # one reply per step, for the oracle
        page.fill("#statement", "the robber isn't in the Kitchen.")
        page.click("#tell button")
        page.wait_for_function("() => document.getElementById('told').textContent.startsWith('heard')")
        page.fill("#statement", "The robber is on the roof")
        page.click("#tell button")
        page.wait_for_function("() => document.getElementById('told').classList.contains('error')")
        told = page.inner_text("#told")  # the three nearest known statements, not all 68
        assert told.split("nearest known statements: ")[1].count("'The robber is ") == 3 and len(told) < 400
        page.wait_for_function("() => guard.state.question && guard.state.question.id === 2")
        page.wait_for_function("() => !guard.state.question || guard.state.question.id !== 2", timeout=30_000)
        guard_page = browser.new_page()  # the guard's own view: the cameras, no belief
        guard_page.goto(url.replace("&view=supervisor", ""))
        guard_page.wait_for_function("() => guard.frameVersion > 0")
        assert not guard_page.locator("#supervisor").is_visible()
        assert browser.new_page().goto(url.split("?")[0]).status == 403
        check_refusals(url)
        steps = guard_page.evaluate("() => guard.state.steps_run")
        guard_page.wait_for_function(f"() => guard.state.steps_run > {steps}")  # the search goes on
        page.close()  # the person leaves, and a Ctrl-C still finishes the files
        guard_page.close()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    metrics = json.loads((tmp_path / "run.json").read_text())
    first, second = metrics["questions"][:2]
    assert first["answer"] is True and first["source"] == "web" and first["latency_s"] > 0.0
    assert second["answer"] is None and second["timed_out"] and not second["cant_tell"]
    (told,) = metrics["statements"]
    assert told["parsed"]["subject"] == "Kitchen" and told["parsed"]["positive"] is False
    assert metrics["pace"]["realtime_factor"] == 4.0 and metrics["human"] == "web"
    assert read_video_info(tmp_path / "run.mp4")[0] == metrics["steps"]
    # the oracle: the same seed offline, the replies given as the simulated human's answers (the filter
    # learning the guard's reliability, as it does by default with a person)
    settings = EpisodeSettings(steps=STEPS, continue_after_capture=True, learn_guard=True)
    with Episode("fleming", settings) as episode:
        again = replay(episode, metrics)
    assert again["entropy"] == metrics["entropy"] and again["map_error_m"] == metrics["map_error_m"]


@pytest.mark.slow
def test_the_web_benchmark_takes_its_screenshot_only_where_told(tmp_path: Path) -> None:
    from benchmarks import web

    shown = Path(__file__).resolve().parent.parent / "docs" / "web_page.png"
    before = shown.read_bytes()
    figures = web.run(quick=True, figure=tmp_path / "page.png")
    assert (tmp_path / "page.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert figures["screenshot"] == str(tmp_path / "page.png") and figures["answers"] == 5
    assert shown.read_bytes() == before  # the page docs/ shows is another run's: left alone
    assert [p.name for p in tmp_path.iterdir()] == ["page.png"]  # no part file left
