"""`python -m benchmarks tables [--check]`: every generated block of README.md and docs/*.md made again from
its JSON; with --check nothing is written, and the command fails where a block differs from its JSON."""

from __future__ import annotations

import functools
import json
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import BinaryIO

from benchmarks.documents.blocks import Block, BlockError, render_document
from world.cli import Parser, UsageError
from world.files import write_atomic

ROOT = Path(__file__).resolve().parent.parent.parent
PROG = "python -m benchmarks tables"


def documents(root: Path) -> list[str]:
    """The pages whose blocks are generated: README.md and every docs/*.md (relative to `root`)."""
    pages = sorted(p.relative_to(root).as_posix() for p in (root / "docs").glob("*.md"))
    return ["README.md", *pages]


def reader(root: Path) -> Callable[[str], object]:
    """A source's relative path to its parsed JSON, each file read once."""

    @functools.cache
    def read(source: str) -> object:
        try:
            return json.loads((root / source).read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise BlockError(f"{source}: {err}") from err

    return read


def render_all(root: Path, blocks: Sequence[Block], write: bool) -> list[Block]:
    """Every document's blocks made from their JSON under `root`; the documents that differ rewritten
    when `write`. Returns the blocks that differed."""
    registered = {b.document for b in blocks}
    pages = documents(root)
    missing = sorted(registered - set(pages))
    if missing:
        raise BlockError(f"the registry names {', '.join(missing)}, which is not there")
    read = reader(root)
    stale: list[Block] = []
    changed: dict[Path, str] = {}
    for document in pages:  # every page rendered before any is written: an error writes nothing
        path = root / document
        text = path.read_text()
        new, differ = render_document(text, document, blocks, read, root)
        stale += differ
        if new != text:
            changed[path] = new
    for path, new in changed.items() if write else ():
        write_atomic(path, functools.partial(_write_text, text=new))
    return stale


def _write_text(stream: BinaryIO, text: str) -> None:
    stream.write(text.encode())


def stale_line(stale: list[Block]) -> str:
    """The one line --check prints: the first block that differs, its document and its JSON."""
    first = stale[0]
    more = f" (and {len(stale) - 1} more blocks)" if len(stale) > 1 else ""
    return (
        f"{PROG}: {first.marker} in {first.document} differs from {', '.join(first.sources)}{more}: "
        f"run {PROG}"
    )


def main(argv: Sequence[str] | None = None, root: Path = ROOT, blocks: Sequence[Block] | None = None) -> int:
    parser = Parser(prog=PROG, description=__doc__)
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 where a block differs")
    if blocks is None:
        from benchmarks.documents.registry import BLOCKS

        blocks = BLOCKS
    try:
        args = parser.parse_args(sys.argv[1:] if argv is None else list(argv))
        stale = render_all(root, blocks, write=not args.check)
    except (UsageError, BlockError, OSError) as err:
        print(f"{PROG}: error: {err}", file=sys.stderr)
        return 2
    if args.check and stale:
        print(stale_line(stale), file=sys.stderr)
        return 1
    return 0
