"""H.264 (yuv420p) MP4 writer that browsers play, safe against interruption."""

from __future__ import annotations

import os
from collections.abc import Generator
from pathlib import Path
from types import TracebackType

import imageio_ffmpeg
import numpy as np


class VideoWriter:
    """Writes RGB frames of one fixed size to an MP4 file.

    Frames go to `<path>.part` while the run lasts; `close()` (also on Ctrl-C, through the context
    manager) finishes the stream and moves it onto `path`, so `path` is always a whole, playable file
    and an older file of that name is only replaced by a finished one. ffmpeg runs in its own process
    group, so a Ctrl-C in the terminal does not kill it before the stream is finished.
    """

    def __init__(self, path: Path | str, fps: float = 4.0, quality: float = 7.0) -> None:
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.fps = float(fps)
        self.quality = float(quality)
        self.frames = 0
        self._size: tuple[int, int] | None = None
        self._gen: Generator[None, np.ndarray, None] | None = None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def write(self, frame: np.ndarray) -> None:
        """Append one (H, W, 3) uint8 RGB frame; H and W must be even and fixed for the file."""
        frame = np.ascontiguousarray(frame, dtype=np.uint8)
        if frame.ndim != 3 or frame.shape[2] != 3:
            raise ValueError(f"a video frame must be (H, W, 3) RGB, got {frame.shape}")
        height, width = frame.shape[:2]
        if self._gen is None:
            if width % 2 or height % 2:
                raise ValueError(f"H.264 yuv420p needs even frame sizes, got {width}x{height}")
            self._size = (width, height)
            self.part.unlink(missing_ok=True)
            gen = imageio_ffmpeg.write_frames(
                str(self.part),
                (width, height),
                fps=self.fps,
                quality=self.quality,
                codec="libx264",
                pix_fmt_out="yuv420p",
                macro_block_size=2,
                output_params=["-preset", "veryfast", "-movflags", "+faststart", "-f", "mp4"],
            )
            gen.send(None)
            self._gen = gen
        elif (width, height) != self._size:
            raise ValueError(f"frame size {width}x{height} differs from the video's {self._size}")
        assert self._gen is not None
        self._gen.send(frame)
        self.frames += 1

    def close(self) -> None:
        """Finish the file (idempotent). A writer that got no frame leaves no file behind."""
        if self._gen is None:
            return
        gen, self._gen = self._gen, None
        gen.close()
        os.replace(self.part, self.path)


def read_video_info(path: Path | str) -> tuple[int, int, int, str]:
    """(frames, width, height, codec) of a video file, by decoding it with ffmpeg."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = reader.__next__()
    count = sum(1 for _ in reader)
    width, height = meta["size"]
    return count, int(width), int(height), str(meta.get("codec", ""))
