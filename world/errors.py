"""The bottom layer's one error type."""


class SceneError(ValueError):
    """A scene that cannot be loaded: unknown name, missing or malformed MJCF, missing elements."""


class RenderingError(RuntimeError):
    """MuJoCo cannot render here (its OpenGL backend, chosen by MUJOCO_GL, does not work)."""
