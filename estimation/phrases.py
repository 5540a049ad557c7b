"""How people say a statement about the robber: the words they use for each relation of the
dictionary, for 'not', and the known statements nearest to one the dictionary does not know."""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass

# The words for each relation, as people say them; matched longest first, so 'in front of' is not 'in'.
RELATION_WORDS: dict[str, str] = {
    "in front of": "in front of",
    "to the left of": "left of",
    "on the left of": "left of",
    "left of": "left of",
    "to the right of": "right of",
    "on the right of": "right of",
    "right of": "right of",
    "behind": "behind",
    "in back of": "behind",
    "at the back of": "behind",
    "next to": "near",
    "close to": "near",
    "beside": "near",
    "by": "near",
    "at": "near",
    "near": "near",
    "inside of": "inside",
    "inside": "inside",
    "within": "inside",
    "in": "inside",
    "outside of": "outside",
    "outside": "outside",
    "out of": "outside",
}
_BY_LENGTH = sorted(RELATION_WORDS, key=lambda phrase: -len(phrase.split()))
# Who the statement is about, and the verb: each optional ("robber left of the desk", "in the hallway").
_WHO = (("the", "robber"), ("robber",), ("the", "thief"), ("thief",), ("he",), ("she",), ("they",), ("it",))
_VERBS = ("is", "was", "are", "s")
_NOT = ("not", "never", "no", "longer")
_FILLER = frozenset({"the", "a", "an", "robber", "is", "of", "to", "on"})
SUGGESTED = 3  # known statements offered for one the dictionary does not know


@dataclass(frozen=True)
class Phrase:
    """A statement as read from a person's words: its relation (the dictionary's name), whether it is
    negated, and the words naming its subject (lower case)."""

    relation: str
    positive: bool
    subject: str


def words(text: str) -> list[str]:
    """A person's words, lower case, without punctuation: "The robber's NOT in the hallway!" ->
    the robber is not in the hallway; "isn't" -> is not."""
    text = text.lower().replace("\u2019", "'").replace("\u2018", "'").replace("`", "'")
    text = re.sub(r"\b(is|are|was|were|does|do)n't\b", r"\1 not", text)
    text = re.sub(r"\b(robber|thief|he|she|it)'s\b", r"\1 is", text)
    return re.findall(r"[a-z0-9]+", text)


def _skip(tokens: list[str], options: tuple[tuple[str, ...], ...]) -> list[str]:
    """`tokens` without the first of `options` it starts with (each option a run of words)."""
    for option in options:
        if tuple(tokens[: len(option)]) == option:
            return tokens[len(option) :]
    return tokens


def read(text: str) -> Phrase | None:
    """'The robber's by the Fridge.' -> Phrase('near', True, 'fridge'); None when no relation is
    where one belongs (after who and the verb, each optional, and 'not')."""
    tokens = _skip(words(text), _WHO)
    tokens = _skip(tokens, tuple((v,) for v in _VERBS))
    positive = True
    while tokens and tokens[0] in _NOT:
        positive, tokens = False, tokens[1:]
    for phrase in _BY_LENGTH:
        said = phrase.split()
        if tokens[: len(said)] == said and len(tokens) > len(said):
            subject = _skip(tokens[len(said) :], (("the",), ("a",), ("an",)))
            if subject:
                return Phrase(RELATION_WORDS[phrase], positive, " ".join(subject))
    return None


def _content(text: str) -> set[str]:
    """The words that tell statements apart: each relation as the dictionary names it, the other
    words but fillers ('the', 'robber', 'is') and 'not'."""
    tokens = words(text)
    found, i = set(), 0
    while i < len(tokens):
        phrase = next((p for p in _BY_LENGTH if tokens[i : i + len(p.split())] == p.split()), None)
        if phrase is None:
            if tokens[i] not in _FILLER and tokens[i] not in _NOT:
                found.add(tokens[i])
            i += 1
        else:
            found.add(RELATION_WORDS[phrase])
            i += len(phrase.split())
    return found


def nearest(text: str, known: tuple[str, ...], count: int = SUGGESTED) -> list[str]:
    """The `count` known statements nearest to `text`: most words shared (each relation counted in
    the dictionary's words, fillers such as 'the' not at all), ties by how alike they are spelt."""
    mine = _content(text)
    said = " ".join(words(text))

    def closeness(statement: str) -> tuple[int, float]:
        shared = len(mine & _content(statement))
        return shared, difflib.SequenceMatcher(None, said, " ".join(words(statement))).ratio()

    return sorted(known, key=closeness, reverse=True)[:count]
