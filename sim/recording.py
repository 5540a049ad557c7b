"""What a run leaves behind besides its metrics: the video frames and the plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim import names
from sim.episode import Episode, EpisodeResult, StepRecord
from sim.layout import CameraSpec
from sim.overlay import (
    COP_COLOUR,
    ROBBER_COLOUR,
    OverheadProjection,
    belief_overlay,
    camera_panel,
    draw_path,
    draw_pose,
    text_panel,
)
from sim.plots import Snapshot, save_series, save_snapshots
from sim.video import VideoWriter

OVERHEAD_SIZE = (960, 512)  # width, height of the overhead view in a video frame
PANEL_HEIGHT = 240
SNAPSHOTS = 6


def _overhead_camera(episode: Episode) -> CameraSpec:
    for camera in episode.scene.layout.cameras:
        if camera.name == names.OVERHEAD_CAMERA:
            return camera
    raise ValueError(f"scene {episode.scene.name!r} has no {names.OVERHEAD_CAMERA!r} camera")


class Recorder:
    """Turns step records into video frames (when a video path is given) and keeps what the plots
    need (when a plots folder is given)."""

    def __init__(
        self, episode: Episode, video: Path | None = None, fps: float = 4.0, plots: Path | None = None
    ) -> None:
        self.episode = episode
        self.video = VideoWriter(video, fps=fps) if video is not None else None
        self.plots = plots
        self.projection = OverheadProjection.of(_overhead_camera(episode), *OVERHEAD_SIZE)
        self.last_question = "(no question yet)"
        self._history: list[Snapshot] = []  # every step's belief (float32), for the snapshot figure

    def add(self, record: StepRecord) -> None:
        if record.question is not None:
            q = record.question
            voi = f"{q.voi:.3f} nats" if np.isfinite(q.voi) else "n/a"
            self.last_question = f"step {q.step}: {q.question} -> {'yes' if q.answer else 'no'} (VOI {voi})"
        if self.plots is not None:
            self._history.append(
                Snapshot(
                    record.step, record.belief.astype(np.float32), record.cop_pose[:2], record.robber_pose[:2]
                )
            )
        if self.video is not None:
            self.video.write(self.frame(record))

    def frame(self, record: StepRecord) -> np.ndarray:
        """One video frame: overhead view with the belief, the cop's view, and the text panel."""
        episode = self.episode
        width, height = OVERHEAD_SIZE
        overhead = episode.world.render(names.OVERHEAD_CAMERA, width, height)
        grid = episode.grid
        top = belief_overlay(overhead, record.belief, grid.origin, grid.resolution, self.projection)
        radius = episode.scene.layout.robot_radius
        draw_path(top, self.projection, record.path)
        draw_pose(top, self.projection, record.robber_pose, ROBBER_COLOUR, radius)
        draw_pose(top, self.projection, record.cop_pose, COP_COLOUR, radius)
        cam_w = PANEL_HEIGHT * 4 // 3
        box = None
        if record.detection.detected and record.detection.box is not None:
            x0, y0, x1, y1 = record.detection.box
            box = (x0, y0, x1 - x0 + 1, y1 - y0 + 1)
        cam = camera_panel(record.camera, box, cam_w, PANEL_HEIGHT)
        s = episode.settings
        det = record.detection
        seen = (
            f"robber seen at {det.range:.2f} m"
            if det.detected and det.range is not None
            else "robber not in view"
        )
        status = f"CAPTURED at step {episode.capture_step}" if record.captured else seen
        lines = [
            f"step {record.step} / {s.steps}   t = {record.time:.0f} s   "
            f"scheduler {s.scheduler} (T={s.horizon})",
            self.last_question,
            f"entropy {record.entropy:.2f} nats   MAP error {record.map_error:.2f} m",
            status,
        ]
        panel = text_panel(lines, width - cam_w, PANEL_HEIGHT)
        return np.vstack([top, np.hstack([cam, panel])])

    def snapshots(self) -> list[Snapshot]:
        """Up to SNAPSHOTS beliefs evenly spread over the steps run, the last one included."""
        if not self._history:
            return []
        picks = np.unique(np.round(np.linspace(0, len(self._history) - 1, SNAPSHOTS)).astype(int))
        return [self._history[i] for i in picks]

    def close(self) -> None:
        """Finish the video file (called on every way out of the run, Ctrl-C included)."""
        if self.video is not None:
            self.video.close()

    def finish(self, result: EpisodeResult) -> list[Path]:
        """Write the plots, if a folder was given; returns the files written."""
        if self.plots is None:
            return []
        self.plots.mkdir(parents=True, exist_ok=True)
        asked = [q.step for q in result.questions]
        return [
            save_series(
                self.plots / "entropy.png",
                result.entropy,
                "entropy (nats)",
                "belief entropy",
                asked,
                result.capture_step,
            ),
            save_series(
                self.plots / "map_error.png",
                result.map_error_m,
                "MAP error (m)",
                "distance from the MAP cell to the robber",
                asked,
                result.capture_step,
            ),
            save_snapshots(
                self.plots / "belief_snapshots.png",
                self.snapshots(),
                self.episode.scene.layout,
                self.episode.grid.resolution,
            ),
        ]
