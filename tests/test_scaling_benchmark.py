"""The scaling benchmark's break-even point and its 32-question subset, on hand-made cases."""

from __future__ import annotations

import math

import pytest

from benchmarks.__main__ import main as benchmarks_main
from benchmarks.scaling import break_even


def test_thebreak_even_interpolates_in_log_log() -> None:
    # exact grows as n^2 from 1 ms at 16, the CNN stays at 4 ms: equal where (n / 16)^2 = 4, n = 32
    exact = {n: (n / 16) ** 2 for n in (16, 32, 68)}
    assert break_even(exact, dict.fromkeys(exact, 4.0)) == pytest.approx(32.0)
    exact = {16: 1.0, 32: 2.0, 68: 8.0}  # the crossing between 32 and 68, where 2 (n / 32)^k = 5
    k = math.log(4.0) / math.log(68 / 32)
    assert break_even(exact, dict.fromkeys(exact, 5.0)) == pytest.approx(32 * 2.5 ** (1 / k), abs=0.1)
    assert "slower at every n" in str(break_even(exact, dict.fromkeys(exact, 0.5)))
    assert "faster at every n" in str(break_even(exact, dict.fromkeys(exact, 50.0)))


def test_the_32_question_subset_is_the_documented_one() -> None:
    from benchmarks._voi_kernels import fleming_decision

    d = fleming_decision("testbed", 32)
    relations = {(q.relation, q.subject) for q in d.queries}
    assert len(relations) == 32
    assert ("in front of", "Fridge") in relations and ("near", "Kitchen") in relations
    assert not any(rel in ("behind", "left of", "right of", "outside") for rel, _ in relations)


def test_only_the_voi_benchmark_takes_a_question_set(capsys: pytest.CaptureFixture[str]) -> None:
    assert benchmarks_main(["motion", "--questions", "testbed"]) == 2
    assert "takes no --questions" in capsys.readouterr().err
