"""Where the cop goes next: belief-driven goals (mass worth seeing, discounted by travel) and looks."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from estimation.grid import Grid
from planning.paths import PathPlanner

Point = tuple[float, float]


@dataclass(frozen=True)
class SearchSettings:
    """How goals are scored. A cell's score is the belief mass around it (a Gaussian blur of width
    `view_sigma`, roughly what the camera takes in from there) times exp(-travel / travel_scale),
    travel being the length of the shortest feasible path from the cop."""

    view_sigma: float = 0.8  # m
    travel_scale: float = 5.0  # m
    switch_ratio: float = 1.3  # a new goal must score this many times the current one's score
    look_range: float = 3.0  # m: how far a look-around weighs the belief
    look_bins: int = 24  # headings considered by a look-around
    look_width: float = math.radians(57.0)  # the camera's horizontal field of view
    standoff: float = 0.6  # m short of a pursued detection


@dataclass(frozen=True)
class Goal:
    """A place to drive to; `score` is its search score at choice time."""

    point: Point
    score: float
    pursuit: bool = False


class GoalChooser:
    """Scores every feasible cell for the cop's next goal on the current belief."""

    def __init__(self, grid: Grid, planner: PathPlanner, settings: SearchSettings | None = None) -> None:
        self.grid = grid
        self.planner = planner
        self.settings = settings or SearchSettings()

    def scores(self, belief: np.ndarray, cop_xy: Point) -> np.ndarray:
        """(rows, cols) goal scores; zero on infeasible or unreachable cells."""
        s = self.settings
        seen = ndimage.gaussian_filter(
            np.asarray(belief, dtype=np.float64), s.view_sigma / self.grid.resolution, mode="constant"
        )
        travel = self.planner.distances_from(cop_xy)
        score = seen * np.exp(-np.where(np.isfinite(travel), travel, np.inf) / s.travel_scale)
        return np.where(self.grid.feasible, score, 0.0)

    def choose(self, belief: np.ndarray, cop_xy: Point) -> Goal:
        """The best-scoring cell on this belief."""
        score = self.scores(belief, cop_xy)
        row, col = np.unravel_index(int(np.argmax(score)), score.shape)
        return Goal(self.grid.centre_of(int(row), int(col)), float(score[row, col]))

    def score_of(self, belief: np.ndarray, cop_xy: Point, point: Point) -> float:
        """The current score of a given goal point."""
        row, col = self.grid.cell_of(np.asarray(point, dtype=float))  # type: ignore[misc]
        if not self.grid.contains_cell(row, col):
            return 0.0
        return float(self.scores(belief, cop_xy)[row, col])

    def pursuit(self, cop_xy: Point, target: Point) -> Goal:
        """A goal `standoff` m short of a detected robber, on the cop's side."""
        d = np.asarray(target, dtype=float) - np.asarray(cop_xy, dtype=float)
        dist = float(np.hypot(*d))
        if dist <= self.settings.standoff:
            return Goal(tuple(np.asarray(cop_xy, dtype=float)), math.inf, pursuit=True)  # type: ignore[arg-type]
        point = np.asarray(cop_xy) + d * (1.0 - self.settings.standoff / dist)
        return Goal((float(point[0]), float(point[1])), math.inf, pursuit=True)

    def look_heading(self, belief: np.ndarray, cop_xy: Point) -> float:
        """The heading (rad) whose camera-wide sector holds the most belief mass within look_range."""
        s = self.settings
        d = self.grid.centres() - np.asarray(cop_xy, dtype=float)
        dist = np.hypot(d[..., 0], d[..., 1])
        near = (dist <= s.look_range) & (dist > 0.05) & (belief > 0)
        if not near.any():
            return 0.0
        angles = np.arctan2(d[..., 1][near], d[..., 0][near])
        centres = np.linspace(-math.pi, math.pi, s.look_bins, endpoint=False)
        off = np.abs(np.angle(np.exp(1j * (angles[None, :] - centres[:, None]))))
        mass = (np.asarray(belief)[near][None, :] * (off <= s.look_width / 2)).sum(axis=1)
        return float(centres[int(np.argmax(mass))])
