"""MuJoCo, imported on first use, with headless EGL rendering unless the user chose a backend."""

from __future__ import annotations

import os
import sys
from types import ModuleType

GL_VARIABLE = "MUJOCO_GL"
HEADLESS_GL = "egl"


def load_mujoco() -> ModuleType:
    """The `mujoco` module. MuJoCo picks its OpenGL backend when it is first imported, so the first
    call sets MUJOCO_GL to EGL (headless: no display needed) unless it is already set or MuJoCo was
    already imported by someone else."""
    if "mujoco" not in sys.modules:
        os.environ.setdefault(GL_VARIABLE, HEADLESS_GL)
    import mujoco

    return mujoco
