"""Shared fixtures: the Fleming scene and its belief grid, loaded once per test session."""

from __future__ import annotations

import pytest

from estimation.grid import Grid
from world.scenes import Scene, load_scene


@pytest.fixture(scope="session")
def scene() -> Scene:
    return load_scene("fleming")


@pytest.fixture(scope="session")
def grid(scene: Scene) -> Grid:
    return Grid.for_layout(scene.layout)
