"""Video frames: the overhead projection lands on the rendered robots; the MP4 writer's promises."""

from __future__ import annotations

import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from estimation.grid import Grid
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.outputs.overlay import OverheadProjection, belief_overlay
from sim.outputs.recording import OVERHEAD_SIZE, FrameContext, compose_frame, question_line
from sim.outputs.video import VideoWriter, read_video_info
from world import names
from world.simulation import World


@pytest.fixture(scope="module")
def world() -> World:
    w = World("fleming", seed=0)
    yield w
    w.close()


def _projection(world: World) -> OverheadProjection:
    camera = next(c for c in world.layout.cameras if c.name == names.OVERHEAD_CAMERA)
    return OverheadProjection.of(camera, *OVERHEAD_SIZE)


@pytest.mark.parametrize("robber_xy", [(-8.5, 0.0), (2.5, -2.6), (-4.0, 3.0)])
def test_projection_matches_the_rendered_robber(world: World, robber_xy: tuple[float, float]) -> None:
    world.reset(cop_pose=(0.0, 0.0, 0.0), robber_pose=(*robber_xy, 0.0))
    image = world.render(names.OVERHEAD_CAMERA, *OVERHEAD_SIZE).astype(int)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    magenta = (r > 180) & (b > 150) & (g < 90)
    vs, us = np.nonzero(magenta)
    assert len(us) > 50
    u, v = _projection(world).to_pixel(robber_xy)
    assert abs(us.mean() - u) < 2.5 and abs(vs.mean() - v) < 2.5


def test_belief_overlay_colours_only_where_the_mass_is(world: World) -> None:
    grid = Grid.for_layout(world.layout)
    image = world.render(names.OVERHEAD_CAMERA, *OVERHEAD_SIZE)
    belief = np.zeros(grid.shape)
    row, col = grid.cell_of((1.0, 0.5))
    belief[row, col] = 1.0
    out = belief_overlay(image, belief, grid.origin, grid.resolution, _projection(world))
    changed = np.argwhere(np.any(out != image, axis=-1))
    assert len(changed) > 0
    u, v = _projection(world).to_pixel(grid.centre_of(row, col))
    assert np.all(np.abs(changed[:, 1] - u) <= 6) and np.all(np.abs(changed[:, 0] - v) <= 6)


def test_writer_makes_an_h264_file_with_every_frame(tmp_path: Path) -> None:
    path = tmp_path / "clip.mp4"
    with VideoWriter(path, fps=5) as video:
        for i in range(7):
            video.write(np.full((64, 96, 3), 30 * i, np.uint8))
    assert read_video_info(path) == (7, 96, 64, "h264")
    assert not path.with_name("clip.mp4.part").exists()


def test_writer_refuses_odd_and_changing_sizes(tmp_path: Path) -> None:
    with VideoWriter(tmp_path / "odd.mp4") as video, pytest.raises(ValueError, match="even"):
        video.write(np.zeros((63, 96, 3), np.uint8))
    assert not (tmp_path / "odd.mp4").exists()
    with VideoWriter(tmp_path / "change.mp4") as video:
        video.write(np.zeros((64, 96, 3), np.uint8))
        with pytest.raises(ValueError, match="differs"):
            video.write(np.zeros((64, 64, 3), np.uint8))
    assert read_video_info(tmp_path / "change.mp4")[0] == 1


def test_an_old_file_is_replaced_only_by_a_finished_one(tmp_path: Path) -> None:
    path = tmp_path / "keep.mp4"
    path.write_bytes(b"old video")
    video = VideoWriter(path)
    video.write(np.zeros((32, 32, 3), np.uint8))
    assert path.read_bytes() == b"old video"  # still writing to the .part file
    video.close()
    assert read_video_info(path)[0] == 1


def _frames_of(records: list, context: FrameContext) -> list[np.ndarray]:
    line, out = "(no question yet)", []
    for record in records:
        line = question_line(record, line)
        out.append(compose_frame(record, context, line))
    return out


@pytest.mark.slow
def test_frames_are_made_from_records_alone_even_in_another_process() -> None:
    settings = EpisodeSettings(steps=3, continue_after_capture=True)
    with Episode("fleming", settings, overhead_size=OVERHEAD_SIZE) as episode:
        episode.reset(0)
        records = [episode.step(0 if k == 0 else None)[1] for k in range(3)]
        context = FrameContext.of(episode)
    here = _frames_of(records, context)
    with ProcessPoolExecutor(1, mp_context=mp.get_context("spawn")) as pool:
        there = pool.submit(_frames_of, records, context).result(timeout=120)
    assert len(there) == 3 and all(np.array_equal(a, b) for a, b in zip(here, there, strict=True))
    assert here[0].shape == (OVERHEAD_SIZE[1] + 240, OVERHEAD_SIZE[0], 3)
