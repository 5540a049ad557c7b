"""Shared fixtures: the Fleming scene and its belief grid, loaded once per test session."""

from __future__ import annotations

import pytest

from estimation.grid import Grid
from world.backend import load_mujoco
from world.scenes import Scene, load_scene

# Some tests import mujoco themselves; the headless backend must be chosen before the first import.
load_mujoco()


@pytest.fixture(scope="session")
def scene() -> Scene:
    return load_scene("fleming")


@pytest.fixture(scope="session")
def grid(scene: Scene) -> Grid:
    return Grid.for_layout(scene.layout)
