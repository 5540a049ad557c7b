"""`opening`: the first questions of a search read from an opening book, then a base rule.

Every search of a scene starts from the same place with the same belief (the prior), so the first
question is the same decision on every seed, and so is the second after each answer to the first
(while the camera has seen nothing, the belief is a function of the answers alone). Those few
decisions can be taken offline, by the value the issue asks a teacher for: the mean capture step of
the closed loop itself (the cop, the camera, the guard and the base rule after the book), run on
robber hypotheses drawn from the prior (the episodes of a block of rollout seeds). `sim.opening`
builds the book that way; this module reads it and asks from it.

The book is a tree keyed by the answers heard so far ('' the first question, '1' the one after a
yes, '0' after a no, '10' after yes then no). The book's question is asked at the k-th decision
only while exactly k answers have been heard, each to the book's question (`heard`, told by the
episode as an answer reaches the belief); anything else (a question the guard could not answer, a
late answer, a statement) ends the book for the episode and the base rule chooses from then on.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import numpy as np

from estimation.queries import QuerySet
from planning.errors import ModelError
from planning.questions.interface import Decision, Scheduler, SchedulerInputs
from world.files import bytes_writer, write_atomic

FORMAT = "opening-book/1"
BASES = ("localize", "decision", "uncertain")  # the base rules a book may hand over to


@dataclass(frozen=True)
class OpeningBook:
    """The first questions of a scene's search by the answers heard (`tree`: key -> question text),
    the rule that chooses after the book (`base`), the moves and question set it was built for, and
    how it was built (`built`: the rollouts' command, seeds and every candidate's figures)."""

    scene: str
    questions: str
    moves: str
    base: str
    tree: dict[str, str]
    built: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        if self.base not in BASES:
            raise ValueError(f"an opening book's base rule is one of {', '.join(BASES)}, not {self.base!r}")
        if "" not in self.tree:
            raise ValueError("an opening book's tree has no first question (key '')")
        for key in self.tree:
            if any(c not in "01" for c in key) or (key and key[:-1] not in self.tree):
                raise ValueError(f"opening book key {key!r}: answers are '0'/'1' after a known node")

    @property
    def depth(self) -> int:
        """The most questions the book asks in an episode."""
        return 1 + max(len(k) for k in self.tree)

    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "scene": self.scene,
            "questions": self.questions,
            "moves": self.moves,
            "base": self.base,
            "tree": dict(sorted(self.tree.items(), key=lambda kv: (len(kv[0]), kv[0]))),
            "built": self.built,
        }

    @classmethod
    def from_json(cls, data: object) -> OpeningBook:
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError(f"not an opening book (format {FORMAT!r})")
        tree = data.get("tree")
        if not isinstance(tree, dict) or not all(isinstance(v, str) for v in tree.values()):
            raise ValueError("an opening book's tree maps answer keys to question texts")
        fields = ("scene", "questions", "moves", "base")
        if not all(isinstance(data.get(f), str) for f in fields):
            raise ValueError(f"an opening book names its {', '.join(fields)}")
        built = data.get("built", {})
        return cls(data["scene"], data["questions"], data["moves"], data["base"], dict(tree), built)


def load_book(path: str | Path) -> OpeningBook:
    """The book in `path`; ModelError (one line) for a missing, unreadable or malformed file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise ModelError(f"opening book {path}: {e.strerror or e}") from None
    except UnicodeDecodeError:
        raise ModelError(f"opening book {path}: not a text file") from None
    try:
        return OpeningBook.from_json(json.loads(text))
    except json.JSONDecodeError as e:
        raise ModelError(f"opening book {path}: not JSON ({e.msg}, line {e.lineno})") from None
    except ValueError as e:
        raise ModelError(f"opening book {path}: {e}") from None


def book_writer(book: OpeningBook) -> Callable[[BinaryIO], object]:
    """What writes the book's JSON into a file."""
    return bytes_writer((json.dumps(book.to_json(), indent=1) + "\n").encode())


def save_book(book: OpeningBook, path: str | Path) -> None:
    """Writes the book, replacing `path` only with a finished file."""
    write_atomic(Path(path), book_writer(book))


class OpeningScheduler:
    """Asks the book's question while the answers heard are the book's (module docstring), then the
    base rule's. `opened` counts the decisions the book took in this episode."""

    def __init__(self, book: OpeningBook, queries: QuerySet, base: Scheduler, scene: str = "") -> None:
        if scene and book.scene != scene:
            raise ModelError(f"the opening book is for scene {book.scene!r}, not {scene!r}")
        texts = [q.text for q in queries]
        unknown = sorted({t for t in book.tree.values() if t not in texts})
        if unknown:
            raise ModelError(
                f"the opening book asks {len(unknown)} question(s) outside this question set "
                f"({unknown[0]!r}); it was built for the {book.questions} questions"
            )
        self.book = book
        self.queries = queries
        self.base = base
        self._index = {t: i for i, t in enumerate(texts)}
        self._answers: list[tuple[str, bool]] = []
        self._asked: list[str] = []
        self._open = True

    @property
    def opened(self) -> int:
        return len(self._asked)

    def reset(self, rng: np.random.Generator) -> None:
        self._answers, self._asked, self._open = [], [], True
        self.base.reset(rng)

    def heard(self, question: str, answer: bool) -> None:
        """An answer reached the belief (the episode tells every one, in order)."""
        self._answers.append((question, answer))

    def _key(self) -> str | None:
        if len(self._answers) != len(self._asked):
            return None
        if any(text != asked for (text, _), asked in zip(self._answers, self._asked, strict=True)):
            return None
        key = "".join("1" if answer else "0" for _, answer in self._answers)
        return key if key in self.book.tree else None

    def select(self, belief: np.ndarray) -> Decision | None:
        key = self._key() if self._open else None
        if key is None:
            self._open = False
            return self.base.select(belief)
        text = self.book.tree[key]
        self._asked.append(text)
        index = self._index[text]
        return Decision(query=self.queries[index], index=index, voi=math.nan, sequence=(index,))


def make_opening(inputs: SchedulerInputs) -> Scheduler:
    inputs.search_of("the opening scheduler")  # its base rules read the search; the book, its start
    if inputs.model is None:
        raise ModelError("the opening scheduler reads an opening book (--model BOOK.json)")
    if inputs.build is None:
        raise ValueError(
            "the opening scheduler builds its base rule through the registry (SchedulerInputs.build)"
        )
    book = load_book(inputs.model)
    base = inputs.build(book.base)
    return OpeningScheduler(book, inputs.queries, base, inputs.scene)
