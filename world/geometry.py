"""Poses and angles on the floor plane, shared by every layer."""

from __future__ import annotations

import math

Point = tuple[float, float]  # x (m), y (m)
Pose = tuple[float, float, float]  # x (m), y (m), yaw (rad, in (-pi, pi])


def clamp(value: float, low: float, high: float) -> float:
    """`value` limited to [low, high] (for scalars: much cheaper than numpy's clip)."""
    return low if value < low else high if value > high else float(value)


def wrap_angle(angle: float) -> float:
    """The angle in (-pi, pi] equal to `angle` modulo 2 pi."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)
