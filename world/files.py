"""Output files replaced only by finished ones: written to `<name>.part` beside them, then moved."""

from __future__ import annotations

import errno
import fcntl
import json
import os
import stat
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

from world.stopping import signals_held

PART_SUFFIX = ".part"
# What reading a NumPy .npz archive raises for a file that is not a whole one: a damaged zip (its
# directory, a member's CRC), a truncated member, or a compressed member whose stream is damaged
# (zlib's own error, raised only when that member is read).
NPZ_READ_ERRORS = (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, zlib.error)


class OutputError(OSError):
    """An output file that cannot be written (an unusable path, a full disk, a failed encoder);
    the message is one line for the user. An older file of that name is left as it was."""


def part_path(path: Path) -> Path:
    """The temporary name an output is written under: `<name>.part` in the same folder."""
    return path.with_name(path.name + PART_SUFFIX)


def reason(err: OSError) -> str:
    """The operating system's words for an error ('No space left on device')."""
    return err.strerror or str(err)


def is_folder(path: Path) -> bool:
    """Whether `path` is a folder; False for a path the system cannot even look up (a name too long,
    a loop of links), which then fails with its own reason when it is written."""
    try:
        return path.is_dir()
    except OSError:
        return False


def is_file(path: Path) -> bool:
    """Whether `path` is a file; False for a path the system cannot even look up (a name too long)."""
    try:
        return path.is_file()
    except OSError:
        return False


def exists(path: Path) -> bool:
    """Whether `path` exists; False for a path the system cannot even look up (a name too long)."""
    try:
        return path.exists()
    except OSError:
        return False


def special_kind(path: Path) -> str | None:
    """What `path` is when it exists but is neither a regular file nor a folder ('a fifo', 'a socket',
    'a device'); None otherwise (links followed)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    if stat.S_ISFIFO(mode):
        return "a fifo"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return None


def input_fault(path: Path) -> str | None:
    """Why `path` cannot be read as an input file, in words that follow its name ('does not exist',
    'is a folder, not a file', 'is a fifo, not a regular file'); None for a regular file."""
    if is_file(path):
        return None
    if is_folder(path):
        return "is a folder, not a file"
    kind = special_kind(path)
    if kind is not None:
        return f"is {kind}, not a regular file"
    return "does not exist"


class PendingFile:
    """An output on its way to `path`. Creating one creates `<name>.part` (replacing a stale one
    left by a killed run) and locks it, so an unusable path fails before any work and two runs
    cannot write the same file at once. `commit()` flushes the part to disk and moves
    it onto `path`; `discard()` removes it. Whatever fails while committing, the part is removed
    and `path` keeps its old content."""

    def __init__(self, path: Path | str) -> None:
        self.path = Path(path)
        self.part = part_path(self.path)
        if is_folder(self.path):
            raise OutputError(f"cannot write {self.path}: it is a folder")
        kind = special_kind(self.path)
        if kind is not None:  # replacing it would take it from whoever reads or writes it
            raise OutputError(f"cannot write {self.path}: it is {kind}, not a regular file")
        self._fd: int | None = None
        try:
            with signals_held():  # a stop signal now would leave a part that nobody removes
                self._create()
        except BaseException:  # a stop signal held meanwhile comes as the block ends: no part stays
            self.discard()
            raise

    def _create(self) -> None:
        try:
            # A part left by a killed run is taken over only when no live process holds its lock,
            # and then replaced by a new file: an encoder that outlived its run may still write
            # into the old one. A symbolic link planted under the part's name is removed, never
            # followed (its target is left as it was).
            if self.part.is_symlink():
                self.part.unlink()
            flags = os.O_WRONLY | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW
            stale = self._locked(os.open(self.part, flags, 0o666))
            try:
                self.part.unlink()
                fd = os.open(self.part, flags | os.O_EXCL, 0o666)
            finally:
                os.close(stale)
            self._fd = self._locked(fd)
        except OutputError:
            raise
        except FileExistsError:
            raise OutputError(f"cannot write {self.path}: another process is writing it") from None
        except OSError as err:
            raise OutputError(f"cannot write {self.path}: {reason(err)}") from None

    def _locked(self, fd: int) -> int:
        """`fd`, locked for this process; OutputError (fd closed) when another process holds it."""
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.EAGAIN, errno.EWOULDBLOCK):
                raise OutputError(f"cannot write {self.path}: another process is writing it") from None
            raise
        return fd

    @property
    def open(self) -> bool:
        """True until the file is committed or discarded."""
        return self._fd is not None

    def commit(self, write: Callable[[BinaryIO], object] | None = None) -> Path:
        """Fill the part with `write` (None: someone else, such as an encoder, already wrote it),
        flush it to disk and move it onto `path`. OutputError (part removed) when that fails."""
        if self._fd is None:
            raise RuntimeError(f"{self.part} was already committed or discarded")
        fd = self._fd
        try:
            if write is not None:
                os.ftruncate(fd, 0)
                with os.fdopen(os.dup(fd), "wb") as f:
                    write(f)
            os.fsync(fd)  # a full disk may only say so now
            os.replace(self.part, self.path)
        except OSError as err:
            self.discard()
            raise OutputError(f"cannot write {self.path}: {reason(err)}") from None
        except BaseException:
            self.discard()
            raise
        self._fd = None
        os.close(fd)
        return self.path

    def discard(self) -> None:
        """Remove the part (idempotent); `path` keeps whatever it held."""
        if self._fd is None:
            return
        with signals_held():  # a stop signal now would leave the part behind
            fd, self._fd = self._fd, None
            try:
                self.part.unlink(missing_ok=True)
            finally:
                os.close(fd)

    def __enter__(self) -> PendingFile:
        return self

    def __exit__(self, *exc: object) -> None:
        self.discard()


def write_atomic(path: Path, write: Callable[[BinaryIO], object]) -> Path:
    """Write `path` through `<name>.part`, so it is never half-written: an existing file is
    replaced only once `write` has finished and the data is on disk. OutputError otherwise."""
    return PendingFile(path).commit(write)


def bytes_writer(data: bytes) -> Callable[[BinaryIO], object]:
    """What writes `data` into a file (for `write_atomic` and `PendingFile.commit`)."""
    return lambda f: f.write(data)


def json_writer(payload: dict) -> Callable[[BinaryIO], object]:
    """What writes `payload` as JSON (one object, a newline after it) into a file."""
    return bytes_writer((json.dumps(payload) + "\n").encode())


def write_json_atomic(path: Path, payload: dict) -> Path:
    """Write JSON (one object, a newline after it) through a temporary file."""
    return write_atomic(path, json_writer(payload))
