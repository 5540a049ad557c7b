"""The README stays true: its two set-up commands are there and its frame-rendering snippet runs."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"


def _blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README.read_text(), flags=re.S)


def test_setup_commands_install_then_run_main_job_and_tests() -> None:
    commands = [line for block in _blocks("bash") for line in block.splitlines() if "pip install" in line]
    assert any("pip install -e ." in c and "python -m sim.run --scene fleming" in c for c in commands)
    tests = [c for c in commands if "python -m pytest" in c]
    assert any('pip install -e ".[test,ray]"' in c for c in tests)  # the sweep tests run a real local Ray
    ci = (README.parent / ".ci" / "run").read_text()
    assert 'pip install --quiet -e ".[test,ray]"' in ci and "python -m pytest" in ci


def test_render_snippet_writes_a_frame(tmp_path: Path) -> None:
    (snippet,) = [b for b in _blocks("python") if "world.render" in b]
    env = {**os.environ, "PYTHONPATH": str(README.parent)}
    subprocess.run([sys.executable, "-c", snippet], cwd=tmp_path, env=env, check=True, timeout=120)
    assert (tmp_path / "frame.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_environment_snippets_run(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(README.parent)}
    snippets = [b for b in _blocks("python") if "gymnasium.make" in b or "episode.run(seed)" in b]
    assert len(snippets) == 2
    # the episode loop as written, with shorter episodes (its searches take 100 steps at most)
    snippets = [re.sub(r"EpisodeSettings\(steps=\d+\)", "EpisodeSettings(steps=8)", b) for b in snippets]
    assert sum("EpisodeSettings(steps=8)" in b for b in snippets) == 1
    for snippet in snippets:
        done = subprocess.run(
            [sys.executable, "-c", snippet],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr
        assert done.stdout.strip()


def test_measured_tables_match_their_json() -> None:
    from benchmarks.tables import render

    text = README.read_text()
    assert render(text) == text, "a README table differs from its JSON: run python -m benchmarks.tables"
    start = text.index("<!-- table:search -->")
    row = text.index("| oracle", start)
    edited = text[:row] + text[row:].replace("| oracle", "| oracle (edited by hand)", 1)
    assert render(edited) == text  # a figure edited by hand is put back from the JSON
