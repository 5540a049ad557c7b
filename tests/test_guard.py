"""A person in the loop, in process: answers, "can't tell", silence and free statements reach the
belief exactly as the simulated human's answers would (the offline re-run is the oracle)."""

from __future__ import annotations

from collections.abc import Iterator
from concurrent.futures import Future

import numpy as np
import pytest

from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.person.guard import Desk, GuardLoop, GuardSettings, GuardView, Outcome, Reply, room_of_question
from tests.replay import FixedHuman, replay

STEPS = 15
FAST = 200.0  # simulated seconds per wall second: the loop runs flat out


@pytest.fixture(scope="module")
def episode() -> Iterator[Episode]:
    with Episode("fleming", EpisodeSettings(steps=STEPS, continue_after_capture=True)) as ep:
        yield ep


class ScriptedGuard:
    """Replies to the n-th question with `answers[n]` (True, False, None for "can't tell", or
    'silent') and sends `statements[step]` when the view after that step comes."""

    source = "web"

    def __init__(self, desk: Desk, answers: list, statements: dict[int, str] | None = None) -> None:
        self.desk, self.answers, self.statements = desk, answers, statements or {}
        self.views: list[GuardView] = []
        self.outcomes: list[Future[Outcome]] = []
        self._asked: set[int] = set()

    def show(self, view: GuardView) -> None:
        self.views.append(view)
        q = view.question
        if q is not None and q.id not in self._asked:
            self._asked.add(q.id)
            answer = self.answers[q.id - 1] if q.id <= len(self.answers) else "silent"
            if answer != "silent":
                self.outcomes.append(self.desk.submit(Reply(self.source, question_id=q.id, answer=answer)))
        if view.cameras is not None and view.steps_run in self.statements:
            text = self.statements.pop(view.steps_run)
            self.outcomes.append(self.desk.submit(Reply(self.source, statement=text)))


def _run(episode: Episode, guard_answers: list, statements: dict | None = None, timeout: float = 30.0):
    desk = Desk()
    guard = ScriptedGuard(desk, guard_answers, statements)
    settings = GuardSettings(realtime_factor=FAST, answer_timeout_s=timeout, supervisor=False)
    result = GuardLoop(episode, guard, desk, settings).run(seed=5)
    return result.metrics(), guard


@pytest.mark.slow
def test_answers_update_the_belief_as_the_simulated_humans_do(episode: Episode) -> None:
    metrics, guard = _run(episode, [True, False, None])
    questions = metrics["questions"]
    assert [q["step"] for q in questions] == [0, 5, 10]
    assert [q["answer"] for q in questions] == [True, False, None]
    assert [q["cant_tell"] for q in questions] == [False, False, True]
    assert all(q["source"] == "web" and q["answer_step"] == q["step"] + 1 for q in questions)
    assert all(q["latency_s"] >= 0.0 and not q["timed_out"] for q in questions)
    assert all(o.result().ok for o in guard.outcomes)
    again = replay(episode, metrics)
    assert metrics["entropy"] == again["entropy"] and metrics["map_error_m"] == again["map_error_m"]
    silent, _ = _run(episode, [])  # the answers did change the belief: the check could fail
    assert silent["entropy"][1:] != metrics["entropy"][1:]
    # every view shows every room's camera; the asked one is the question's room's
    first = next(v for v in guard.views if v.question is not None)
    assert first.cameras is not None and len(first.cameras) == 6
    assert all(frame.shape == (240, 320, 3) and frame.any() for frame in first.cameras.values())
    q = first.question
    assert q is not None and q.camera == f"security_{str(q.room).lower().replace(' ', '_')}"


@pytest.mark.slow
def test_silence_times_out_and_the_cop_goes_on(episode: Episode) -> None:
    metrics, _ = _run(episode, [], timeout=0.1)
    questions = metrics["questions"]
    assert questions and all(q["answer"] is None and q["timed_out"] for q in questions[:-1])
    assert all(q["latency_s"] == pytest.approx(0.1) for q in questions if q["timed_out"])
    # no answer, no update: the same run as without questions
    assert metrics["entropy"] == replay(episode, metrics)["entropy"]
    assert metrics["entropy"] == replay(episode, {**metrics, "questions": []})["entropy"]


@pytest.mark.slow
def test_free_statements_are_parsed_and_an_unknown_one_is_refused(episode: Episode) -> None:
    statements = {2: "the robber is NOT inside the Kitchen.", 3: "The robber is on the roof"}
    metrics, guard = _run(episode, ["silent"] * 5, statements)
    (told,) = metrics["statements"]
    assert told["step"] == 2 and told["text"] == "the robber is NOT inside the Kitchen."
    assert told["parsed"] == {
        "relation": "inside",
        "subject": "Kitchen",
        "positive": False,
        "statement": "The robber is not inside the kitchen",
    }
    ok, refused = (o.result() for o in guard.outcomes)
    assert ok.ok and ok.entropy_before is not None and ok.entropy_after is not None
    assert not refused.ok and "the nearest known statements" in refused.message
    suggested = refused.message.split("the nearest known statements: ")[1]
    assert suggested.count("'The robber is ") == 3  # three suggestions, not the 68 known
    again = replay(episode, {**metrics, "questions": []})
    assert metrics["entropy"] == again["entropy"]


def test_a_closed_desk_refuses_replies_and_rooms_of_questions(episode: Episode) -> None:
    desk = Desk()
    waiting = desk.submit(Reply("web", statement="The robber is inside the study"))
    desk.close()
    assert not waiting.result().ok and not desk.submit(Reply("web", question_id=1, answer=True)).result().ok
    layout = episode.scene.layout
    assert room_of_question(layout, "near", "Fridge") == "Kitchen"
    assert room_of_question(layout, "inside", "Study") == "Study"
    # every question of the testbed's 68 has its room or none: a room's 'near' is the room, its
    # 'outside' no one room, a landmark's every relation the landmark's room
    assert room_of_question(layout, "near", "Hallway") == "Hallway"
    assert room_of_question(layout, "outside", "Hallway") is None
    assert room_of_question(layout, "behind", "Fridge") == "Kitchen"
    for query in episode.queries:
        room = room_of_question(layout, query.relation, query.subject)
        assert room is None or room in {r.name for r in layout.rooms}
    with pytest.raises(ValueError):
        GuardSettings(realtime_factor=0.0)
    with pytest.raises(ValueError):
        GuardSettings(answer_timeout_s=-1.0)


@pytest.mark.slow
def test_a_simulated_human_who_cannot_tell_leaves_the_belief_alone(episode: Episode) -> None:
    episode.reset(3)
    episode.human = FixedHuman(None)
    _, asked = episode.step(0)
    episode.reset(3)
    _, silent = episode.step(None)
    assert asked.question is not None and asked.question.answer is None and asked.question.cant_tell
    assert np.array_equal(asked.belief, silent.belief)
    assert episode.result().metrics()["questions"] == []
