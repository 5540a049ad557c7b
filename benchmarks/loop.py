"""Closed-loop speed: 400 decision steps of the Fleming search, with and without video (exact
myopic VOI), and without video for the main command's default (the shipped network at depth 3)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.outputs.recording import OVERHEAD_SIZE, FrameContext, Recorder
from sim.outputs.video import read_video_info

TARGET_VIDEO_WALL_S = 60.0  # 400 steps with video on this 2-core CPU


SEED = 11


def _timed_run(settings: EpisodeSettings, video: Path | None) -> tuple[float, int]:
    episode = Episode("fleming", settings, overhead_size=OVERHEAD_SIZE if video is not None else None)
    recorder = Recorder(FrameContext.of(episode), video=video)
    try:
        start = time.perf_counter()
        result = episode.run(SEED, recorder.add)
        recorder.close()
        wall = time.perf_counter() - start
    finally:
        episode.close()
    return wall, result.steps


def run(quick: bool = False) -> dict:
    steps = 60 if quick else 400
    # Exact myopic VOI asks every 5 steps; the run goes on after a capture so that every step is timed.
    settings = EpisodeSettings(
        steps=steps, scheduler="exact", voi_depth=1, continue_after_capture=True, questions="paper"
    )
    wall_plain, n_plain = _timed_run(settings, None)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "loop.mp4"
        wall_video, n_video = _timed_run(settings, path)
        frames, width, height, codec = read_video_info(path)
        size_mb = path.stat().st_size / 2**20
    # the main command's own default: the shipped network at depth 3
    default = EpisodeSettings(steps=steps, scheduler="cnn", voi_depth=3, continue_after_capture=True)
    wall_default, n_default = _timed_run(default, None)
    return {
        "steps": steps,
        "scheduler": settings.scheduler,
        "steps_per_s": {
            "without_video": round(n_plain / wall_plain, 2),
            "with_video": round(n_video / wall_video, 2),
        },
        "wall_s": {"without_video": round(wall_plain, 2), "with_video": round(wall_video, 2)},
        "cnn_depth3_steps_per_s": round(n_default / wall_default, 2),
        "video": {"frames": frames, "size": f"{width}x{height}", "codec": codec, "mb": round(size_mb, 2)},
        "target_video_wall_s": TARGET_VIDEO_WALL_S * steps / 400,
        "target_met": wall_video <= TARGET_VIDEO_WALL_S * steps / 400,
    }
