"""The answers benchmark's figures of one answer, against hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.answers import Recording, answer_figures, binary_entropy_bits
from estimation.queries import Query, QuerySet
from planning.questions.baselines import UncertainScheduler
from planning.questions.interface import Decision


def test_a_certain_answer_on_half_the_mass_moves_one_bit_and_was_worth_one() -> None:
    prior = np.full((2, 2), 0.25)
    p_yes = np.array([[1.0, 1.0], [0.0, 0.0]])  # 'the top row?', answered without error
    near = np.array([[True, False], [False, False]])  # the robber stands in the top-left cell
    figures = answer_figures(prior, p_yes, True, near)
    assert figures["bits"] == pytest.approx(1.0)  # the belief halved onto the top row: KL = log2 2
    assert figures["expected_bits"] == pytest.approx(1.0)  # H(1/2) - 0
    assert figures["near_gain"] == pytest.approx(0.5 - 0.25)


def test_a_noisy_answer_by_hand() -> None:
    prior = np.array([[0.5, 0.5]])
    p_yes = np.array([[0.9, 0.2]])  # P(yes) = 0.55
    near = np.array([[False, True]])
    figures = answer_figures(prior, p_yes, False, near)  # 'no': posterior 0.1 / 0.8 of 0.45
    posterior = np.array([0.05, 0.4]) / 0.45
    assert figures["bits"] == pytest.approx(float((posterior * np.log2(posterior / 0.5)).sum()))
    expected = binary_entropy_bits(np.array(0.55)) - 0.5 * (
        binary_entropy_bits(np.array(0.9)) + binary_entropy_bits(np.array(0.2))
    )
    assert figures["expected_bits"] == pytest.approx(float(expected))
    assert figures["near_gain"] == pytest.approx(0.4 / 0.45 - 0.5)
    assert float(binary_entropy_bits(np.array(0.5))) == pytest.approx(1.0)
    assert float(binary_entropy_bits(np.array(1.0))) == pytest.approx(0.0, abs=1e-12)
    assert not math.isnan(float(binary_entropy_bits(np.array(0.0))))


def test_recording_keeps_the_belief_and_the_decision_it_passes_on() -> None:
    maps = np.array([[[1.0, 0.0]], [[0.5, 0.5]]])
    queries = QuerySet.of([Query(f"q{i}", m, "near", f"s{i}") for i, m in enumerate(maps)])
    recording = Recording(UncertainScheduler(queries))
    recording.reset(np.random.default_rng(0))
    belief = np.array([[0.5, 0.5]])
    decision = recording.select(belief)
    assert isinstance(decision, Decision)
    assert recording.last is not None
    kept, passed = recording.last
    assert passed is decision and np.array_equal(kept, belief) and kept is not belief
