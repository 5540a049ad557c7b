"""Shared fixtures: the Fleming scene and its belief grid, loaded once per test session."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from estimation.grid import Grid
from world.backend import load_mujoco
from world.scenes import SCENES_DIR, Scene, load_scene

# Some tests import mujoco themselves; the headless backend must be chosen before the first import.
load_mujoco()


@pytest.fixture(scope="session")
def scene() -> Scene:
    return load_scene("fleming")


@pytest.fixture(scope="session")
def grid(scene: Scene) -> Grid:
    return Grid.for_layout(scene.layout)


SceneVariant = Callable[..., Path]


@pytest.fixture
def scene_variant(tmp_path: Path) -> SceneVariant:
    """A copy of the Fleming scene (with its include folder) with one piece of the text of one of its
    files (`part`, relative to the scene folder) replaced; returns the new scene's MJCF file.
    Test-only variants are made from the shipped files, not kept."""

    def make(old: str, new: str, part: str = "fleming.xml") -> Path:
        folder = tmp_path / f"variant{len(list(tmp_path.iterdir()))}"
        shutil.copytree(SCENES_DIR, folder)
        edited = folder / part
        text = edited.read_text()
        assert old in text, f"{old!r} is not in {part}"
        edited.write_text(text.replace(old, new, 1))
        return folder / "fleming.xml"

    return make


# The files whose tests take longest run first: with a test file to each of two workers (-n 2 --dist
# loadfile) a long file handed out last keeps one worker busy while the other has nothing left.
LONGEST_FIRST = ("test_web.py", "test_voinet.py", "test_faults.py", "test_faults_cases.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    def rank(item: pytest.Item) -> int:
        name = item.path.name
        return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=rank)  # stable: the order within each file, and of the other files, is kept
