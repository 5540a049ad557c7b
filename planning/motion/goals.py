"""Where the cop goes next: belief-driven goals (mass worth seeing, discounted by travel) and looks."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from estimation.grid import Grid
from planning.motion.paths import PathPlanner
from world.geometry import Point, Pose


@dataclass(frozen=True)
class SearchSettings:
    """How goals are scored. A cell's score is the belief mass around it, spread by `spread` (a
    wall-aware operator such as a few steps of the motion model: mass behind a wall does not count
    for a cell that cannot see it) times exp(-travel / travel_scale), travel being the length of
    the shortest feasible path from the cop. Goals keep `goal_clearance` from obstacles."""

    travel_scale: float = 5.0  # m
    goal_clearance: float = 0.15  # m beyond the robot radius
    switch_ratio: float = 1.3  # a new goal must score this many times the current one's score
    look_headings: int = 12  # headings a look-around compares
    standoff: float = 0.6  # m short of a pursued detection


@dataclass(frozen=True)
class Goal:
    """A place to drive to; `score` is its search score at choice time."""

    point: Point
    score: float
    pursuit: bool = False


Spread = Callable[[np.ndarray], np.ndarray]  # (rows, cols) belief -> mass worth seeing near each cell
Visibility = Callable[[Pose], np.ndarray]  # cop pose -> (rows, cols) bool: cells its camera sees


class GoalChooser:
    """Scores every feasible cell for the cop's next goal on the current belief."""

    def __init__(
        self,
        grid: Grid,
        planner: PathPlanner,
        spread: Spread,
        visibility: Visibility,
        settings: SearchSettings | None = None,
    ) -> None:
        self.grid = grid
        self.planner = planner
        self.spread = spread
        self.visibility = visibility
        self.settings = s = settings or SearchSettings()
        self.goal_cells = planner.clearance >= s.goal_clearance
        if not self.goal_cells.any():
            self.goal_cells = grid.feasible

    def reach(self, cop_xy: Point) -> np.ndarray:
        """(rows, cols) travel discount exp(-travel / travel_scale) of every goal cell from the cop;
        zero off the goal cells or where unreachable. A goal's score is its spread mass times this."""
        travel = self.planner.distances_from(cop_xy)
        return np.where(self.goal_cells, np.exp(-travel / self.settings.travel_scale), 0.0)

    def scores(self, belief: np.ndarray, cop_xy: Point) -> np.ndarray:
        """(rows, cols) goal scores; zero off the goal cells or where unreachable. Linear in the
        belief: the score of a goal is sum_x belief(x) times a weight of (goal, x)."""
        seen = np.asarray(self.spread(np.asarray(belief, dtype=np.float64)), dtype=np.float64)
        return seen * self.reach(cop_xy)

    def choose(self, belief: np.ndarray, cop_xy: Point, current: Point | None = None) -> Goal:
        """The best-scoring cell on this belief; given the `current` goal, that goal (with its new
        score) unless the best scores more than `switch_ratio` times as much, so the cop does not
        dither between goals of about equal worth."""
        score = self.scores(belief, cop_xy)
        row, col = np.unravel_index(int(np.argmax(score)), score.shape)
        best = Goal(self.grid.centre_of(int(row), int(col)), float(score[row, col]))
        if current is None:
            return best
        r, c = self.grid.cell_of(np.asarray(current, dtype=float))  # type: ignore[misc]
        held = float(score[r, c]) if self.grid.contains_cell(r, c) else 0.0
        if best.score > self.settings.switch_ratio * held:
            return best
        return Goal((float(current[0]), float(current[1])), held)

    def pursuit(self, cop_xy: Point, target: Point) -> Goal:
        """A goal `standoff` m short of a detected robber, on the cop's side."""
        d = np.asarray(target, dtype=float) - np.asarray(cop_xy, dtype=float)
        dist = float(np.hypot(*d))
        if dist <= self.settings.standoff:
            return Goal(tuple(np.asarray(cop_xy, dtype=float)), math.inf, pursuit=True)  # type: ignore[arg-type]
        point = np.asarray(cop_xy) + d * (1.0 - self.settings.standoff / dist)
        return Goal((float(point[0]), float(point[1])), math.inf, pursuit=True)

    def look_heading(self, belief: np.ndarray, cop_pose: Pose) -> float:
        """The heading (rad) at which the camera, from where the cop stands, sees the most mass."""
        x, y, yaw = cop_pose
        headings = yaw + np.linspace(0.0, 2 * math.pi, self.settings.look_headings, endpoint=False)
        b = np.asarray(belief)
        mass = [float(b[self.visibility((x, y, float(h)))].sum()) for h in headings]
        return float(math.remainder(headings[int(np.argmax(mass))], 2 * math.pi))
