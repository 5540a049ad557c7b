"""`python -m sim.run --human terminal`: a person answers on the terminal; and the person's options
refuse nonsense in one line."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from sim.run import main

ROOT = Path(__file__).resolve().parent.parent


def run_cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "sim.run", *args]
    return subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


@pytest.mark.slow
def test_a_person_answers_on_the_terminal(tmp_path: Path) -> None:
    metrics = tmp_path / "run.json"
    command = [
        sys.executable, "-m", "sim.run", "--scene", "fleming", "--human", "terminal", "--seed", "5",
        "--steps", "30", "--continue-after-capture", "--realtime-factor", "4", "--answer-timeout", "3",
        "--metrics", str(metrics),
    ]  # fmt: skip
    proc = subprocess.Popen(
        command, cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert proc.stdin is not None and proc.stdout is not None
    said: list[str] = []
    try:
        for line in proc.stdout:
            said.append(line)
            if line.startswith("step 0: Is the robber"):
                break
        snapshot = Path(said[-1].split("cameras: ")[1].strip())
        assert snapshot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        proc.stdin.write("y\nThe robber's in the study!\nthe robber is under the stairs\n")
        proc.stdin.flush()
        refused = next(line for line in proc.stdout if "nearest known statements" in line)
        assert refused.split("nearest known statements: ")[1].count("'The robber is ") == 3  # not all 68
        out, err = proc.communicate(timeout=120)  # closes stdin: the person goes, the search goes on
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert any("The cop learns how far to trust your answers" in line for line in said)  # by default
    assert "page" not in "".join(said) + refused + out  # the terminal has no page to speak of
    data = json.loads(metrics.read_text())
    first, *rest = data["questions"]
    assert first["answer"] is True and first["source"] == "terminal" and first["answer_step"] >= 1
    assert rest and all(q["answer"] is None and q["timed_out"] for q in rest[:-1])
    (told,) = data["statements"]
    assert told["source"] == "terminal" and told["parsed"]["subject"] == "Study"
    assert data["steps"] == 30 and data["pace"]["target_step_s"] == 0.25


@pytest.mark.parametrize(
    "args",
    [
        ("--human", "someone"),
        ("--human", "web", "--realtime-factor", "0"),
        ("--human", "web", "--realtime-factor", "nan"),
        ("--human", "terminal", "--answer-timeout", "-1"),
        ("--human", "web", "--port", "70000"),
        ("--port", "8000"),
        ("--human", "terminal", "--view", "supervisor"),
    ],
    ids=["unknown-human", "zero-factor", "nan-factor", "negative-timeout", "bad-port", "port-without-web",
         "view-without-web"],
)  # fmt: skip
def test_nonsense_person_options_get_one_line(
    args: tuple[str, ...], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["--scene", "fleming", *args]) == 2  # the command in this process
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


@pytest.mark.slow
def test_a_port_in_use_gets_one_line() -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        result = run_cli("--scene", "fleming", "--human", "web", "--port", str(busy.getsockname()[1]))
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "port" in result.stderr
    assert "Traceback" not in result.stderr
