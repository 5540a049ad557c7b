"""Errors of the planning layer's files, each reported by the commands in one line (exit status 2)."""

from __future__ import annotations


class ModelError(ValueError):
    """A checkpoint that cannot be read, or that was made for another scene, grid, question list or depth."""


class Stopped(Exception):
    """A long computation inside one decision (an exact VOI of depth 3) given up because the run was
    asked to stop: the decision is not made, and the run ends with the steps it finished."""
