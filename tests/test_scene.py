"""Scenario checks of the MJCF scenes: every element the code relies on exists; bad scenes fail clearly."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from world import names
from world.physics import ACTUATOR_SUFFIXES, JOINT_SUFFIXES, ROBOTS, Physics
from world.scenes import SceneError, load_scene, load_scene_file, scene_names

DATA = Path(__file__).parent / "data"
OBJ = mujoco.mjtObj


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> set[str]:
    return {mujoco.mj_id2name(model, obj, i) or "" for i in range(count)}


@pytest.fixture(scope="module", params=scene_names())
def scene(request: pytest.FixtureRequest):  # type: ignore[no-untyped-def]
    return load_scene(request.param)


def test_every_named_element_exists(scene) -> None:  # type: ignore[no-untyped-def]
    m = scene.model
    bodies = _names(m, OBJ.mjOBJ_BODY, m.nbody)
    geoms = _names(m, OBJ.mjOBJ_GEOM, m.ngeom)
    joints = _names(m, OBJ.mjOBJ_JOINT, m.njnt)
    actuators = _names(m, OBJ.mjOBJ_ACTUATOR, m.nu)
    cameras = _names(m, OBJ.mjOBJ_CAMERA, m.ncam)
    sites = _names(m, OBJ.mjOBJ_SITE, m.nsite)
    assert {names.COP_BODY, names.ROBBER_BODY} <= bodies
    assert {names.COP_BASE_GEOM, names.ROBBER_BASE_GEOM} <= geoms
    assert {names.COP_CAMERA, names.OVERHEAD_CAMERA} <= cameras
    assert names.BOUNDS_SITE in sites
    for robot in ROBOTS:
        assert {robot + s for s in JOINT_SUFFIXES} <= joints
        assert {robot + s for s in ACTUATOR_SUFFIXES} <= actuators
    rooms = {room.name for room in scene.layout.rooms}
    security = {c for c in cameras if c.startswith(names.SECURITY_CAMERA_PREFIX)}
    assert len(security) == len(rooms)
    assert all(cam.room in rooms for cam in scene.layout.cameras if cam.name in security)
    # The ids Physics looks up once are those of the named elements: a robot placed is where its named body
    # is, and a command reaches its named actuators.
    physics = Physics(m)
    poses = dict(zip(ROBOTS, ((1.0, -0.5, 0.3), (-2.0, 1.5, -1.2)), strict=True))
    for robot, pose in poses.items():
        physics.place(robot, pose)
    physics.forward()
    for robot, (x, y, yaw) in poses.items():
        body = mujoco.mj_name2id(m, OBJ.mjOBJ_BODY, robot)
        xmat = physics.data.xmat[body]
        assert physics.data.xpos[body][:2] == pytest.approx((x, y), abs=1e-9)
        assert np.arctan2(xmat[3], xmat[0]) == pytest.approx(yaw, abs=1e-9)
        assert physics.pose(robot) == pytest.approx((x, y, yaw), abs=1e-9)
        physics.drive(robot, 0.4, -0.7)
        actuators = [mujoco.mj_name2id(m, OBJ.mjOBJ_ACTUATOR, robot + s) for s in ACTUATOR_SUFFIXES]
        assert physics.data.ctrl[actuators] == pytest.approx([0.4, 0.0, -0.7])


def test_fleming_has_the_papers_map() -> None:
    layout = load_scene("fleming").layout
    assert len(layout.rooms) == 6
    assert len(layout.landmarks) == 10
    assert len([w for w in layout.walls if w.name.startswith(names.WALL_GEOM_PREFIX)]) == 18


def test_robots_are_034_m_bases_that_collide_with_the_map(scene) -> None:  # type: ignore[no-untyped-def]
    m = scene.model
    for geom in (names.COP_BASE_GEOM, names.ROBBER_BASE_GEOM):
        g = mujoco.mj_name2id(m, OBJ.mjOBJ_GEOM, geom)
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER
        assert m.geom_size[g, 0] * 2 == pytest.approx(0.34)
        assert m.geom_contype[g] & m.geom_conaffinity[g]
    physics = Physics(m)
    assert physics.obstacle_geoms, "walls and furniture must collide"
    walls = {w.name for w in scene.layout.walls} | {lm.key for lm in scene.layout.landmarks}
    obstacle_names = {mujoco.mj_id2name(m, OBJ.mjOBJ_GEOM, g) for g in physics.obstacle_geoms}
    assert walls <= obstacle_names


def test_robber_colour_is_its_own(scene) -> None:  # type: ignore[no-untyped-def]
    m = scene.model
    robber = mujoco.mj_name2id(m, OBJ.mjOBJ_BODY, names.ROBBER_BODY)
    base = mujoco.mj_name2id(m, OBJ.mjOBJ_GEOM, names.ROBBER_BASE_GEOM)
    colour = m.mat_rgba[m.geom_matid[base], :3]
    for g in range(m.ngeom):
        rgba = m.mat_rgba[m.geom_matid[g], :3] if m.geom_matid[g] >= 0 else m.geom_rgba[g, :3]
        if m.geom_bodyid[g] != robber:
            assert np.abs(rgba - colour).max() > 0.3, mujoco.mj_id2name(m, OBJ.mjOBJ_GEOM, g)


def test_unknown_scene_lists_the_known_ones() -> None:
    with pytest.raises(SceneError, match="known scenes: fleming"):
        load_scene("atlantis")


def test_missing_scene_file_is_named() -> None:
    with pytest.raises(SceneError, match=r"missing\.xml does not exist"):
        load_scene_file(DATA / "missing.xml")


@pytest.mark.parametrize(
    ("file", "mujoco_says"),
    [("malformed.xml", "XML_ERROR_MISMATCHED_ELEMENT"), ("bad_value.xml", "bad format in attribute 'size'")],
    ids=["unclosed-tag", "bad-attribute"],
)
def test_malformed_scene_names_file_and_mujoco_message(file: str, mujoco_says: str) -> None:
    with pytest.raises(SceneError, match=rf"{file}.*{mujoco_says}"):
        load_scene_file(DATA / file)


def test_scene_without_robots_is_refused() -> None:
    with pytest.raises(SceneError, match=r"no_robots\.xml has no geom named 'cop_base'"):
        load_scene_file(DATA / "no_robots.xml")


def test_scene_data_comes_from_the_scene_file(scene) -> None:  # type: ignore[no-untyped-def]
    layout = scene.layout
    assert layout.prior is not None and len(layout.prior) == 6
    assert layout.prior[0].weight == 32 and layout.prior[0].mean == (-5.5, 2.0)
    assert layout.cop_start == pytest.approx((0.0, 0.0, np.pi / 2))
    assert layout.cop_camera.forward == pytest.approx(0.12) and layout.cop_camera.height == pytest.approx(
        0.36
    )
    assert layout.cop_camera.tilt_deg == pytest.approx(8.0, abs=0.01)
    assert layout.robber_shape.top == pytest.approx(
        0.49
    ) and layout.robber_shape.base_radius == pytest.approx(0.17)
    assert [(q.relation, q.subject) for q in layout.questions[:2]] == [("near", "Bookcase"), ("near", "Desk")]
    assert len(layout.questions) == 16 and layout.questions[-1].subject == "Dining Room"


BAD_SCENE_DATA = {
    "prior-length": (
        ('data="32 -5.5 2.0 5.0 2.0   14', 'data="32 -5.5 2.0 5.0   14'),
        "5 numbers per component",
    ),
    "prior-weight": (
        ('data="32 -5.5 2.0 5.0 2.0   14', 'data="-32 -5.5 2.0 5.0 2.0   14'),
        "must be positive",
    ),
    "question": (("near landmark_bookcase;", "near landmark_sofa;"), "'near landmark_sofa' must be"),
    "relation": (("inside room_study;", "behind room_study;"), "'behind room_study' must be"),
    "cop-start": (
        ('<numeric name="cop_start" data="0 0 90"/>', '<numeric name="cop_start" data="0 0"/>'),
        "cop_start",
    ),
    "camera": (
        (
            '<camera name="cop_camera" pos="0.12 0 0.36"',
            '<camera name="cop_camera" pos="0.12 0.05 0.36"',
            "include/robots.xml",
        ),
        "cop's axis",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_SCENE_DATA), ids=str)
def test_bad_scene_data_is_refused_with_the_file_named(case: str, scene_variant) -> None:  # type: ignore[no-untyped-def]
    edit, message = BAD_SCENE_DATA[case]
    path = scene_variant(*edit)
    with pytest.raises(SceneError, match=message) as err:
        load_scene_file(path)
    assert str(path) in str(err.value)


def test_a_scene_without_a_question_list_asks_of_every_landmark_and_room(scene, scene_variant) -> None:  # type: ignore[no-untyped-def]
    path = scene_variant('<text name="questions"', '<text name="notes"')
    layout = load_scene_file(path).layout
    assert layout.questions == scene.layout.questions  # Fleming lists them in that order
