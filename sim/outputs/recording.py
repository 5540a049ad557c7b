"""What a run leaves besides its metrics: video frames and plots, made from step records alone."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from estimation.patches import camera_label
from planning.registry import scheduler_label
from sim.environments.task import EpisodeResult, QuestionRecord, StatementRecord, StepRecord
from sim.outputs.overlay import (
    COP_COLOUR,
    ROBBER_COLOUR,
    OverheadProjection,
    belief_overlay,
    camera_panel,
    draw_patch,
    draw_path,
    draw_pose,
    text_panel,
)
from sim.outputs.plots import PlotFolder, Snapshot, save_series, save_snapshots
from sim.outputs.video import VideoWriter
from world import names
from world.errors import SceneError
from world.layout import CameraSpec, Layout

if TYPE_CHECKING:
    from sim.environments.by_scenario import Environment

OVERHEAD_SIZE = (960, 512)  # width, height of the overhead view in a video frame
PANEL_HEIGHT = 240
SNAPSHOTS = 6


def _overhead_camera(layout: Layout) -> CameraSpec:
    for camera in layout.cameras:
        if camera.name == names.OVERHEAD_CAMERA:
            return camera
    raise SceneError(
        f"scene {layout.scene!r} has no camera named {names.OVERHEAD_CAMERA!r}; a video needs one"
    )


@dataclass(frozen=True, eq=False)
class FrameContext:
    """What a frame needs besides its step record: the map, the grid's placement and the run's header."""

    layout: Layout
    grid_origin: tuple[float, float]
    grid_resolution: float
    steps: int
    scheduler: str
    voi_depth: int

    @classmethod
    def of(cls, episode: Environment) -> FrameContext:
        grid = episode.grid
        s = episode.settings
        return cls(
            episode.scene.layout,
            grid.origin,
            grid.resolution,
            s.steps,
            episode.scheduler_name,
            episode.voi_depth,
        )

    @cached_property
    def projection(self) -> OverheadProjection:
        return OverheadProjection.of(_overhead_camera(self.layout), *OVERHEAD_SIZE)


def answer_word(record: QuestionRecord) -> str:
    """'yes', 'no', "can't tell" or 'no answer in time' (the last two left the belief as it was)."""
    if record.answer is not None:
        return "yes" if record.answer else "no"
    return "can't tell" if record.cant_tell else "no answer in time"


def question_line(record: StepRecord, previous: str) -> str:
    """The text panel's question line: this step's question or a person's latest reply, else the
    last one shown."""
    line = previous
    for reply in (*record.heard, record.question):
        if isinstance(reply, StatementRecord):
            line = f"step {reply.step}: told '{reply.statement}'"
        elif reply is not None:
            voi = f"{reply.voi:.3f} {reply.voi_unit}" if np.isfinite(reply.voi) else "n/a"
            line = f"step {reply.step}: {reply.question} -> {answer_word(reply)} (VOI {voi})"
    return line


def _trust(record: StepRecord) -> str:
    """The filter's trust in the guard (the probability that an answer is right), where it has one."""
    r = record.guard_reliability
    return f"   guard trust {r:.2f}" if math.isfinite(r) else ""


def compose_frame(record: StepRecord, context: FrameContext, question: str) -> np.ndarray:
    """One video frame: the overhead view with the belief, the cop's view, and the text panel."""
    if record.overhead is None:
        raise ValueError("the step record has no overhead render (build the episode with overhead_size)")
    width, _ = OVERHEAD_SIZE
    projection = context.projection
    top = belief_overlay(
        record.overhead, record.belief, context.grid_origin, context.grid_resolution, projection
    )
    radius = context.layout.robot_radius
    asked = record.question.question if record.question is not None else None
    patches = context.layout.patch_cameras
    for i, camera in enumerate(patches):
        draw_patch(top, projection, camera.patch.corners(), str(i + 1), lit=asked == camera_label(i))
    draw_path(top, projection, record.path)
    draw_pose(top, projection, record.robber_pose, ROBBER_COLOUR, radius)
    if record.cop_pose is not None:
        draw_pose(top, projection, record.cop_pose, COP_COLOUR, radius)
    cam_w = PANEL_HEIGHT * 4 // 3
    det = record.detection
    box = None
    if det.detected and det.box is not None:
        x0, y0, x1, y1 = det.box
        box = (x0, y0, x1 - x0 + 1, y1 - y0 + 1)
    if patches:  # the grid world: the frame of the camera asked, if one was
        cam = camera_panel(record.camera, box, cam_w, PANEL_HEIGHT, label=(asked or "no camera").lower())
        seen = "target in the camera's view" if det.detected else "target not in the camera's view"
    else:
        cam = camera_panel(record.camera, box, cam_w, PANEL_HEIGHT)
        seen = (
            f"robber seen at {det.range:.2f} m"
            if det.detected and det.range is not None
            else "robber not in view"
        )
    lines = [
        f"step {record.step} / {context.steps}   t = {record.time:.0f} s   "
        f"scheduler {scheduler_label(context.scheduler, context.voi_depth)}",
        question,
        f"entropy {record.entropy:.2f} nats   MAP error {record.map_error:.2f} m" + _trust(record),
        f"CAPTURED at step {record.capture_step}" if record.captured else seen,
    ]
    panel = text_panel(lines, width - cam_w, PANEL_HEIGHT)
    return np.vstack([top, np.hstack([cam, panel])])


class Recorder:
    """Turns step records into video frames (when a video is given) and keeps what the plots need
    (when a plots folder is given). Needs nothing of the live episode. `video` and `plots` may be
    paths, or a VideoWriter and a PlotFolder already made (their temporary files reserved, so an
    unusable path failed before the run)."""

    def __init__(
        self,
        context: FrameContext,
        video: Path | VideoWriter | None = None,
        fps: float = 4.0,
        plots: Path | PlotFolder | None = None,
    ) -> None:
        self.context = context
        if video is not None:
            _overhead_camera(context.layout)  # a scene without one fails now, not at the first frame
        self.video = VideoWriter(video, fps=fps) if isinstance(video, Path | str) else video
        try:
            self.plots = PlotFolder(plots) if isinstance(plots, Path | str) else plots
        except BaseException:
            if self.video is not None:
                self.video.abort()
            raise
        self.last_question = "(no question yet)"
        self._history: list[Snapshot] = []  # every step's belief (float32), for the snapshot figure

    def add(self, record: StepRecord) -> None:
        self.last_question = question_line(record, self.last_question)
        if self.plots is not None:
            belief = record.belief.astype(np.float32)
            cop = None if record.cop_pose is None else record.cop_pose[:2]
            self._history.append(Snapshot(record.step, belief, cop, record.robber_pose[:2]))
        if self.video is not None:
            self.video.write(compose_frame(record, self.context, self.last_question))

    def snapshots(self) -> list[Snapshot]:
        """Up to SNAPSHOTS beliefs evenly spread over the steps run, the last one included."""
        if not self._history:
            return []
        picks = np.unique(np.round(np.linspace(0, len(self._history) - 1, SNAPSHOTS)).astype(int))
        return [self._history[i] for i in picks]

    def close(self) -> None:
        """Finish the video file (called on every way out of the run, Ctrl-C included); VideoError
        when it could not be finished (the old file is then untouched)."""
        if self.video is not None:
            self.video.close()

    def abort_video(self) -> None:
        """Drop the video (the old file of that name stays)."""
        if self.video is not None:
            self.video.abort()

    def abort(self) -> None:
        """Write nothing: drop the video and the plots' reservations (a run that failed)."""
        if self.video is not None:
            self.video.abort()
        if self.plots is not None:
            self.plots.discard()

    def finish(self, result: EpisodeResult) -> list[Path]:
        """Write the plots, if a folder was given; returns the files written. OutputError when one
        cannot be written (the ones before it stay written, the others are not)."""
        if self.plots is None:
            return []
        files = self.plots.files
        asked = [q.step for q in result.questions]
        entropy_title, error_title = "belief entropy", "distance from the MAP cell to the robber"
        layout, resolution = self.context.layout, self.context.grid_resolution
        try:
            return [
                save_series(
                    files["entropy.png"],
                    result.entropy,
                    "entropy (nats)",
                    entropy_title,
                    asked,
                    result.capture_step,
                ),
                save_series(
                    files["map_error.png"],
                    result.map_error_m,
                    "MAP error (m)",
                    error_title,
                    asked,
                    result.capture_step,
                ),
                save_snapshots(files["belief_snapshots.png"], self.snapshots(), layout, resolution),
            ]
        finally:
            self.plots.discard()  # whatever was not written
