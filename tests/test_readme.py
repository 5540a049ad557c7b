"""The README stays one true page: its two set-up commands are there (and CI runs the second), it fits
200 lines of 110 characters, its one table is the generated search table, its links lead to pages that
exist; and the snippets of docs/usage.md, where its other parts moved, run."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
USAGE = ROOT / "docs" / "usage.md"


def _blocks(language: str, page: Path = README) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", page.read_text(), flags=re.S)


def _commands(page: Path = README) -> list[str]:
    """The shell commands of a page's bash blocks, a line continued by a backslash joined to the next."""
    joined = [re.sub(r"\\\n\s*", "", block) for block in _blocks("bash", page)]
    return [line for block in joined for line in block.splitlines() if line.strip()]


def test_setup_commands_install_then_run_main_job_and_tests() -> None:
    commands = [c for c in _commands() if "pip install" in c]
    assert any(
        c.startswith("python3 -m venv .venv")
        and "pip install -e . &&" in c
        and "python -m sim.run --scene fleming" in c
        for c in commands
    )
    tests = [c for c in commands if "python -m pytest" in c]
    assert any('pip install -e ".[test,ray]"' in c for c in tests)  # the sweep tests run a real local Ray
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install --quiet -e ".[test,ray]"' in ci and "python -m pytest" in ci
    assert 'pip install --quiet -e ".[docs]"' in ci and "mkdocs build --strict" in ci  # the docs as a site


def test_the_command_join_would_see_a_continued_line() -> None:
    page = "```bash\npip install -e . && \\\n    python -m sim.run --scene fleming\n```\n"
    assert re.sub(r"\\\n\s*", "", re.findall(r"```bash\n(.*?)```", page, flags=re.S)[0]).startswith(
        "pip install -e . && python -m sim.run"
    )


def test_the_readme_is_one_page() -> None:
    lines = README.read_text().splitlines()
    assert len(lines) <= 200
    long = [(n, len(line)) for n, line in enumerate(lines, 1) if len(line) > 110]
    assert not long, f"lines over 110 characters: {long}"
    tables = [n for n, line in enumerate(lines) if line.startswith("|---")]
    assert len(tables) == 1  # one results table ...
    assert "<!-- table:search -->" in README.read_text()  # ... the generated search table


def test_the_readme_says_on_what_runs_its_table_was_measured() -> None:
    text = " ".join(README.read_text().split())
    start, end = text.index("<!-- text:search-runs -->"), text.index("<!-- /text:search-runs -->")
    runs = text[start:end]
    assert re.search(r"on seeds \d+-\d+, \d+ episodes a row", runs) and re.search(
        r"at most \d+ decision steps", runs
    )


def test_the_readme_links_lead_to_pages_and_plots_that_exist() -> None:
    targets = re.findall(r"\]\(([^)#\s]+)", README.read_text())
    assert any(t.startswith("docs/") and t.endswith(".md") for t in targets)
    missing = [t for t in targets if not t.startswith("http") and not (ROOT / t).exists()]
    assert not missing, f"README links to {missing}"


@pytest.mark.slow
def test_render_snippet_writes_a_frame(tmp_path: Path) -> None:
    (snippet,) = [b for b in _blocks("python", USAGE) if "world.render" in b]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    subprocess.run([sys.executable, "-c", snippet], cwd=tmp_path, env=env, check=True, timeout=120)
    assert (tmp_path / "frame.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_environment_snippets_run(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    snippets = [b for b in _blocks("python", USAGE) if "gymnasium.make" in b or "episode.run(seed)" in b]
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


def test_the_option_reference_names_every_option_of_the_main_command() -> None:
    from sim.run import build_parser

    options = {o for action in build_parser()._actions for o in action.option_strings if o.startswith("--")}
    options.discard("--help")
    listed = set(re.findall(r"^\| `(--[a-z-]+)", USAGE.read_text(), flags=re.M))
    assert listed == options, f"in --help only: {options - listed}; on the page only: {listed - options}"
