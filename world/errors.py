"""The bottom layer's one error type."""


class SceneError(ValueError):
    """A scene that cannot be loaded: unknown name, missing or malformed MJCF, missing elements."""
