"""The testbed's 68 questions: the fronts and the list in the scene file, each relation's softmax model
against its formula, the parser, and the commands' --questions."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from estimation.grid import Grid
from estimation.semantic import (
    Dictionary,
    Softmax,
    UnknownStatement,
    class_probabilities,
    side_probability,
    statement_of,
)
from sim.environments.settings import EpisodeSettings
from sim.evaluate import main as evaluate_main
from sim.sweeps.runner import episode
from world.errors import SceneError
from world.layout import DIRECTIONS, Footprint, Layout
from world.scenes import Scene, load_scene_file

OBJECT_RELATIONS = ("near", "behind", "in front of", "left of", "right of")
ROOM_RELATIONS = ("inside", "near", "outside")


@pytest.fixture(scope="module")
def testbed(scene: Scene, grid: Grid) -> Dictionary:
    return Dictionary(scene.layout, grid, questions="testbed")


def test_the_scene_lists_68_questions_five_per_landmark_three_per_room(scene: Scene) -> None:
    layout = scene.layout
    questions = layout.question_set("testbed")
    assert len(questions) == 68 == 5 * len(layout.landmarks) + 3 * len(layout.rooms)
    for lm in layout.landmarks:
        assert [q.relation for q in questions if q.subject == lm.name] == list(OBJECT_RELATIONS)
    for room in layout.rooms:
        assert [q.relation for q in questions if q.subject == room.name] == list(ROOM_RELATIONS)
    assert layout.question_set("paper") == layout.questions and len(layout.questions) == 16
    with pytest.raises(KeyError, match="no question set 'tiny'"):
        layout.question_set("tiny")


def test_each_front_is_the_face_its_site_marks(scene: Scene) -> None:
    """Fleming's landmarks face out of their geom's +x axis (posters and shelves into their room, the
    fridge out of its corner): the front_* sites sit on those faces."""
    fronts = {lm.name: lm.front for lm in scene.layout.landmarks}
    assert fronts == dict.fromkeys(fronts, 0)
    fridge = next(lm for lm in scene.layout.landmarks if lm.name == "Fridge")
    normal = fridge.footprint.faces()[0][fridge.front]
    assert normal == pytest.approx([math.sqrt(0.5), -math.sqrt(0.5)])  # south-east, into the kitchen


def _classes_by_hand(footprint: Footprint, point: np.ndarray, s: Softmax) -> list[float]:
    """The nine class probabilities at one point, one logit at a time: inside 0, per face
    s_n t_i and s_o t_i - b, with t_i = n_i . x - d_i."""
    normals, offsets = footprint.faces()
    t = [float(normals[i] @ point - offsets[i]) for i in range(4)]
    logits = [0.0] + [s.s_near * ti for ti in t] + [s.s_outside * ti - s.bias for ti in t]
    peak = max(logits)
    weights = [math.exp(v - peak) for v in logits]
    return [w / sum(weights) for w in weights]


def test_every_relation_follows_its_stated_formula(testbed: Dictionary, scene: Scene) -> None:
    s = testbed.softmax
    rng = np.random.default_rng(7)
    points = rng.uniform((-9.5, -3.33), (4.0, 3.68), size=(40, 2))
    for relation, subject in testbed.subjects:
        got = testbed.truth(relation, subject, points)
        for point, value in zip(points, got, strict=True):
            if subject in {lm.name for lm in scene.layout.landmarks}:
                lm = scene.layout.landmark(subject)
                c = _classes_by_hand(lm.footprint, point, s)
                assert lm.front is not None
                if relation == "near":
                    want = c[0] + sum(c[1:5])
                else:  # in front of: the front face; left of: the next face counter-clockwise; ...
                    want = c[1 + (lm.front + DIRECTIONS.index(relation)) % 4]
            else:
                c = _classes_by_hand(scene.layout.room(subject).footprint, point, s)
                want = {"inside": c[0], "near": sum(c[1:5]), "outside": sum(c[5:9])}[relation]
            assert value == pytest.approx(want, rel=1e-9, abs=1e-12), (relation, subject, point)


def test_the_sides_partition_near_and_the_room_classes_sum_to_one(testbed: Dictionary, grid: Grid) -> None:
    xy = grid.centres()
    for lm in testbed.layout.landmarks:
        sides = sum(testbed.truth(rel, lm.name, xy) for rel in DIRECTIONS)
        inside = class_probabilities(lm.footprint, xy, testbed.softmax)[0]
        assert np.allclose(testbed.truth("near", lm.name, xy), sides + inside)
    for room in testbed.layout.rooms:
        total = sum(testbed.truth(rel, room.name, xy) for rel in ROOM_RELATIONS)
        assert np.allclose(total, 1.0)


def test_directions_by_hand_on_a_box_facing_east() -> None:
    """A 1 m x 1 m box at the origin facing +x: 'in front of' is east, 'left of' (its own left) north,
    'behind' west, 'right of' south; 0.5 m from a face the near subclass of that face holds
    e^5 / (1 + e^5 + e^4.5) of the mass (the other faces' logits are far below)."""
    box = Footprint(center=(0.0, 0.0), half_size=(0.5, 0.5))
    east, north, west, south = (1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)
    for face, point in enumerate((east, north, west, south)):
        p = side_probability(box, face, np.array(point))
        assert float(p) == pytest.approx(math.exp(5) / (1 + math.exp(5) + math.exp(4.5)), rel=1e-3)
        other = side_probability(box, face + 2, np.array(point))  # the opposite side
        assert float(other) < 1e-6


def test_left_is_the_landmarks_own_left(testbed: Dictionary, scene: Scene) -> None:
    desk = scene.layout.landmark("Desk")  # faces east: its own left is north
    (cx, cy), (_, hy) = desk.footprint.center, desk.footprint.half_size
    north = np.array([cx, cy + hy + 0.4])
    assert testbed.truth("left of", "Desk", north) > 0.5 > testbed.truth("right of", "Desk", north)
    east = np.array([cx + desk.footprint.half_size[0] + 0.4, cy])
    assert testbed.truth("in front of", "Desk", east) > 0.5 > testbed.truth("behind", "Desk", east)


def test_statements_of_every_relation_parse_into_the_same_models(testbed: Dictionary, grid: Grid) -> None:
    queries = testbed.query_set()
    assert len(queries) == 68 and len(set(queries.texts)) == 68
    for query in queries:
        assert testbed.parse_question(query.text) == (query.relation, query.subject)
        for answer in (True, False):
            statement = statement_of(query, answer)
            assert testbed.parse(statement.text) == statement
            assert np.array_equal(testbed.likelihood(statement.text), query.likelihood(answer))
    said = testbed.parse("the robber is NOT to the left of the Dining  Table.")
    assert (said.relation, said.subject, said.positive) == ("left of", "Dining Table", False)
    assert testbed.parse("The robber is outside the kitchen").relation == "outside"
    # the paper's dictionary asks 16 questions but understands every statement the scene has a model for
    paper = Dictionary(testbed.layout, grid)
    assert np.array_equal(
        paper.likelihood("The robber is behind the fridge"),
        testbed.likelihood("The robber is behind the fridge"),
    )
    for sentence in (
        "The robber is behind the kitchen",
        "The robber is outside the fern",
        "The robber is under the desk",
    ):
        with pytest.raises(UnknownStatement):
            testbed.parse(sentence)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            'name="front_desk" class="region" pos="-5.1950 -2.0000',
            'name="front_desk" class="region" pos="-5.5 -1.0',
            "must lie on a face",
        ),
        ('<site name="front_fern"', '<site name="front_sofa"', "names no landmark"),
        ('<site name="front_fern"', '<site name="notes_fern"', "needs the landmark's front"),
        ("outside room_study;", "behind room_study;", "'behind room_study' must be"),
    ],
    ids=["front-off-the-face", "front-of-nothing", "direction-without-front", "direction-of-a-room"],
)
def test_bad_fronts_and_relations_are_refused_with_the_file_named(
    scene_variant, old: str, new: str, message: str
) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant(old, new)
    with pytest.raises(SceneError, match=message) as err:
        load_scene_file(path)
    assert str(path) in str(err.value)


def test_a_scene_without_fronts_keeps_the_paper_questions(scene_variant) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant('<text name="questions_testbed"', '<text name="notes_testbed"')
    layout: Layout = load_scene_file(path).layout
    assert [name for name, _ in layout.question_sets] == ["paper"]


def test_an_episode_asks_the_68_and_a_16_question_checkpoint_is_refused(
    capsys: pytest.CaptureFixture[str],
) -> None:
    capsys.readouterr()
    from sim.environments.scenarios import SCENARIOS

    sixteen = str(SCENARIOS["fleming"].model_for(1))
    assert (
        evaluate_main(["--questions", "testbed", "--horizon", "1", "--trials", "1", "--model", sixteen]) == 2
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another question list (16 questions, not these 68" in err[0]
    env = episode(
        EpisodeSettings(steps=1, scheduler="none", voi_depth=1, questions="testbed")
    )  # the one above
    assert (
        len(env.queries) == 68
        and env.queries.texts == Dictionary(env.scene.layout, env.grid, questions="testbed").query_set().texts
    )
    env.reset(0)
    assert env.hear_statement("The robber is not behind the fridge", "test").relation == "behind"


@pytest.mark.slow
def test_the_default_set_is_the_68_and_a_network_asks_the_set_it_was_trained_on(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Fleming's default question set is the testbed's (the default scheduler catches sooner with it);
    a network scheduler left to the default asks the set of its checkpoint (the shipped ones: the 16);
    a named set is asked as named, and a checkpoint of the other set is refused in one line."""
    from planning.errors import ModelError
    from sim.environments.episode import Episode
    from sim.environments.scenarios import SCENARIOS

    cases = [({}, "testbed", 68), ({"scheduler": "uncertain"}, "testbed", 68)]
    cases += [
        ({"scheduler": "cnn", "voi_depth": 1}, "paper", 16),
        ({"scheduler": "cnn-decision"}, "paper", 16),
    ]
    cases += [({"questions": "paper"}, "paper", 16)]
    for settings, name, n in cases:
        with Episode("fleming", EpisodeSettings(steps=1, **settings)) as env:
            assert (env.question_set, len(env.queries)) == (name, n), settings
    for depth in (1, 2):  # the shipped 68-question networks, for the set named
        settings = EpisodeSettings(steps=1, scheduler="cnn", voi_depth=depth, questions="testbed")
        with Episode("fleming", settings) as env:
            env.reset(0)
            assert len(env.queries) == 68 and env.scheduler.select(env.belief.p) is not None
    sixteen = str(SCENARIOS["fleming"].model_for(3))
    with pytest.raises(ModelError, match="16 questions, not these 68"):
        Episode("fleming", EpisodeSettings(steps=1, scheduler="cnn", questions="testbed", model=sixteen))
    with pytest.raises(
        SceneError,
        match=r"testbed questions for depth 3 \(depths: 1, 2\); give --model, or --questions paper",
    ):
        Episode("fleming", EpisodeSettings(steps=1, scheduler="cnn", questions="testbed"))
    with Episode("fleming", EpisodeSettings(steps=1, questions="testbed")) as env:
        assert env.run(0).metrics()["question_set"] == "testbed"
    capsys.readouterr()
    assert evaluate_main(["--horizon", "1", "--trials", "1", "--steps", "1", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["question_set"] == "paper"  # the shipped network's
