"""Soft sensing: softmax models, the 16 questions, the human model, the parser and the kitchen scenario."""

from __future__ import annotations

import numpy as np
import pytest

from estimation.belief import Belief, gaussian_mixture_prior
from estimation.grid import Grid
from estimation.motion import motion_model
from estimation.phrases import nearest
from estimation.semantic import (
    Dictionary,
    HumanErrorModel,
    SimulatedHuman,
    Softmax,
    Statement,
    UnknownStatement,
    class_probabilities,
    inside_probability,
    near_probability,
    statement_of,
)
from world.layout import Footprint
from world.scenes import load_scene


@pytest.fixture(scope="module")
def dictionary() -> Dictionary:
    layout = load_scene("fleming").layout
    return Dictionary(layout, Grid.for_layout(layout))


def test_softmax_classes_sum_to_one_and_match_the_formulation() -> None:
    box = Footprint(center=(0.0, 0.0), half_size=(0.5, 0.3), yaw=0.4)
    rng = np.random.default_rng(0)
    points = rng.uniform(-3, 3, size=(200, 2))
    inside, near, outside = class_probabilities(box, points)
    assert np.allclose(inside + near + outside, 1.0)
    # By hand for one point: logits 0, 10 t_i, 11 t_i - 1 over the 4 faces.
    normals, offsets = box.faces()
    t = normals @ points[0] - offsets
    logits = np.concatenate([[0.0], 10 * t, 11 * t - 1])
    p = np.exp(logits - logits.max())
    p /= p.sum()
    assert inside[0] == pytest.approx(p[0])
    assert near[0] == pytest.approx(p[1:5].sum())
    # Deep inside -> inside; far away -> outside; near / outside boundary about 1 m out.
    axis = np.array([[0.0, 0.0], [0.0, 1.5 + 1.0], [0.0, 7.0]])
    inside, near, outside = class_probabilities(Footprint((0.0, 0.0), (2.0, 1.5)), axis, Softmax())
    assert inside[0] > 0.99
    assert near[1] == pytest.approx(outside[1], rel=0.01)
    assert outside[2] > 0.98


def test_near_is_soft_and_inside_is_sharp(dictionary: Dictionary) -> None:
    table = dictionary.layout.landmark("Dining Table").footprint
    normals, offsets = table.faces()
    centre = np.asarray(table.center)
    at = lambda d: centre + normals[0] * (offsets[0] - normals[0] @ centre + d)  # noqa: E731
    peak = max(float(near_probability(table, at(d))) for d in np.linspace(0.3, 1.0, 15))
    assert 0.55 < peak < 0.7  # FLEMING.md: peaks near 0.63 about 0.5-0.8 m from the edge
    assert 0.2 < float(near_probability(table, at(2.0))) < 0.4  # still soft at 2 m
    kitchen = dictionary.layout.room("Kitchen").footprint
    assert float(inside_probability(kitchen, np.array([-5.0, 2.5]))) > 0.99
    assert float(inside_probability(kitchen, np.array([-5.0, 0.5]))) < 0.01


def test_the_sixteen_questions(dictionary: Dictionary) -> None:
    queries = dictionary.query_set()
    assert len(queries) == 16
    assert queries.p_yes.shape == (16, 72, 136)
    assert "Is the robber near the dining table?" in queries.texts
    assert "Is the robber inside the kitchen?" in queries.texts
    assert sum(q.relation == "near" for q in queries) == 10
    assert sum(q.relation == "inside" for q in queries) == 6
    human = HumanErrorModel()
    assert queries.p_yes.min() >= human.false_alarm_rate - 1e-12
    assert queries.p_yes.max() <= human.hit_rate + 1e-12


def test_human_error_model() -> None:
    model = HumanErrorModel(hit_rate=0.9, false_alarm_rate=0.2)
    assert np.allclose(model.p_yes(np.array([0.0, 0.5, 1.0])), [0.2, 0.55, 0.9])
    assert HumanErrorModel(hit_rate=1.0, false_alarm_rate=0.1).p_yes(0.5) == pytest.approx(0.1 + 0.9 * 0.5)
    with pytest.raises(ValueError):
        HumanErrorModel(hit_rate=1.2)


def test_parser_round_trips_every_question(dictionary: Dictionary) -> None:
    for query in dictionary.query_set():
        for answer in (True, False):
            statement = statement_of(query, answer)
            parsed = dictionary.parse(statement.text)
            assert parsed == statement
            assert np.array_equal(dictionary.likelihood(statement.text), query.likelihood(answer))
        assert dictionary.parse_question(query.text) == (query.relation, query.subject)
    assert dictionary.parse("the robber is NOT inside the Billiard  Room.").positive is False
    assert statement_of(dictionary.query_set()[0], True).text.startswith("The robber is near the ")


@pytest.mark.parametrize(
    "sentence",
    ["The robber is near the piano", "The robber is inside the dining table", "Where is the robber?", ""],
)
def test_parser_rejects_statements_outside_the_dictionary(dictionary: Dictionary, sentence: str) -> None:
    with pytest.raises(UnknownStatement):
        dictionary.parse(sentence)


@pytest.mark.parametrize(
    ("sentence", "relation", "subject", "positive"),
    [
        ("The robber is in the hallway", "inside", "Hallway", True),
        ("robber left of the desk", "left of", "Desk", True),
        ("The robber's by the Fridge.", "near", "Fridge", True),
        ("the robber isn\u2019t next to the checkers table!", "near", "Checkers Table", False),
        ("ROBBER BESIDE THE MARS POSTER", "near", "Mars Poster", True),
        ("The robber is not in the dining room", "inside", "Dining Room", False),
        ("he is to the right of the fern", "right of", "Fern", True),
        ("The robber is in front of the bookcase", "in front of", "Bookcase", True),  # not 'in'
        ("in the billiard room", "inside", "Billiard Room", True),
        ("The robber is outside of the kitchen", "outside", "Kitchen", True),
    ],
)
def test_the_words_people_use_map_to_the_dictionary(
    dictionary: Dictionary, sentence: str, relation: str, subject: str, positive: bool
) -> None:
    assert dictionary.parse(sentence) == Statement(relation, subject, positive)


@pytest.mark.parametrize(
    ("sentence", "first"),
    [
        ("The robber is near the sofa", "near"),
        ("the robber is near the fridg", "The robber is near the fridge"),
        ("robber in the halway", "The robber is inside the hallway"),
        ("The robber is inside the dining table", "the dining table"),
    ],
)
def test_an_unknown_statement_gets_the_three_nearest_known_ones(
    dictionary: Dictionary, sentence: str, first: str
) -> None:
    with pytest.raises(UnknownStatement) as refused:
        dictionary.parse(sentence)
    message = str(refused.value)
    suggested = message.split("the nearest known statements: ")[1]
    offered = [part.split("'")[0] for part in suggested.split("'The robber is ")[1:]]
    assert len(offered) == 3 and len(message) < 400, message  # not the 68 known statements
    assert first in suggested.split(";")[0], message
    assert nearest(sentence, dictionary.sentences()) == [f"The robber is {o}" for o in offered]


def test_simulated_human_answers_from_the_true_position(dictionary: Dictionary) -> None:
    queries = dictionary.query_set()
    kitchen = queries[queries.index("Is the robber inside the kitchen?")]
    human = SimulatedHuman(dictionary, np.random.default_rng(0))
    answers = [human.answer(kitchen, (-5.0, 2.5)) for _ in range(2000)]
    assert np.mean(answers) == pytest.approx(0.95, abs=0.02)
    answers = [human.answer(kitchen, (-5.0, -0.2)) for _ in range(2000)]
    assert np.mean(answers) == pytest.approx(0.1, abs=0.02)
    first = SimulatedHuman(dictionary, np.random.default_rng(5))
    second = SimulatedHuman(dictionary, np.random.default_rng(5))
    spot = (-8.3, -1.4)  # beside the dining table: a soft answer
    assert [first.answer(q, spot) for q in queries] == [second.answer(q, spot) for q in queries]
    perfect = SimulatedHuman(dictionary, np.random.default_rng(1), HumanErrorModel(1.0, 0.0))  # a mismatch
    assert perfect.probability_yes(kitchen, (-5.0, 2.5)) > 0.99


def test_three_yes_answers_put_the_robber_in_the_kitchen(dictionary: Dictionary) -> None:
    grid = dictionary.grid
    queries = dictionary.query_set()
    kitchen = queries[queries.index("Is the robber inside the kitchen?")]
    human = SimulatedHuman(dictionary, np.random.default_rng(7))
    robber = (-5.5, 2.6)  # parked in the kitchen
    belief = Belief.start(grid, motion_model(grid), gaussian_mixture_prior(grid, grid.layout.prior or ()))
    answers = []
    while sum(answers) < 3:
        belief = belief.predict(5)  # one question every n_q = 5 steps
        answers.append(human.answer(kitchen, robber))
        belief = belief.update(kitchen.likelihood(answers[-1]))
    assert len(answers) <= 6
    assert belief.room_mass()["Kitchen"] > 0.9
