"""Generated blocks: what one is, where it sits in its document, how a document's blocks are rendered, and
the helpers the renderers share (paragraphs filled to the page's width, intervals, plot links)."""

from __future__ import annotations

import posixpath
import re
import textwrap
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

KINDS = ("table", "text", "figure")
WIDTH = 100  # the columns a generated paragraph is filled to (the README allows 110)
MARKER = re.compile(r"<!-- (/?)([a-z]+):([A-Za-z0-9_.+-]+) -->")
CODE = re.compile(r"`[^`]*`")  # a code span is never split across lines
KEEP = "\x00"  # a space inside a code span while a paragraph is filled
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")


class BlockError(ValueError):
    """A document whose markers do not fit the registry, a JSON a renderer cannot read, or a plot that
    is not there."""


@dataclass(frozen=True)
class Block:
    """One generated block: its kind and name (the marker `<!-- KIND:NAME -->`), the document that holds
    it, the JSON files it is made from (relative to the repository) and the function that makes it from
    them (one parsed JSON per source, in order)."""

    kind: str
    name: str
    document: str
    sources: tuple[str, ...]
    make: Callable[..., str]

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"a block's kind is one of {', '.join(KINDS)}, not {self.kind!r}")
        if not self.sources or not all(s.endswith(".json") for s in self.sources):
            raise ValueError(f"block {self.marker} must name the JSON it is made from")

    @property
    def marker(self) -> str:
        return f"{self.kind}:{self.name}"

    def render(self, read: Callable[[str], object]) -> str:
        """The block's text from its JSON (`read`: a source's relative path to its parsed JSON)."""
        data = [read(source) for source in self.sources]
        try:
            made = self.make(*data)
        except (KeyError, IndexError, TypeError, ValueError, ZeroDivisionError, StopIteration) as err:
            raise BlockError(
                f"{self.marker} ({self.document}) cannot be made from {', '.join(self.sources)}: "
                f"{type(err).__name__}: {err}"
            ) from err
        return made.strip("\n")


def wrapped(block: str) -> str:
    """How a block's text sits between its markers (blank lines keep Markdown from reading the comments
    and the text as one HTML block)."""
    return f"\n\n{block}\n\n"


def render_document(
    text: str, document: str, blocks: Iterable[Block], read: Callable[[str], object], root: Path
) -> tuple[str, list[Block]]:
    """`text` (the document `document`) with every block of it made again from its JSON, and the blocks
    whose text differed. BlockError for a marker no block of the registry makes, a block that is not in
    its document exactly once between its two markers, or a plot a figure block names that is missing."""
    mine = {b.marker: b for b in blocks if b.document == document}
    _check_markers(text, document, mine)
    stale = []
    for marker, block in mine.items():
        made = block.render(read)
        if block.kind == "figure":
            _check_plots(made, document, block, root)
        begin, end = f"<!-- {marker} -->", f"<!-- /{marker} -->"
        start = text.index(begin) + len(begin)
        stop = text.index(end, start)
        if text[start:stop] != wrapped(made):
            stale.append(block)
            text = text[:start] + wrapped(made) + text[stop:]
    return text, stale


def _check_markers(text: str, document: str, mine: dict[str, Block]) -> None:
    found: dict[str, list[str]] = {}
    for match in MARKER.finditer(text):
        found.setdefault(f"{match.group(2)}:{match.group(3)}", []).append(match.group(1))
    for marker, ends in found.items():
        if marker not in mine:
            raise BlockError(f"{document} holds the block {marker}, which no renderer makes")
        if ends != ["", "/"]:
            raise BlockError(f"{document} must hold {marker} once between its markers (found {ends})")
    missing = [m for m in mine if m not in found]
    if missing:
        raise BlockError(f"{document} lacks the markers of {', '.join(missing)}")


def _check_plots(made: str, document: str, block: Block, root: Path) -> None:
    for target in IMAGE.findall(made):
        path = root / posixpath.normpath(posixpath.join(posixpath.dirname(document), target))
        if not path.is_file():
            raise BlockError(f"{block.marker} ({document}) shows {target}, which is not there")


def image(path: str, document: str, caption: str) -> str:
    """A plot's Markdown image, its path (relative to the repository, as benchmarks write it) made
    relative to the document that shows it."""
    relative = posixpath.relpath(path, posixpath.dirname(document) or ".")
    return f"![{caption}]({relative})"


def prose(*paragraphs: str, width: int = WIDTH) -> str:
    """Paragraphs filled to `width` columns, a blank line between them; a paragraph that starts with
    '- ' is a bullet (hanging indent) and joins the bullets before it in one list."""
    out: list[str] = []
    for paragraph in paragraphs:
        words = CODE.sub(lambda m: m.group(0).replace(" ", KEEP), " ".join(paragraph.split()))
        bullet = words.startswith("- ")
        words = words.replace(" - ", f"{KEEP}-{KEEP}")  # no line of the paragraph starts a list
        filled = textwrap.fill(
            words[2:] if bullet else words,
            width,
            initial_indent="- " if bullet else "",
            subsequent_indent="  " if bullet else "",
            break_long_words=False,
            break_on_hyphens=False,
        ).replace(KEEP, " ")
        if out:
            out.append("\n" if bullet and out[-1].startswith("- ") else "\n\n")
        out.append(filled)
    return "".join(out)


def interval(values: list[float] | tuple[float, float], spec: str = ".1f") -> str:
    """A 95 % interval, '[low, high]'."""
    low, high = values
    return f"[{low:{spec}}, {high:{spec}}]"


def table(head: list[str], rows: Iterable[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def seeds(first: int, count: int) -> str:
    """'seeds 0-99'."""
    return f"seeds {first}-{first + count - 1}"


def verdict(met: bool) -> str:
    return "met" if met else "not met"
