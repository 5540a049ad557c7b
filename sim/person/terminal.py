"""The guard on a terminal: each question with the path of a security-camera snapshot; y / n / Enter
("I can't tell") or a free statement on a line, read in a thread of its own."""

from __future__ import annotations

import threading
from pathlib import Path
from typing import TextIO

import cv2
import numpy as np

from sim.person.guard import Desk, GuardView, Reply
from world.files import write_atomic
from world.layout import CameraSpec

MAX_STATEMENT = 200  # characters of a statement, as on the web page
HIGHLIGHT = (255, 190, 40)  # RGB border of the camera the question is about
COLUMNS = 3


def snapshot(cameras: tuple[CameraSpec, ...], frames: dict[str, np.ndarray], asked: str | None) -> np.ndarray:
    """All security frames in one RGB image, each labelled with its room, the asked camera framed."""
    tiles = []
    for camera in cameras:
        tile = frames[camera.name].copy()
        if camera.name == asked:
            cv2.rectangle(tile, (0, 0), (tile.shape[1] - 1, tile.shape[0] - 1), HIGHLIGHT, 6)
        label = f"{camera.room}{'  <- asked' if camera.name == asked else ''}"
        cv2.putText(tile, label, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
        tiles.append(tile)
    while len(tiles) % COLUMNS:
        tiles.append(np.zeros_like(tiles[0]))
    rows = [np.hstack(tiles[i : i + COLUMNS]) for i in range(0, len(tiles), COLUMNS)]
    return np.vstack(rows)


class TerminalGuard:
    """A person at a terminal as the episode's Guard."""

    source = "terminal"

    def __init__(
        self,
        desk: Desk,
        cameras: tuple[CameraSpec, ...],
        folder: Path,
        stdin: TextIO,
        stdout: TextIO,
        learns: bool = False,
    ) -> None:
        """`learns`: the filter learns how far to trust the person's answers (said at the start)."""
        self.desk, self.cameras, self.folder = desk, cameras, folder
        self.learns = learns
        self.stdin, self.stdout = stdin, stdout
        self._frames: dict[str, np.ndarray] = {}
        self._question: int | None = None
        self._shown: int | None = None
        self._snapshot: Path | None = None  # the latest question's snapshot file
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, name="guard-terminal", daemon=True)

    def start(self) -> None:
        self._say(
            "You are the security guard. Answer each question with y (yes), n (no) or Enter (I can't "
            "tell); type a statement such as 'The robber is inside the kitchen' at any time."
        )
        self._say(
            "The cop learns how far to trust your answers from how well they fit what its camera sees "
            "(--no-learn-guard: it trusts you as its model guard)."
            if self.learns
            else "The cop trusts your answers as much as its model guard's (--no-learn-guard)."
        )
        self._reader.start()

    def show(self, view: GuardView) -> None:
        if view.cameras is not None:
            self._frames = view.cameras
        q = view.question
        with self._lock:
            self._question = None if q is None or view.done else q.id
        if q is not None and q.id != self._shown:
            self._shown = q.id
            path = self.folder / f"question_{q.id:03d}_step_{q.step:04d}.png"
            image = snapshot(self.cameras, self._frames, q.camera)
            ok, data = cv2.imencode(".png", image[..., ::-1])
            if ok:
                write_atomic(path, lambda f: f.write(data.tobytes()))
                if self._snapshot is not None:  # only the open question's snapshot is kept
                    self._snapshot.unlink(missing_ok=True)
                self._snapshot = path
            room = f" (about the {q.room.lower()})" if q.room else ""
            self._say(f"step {q.step}: {q.text}{room}  cameras: {path}")
            self._say(f"  y / n / Enter (can't tell), {q.timeout_s:g} s to answer > ")
        if view.message:
            self._say(f"  [{view.message}]")

    def _say(self, line: str) -> None:
        print(line, file=self.stdout, flush=True)

    def _read(self) -> None:
        for line in self.stdin:
            text = line.strip()
            with self._lock:
                question = self._question
            word = text.lower()
            if word in ("y", "yes", "n", "no", ""):
                if question is None:
                    continue
                answer = None if not word else word.startswith("y")
                self.desk.submit(Reply(self.source, question_id=question, answer=answer))
            elif len(text) > MAX_STATEMENT:
                self._say(f"  [a statement is at most {MAX_STATEMENT} characters, not {len(text):,}]")
            else:
                outcome = self.desk.submit(Reply(self.source, statement=text)).result()
                if not outcome.ok:
                    self._say(f"  [{outcome.message}]")
