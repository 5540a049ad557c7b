"""The camera likelihood on the grid: geometry, visibility, rates, and the two scenarios."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from estimation.belief import Belief, uniform_prior, update
from estimation.calibration import true_cell, truth_level
from estimation.camera import CameraModel, CameraSensor
from estimation.detector import NO_DETECTION, Detection, DetectorSettings, detect
from estimation.grid import Grid
from estimation.motion import motion_model
from estimation.pinhole import CameraGeometry
from world.simulation import World


@pytest.fixture(scope="module")
def world() -> Iterator[World]:
    with World("fleming", seed=0) as w:
        yield w


@pytest.fixture(scope="module")
def sensor(world: World) -> CameraSensor:
    return CameraSensor.of(Grid.for_layout(world.layout))


@pytest.fixture(scope="module")
def detector(world: World) -> DetectorSettings:
    return DetectorSettings.for_layout(world.layout)


def test_geometry_matches_the_scene(world: World) -> None:
    camera = world.scene.model.camera("cop_camera")
    geometry = CameraGeometry.of(world.layout.cop_camera)
    assert (geometry.forward, 0.0, geometry.height) == pytest.approx(tuple(camera.pos))
    assert geometry.fovy_deg == pytest.approx(float(camera.fovy[0]))
    # The camera looks along -z of its frame: forward and tilt_deg below the horizon.
    w, x, y, z = camera.quat
    look = -np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    assert np.degrees(np.arcsin(-look[2])) == pytest.approx(geometry.tilt_deg, abs=0.05)
    assert np.degrees(geometry.hfov) == pytest.approx(57.0, abs=0.2)


def test_visibility_is_the_view_cone_cut_by_walls(sensor: CameraSensor) -> None:
    grid = sensor.grid
    cop = (-4.0, 0.0, np.pi / 2)  # hallway, facing the kitchen wall at y = 1.4
    visible = sensor.visibility(cop)
    assert visible[grid.cell_of((-4.0, 1.0))]
    assert not visible[grid.cell_of((-4.0, 2.0))]  # behind the wall
    assert not visible[grid.cell_of((-4.0, -0.6))]  # behind the cop
    assert not visible[grid.cell_of((-3.0, 0.6))]  # outside the 57 deg view
    distance, bearing = sensor.polar(cop)
    assert np.all(distance[visible] <= 3.0)
    assert np.all(np.abs(bearing[visible]) <= np.radians(28.6))


@pytest.mark.slow
def test_visibility_against_a_plain_loop(sensor: CameraSensor) -> None:
    """Same rule by explicit loops: sample each ray as often as the vectorised code (half a cell
    over the longest ray), endpoint included; and nearly the same answer with 300 samples a ray."""
    grid = sensor.grid
    cop = (-1.0, 0.3, -2.4)
    cam = np.array(sensor.model.geometry.position(cop))
    visible = sensor.visibility(cop)
    rng, bearing = sensor.polar(cop)
    in_cone = (rng <= 3.0) & (np.abs(bearing) <= sensor.model.geometry.hfov / 2)
    n_samples = int(np.ceil(3.0 / (0.5 * grid.resolution))) + 1
    fine_disagree = 0
    for row, col in zip(*np.nonzero(in_cone), strict=True):
        end = np.array(grid.centre_of(row, col))
        results = []
        for n in (n_samples, 300):
            clear = True
            for t in np.linspace(0.0, 1.0, n)[1:]:
                r, c = grid.cell_of(cam + t * (end - cam))
                clear = clear and grid.contains_cell(r, c) and not sensor.blocked[r, c]
            results.append(clear)
        assert visible[row, col] == results[0]
        fine_disagree += results[0] != results[1]
    assert not visible[~in_cone].any()
    assert fine_disagree <= 0.02 * in_cone.sum()


def test_likelihood_values(sensor: CameraSensor) -> None:
    m = sensor.model
    cop = (0.0, 0.0, 0.0)
    visible = sensor.visibility(cop)
    none = sensor.likelihood(cop, NO_DETECTION)
    assert np.allclose(none[visible], 1.0 - m.p_detect)
    assert np.allclose(none[~visible], 1.0 - m.p_false_alarm)
    seen = sensor.likelihood(cop, Detection(True, point=(1.6, 0.0), bearing=0.0, range=1.6))
    assert seen.min() > 0.0
    assert sensor.grid.centre_of(*np.unravel_index(np.argmax(seen), seen.shape)) == pytest.approx(
        (1.65, 0.02)
    )
    with pytest.raises(ValueError):
        CameraModel(sensor.model.geometry, p_detect=0.01, p_false_alarm=0.1)


def test_robber_in_front_of_the_camera_puts_the_map_on_it(
    world: World, sensor: CameraSensor, detector: DetectorSettings
) -> None:
    cop, robber = (-5.0, 0.1, 0.2), (-3.4, 0.4, 1.0)
    world.reset(cop_pose=cop, robber_pose=robber)
    detection = detect(world.render("cop_camera", 320, 240), detector)
    assert detection.detected
    belief = Belief.start(sensor.grid, motion_model(sensor.grid)).update(sensor.likelihood(cop, detection))
    assert np.hypot(*np.subtract(belief.map_point(), robber[:2])) < 0.5
    # A detection may be a false alarm (p_false_alarm 0.01): with most of the map out of view, about
    # a sixth of the mass stays spread over the rest of the map.
    assert belief.p[sensor.visibility(cop, margin=0.3)].sum() > 0.8


def test_robber_behind_a_wall_keeps_the_occluded_mass(
    world: World, sensor: CameraSensor, detector: DetectorSettings
) -> None:
    cop, robber = (-4.0, 0.5, np.pi / 2), (-4.0, 2.4, 0.0)  # hallway facing the kitchen wall
    world.reset(cop_pose=cop, robber_pose=robber)
    detection = detect(world.render("cop_camera", 320, 240), detector)
    assert not detection.detected
    grid = sensor.grid
    prior = uniform_prior(grid)
    posterior = update(prior, sensor.likelihood(cop, detection))
    visible = sensor.visibility(cop)
    rng, bearing = sensor.polar(cop)
    occluded = grid.feasible & ~visible & (rng <= 3.0) & (np.abs(bearing) < sensor.model.geometry.hfov / 2)
    assert occluded[grid.cell_of(robber[:2])]
    assert np.all(posterior[occluded] >= prior[occluded])  # nothing taken from behind the wall
    assert np.all(posterior[visible & grid.feasible] < 0.1 * prior[visible & grid.feasible])
    assert posterior.sum() == pytest.approx(1.0)


@pytest.mark.parametrize(
    "robber_xy", [(-3.65, 0.0), (-3.67, 0.12), (-3.64, -0.15)], ids=["ahead", "left", "right"]
)
def test_robots_touching_keep_the_truth_inside_the_belief(
    world: World, sensor: CameraSensor, detector: DetectorSettings, robber_xy: tuple[float, float]
) -> None:
    """A robber against the cop fills the frame: the detector can only guess its range, and the
    likelihood must not bet on the guess (the truth stays inside the posterior's 50% region)."""
    cop = (-4.0, 0.0, 0.0)
    world.reset(cop_pose=cop, robber_pose=(*robber_xy, 0.0))
    detection = detect(world.render("cop_camera", 320, 240), detector)
    assert detection.detected and detection.range_guessed
    posterior = update(uniform_prior(sensor.grid), sensor.likelihood(cop, detection))
    assert truth_level(posterior, true_cell(sensor.grid, robber_xy)) < 0.5
    assert posterior[sensor.visibility(cop, margin=0.3)].sum() > 0.5


@pytest.mark.parametrize("robber_xy", [(-3.2, 0.05), (-3.05, 0.2)], ids=["0.7m", "0.85m"])
def test_a_close_detection_is_as_sharp_as_the_detector(
    world: World, sensor: CameraSensor, detector: DetectorSettings, robber_xy: tuple[float, float]
) -> None:
    """Following the robber at arm's length (a whole robber within 1 m): the likelihood uses the
    detector's close-range error (about 0.01 m of range and 0.5 deg of bearing, plus the robber's
    spread inside a cell, which dominates at 0.1 m cells), so the posterior of a uniform prior still
    puts the truth inside its 90 % region, and half its mass on at most as many cells as the far
    field's sigmas would."""
    cop = (-4.0, 0.0, 0.0)
    world.reset(cop_pose=cop, robber_pose=(*robber_xy, 0.0))
    detection = detect(world.render("cop_camera", 320, 240), detector)
    assert detection.detected and not detection.range_guessed
    assert sensor.measured_polar(detection)[0] < sensor.model.close_range

    def half_mass_cells(model: CameraModel) -> int:
        likelihood = CameraSensor(sensor.grid, sensor.blocked, model).likelihood(cop, detection)
        posterior = update(uniform_prior(sensor.grid), likelihood)
        assert truth_level(posterior, true_cell(sensor.grid, robber_xy)) < 0.9
        return int(np.searchsorted(np.cumsum(np.sort(posterior.ravel())[::-1]), 0.5)) + 1

    close = half_mass_cells(sensor.model)
    assert close <= 3
    assert half_mass_cells(CameraModel(geometry=sensor.model.geometry, close_range=0.0)) >= close


def test_the_blurred_cell_is_a_box_convolved_with_the_error() -> None:
    """The close-range density against a plain numerical convolution of a uniform box with a Gaussian."""
    from estimation.camera import _blurred_box

    half, sigma = 0.07, 0.006
    x = np.linspace(-half, half, 20001)
    for offset in (0.0, 0.03, 0.068, 0.075, 0.1):
        gauss = np.exp(-0.5 * ((offset - x) / sigma) ** 2) / (sigma * np.sqrt(2.0 * np.pi))
        plain = np.trapezoid(gauss, x) / (2.0 * half)
        assert _blurred_box(np.array(offset), half, sigma) == pytest.approx(plain, rel=1e-6, abs=1e-9)
    total = np.trapezoid(_blurred_box(np.linspace(-1, 1, 40001), half, sigma), np.linspace(-1, 1, 40001))
    assert total == pytest.approx(1.0, rel=1e-6)  # a density
