"""`python -m benchmarks`: bad input is one line and exit status 2, never a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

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
    ],
    ids=["cnn-without-data", "cnn-missing-data", "cnn-garbage-data", "decision-cnn-without-data",
         "decision-cnn-garbage-data", "negative-first-seed",
         "unknown-row", "option-it-does-not-take"],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(
    args: list[str], expected: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "garbage.npz").write_text("not an archive\n")
    assert main([a.format(tmp=tmp_path) for a in args]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1, err
    assert lines[0].startswith("python -m benchmarks: error: ") and expected in lines[0]
