"""Output files replaced only by finished ones: written to a temporary name in the same folder, then moved."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO


def write_atomic(path: Path, write: Callable[[BinaryIO], object]) -> None:
    """Write `path` through a temporary file beside it, so it is never half-written: an existing
    file is replaced only once `write` has finished (whatever fails, the temporary file goes)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent if str(path.parent) else ".")
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # the permissions an ordinary new file would get
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json_atomic(path: Path, payload: dict) -> None:
    """Write JSON (one object, a newline after it) through a temporary file."""
    write_atomic(path, lambda f: f.write((json.dumps(payload) + "\n").encode()))
