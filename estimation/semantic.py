"""Soft sensing: softmax spatial-relation models, the human error model, the question sets, the parser."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from estimation.grid import Grid
from estimation.phrases import nearest, read, words
from estimation.queries import Query, QuerySet
from world.layout import (
    DEFAULT_QUESTIONS,
    DIRECTIONS,
    LANDMARK_RELATIONS,
    ROOM_RELATIONS,
    Footprint,
    Landmark,
    Layout,
)


@dataclass(frozen=True)
class Softmax:
    """The testbed's softmax footprint model (FLEMING.md, after Ahmed et al. T-RO 2013).

    Per face i (outward normal n_i, offset d_i, distance t_i = n_i . x - d_i): class 'inside' has
    logit 0, a 'near' subclass s_n t_i, an 'outside' subclass s_o t_i - b. The near/outside
    boundary lies b / (s_o - s_n) = 1 m from the footprint."""

    s_near: float = 10.0
    s_outside: float = 11.0
    bias: float = 1.0


def class_weights(footprint: Footprint, points: np.ndarray, softmax: Softmax = Softmax()) -> np.ndarray:
    """The softmax's nine classes at points (..., 2): (..., 9) = inside, the 4 'near' subclasses, the
    4 'outside' subclasses, faces in the order of `footprint.faces()` (counter-clockwise)."""
    normals, offsets = footprint.faces()
    t = np.asarray(points, dtype=float) @ normals.T - offsets  # (..., 4)
    logits = np.concatenate(
        [np.zeros((*t.shape[:-1], 1)), softmax.s_near * t, softmax.s_outside * t - softmax.bias], axis=-1
    )
    logits -= logits.max(axis=-1, keepdims=True)
    weights = np.exp(logits)
    weights /= weights.sum(axis=-1, keepdims=True)
    return weights


def class_probabilities(
    footprint: Footprint, points: np.ndarray, softmax: Softmax = Softmax()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """P(inside), P(near), P(outside) at points (..., 2), summed over the subclasses of each class."""
    weights = class_weights(footprint, points, softmax)
    return weights[..., 0], weights[..., 1:5].sum(axis=-1), weights[..., 5:9].sum(axis=-1)


def side_probability(
    footprint: Footprint, face: int, points: np.ndarray, softmax: Softmax = Softmax()
) -> np.ndarray:
    """P(a point is near a landmark on the side of face `face`): that face's 'near' subclass. The
    four sides and 'inside' partition 'near': behind + in front + left + right + inside = near."""
    return class_weights(footprint, points, softmax)[..., 1 + face % 4]


def near_probability(footprint: Footprint, points: np.ndarray, softmax: Softmax = Softmax()) -> np.ndarray:
    """P(a point is 'near' a landmark). 'Inside' counts as near: a robot touching the furniture is
    near it, which keeps P(near) from dipping at the footprint's edge (the robot's centre never gets
    inside a landmark's footprint anyway: those cells are infeasible)."""
    inside, near, _ = class_probabilities(footprint, points, softmax)
    return inside + near


def inside_probability(footprint: Footprint, points: np.ndarray, softmax: Softmax = Softmax()) -> np.ndarray:
    """P(a point is 'inside' a room): the softmax's inside class."""
    return class_probabilities(footprint, points, softmax)[0]


def room_near_probability(
    footprint: Footprint, points: np.ndarray, softmax: Softmax = Softmax()
) -> np.ndarray:
    """P(a point is 'near' a room): the 'near' subclasses (not inside it, within about 1 m of it)."""
    return class_probabilities(footprint, points, softmax)[1]


def outside_probability(footprint: Footprint, points: np.ndarray, softmax: Softmax = Softmax()) -> np.ndarray:
    """P(a point is 'outside' a room): the 'outside' subclasses. Inside + near + outside = 1."""
    return class_probabilities(footprint, points, softmax)[2]


@dataclass(frozen=True)
class HumanErrorModel:
    """How a person's answer depends on the truth: P(yes | x) = f + (h - f) p(x), where p(x) is the
    semantic probability that the statement holds at x, h the probability of "yes" when it holds
    and f the probability of "yes" when it does not.

    Defaults: f = 0.1 as in the testbed's VOI (P(yes | x) = 0.1 + 0.9 p(x)); h = 0.95 rather than
    the testbed's 1.0, so a wrong "no" is possible too and neither answer has a zero likelihood
    anywhere. The same model drives the simulated human and the filter unless a mismatch is asked for.
    """

    hit_rate: float = 0.95
    false_alarm_rate: float = 0.1

    def __post_init__(self) -> None:
        for name in ("hit_rate", "false_alarm_rate"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], got {value}")

    def p_yes(self, p_true: np.ndarray) -> np.ndarray:
        f, h = self.false_alarm_rate, self.hit_rate
        return f + (h - f) * np.asarray(p_true, dtype=float)


RELATIONS = tuple(dict.fromkeys(LANDMARK_RELATIONS + ROOM_RELATIONS))  # near, behind, ..., inside, outside


@dataclass(frozen=True)
class Statement:
    """A sentence of the dictionary: 'The robber is [not] <relation> the <subject>'."""

    relation: str
    subject: str  # display name of the landmark or room
    positive: bool = True

    @property
    def text(self) -> str:
        negation = "" if self.positive else "not "
        return f"The robber is {negation}{self.relation} the {self.subject.lower()}"


class UnknownStatement(ValueError):
    """A sentence outside the dictionary."""


def _shown(text: str, limit: int = 80) -> str:
    """A person's words as an error message quotes them: cut to `limit` characters."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


_RELATION = (
    r"(near|inside|outside|behind|in\s+front\s+of|(?:to\s+the\s+)?left\s+of|(?:to\s+the\s+)?right\s+of)"
)
_QUESTION = re.compile(rf"^\s*is\s+the\s+robber\s+{_RELATION}\s+(?:the\s+)?(.+?)\s*\??\s*$", re.IGNORECASE)


def _relation_of(phrase: str) -> str:
    """'to the  Left of' -> 'left of': a relation as the dictionary names it."""
    words = phrase.lower().split()
    return " ".join(words[2:] if words[:2] == ["to", "the"] else words)


def question_text(relation: str, subject: str) -> str:
    return f"Is the robber {relation} the {subject.lower()}?"


@dataclass(frozen=True, eq=False)
class Dictionary:
    """A scene's dictionary: its questions (the scene's question set `questions`: 'paper', the 16
    near / inside questions, or 'testbed', the 68 of every relation), with their semantic
    probabilities on a grid (before any human error).

    Landmark relations: near (the footprint's inside class plus its four 'near' subclasses), and
    in front of / left of / behind / right of, the 'near' subclass of the face the landmark's front
    names (its front_* site) and of the faces counter-clockwise from it: left and right are the
    landmark's own, facing out of its front. Room relations: inside, near and outside, the three
    classes of the room's softmax. A statement may use any relation the scene supports, asked or not."""

    layout: Layout
    grid: Grid
    softmax: Softmax = Softmax()
    questions: str = DEFAULT_QUESTIONS

    def __post_init__(self) -> None:
        self.layout.question_set(self.questions)  # KeyError for a set the scene does not have

    @property
    def subjects(self) -> tuple[tuple[str, str], ...]:
        """(relation, subject) pairs in question order: the scene's question list."""
        return tuple((q.relation, q.subject) for q in self.layout.question_set(self.questions))

    def _landmark(self, subject: str) -> Landmark | None:
        return next((lm for lm in self.layout.landmarks if lm.name == subject), None)

    def supports(self, relation: str, subject: str) -> bool:
        """Whether the scene has a model for '<relation> <subject>' (a direction needs a front)."""
        landmark = self._landmark(subject)
        if landmark is not None:
            return relation == "near" or (relation in DIRECTIONS and landmark.front is not None)
        return relation in ROOM_RELATIONS and any(room.name == subject for room in self.layout.rooms)

    def footprint(self, relation: str, subject: str) -> Footprint:
        if relation not in RELATIONS:
            raise UnknownStatement(f"unknown relation {relation!r}; known: {', '.join(RELATIONS)}")
        landmark = self._landmark(subject) if relation in LANDMARK_RELATIONS else None
        if landmark is not None:
            return landmark.footprint
        if relation in ROOM_RELATIONS:
            return self.layout.room(subject).footprint
        return self.layout.landmark(subject).footprint

    def truth(self, relation: str, subject: str, points: np.ndarray) -> np.ndarray:
        """The semantic probability p(x) that '<relation> <subject>' holds at points (..., 2)."""
        footprint = self.footprint(relation, subject)
        landmark = self._landmark(subject)
        if landmark is not None and relation in DIRECTIONS:
            if landmark.front is None:
                raise UnknownStatement(
                    f"the scene gives no front of the {subject.lower()}, so no {relation!r}"
                )
            return side_probability(
                footprint, landmark.front + DIRECTIONS.index(relation), points, self.softmax
            )
        if landmark is not None:
            return near_probability(footprint, points, self.softmax)
        room_models = {
            "inside": inside_probability,
            "near": room_near_probability,
            "outside": outside_probability,
        }
        return room_models[relation](footprint, points, self.softmax)

    def query(self, relation: str, subject: str, human: HumanErrorModel = HumanErrorModel()) -> Query:
        p_true = self.truth(relation, subject, self.grid.centres())
        text = question_text(relation, subject)
        rates = (human.false_alarm_rate, human.hit_rate)
        return Query(text, human.p_yes(p_true), relation=relation, subject=subject, rates=rates)

    def query_set(self, human: HumanErrorModel = HumanErrorModel()) -> QuerySet:
        """The scene's questions as a QuerySet (Fleming 'paper': 10 'near' landmarks, 6 'inside'
        rooms; 'testbed': 5 relations of each landmark, 3 of each room, 68 in all)."""
        return QuerySet.of([self.query(rel, subj, human) for rel, subj in self.subjects])

    def _subject(self, relation: str, phrase: str, sentence: str) -> str:
        wanted = " ".join(words(phrase))
        names = [lm.name for lm in self.layout.landmarks] + [room.name for room in self.layout.rooms]
        for subject in names:
            if " ".join(words(subject)) == wanted and self.supports(relation, subject):
                return subject
        raise UnknownStatement(f"{_shown(sentence)!r} is not in the dictionary; {self.suggestions(sentence)}")

    def suggestions(self, sentence: str) -> str:
        """The known statements nearest to `sentence` (estimation.phrases.nearest), as a refusal
        offers them."""
        shown = "; ".join(repr(s) for s in nearest(sentence, self.sentences()))
        return f"the nearest known statements: {shown} (each may also be said with 'not')"

    def parse(self, sentence: str) -> Statement:
        """A person's statement -> Statement: 'The robber is near the dining table', 'robber's by
        the fridge', "The robber isn't in the Kitchen!" (the words people use for each relation and
        for 'not', estimation.phrases); UnknownStatement for anything else, with the nearest known
        statements."""
        phrase = read(sentence)
        if phrase is None:
            raise UnknownStatement(
                f"cannot read {_shown(sentence)!r} as 'The robber is [not] <relation> the <landmark or "
                f"room>'; {self.suggestions(sentence)}"
            )
        return Statement(
            phrase.relation, self._subject(phrase.relation, phrase.subject, sentence), phrase.positive
        )

    def parse_question(self, text: str) -> tuple[str, str]:
        """'Is the robber near the dining table?' -> ('near', 'Dining Table')."""
        match = _QUESTION.match(text)
        if match is None:
            expected = f"expected 'Is the robber <{'|'.join(RELATIONS)}> the ...?'"
            raise UnknownStatement(f"cannot read question {_shown(text)!r}: {expected}")
        relation, phrase = match.groups()
        relation = _relation_of(relation)
        return relation, self._subject(relation, phrase, text)

    def sentences(self) -> tuple[str, ...]:
        """Every statement of the question set, positive form (each may also be said with 'not')."""
        return tuple(Statement(rel, subj).text for rel, subj in self.subjects)

    def likelihood(self, sentence: str, human: HumanErrorModel = HumanErrorModel()) -> np.ndarray:
        """P(this statement is made | cell): a statement is the human's yes (or, negated, no) answer."""
        statement = self.parse(sentence)
        return self.query(statement.relation, statement.subject, human).likelihood(statement.positive)


def statement_of(query: Query, answer: bool) -> Statement:
    """The statement a yes/no answer to a query makes: yes -> 'The robber is near ...'."""
    return Statement(query.relation, query.subject, answer)


class Human(Protocol):
    """Anyone who answers the cop's questions; a real person may ignore `robber_xy`. None means no
    answer ("I can't tell", or none in time): no measurement."""

    def answer(self, query: Query, robber_xy: tuple[float, float]) -> bool | None: ...


class SimulatedHuman:
    """A human who sees the robber's true position and answers through their own error model,
    with their own seeded generator: P(yes) = error.p_yes(p(robber_xy)), p from the dictionary's
    softmax at the exact position (not the grid cell)."""

    def __init__(
        self, dictionary: Dictionary, rng: np.random.Generator, error: HumanErrorModel = HumanErrorModel()
    ) -> None:
        self.dictionary = dictionary
        self.error = error
        self._rng = rng

    def probability_yes(self, query: Query, robber_xy: tuple[float, float]) -> float:
        relation, subject = query.relation, query.subject
        if not relation or not subject:
            relation, subject = self.dictionary.parse_question(query.text)
        p_true = self.dictionary.truth(relation, subject, np.asarray(robber_xy, dtype=float)[:2])
        return float(self.error.p_yes(p_true))

    def answer(self, query: Query, robber_xy: tuple[float, float]) -> bool:
        return bool(self._rng.random() < self.probability_yes(query, robber_xy))
