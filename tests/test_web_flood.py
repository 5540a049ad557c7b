"""The guard's page under hostile traffic, served for real (uvicorn on 127.0.0.1) in this process: a
statement before the page is open, a reply whose sender gave up, and 200 concurrent statements
during a live run; and the terminal's long lines and snapshot folders."""

from __future__ import annotations

import io
import json
import tempfile
import threading
import time
import urllib.error
import urllib.request
from collections import Counter
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.outputs.recording import OVERHEAD_SIZE
from sim.person.guard import Desk, GuardLoop, GuardSettings, Outcome, Reply, security_cameras

pytest.importorskip("uvicorn")
from sim.person.web.server import Hub, WebGuard, WebServer

KITCHEN = "The robber is inside the kitchen"


@pytest.fixture(scope="module")
def episode() -> Iterator[Episode]:
    settings = EpisodeSettings(steps=12, continue_after_capture=True, scheduler="uncertain")
    with Episode("fleming", settings, overhead_size=OVERHEAD_SIZE) as ep:
        yield ep


def post(server: WebServer, text: str) -> tuple[int, dict]:
    request = urllib.request.Request(
        f"http://127.0.0.1:{server.port}/answer?token={server.token}",
        data=json.dumps({"statement": text}).encode(),
        headers={"Content-Type": "application/json"},
        method="POST",
    )
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as err:
        return err.code, json.loads(err.read() or b"{}")


def test_a_statement_before_the_page_is_open_is_refused_at_once(episode: Episode) -> None:
    desk = Desk()
    with WebServer(Hub(security_cameras(episode.scene.layout), supervisor=False), desk) as server:
        started = time.perf_counter()
        status, reply = post(server, KITCHEN)
    assert status == 422 and "has not begun" in reply["message"]
    assert time.perf_counter() - started < 5  # not the 10 s wait and 503 of before


def test_a_reply_whose_sender_gave_up_is_dropped_not_settled() -> None:
    desk = Desk()
    desk.open()
    gave_up = desk.submit(Reply("web", statement=KITCHEN))
    kept = desk.submit(Reply("web", statement="The robber is near the fridge"))
    assert gave_up.cancel()  # the page was told the episode did not take it (503)
    taken = desk.take(0)
    assert taken is not None and taken[0].statement == "The robber is near the fridge" and taken[1] is kept
    assert not kept.cancel()  # taken: running, it can no longer be cancelled under the loop
    kept.set_result(Outcome(True, "heard", 1))  # settling it raises nothing (InvalidStateError before)
    assert desk.take(0) is None


@pytest.mark.slow
def test_two_hundred_concurrent_statements_in_a_live_run(episode: Episode) -> None:
    desk = Desk()
    hub = Hub(security_cameras(episode.scene.layout), supervisor=True)
    settings = GuardSettings(realtime_factor=0.5, answer_timeout_s=1.0, supervisor=True)  # 2 s a step
    loop = GuardLoop(episode, WebGuard(hub), desk, settings)
    flooded = threading.Event()
    texts = [KITCHEN, "The robber is not near the fridge", "The robber is inside the hallway"]
    replies: list[tuple[int, dict]] = []

    def flood(server: WebServer) -> None:  # the page's side; the loop runs in this test's thread
        while post(server, texts[0])[0] != 200:  # until the search has begun
            time.sleep(0.05)
        with ThreadPoolExecutor(32) as pool:
            replies.extend(pool.map(lambda i: post(server, texts[i % 3]), range(200)))
        flooded.set()

    with WebServer(hub, desk) as server:
        sender = threading.Thread(target=flood, args=(server,), daemon=True)
        sender.start()
        metrics = loop.run(5, stop=flooded.is_set).metrics()  # an InvalidStateError would show here
        sender.join(timeout=60)
    statuses = Counter(status for status, _ in replies)
    assert statuses == Counter({200: 200}), statuses  # none refused with 503, none lost
    told = metrics["statements"]
    period = episode.question_period
    seen = Counter((s["step"] // period, s["parsed"]["statement"]) for s in told)
    assert max(seen.values()) == 1  # each statement counted once in its question period
    assert len(told) + loop.repeated == 201 and len(told) <= 3 * len(texts)  # 12 steps: 3 periods
    assert sum("counted once" in reply["message"] for _, reply in replies) <= loop.repeated


@pytest.mark.slow
def test_the_terminal_cuts_a_long_line_and_leaves_no_snapshots(
    episode: Episode, monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    import argparse

    from sim.person.cli import open_guard

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    long = "The robber is near the " + "x" * 266_000
    stdin = io.StringIO(long + "\n" + "The robber is near the " + "y" * 150 + "\n")
    stdout = io.StringIO()
    args = argparse.Namespace(human="terminal")
    settings = GuardSettings(realtime_factor=20.0, answer_timeout_s=0.2, supervisor=False)
    with open_guard(args, episode, stdin, stdout, lambda: False) as (guard, desk):
        GuardLoop(episode, guard, desk, settings).run(5)
        time.sleep(0.2)  # the reader thread has read both lines
    said = stdout.getvalue()
    assert "a statement is at most 200 characters, not 266,023" in said
    assert max(len(line) for line in said.splitlines()) < 2000
    assert list(tmp_path.iterdir()) == []  # the guard-snapshots-* folder is gone
