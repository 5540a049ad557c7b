"""Shortest paths on the feasibility grid that keep clear of walls, shortcut by line of sight."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from estimation.grid import Grid
from world.geometry import Point


@dataclass(frozen=True)
class PathSettings:
    """Cost of running close to obstacles and the room that shortcuts must keep.

    Clearances are measured beyond the grid's inflation (the robot radius), from cell centres.
    """

    clearance: float = 0.4  # m: cells closer than this to an infeasible cell cost extra
    clearance_weight: float = 6.0  # extra cost per metre at zero clearance (quadratic fall-off)
    shortcut_clearance: float = 0.2  # m: a shortcut keeps this much room, or as much as the path had
    sample_step: float = 0.025  # m between line-of-sight samples


def path_length(path: np.ndarray) -> float:
    """Length (m) of a polyline (K, 2)."""
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


class PathPlanner:
    """Dijkstra (A* with a zero heuristic, run in compiled code, so optimal) over the 8-connected
    feasible cells of a grid, with a cost that rises near obstacles, then greedy line-of-sight
    shortcutting. Built once per grid."""

    def __init__(self, grid: Grid, settings: PathSettings | None = None) -> None:
        self.grid = grid
        self.settings = s = settings or PathSettings()
        feasible = grid.feasible
        res = grid.resolution
        # Clearance of each feasible cell: distance (m) to the nearest infeasible cell centre.
        self.clearance = ndimage.distance_transform_edt(feasible) * res
        self.clearance.flags.writeable = False
        # For every cell, the nearest feasible cell (to snap starts and goals onto the graph).
        _, nearest = ndimage.distance_transform_edt(~feasible, return_indices=True)
        self._nearest = nearest
        penalty = np.clip(1.0 - self.clearance / s.clearance, 0.0, 1.0) ** 2
        cost = 1.0 + s.clearance_weight * penalty
        self._graph = self._build_graph(feasible, cost, res)

    @staticmethod
    def _build_graph(feasible: np.ndarray, cost: np.ndarray, res: float) -> csr_matrix:
        rows, cols = feasible.shape
        index = np.arange(rows * cols).reshape(rows, cols)
        src, dst, weight = [], [], []
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r0, r1 = max(0, -dr), rows - max(0, dr)
            c0, c1 = max(0, -dc), cols - max(0, dc)
            a = (slice(r0, r1), slice(c0, c1))
            b = (slice(r0 + dr, r1 + dr), slice(c0 + dc, c1 + dc))
            ok = feasible[a] & feasible[b]
            if dr and dc:  # no diagonal squeezes past a corner
                ok &= feasible[r0 + dr : r1 + dr, c0:c1] & feasible[r0:r1, c0 + dc : c1 + dc]
            length = res * math.hypot(dr, dc)
            w = length * 0.5 * (cost[a] + cost[b])
            for u, v in ((index[a][ok], index[b][ok]), (index[b][ok], index[a][ok])):
                src.append(u)
                dst.append(v)
                weight.append(w[ok])
        n = rows * cols
        return csr_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))), shape=(n, n))

    # --- queries -----------------------------------------------------------------------------
    def clearance_at(self, points: np.ndarray) -> np.ndarray:
        """Clearance (m) of the cells containing points (..., 2); 0 outside the grid or infeasible."""
        cells = np.asarray(self.grid.cell_of(np.asarray(points, dtype=float).reshape(-1, 2)))
        r, c = cells[:, 0], cells[:, 1]
        inside = (r >= 0) & (r < self.grid.rows) & (c >= 0) & (c < self.grid.cols)
        out = np.zeros(len(cells))
        out[inside] = self.clearance[r[inside], c[inside]]
        return out.reshape(np.shape(points)[:-1])

    def nearest_feasible_cell(self, point: Point) -> tuple[int, int]:
        """The feasible cell nearest to the cell containing `point` (clamped onto the grid)."""
        row, col = self.grid.cell_of(np.asarray(point, dtype=float))  # type: ignore[misc]
        row = min(max(row, 0), self.grid.rows - 1)
        col = min(max(col, 0), self.grid.cols - 1)
        return int(self._nearest[0, row, col]), int(self._nearest[1, row, col])

    def line_of_sight(self, a: Point, b: Point, min_clearance: float, leave: float = 0.0) -> bool:
        """True where every sample of the segment a-b lies in a feasible cell with at least
        `min_clearance` (and always > 0); samples within `leave` of `a` only need to be feasible."""
        a_, b_ = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        length = float(np.linalg.norm(b_ - a_))
        n = max(2, math.ceil(length / self.settings.sample_step) + 1)
        t = np.linspace(0.0, 1.0, n)
        clear = self.clearance_at(a_ + t[:, None] * (b_ - a_))
        need = np.where(t * length < leave, 1e-9, max(min_clearance, 1e-9))
        return bool(np.all(clear >= need))

    def plan(self, start: Point, goal: Point) -> np.ndarray | None:
        """Waypoints (K, 2) from `start` to `goal` (both included; a goal in an infeasible cell is
        moved to the nearest feasible cell centre), or None when the goal cannot be reached."""
        grid = self.grid
        s_cell = self.nearest_feasible_cell(start)
        g_cell = self.nearest_feasible_cell(goal)
        goal_pt = goal if grid.is_feasible(goal) else grid.centre_of(*g_cell)
        s_idx = s_cell[0] * grid.cols + s_cell[1]
        g_idx = g_cell[0] * grid.cols + g_cell[1]
        if s_idx == g_idx:
            return np.array([start, goal_pt], dtype=float)
        dist, pred = dijkstra(self._graph, indices=s_idx, return_predecessors=True)
        if not np.isfinite(dist[g_idx]):
            return None
        chain = [g_idx]
        while chain[-1] != s_idx:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        rows, cols = np.divmod(np.asarray(chain), grid.cols)
        centres = grid.centres()[rows, cols]
        cells = np.vstack([centres[:-1], goal_pt])
        if grid.is_feasible(start):
            return self.shortcut(np.vstack([start, cells[1:]]))
        # From an infeasible start, first drive straight onto the graph, then follow the path.
        return np.vstack([start, self.shortcut(cells)])

    def shortcut(self, path: np.ndarray) -> np.ndarray:
        """Greedy line-of-sight shortcutting: from each kept point, jump to the farthest later point
        in sight (scanning forward); a jump keeps `shortcut_clearance`, or as much as the
        original stretch had where that was less (the point it leaves from does not count: a
        jump from a tight spot must leave it within one cell and a half)."""
        path = np.asarray(path, dtype=float)
        if len(path) <= 2:
            return path
        clear = self.clearance_at(path)
        target = self.settings.shortcut_clearance
        kept = [0]
        i = 0
        while i < len(path) - 1:
            j = i + 1
            need = min(target, clear[j])
            leave = 1.5 * self.grid.resolution if clear[i] < target else 0.0
            while j + 1 < len(path):
                need_next = min(need, clear[j + 1])
                if not self.line_of_sight(path[i], path[j + 1], need_next, leave):
                    break
                j, need = j + 1, need_next
            kept.append(j)
            i = j
        return path[kept]

    def distances_from(self, point: Point) -> np.ndarray:
        """Cost-weighted path length (m, the planner's metric) from `point` to every cell,
        (rows, cols); inf where unreachable or infeasible."""
        row, col = self.nearest_feasible_cell(point)
        dist = dijkstra(self._graph, indices=row * self.grid.cols + col)
        return np.where(self.grid.feasible.ravel(), dist, np.inf).reshape(self.grid.shape)

    def tree_to(self, point: Point) -> tuple[np.ndarray, np.ndarray]:
        """The shortest-path tree toward `point` (the graph is undirected): the cost-weighted
        distance of every cell to it, (rows, cols), inf where unreachable; and, for every cell (row-
        major index), the next cell on its shortest path to `point` (-1 at `point` itself and where
        unreachable)."""
        row, col = self.nearest_feasible_cell(point)
        dist, pred = dijkstra(self._graph, indices=row * self.grid.cols + col, return_predecessors=True)
        dist = np.where(self.grid.feasible.ravel(), dist, np.inf).reshape(self.grid.shape)
        return dist, np.where(pred < 0, -1, pred).astype(np.int64)


class Polyline:
    """A path (K, 2) parametrised by arc length: projection, points and headings along it."""

    def __init__(self, points: np.ndarray) -> None:
        pts = np.asarray(points, dtype=float)
        keep = np.concatenate([[True], np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9])
        self.points = pts[keep]
        if len(self.points) == 1:
            self.points = np.vstack([self.points, self.points])
        seg = np.diff(self.points, axis=0)
        self._seg = seg
        self._seg_len = np.maximum(np.linalg.norm(seg, axis=1), 1e-12)
        self._s = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self._heading = np.arctan2(seg[:, 1], seg[:, 0])

    @property
    def length(self) -> float:
        return float(self._s[-1])

    @property
    def end(self) -> np.ndarray:
        return self.points[-1]

    def project(
        self, point: Point | np.ndarray, s_min: float = 0.0, s_max: float = math.inf
    ) -> tuple[float, float]:
        """(arc length, distance) of the point of the path nearest to `point`, within [s_min, s_max]."""
        p = np.asarray(point, dtype=float)[:2]
        t = np.einsum("ij,ij->i", p - self.points[:-1], self._seg) / self._seg_len**2
        s = self._s[:-1] + np.clip(t, 0.0, 1.0) * self._seg_len
        s = np.clip(s, s_min, min(s_max, self.length))
        q = self.point_at(s)
        d = np.linalg.norm(q - p, axis=1)
        i = int(np.argmin(d))
        return float(s[i]), float(d[i])

    def _segment(self, s: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self._s, s, side="right") - 1, 0, len(self._seg) - 1)

    def point_at(self, s: np.ndarray | float) -> np.ndarray:
        """Points (..., 2) at arc lengths s (clamped to the path)."""
        arc = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        i = self._segment(arc)
        t = ((arc - self._s[i]) / self._seg_len[i])[..., None]
        return self.points[i] + t * self._seg[i]

    def heading_at(self, s: np.ndarray | float) -> np.ndarray:
        """Direction (rad) of the path at arc lengths s."""
        arc = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        return self._heading[self._segment(arc)]

    def turn_angles(self) -> tuple[np.ndarray, np.ndarray]:
        """Arc lengths of the interior vertices and the absolute turn (rad) at each."""
        turn = np.abs((np.diff(self._heading) + np.pi) % (2 * np.pi) - np.pi)
        return self._s[1:-1], turn
