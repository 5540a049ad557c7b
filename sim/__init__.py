"""MuJoCo side of the search simulation: scenes, the world, and (at the top) the closed loop."""

import os

# MuJoCo picks its OpenGL backend when it is first imported; headless EGL unless the user chose.
os.environ.setdefault("MUJOCO_GL", "egl")
