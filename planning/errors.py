"""Errors of the planning layer's files, each reported by the commands in one line (exit status 2)."""

from __future__ import annotations


class ModelError(ValueError):
    """A checkpoint that cannot be read, or that was made for another scene, grid, question list or depth."""
