"""`python -m benchmarks`: bad input is one line and exit status 2, never a traceback; it lists and runs the
benchmarks alone, and `tables` is the documents' command."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import benchmarks
from benchmarks import BENCHMARKS
from benchmarks.__main__ import main


@pytest.mark.parametrize(
    "args, expected",
    [
        (["cnn"], "needs --data"),
        (["cnn", "--data", "{tmp}/missing.npz"], "does not exist"),
        (["cnn", "--data", "{tmp}/garbage.npz"], "not a NumPy .npz archive"),
        (["decision_cnn"], "needs --data"),
        (["decision_cnn", "--data", "{tmp}/garbage.npz"], "not a NumPy .npz archive"),
        (["search", "--first-seed", "-1"], "--first-seed must be between 0 and 2**63 - 1"),
        (["search", "--schedulers", "psychic"], "unknown 'psychic'"),
        (["voi", "--first-seed", "3"], "takes no --first-seed"),
        (["voi", "--figure", "{tmp}/voi.png"], "takes no --figure"),
        (["belief", "--figure", "{tmp}/reliability.txt"], "--figure must name a .png file"),
        (["belief", "--figure", "{tmp}/missing/reliability.png"], "--figure: "),
        (["belief", "--figure", "{tmp}/folder.png"], "it is a folder"),
    ],
    ids=["cnn-without-data", "cnn-missing-data", "cnn-garbage-data", "decision-cnn-without-data",
         "decision-cnn-garbage-data", "negative-first-seed",
         "unknown-row", "option-it-does-not-take", "figure-it-does-not-draw", "figure-not-png",
         "figure-in-a-missing-folder", "figure-a-folder"],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(
    args: list[str], expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "garbage.npz").write_text("not an archive\n")
    (tmp_path / "folder.png").mkdir()
    assert main([a.format(tmp=tmp_path) for a in args]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1, err
    assert lines[0].startswith("python -m benchmarks: error: ") and expected in lines[0]


def _modules_defining_run() -> list[str]:
    """The modules of benchmarks/ with a function `run` at their top (read, not imported)."""
    folder = Path(benchmarks.__file__).parent
    return sorted(
        p.stem
        for p in folder.glob("*.py")
        if any(isinstance(n, ast.FunctionDef) and n.name == "run" for n in ast.parse(p.read_text()).body)
    )


def test_the_benchmark_list_is_the_modules_that_define_run() -> None:
    assert list(BENCHMARKS) == _modules_defining_run()
    assert "tables" not in BENCHMARKS and "protocol" not in BENCHMARKS  # a renderer and a module of rules


@pytest.mark.parametrize("name", ["protocol", "_timing", "__main__"])
def test_a_module_that_is_not_a_benchmark_is_unknown_in_one_line(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([name]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert (
        len(lines) == 1 and f"unknown benchmark {name!r}" in lines[0] and "tables [--check]" not in lines[0]
    )


def test_help_lists_the_benchmarks_and_the_tables_command(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert f"one of: {', '.join(BENCHMARKS)}; or tables [--check]" in out


def test_tables_is_the_documents_command_and_its_check_passes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["tables", "--check"]) == 0, capsys.readouterr().err
    assert capsys.readouterr() == ("", "")


@pytest.mark.slow
def test_the_belief_benchmark_draws_its_figure_only_where_told(tmp_path: Path) -> None:
    from benchmarks import belief

    shown = Path(benchmarks.__file__).parent.parent / "docs" / "reliability.png"
    before = shown.read_bytes()
    belief.run(quick=True)
    drawn = belief.run(quick=True, figure=tmp_path / "reliability.png")
    assert (tmp_path / "reliability.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert shown.read_bytes() == before  # the figure docs/ shows is another run's: left alone
    assert drawn["coverage"]  # the figures come back as before
