"""The project's data, installed with its code: the MJCF scenes (scenes/, with their shared include/
folder) and the shipped checkpoints (models/), found from this package wherever it is installed."""

from __future__ import annotations

from pathlib import Path

ASSETS_DIR = Path(__file__).resolve().parent
SCENES_DIR = ASSETS_DIR / "scenes"
MODELS_DIR = ASSETS_DIR / "models"

__all__ = ["ASSETS_DIR", "MODELS_DIR", "SCENES_DIR"]
