"""H.264 (yuv420p) MP4 writer that browsers play; only a finished, verified file replaces an old one."""

from __future__ import annotations

import collections
import errno
import os
import re
import subprocess
import threading
from fractions import Fraction
from pathlib import Path
from types import TracebackType
from typing import IO

import cv2
import imageio_ffmpeg
import numpy as np

from world.files import OutputError, PendingFile
from world.stopping import signals_held

# Errors of the operating system that ffmpeg may report in its own words; named alone when seen.
_OS_ERRORS = tuple(os.strerror(e) for e in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO, errno.EROFS))


class VideoError(OutputError):
    """The video could not be finished (the encoder failed, the disk is full, a frame was cut
    short); its temporary file is gone and an older file of that name is untouched."""


class VideoWriter:
    """Writes RGB frames of one fixed size to an MP4 file through ffmpeg (imageio-ffmpeg's binary).

    Creating the writer creates `<path>.part` (an unusable path fails at once, with OutputError).
    Frames are piped to ffmpeg, which writes the part; `close()` (also on Ctrl-C, through the
    context manager) ends the stream and moves the part onto `path` only when ffmpeg exited 0 and
    the file opens with every frame written; otherwise it removes the part and raises VideoError.
    A frame whose writing was interrupted (a second Ctrl-C) spoils the stream, so that video is
    dropped too. ffmpeg runs in its own session, so a Ctrl-C in the terminal does not kill it.
    """

    def __init__(self, path: Path | str, fps: float = 4.0, quality: float = 7.0) -> None:
        if not 1.0 <= quality <= 10.0:
            raise ValueError(f"quality must lie in [1, 10], got {quality}")
        self.path = Path(path)
        self.fps = float(fps)
        self.quality = float(quality)
        self.frames = 0
        self._file = PendingFile(self.path)
        self.part = self._file.part
        self._size: tuple[int, int] | None = None
        self._process: subprocess.Popen[bytes] | None = None
        self._stderr: collections.deque[str] = collections.deque(maxlen=20)
        self._reader: threading.Thread | None = None
        self._spoiled: str | None = None  # why the stream cannot be finished, once it cannot
        self._closed = False

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    @property
    def ffmpeg_pid(self) -> int | None:
        """The encoder's process id while it runs (None before the first frame)."""
        return None if self._process is None else self._process.pid

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 RGB frame; H and W must be even and fixed for the file."""
        if self._closed:
            raise RuntimeError(f"the video {self.path} is closed")
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"a video frame must be (H, W, 3) RGB, got {frame.shape}")
        height, width = frame.shape[:2]
        if self._process is None:
            if width % 2 or height % 2:
                raise ValueError(f"H.264 yuv420p needs even frame sizes, got {width}x{height}")
            self._size = (width, height)
            self._start(width, height)
        elif (width, height) != self._size:
            raise ValueError(f"frame size {width}x{height} differs from the video's {self._size}")
        if self._spoiled is not None:
            raise VideoError(self._spoiled)
        assert self._process is not None and self._process.stdin is not None
        try:
            self._process.stdin.write(frame.data)
            self._process.stdin.flush()
        except BrokenPipeError:
            self._process.wait()
            self._spoiled = f"cannot write {self.path}: ffmpeg stopped: {self._ffmpeg_says()}"
            raise VideoError(self._spoiled) from None
        except BaseException:  # interrupted part way: the stream lost its frame boundary
            self._spoiled = f"the video {self.path} was not finished: a frame was cut short"
            raise
        self.frames += 1

    def _start(self, width: int, height: int) -> None:
        crf = int((1.0 - self.quality / 10.0) * 51)
        command = [
            imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-nostdin", "-v", "error",
            "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
            "-r", str(Fraction(self.fps).limit_denominator(1000)), "-i", "pipe:0", "-an",
            "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", str(crf), "-preset", "veryfast",
            "-movflags", "+faststart", "-f", "mp4", str(self.part),
        ]  # fmt: skip
        # A stop signal while the encoder starts would leave it running unknown to this writer (and free
        # to create the temporary file again after it was removed): the signals wait until it is known.
        try:
            with signals_held():
                self._process = subprocess.Popen(
                    command,
                    stdin=subprocess.PIPE,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.PIPE,
                    start_new_session=True,
                )
        except OSError as err:
            raise VideoError(f"cannot start ffmpeg for {self.path}: {err.strerror or err}") from None
        assert self._process.stderr is not None
        self._reader = threading.Thread(
            target=self._read_stderr, args=(self._process.stderr,), name="ffmpeg-stderr", daemon=True
        )
        self._reader.start()

    def _read_stderr(self, stream: IO[bytes]) -> None:
        for raw in stream:
            line = raw.decode(errors="replace").strip()
            if line:
                self._stderr.append(line)

    def _ffmpeg_says(self) -> str:
        """ffmpeg's reason in a few words: an operating-system error it names, else its last line."""
        if self._reader is not None:
            self._reader.join(timeout=5)
        lines = list(self._stderr)
        for message in _OS_ERRORS:
            if any(message in line for line in lines):
                return message
        if not lines:
            code = None if self._process is None else self._process.returncode
            return f"exit status {code}"
        return re.sub(r"^\[[^\]]*\]\s*", "", lines[-1])

    def close(self) -> None:
        """Finish the file (idempotent). A writer that got no frame leaves no file behind.
        VideoError, with the part removed and `path` untouched, when the video is not whole."""
        if self._closed:
            return
        self._closed = True
        process = self._process
        if process is None:
            self._file.discard()
            return
        try:
            if self._spoiled is not None:
                raise VideoError(self._spoiled)
            assert process.stdin is not None
            try:
                process.stdin.close()
            except BrokenPipeError:
                pass
            code = process.wait()
            if code != 0:
                raise VideoError(f"cannot write {self.path}: ffmpeg failed: {self._ffmpeg_says()}")
            problem = verify_video(self.part, self.frames)
            if problem is not None:
                raise VideoError(f"cannot write {self.path}: {problem}")
            self._file.commit()
        except BaseException:
            self._abort()
            raise

    def abort(self) -> None:
        """Drop the video: stop ffmpeg, remove the part; `path` keeps what it held (idempotent)."""
        self._closed = True
        self._abort()

    def _abort(self) -> None:
        process = self._process
        if process is not None and process.poll() is None:
            process.kill()
            process.wait()
        if process is not None and process.stdin is not None:
            try:
                process.stdin.close()
            except OSError:
                pass
        self._file.discard()


def verify_video(path: Path | str, frames: int) -> str | None:
    """None when the file opens as a video of `frames` frames whose first and last frames decode;
    else what is wrong with it."""
    capture = cv2.VideoCapture(str(path), cv2.CAP_FFMPEG)
    try:
        if not capture.isOpened():
            return "the encoded file does not open"
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        if count != frames:
            return f"the encoded file holds {count} frames, not {frames}"
        ok, _ = capture.read()
        if ok and frames > 1:
            capture.set(cv2.CAP_PROP_POS_FRAMES, frames - 1)
            ok, _ = capture.read()
        return None if ok else "the encoded file does not decode"
    finally:
        capture.release()


def read_video_info(path: Path | str) -> tuple[int, int, int, str]:
    """(frames, width, height, codec) of a video file, by decoding it with ffmpeg."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    count = sum(1 for _ in reader)
    width, height = meta["size"]
    return count, int(width), int(height), str(meta.get("codec", ""))
