"""The cop camera's optics: where it sits on the cop, its field of view, and the ray through a pixel."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from world.layout import CameraMount

USEFUL_RANGE = 3.0  # m: how far the camera and its detector are trusted to see the robber


@dataclass(frozen=True)
class CameraGeometry:
    """The cop's onboard camera: `forward` m ahead of the cop centre at `height` m, pitched
    `tilt_deg` down, vertical field of view `fovy_deg`, square pixels (MuJoCo's pinhole), frames of
    width / height `aspect`. Built from the scene's camera mount (`of`)."""

    forward: float
    height: float
    tilt_deg: float
    fovy_deg: float
    aspect: float = 4.0 / 3.0

    @classmethod
    def of(cls, mount: CameraMount, width: int = 320, height: int = 240) -> CameraGeometry:
        """The geometry of a scene's camera mount for frames of `width` x `height` pixels."""
        return cls(mount.forward, mount.height, mount.tilt_deg, mount.fovy_deg, width / height)

    @property
    def hfov(self) -> float:
        """Horizontal field of view in radians (57 deg at 4:3 for the Fleming cop)."""
        return 2.0 * float(np.arctan(self.aspect * np.tan(np.radians(self.fovy_deg) / 2.0)))

    def position(self, cop_pose: tuple[float, float, float]) -> tuple[float, float]:
        """World (x, y) of the camera for a cop pose (x, y, yaw)."""
        x, y, yaw = cop_pose
        return x + self.forward * np.cos(yaw), y + self.forward * np.sin(yaw)


class Pinhole:
    """Pixel rays of the cop camera in the cop frame (x forward, y left, z up)."""

    def __init__(self, geometry: CameraGeometry, width: int, height: int) -> None:
        tau = np.radians(geometry.tilt_deg)
        self.forward = np.array([np.cos(tau), 0.0, -np.sin(tau)])
        self.right = np.array([0.0, -1.0, 0.0])
        self.up = np.array([np.sin(tau), 0.0, np.cos(tau)])
        self.focal = (height / 2.0) / np.tan(np.radians(geometry.fovy_deg) / 2.0)
        self.cx, self.cy = width / 2.0, height / 2.0
        self.origin = np.array([geometry.forward, 0.0, geometry.height])

    def ray(self, u: float, v: float) -> np.ndarray:
        """Direction through image point (u, v) (continuous pixel coordinates, v down)."""
        return self.forward + (u - self.cx) / self.focal * self.right - (v - self.cy) / self.focal * self.up

    def on_plane(self, u: float, v: float, z: float) -> np.ndarray | None:
        """Where the ray through (u, v) meets the horizontal plane at height z (None if it does not)."""
        d = self.ray(u, v)
        s = (z - self.origin[2]) / d[2] if abs(d[2]) > 1e-9 else -1.0
        return self.origin + s * d if s > 0 else None

    def bearing(self, u: float, v: float) -> float:
        d = self.ray(u, v)
        return float(np.arctan2(d[1], d[0]))
