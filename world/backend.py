"""MuJoCo, imported on first use, with headless EGL rendering unless the user chose a backend."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
import warnings
from types import ModuleType
from typing import TYPE_CHECKING

from world.errors import RenderingError
from world.stopping import signals_held

if TYPE_CHECKING:
    from collections.abc import Callable

    import mujoco
    import numpy as np

GL_VARIABLE = "MUJOCO_GL"
HEADLESS_GL = "egl"
BACKENDS = ("egl", "osmesa", "glfw")  # the OpenGL backends of MuJoCo on Linux, tried in this order

# Renders one frame of an empty model with the backend named by MUJOCO_GL; exits 0 when it works.
_PROBE = (
    "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
    "r = mujoco.Renderer(m, 16, 16); r.update_scene(mujoco.MjData(m)); r.render(); r.close()"
)


def load_mujoco() -> ModuleType:
    """The `mujoco` module. MuJoCo picks its OpenGL backend when it is first imported, so the first
    call sets MUJOCO_GL to EGL (headless: no display needed) unless it is already set or MuJoCo was
    already imported by someone else. RenderingError (one line, naming the backends that work
    here) when MUJOCO_GL names no backend MuJoCo knows."""
    if "mujoco" not in sys.modules:
        os.environ.setdefault(GL_VARIABLE, HEADLESS_GL)
    try:
        import mujoco
    except Exception as err:  # an unknown MUJOCO_GL, or a backend whose libraries are missing (osmesa)
        raise RenderingError(_cannot_render(f"{type(err).__name__}: {err}")) from None
    return mujoco


@functools.cache
def working_backends() -> tuple[str, ...]:
    """The backends that render on this machine, each tried in a fresh Python process (a process
    cannot switch backends once MuJoCo is imported)."""
    works = []
    for backend in BACKENDS:
        # Each backend sets PyOpenGL's platform itself (MuJoCo's osmesa and egl modules do, in the
        # process that imported them): the probe starts without it.
        env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"} | {GL_VARIABLE: backend}
        try:
            probe = subprocess.run(
                [sys.executable, "-c", _PROBE], env=env, capture_output=True, timeout=60, check=False
            )
        except (OSError, subprocess.TimeoutExpired):
            continue
        if probe.returncode == 0:
            works.append(backend)
    return tuple(works)


def _cannot_render(why: str) -> str:
    chosen = os.environ.get(GL_VARIABLE)
    setting = "unset" if chosen is None else repr(chosen)
    platform = os.environ.get("PYOPENGL_PLATFORM")
    if "PYOPENGL_PLATFORM" in why and platform and platform != chosen:
        # MuJoCo's own words for this case print a literal '{!r}' where the value belongs
        return (
            f"MuJoCo cannot render with MUJOCO_GL {setting}: PYOPENGL_PLATFORM is {platform!r}, and "
            f"MuJoCo's {chosen} backend needs it unset or {chosen!r}; unset PYOPENGL_PLATFORM"
        )
    works = working_backends()
    advice = (
        f"backends that work here: {', '.join(works)} (set MUJOCO_GL to one of them"
        + (", or unset it for egl)" if HEADLESS_GL in works else ")")
        if works
        else f"no backend works here (tried {', '.join(BACKENDS)})"
    )
    first = " ".join(why.split())[:200]
    display = "" if os.environ.get("DISPLAY") else ", no DISPLAY"
    return f"MuJoCo cannot render with MUJOCO_GL {setting}{display}: {first}; {advice}"


def make_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """An offscreen renderer; RenderingError in one line when the OpenGL backend does not work
    (MuJoCo's own errors differ by backend: a FatalError, an AttributeError, an ImportError)."""
    mj = load_mujoco()
    with warnings.catch_warnings(record=True) as said:  # glfw warns before it fails: its reason
        warnings.simplefilter("always")
        try:
            return mj.Renderer(model, height=height, width=width)
        except ValueError:  # a size beyond the model's offscreen buffer: the caller's mistake
            raise
        except Exception as err:
            why = str(said[0].message) if said else f"{type(err).__name__}: {err}"
            raise RenderingError(_cannot_render(why)) from None


class Frames:
    """The offscreen renderers of one model, one for each frame size, made on first use.

    A frame is rendered with the stop signals held (`world.stopping.signals_held`, a few ms): MuJoCo's
    EGL calls go through ctypes, which takes the Interrupted a stop signal's handler raises while it
    converts an argument for a fault of its own (ctypes.ArgumentError), so a stop that came mid-frame
    would end a command with a traceback instead of its stop."""

    def __init__(self, model: mujoco.MjModel, made: Callable[[], object] | None = None) -> None:
        self.model = model
        self._made = made  # run after a renderer is made (making one runs mj_forward on its own data)
        self._by_size: dict[tuple[int, int], mujoco.Renderer] = {}

    def render(self, data: mujoco.MjData, camera: str, width: int, height: int) -> np.ndarray:
        """An RGB frame (height, width, 3) uint8 of `camera` in the state `data` holds."""
        key = (int(width), int(height))
        if key != (width, height) or min(key) < 1:
            raise ValueError(f"a frame needs whole numbers of pixels, at least 1 x 1; got {width} x {height}")
        with signals_held():
            renderer = self._by_size.get(key)
            if renderer is None:
                renderer = self._by_size[key] = make_renderer(self.model, *key)
                if self._made is not None:
                    self._made()
            renderer.update_scene(data, camera=camera)
            return renderer.render()

    def close(self) -> None:
        """Free the renderers' OpenGL contexts."""
        with signals_held():
            for renderer in self._by_size.values():
                renderer.close()
            self._by_size.clear()
