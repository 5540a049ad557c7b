"""The opening book: its file, the scheduler that asks from it, the episode that tells it the answers,
and the command that builds it by rollouts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from estimation.queries import Query, QuerySet
from planning.errors import ModelError
from planning.questions.interface import Decision
from planning.questions.opening import OpeningBook, OpeningScheduler, load_book, save_book
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.opening import censored_steps, distinct, main, recorded_command

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def queries(n: int = 4) -> QuerySet:
    rng = np.random.default_rng(0)
    return QuerySet(tuple(Query(f"q{i}?", rng.uniform(0.05, 0.95, (3, 4))) for i in range(n)))


class Last:
    """A base rule that always asks the last question, and counts its calls."""

    def __init__(self, qs: QuerySet) -> None:
        self.qs, self.calls, self.resets = qs, 0, 0

    def reset(self, rng: np.random.Generator) -> None:
        self.resets += 1

    def select(self, belief: np.ndarray) -> Decision | None:
        self.calls += 1
        i = len(self.qs) - 1
        return Decision(query=self.qs[i], index=i)


def book(tree: dict[str, str], moves: str = "swift") -> OpeningBook:
    return OpeningBook("fleming", "testbed", moves, "localize", tree)


def test_the_book_asks_by_the_answers_heard_then_hands_over_to_its_base() -> None:
    qs = queries()
    base = Last(qs)
    s = OpeningScheduler(book({"": "q0?", "1": "q1?", "0": "q2?"}), qs, base)
    b = np.full((3, 4), 1 / 12)
    s.reset(np.random.default_rng(0))
    assert base.resets == 1
    assert s.select(b).index == 0
    s.heard("q0?", False)
    assert s.select(b).index == 2  # after a no
    s.heard("q2?", True)
    assert s.select(b).index == 3 and base.calls == 1  # the book is two deep: the base from here on
    s.heard("q3?", True)
    assert s.select(b).index == 3 and s.opened == 2
    s.reset(np.random.default_rng(1))  # a new episode opens the book again
    assert s.select(b).index == 0
    s.heard("q0?", True)
    assert s.select(b).index == 1


@pytest.mark.parametrize("heard", [[], [("q3?", True)], [("q0?", True), ("q3?", False)]], ids=str)
def test_an_answer_the_book_did_not_ask_for_or_none_at_all_ends_the_book(heard: list) -> None:
    qs = queries()
    base = Last(qs)
    s = OpeningScheduler(book({"": "q0?", "1": "q1?", "0": "q2?"}), qs, base)
    b = np.full((3, 4), 1 / 12)
    s.reset(np.random.default_rng(0))
    assert s.select(b).index == 0
    for text, answer in heard:  # none (the guard could not tell), a statement, one too many
        s.heard(text, answer)
    assert s.select(b).index == 3
    s.heard("q0?", True)  # and it stays closed for the rest of the episode
    assert s.select(b).index == 3


def test_a_book_is_checked_when_built_and_when_read(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="first question"):
        book({"1": "q1?"})
    with pytest.raises(ValueError, match="after a known node"):
        book({"": "q0?", "01": "q1?"})
    with pytest.raises(ValueError, match="base rule"):
        OpeningBook("fleming", "testbed", "swift", "oracle", {"": "q0?"})
    with pytest.raises(ModelError, match="outside this question set"):
        OpeningScheduler(book({"": "q9?"}), queries(), Last(queries()))
    with pytest.raises(ModelError, match="for scene 'fleming', not 'gridworld'"):
        OpeningScheduler(book({"": "q0?"}), queries(), Last(queries()), scene="gridworld")
    path = tmp_path / "book.json"
    kept = OpeningBook("fleming", "testbed", "swift", "localize", {"": "q0?", "0": "q2?"}, {"steps": 9})
    save_book(kept, path)
    assert load_book(path) == kept and load_book(path).built == {"steps": 9} and kept.depth == 2
    bad = {
        "missing.json": None,
        "text.json": "not json",
        "other.json": json.dumps({"format": "something else"}),
        "tree.json": json.dumps({**kept.to_json(), "tree": {"": 3}}),
        "keys.json": json.dumps({**kept.to_json(), "tree": {"0": "q1?"}}),
    }
    for name, text in bad.items():
        if text is not None:
            (tmp_path / name).write_text(text)
        with pytest.raises(ModelError, match=f"opening book {tmp_path / name}: "):
            load_book(tmp_path / name)


def test_distinct_candidates_leave_out_a_question_that_asks_the_same_again() -> None:
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0.1, 0.9, (2, 3, 4))
    qs = QuerySet(
        (Query("a?", a), Query("not a?", 1.0 - a), Query("b?", b), Query("flat?", np.full((3, 4), 0.5)))
    )
    assert distinct(np.array([0, 1, 3, 2]), qs, 3) == [0, 2]  # the opposite and the flat one dropped
    assert distinct(np.array([1, 0, 2]), qs, 1) == [1]


def test_censored_steps_count_an_uncaught_episode_as_all_its_steps() -> None:
    rows = [{"captured": True, "capture_step": 4}, {"captured": False, "capture_step": None}]
    assert censored_steps(rows, 50).tolist() == [5.0, 50.0]


def settings(scheduler: str, model: str | None = None, moves: str = "swift") -> EpisodeSettings:
    return EpisodeSettings(steps=40, scheduler=scheduler, questions="testbed", moves=moves, model=model)


def test_a_book_of_the_base_rules_own_first_question_is_the_base_rule(tmp_path: Path) -> None:
    with Episode("fleming", settings("localize")) as plain:
        alone = plain.run(3)
    first = alone.questions[0].question
    path = tmp_path / "book.json"
    save_book(book({"": first}), path)
    with Episode("fleming", settings("opening", str(path))) as opened:
        again = opened.run(3)
        assert opened.scheduler.opened == 1  # type: ignore[attr-defined]
    assert [q.question for q in again.questions] == [q.question for q in alone.questions]
    assert [q.answer for q in again.questions] == [q.answer for q in alone.questions]
    assert (again.captured, again.capture_step) == (alone.captured, alone.capture_step)


def test_the_episode_tells_the_book_its_answers_and_the_book_follows_them(tmp_path: Path) -> None:
    path = tmp_path / "book.json"
    tree = {"": "Is the robber inside the library?", "1": "Is the robber near the chair?"}
    tree["0"] = "Is the robber inside the kitchen?"
    save_book(book(tree), path)
    with Episode("fleming", settings("opening", str(path))) as env:
        for seed in (0, 1, 2):
            asked = env.run(seed).questions
            assert asked[0].question == tree[""]
            if len(asked) > 1:
                assert asked[1].question == tree["1" if asked[0].answer else "0"], seed


def test_a_book_built_for_other_moves_is_refused_in_one_line(tmp_path: Path) -> None:
    path = tmp_path / "book.json"
    save_book(book({"": "Is the robber inside the library?"}, moves="steady"), path)
    with pytest.raises(ModelError, match="built for the steady moves, not swift; give --moves steady"):
        Episode("fleming", settings("opening", str(path)))


def test_the_command_builds_a_book_whose_choices_are_its_rollouts_best(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "book.json"
    args = ["--seeds", "4", "--first-seed", "5000", "--steps", "25", "--candidates", "2"]
    args += ["--depth", "2", "--min-seeds", "1", "--workers", "1", "--out", str(out)]
    assert main(args) == 0
    built = load_book(out)
    assert built.base == "localize" and built.moves == "swift" and built.questions == "testbed"
    root = built.built["nodes"][""]
    assert root["seeds"] == 4 and len(root["candidates"]) == 2
    means = [c["mean_capture_step"] for c in root["candidates"]]
    assert means == sorted(means) and root["chosen"] == root["candidates"][0]["question"]
    assert built.tree[""] == root["chosen"]
    children = [built.built["nodes"][k] for k in ("1", "0")]
    assert sum(c["seeds"] for c in children) <= 4  # the seeds part by their answer
    assert built.built["rollout_seeds"] == [5000, 5003]
    assert built.built["command"] == "python -m sim.opening " + " ".join([*args[:-1], "book.json"])
    assert str(tmp_path) not in out.read_text()  # no path of this machine travels with the book


def test_the_recorded_command_keeps_the_options_that_define_the_book() -> None:
    argv = ["--depth", "3", "--results=/scratch/r", "--out", "/scratch/b.json"]
    argv += ["--results", "/x", "--seeds", "9"]
    assert recorded_command(argv) == "python -m sim.opening --depth 3 --out b.json --seeds 9"
    assert recorded_command(["--out=/a/b/c.json"]) == "python -m sim.opening --out c.json"


@pytest.mark.parametrize(
    ("args", "said"),
    [
        (["--first-seed", "100"], "--first-seed must be 1000 or more"),
        (["--depth", "9"], "--depth must be between 1 and 4"),
        (["--candidates", "0"], "--candidates must be at least 1"),
        (["--steps", "0"], "--steps must be between 1"),
        (["--base", "oracle"], "invalid choice"),
        (["--seeds", "10"], "--min-seeds 30 is more than the 10 rollout seeds"),
    ],
    ids=str,
)
def test_nonsense_options_get_one_line_and_status_2(
    args: list[str], said: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "book.json"
    out.write_text("kept")
    assert main([*args, "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and said in lines[0], lines
    assert out.read_text() == "kept"


def test_the_scenes_own_book_sets_the_moves_and_questions_a_run_names_none_of() -> None:
    from assets import MODELS_DIR

    with Episode("fleming", EpisodeSettings(steps=5, scheduler="opening")) as env:
        shipped = load_book(MODELS_DIR / "fleming68_opening.json")
        assert (env.moves, env.question_set) == (shipped.moves, shipped.questions)
        assert env.model_file == str(MODELS_DIR / "fleming68_opening.json")
        asked = env.run(0).questions
        assert asked[0].question == shipped.tree[""]


def test_sim_run_refuses_the_book_where_it_cannot_ask_from_it_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tests.test_run import one_line_exit_2

    base = ["--scheduler", "opening", "--steps", "3", "--quiet"]
    assert "needs a search scenario with a cop" in one_line_exit_2([*base, "--scene", "gridworld"], capsys)
    assert "give --moves swift" in one_line_exit_2([*base, "--moves", "steady"], capsys)
    assert "built for the testbed questions" in one_line_exit_2([*base, "--questions", "paper"], capsys)
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"format": "something else"}))
    said = one_line_exit_2([*base, "--model", str(other)], capsys)
    assert f"opening book {other}: not an opening book" in said
