"""The OpenCV detector on real rendered frames and on synthetic ones."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from estimation.detector import Detection, DetectorSettings, detect, robber_mask
from world.simulation import World


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    with World("fleming", seed=0) as w:
        yield w


@pytest.fixture(scope="module")
def detector(world: World) -> DetectorSettings:
    return DetectorSettings.for_layout(world.layout)


def frame(world: World, cop: tuple[float, float, float], robber: tuple[float, float, float]) -> np.ndarray:
    world.reset(cop_pose=cop, robber_pose=robber)
    return world.render("cop_camera", 320, 240)


def test_robber_shape_matches_the_scene(world: World) -> None:
    model = world.scene.model
    shape = world.layout.robber_shape  # read from the scene file
    base = model.geom("robber_base")
    tower = model.geom("robber_tower")
    assert shape.base_radius == pytest.approx(base.size[0])
    assert shape.base_bottom == pytest.approx(base.pos[2] - base.size[1])
    assert shape.base_top == pytest.approx(base.pos[2] + base.size[1])
    assert shape.tower_radius == pytest.approx(tower.size[0])
    assert shape.top == pytest.approx(tower.pos[2] + tower.size[1])


@pytest.mark.parametrize(
    "robber",
    [(1.5, 0.0, 0.0), (2.5, 0.6, 1.0), (0.9, -0.3, 2.0)],
    ids=["ahead", "left-far", "right-near"],
)
def test_detects_the_robber_in_view(
    world: World, detector: DetectorSettings, robber: tuple[float, float, float]
) -> None:
    detection = detect(frame(world, (0.0, 0.0, 0.0), robber), detector)
    assert detection.detected and detection.point is not None and detection.range is not None
    assert np.hypot(detection.point[0] - robber[0], detection.point[1] - robber[1]) < 0.08
    assert np.degrees(detection.bearing) == pytest.approx(
        np.degrees(np.arctan2(robber[1], robber[0])), abs=1.5
    )
    assert detection.within(1.0) == (np.hypot(*robber[:2]) <= 1.0)


def test_no_detection_without_the_robber_in_view(world: World, detector: DetectorSettings) -> None:
    assert not detect(frame(world, (0.0, 0.0, 0.0), (-2.0, 0.0, 0.0)), detector).detected  # behind the cop
    assert not detect(
        frame(world, (-4.0, 0.6, np.pi / 2), (-4.0, 2.4, 0.0)), detector
    ).detected  # behind a wall
    assert not detect(
        frame(world, (-8.0, 0.0, 0.0), (-3.5, 0.2, 0.0)), detector
    ).detected  # 4.4 m: out of range


def test_synthetic_frames(detector: DetectorSettings) -> None:
    blank = np.full((120, 160, 3), 128, dtype=np.uint8)
    assert detect(blank, detector) == Detection(False)
    speck = blank.copy()
    speck[60:62, 80:82] = (242, 13, 217)  # 4 magenta pixels: noise, not a robber
    assert not detect(speck, detector).detected
    red = blank.copy()
    red[40:80, 60:80] = (220, 30, 30)  # red is not the robber's colour
    assert robber_mask(red, detector).max() == 0
