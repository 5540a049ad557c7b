"""The robber's motion over (target room, cell): travel along shortest paths to a room, wander there,
then pick the next room; walls and doorways respected."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from estimation.grid import Grid
from estimation.heading_motion import ModeMotionModel
from estimation.motion import RandomWalk, _offsets, _segment_clear, build_transition


@dataclass(frozen=True)
class RoomGoalWalk:
    """One step of the robber as the filter models it, over states (target room r, cell c).

    Travelling (c outside r): with probability `stop` the robber stays (it turns on the spot at a
    path vertex); otherwise it drives `speed` m downhill along the shortest-path distance to room r,
    to the reachable cells about `speed` away that bring it nearest (weights exp(-excess / `sharpness`)).
    Arrived (c inside r): it wanders by `wander` (a wall-aware walk), and with probability `switch`
    picks a new target room, in proportion to the room's share of the robber's goal cells (cells
    with `goal_clearance` m of room), its own room included. The robber's goals are uniform cells,
    so its rooms are chosen the same way; the filter does not know which room it is heading for."""

    speed: float = 0.3  # m per step: the robber's top speed (FLEMING.md)
    stop: float = 0.1  # probability per travelling step of standing (turning on the spot)
    sharpness: float = 0.05  # m: how tightly travel follows the shortest path
    switch: float = 0.1  # probability per step, once arrived, of choosing the next target room
    wander: RandomWalk = RandomWalk(radius=0.3, stay=0.1)
    goal_clearance: float = 0.2  # m beyond the robot radius, as the robber's goals

    def __post_init__(self) -> None:
        if not (0.0 <= self.stop <= 1.0 and 0.0 <= self.switch <= 1.0 and self.sharpness > 0.0):
            raise ValueError(f"need probabilities in [0, 1] and a positive sharpness, got {self}")


def _graph(feasible: np.ndarray, resolution: float) -> sp.csr_matrix:
    """8-connected feasible cells, edge lengths in metres, no diagonal squeezes past corners."""
    rows, cols = feasible.shape
    index = np.arange(rows * cols).reshape(rows, cols)
    src, dst, weight = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = (slice(r0, r1), slice(c0, c1))
        b = (slice(r0 + dr, r1 + dr), slice(c0 + dc, c1 + dc))
        ok = feasible[a] & feasible[b]
        if dr and dc:
            ok &= feasible[r0 + dr : r1 + dr, c0:c1] & feasible[r0:r1, c0 + dc : c1 + dc]
        length = resolution * float(np.hypot(dr, dc))
        for u, v in ((index[a][ok], index[b][ok]), (index[b][ok], index[a][ok])):
            src.append(u)
            dst.append(v)
            weight.append(np.full(len(u), length))
    n = rows * cols
    return sp.csr_matrix((np.concatenate(weight), (np.concatenate(src), np.concatenate(dst))), shape=(n, n))


def _travel(
    feasible: np.ndarray, distance: np.ndarray, walk: RoomGoalWalk, resolution: float
) -> sp.csr_matrix:
    """The downhill move of `speed` m on one room's distance field: T[to, from] over cells (rows whose
    column is empty are cells already in the room or cut off from it)."""
    rows, cols = feasible.shape
    reach = walk.speed / resolution
    ring = [o for o in _offsets(reach + 0.5) if np.hypot(*o) >= reach - 0.5]
    src = np.argwhere(feasible & np.isfinite(distance) & (distance > 0.0))
    src_idx = src[:, 0] * cols + src[:, 1]
    flat = distance.ravel()
    cand_to, cand_from, cand_gain = [], [], []
    for offset in ring:
        ok = _segment_clear(feasible, src, np.asarray(offset))
        dst = src[ok] + offset
        dst_idx = dst[:, 0] * cols + dst[:, 1]
        cand_to.append(dst_idx)
        cand_from.append(np.flatnonzero(ok))
        cand_gain.append(flat[dst_idx])
    to = np.concatenate(cand_to)
    frm = np.concatenate(cand_from)
    d = np.concatenate(cand_gain)
    best = np.full(len(src), np.inf)
    np.minimum.at(best, frm, d)
    w = np.exp(-(d - best[frm]) / walk.sharpness)
    total = np.bincount(frm, weights=w, minlength=len(src))
    w = w / total[frm]
    n = rows * cols
    return sp.csr_matrix((w, (to, src_idx[frm])), shape=(n, n))


def room_shares(grid: Grid, walk: RoomGoalWalk) -> np.ndarray:
    """Each room's share of the robber's goal cells: how often it is the next target."""
    room = grid.room_index.ravel()
    clearance = ndimage.distance_transform_edt(grid.feasible) * grid.resolution
    goals = (clearance >= walk.goal_clearance).ravel() & (room >= 0)
    return np.bincount(room[goals], minlength=int(room.max()) + 1) / goals.sum()


def build_room_goal_transition(grid: Grid, walk: RoomGoalWalk) -> sp.csr_matrix:
    """T[to, from] over states r * cells + cell: column-stochastic on feasible cells' states."""
    feasible = grid.feasible
    cells = grid.size
    room = grid.room_index.ravel()
    n_rooms = int(room.max()) + 1
    live = feasible.ravel()
    share = room_shares(grid, walk)
    graph = _graph(feasible, grid.resolution)
    wander = build_transition(feasible, walk.wander, grid.resolution)
    stay = sp.diags(live.astype(float))
    blocks: list[list[sp.csr_matrix | None]] = [[None] * n_rooms for _ in range(n_rooms)]
    for r in range(n_rooms):
        inside = live & (room == r)
        distance = dijkstra(graph, indices=np.flatnonzero(inside), min_only=True).reshape(grid.shape)
        travel = _travel(feasible, distance, walk, grid.resolution)
        travelling = live & ~inside & np.isfinite(distance.ravel())
        move = walk.stop * stay + (1.0 - walk.stop) * travel
        # arrived (or cut off from the room): wander, and maybe choose the next room
        arrived = sp.diags((live & ~travelling).astype(float))
        keep = (move @ sp.diags(travelling.astype(float))) + (1.0 - walk.switch) * (wander @ arrived)
        for r2 in range(n_rooms):
            part = walk.switch * share[r2] * (wander @ arrived)
            blocks[r2][r] = part + keep if r2 == r else part
    return sp.bmat(blocks, format="csr")


_CACHE: dict[tuple, ModeMotionModel] = {}


def room_goal_motion_model(grid: Grid, walk: RoomGoalWalk | None = None) -> ModeMotionModel:
    """The room-goal motion model of a grid, built once per (grid contents, walk) and cached in memory."""
    walk = walk or RoomGoalWalk()
    digest = hashlib.sha1(np.packbits(grid.feasible).tobytes()).hexdigest()
    key = (tuple(grid.shape), tuple(grid.origin), grid.resolution, digest, walk)
    model = _CACHE.get(key)
    if model is None:
        transition = build_room_goal_transition(grid, walk)
        model = ModeMotionModel(
            grid=grid, modes=int(grid.room_index.max()) + 1, transition=transition, walk=walk
        )
        _CACHE[key] = model
    return model
