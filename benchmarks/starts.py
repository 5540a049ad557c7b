"""Where the robber starts on each seed (its drawn start, before any step), by room: the key that the
questions page's table of capture steps by start room joins with the search figures. The start is drawn
from the prior, the same on every row of a seed, so one reset per seed tells it."""

from __future__ import annotations

from collections import Counter

import numpy as np

from planning.motion.paths import PathPlanner, PathSettings
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings

DEFAULT_SEEDS = 800  # the report and tuning seeds and the 600-seed block after them (0-799)


def run(quick: bool = False, seeds: int | None = None, first_seed: int | None = None) -> dict:
    """Each seed's robber start: x, y (m), the room it lies in ('hallway east' for the hallway beyond
    the cop's start, where no room question can tell it apart from the rest of the hallway) and
    `path_m`, the length (m) of the shortest 8-connected path over the feasible cells from the cop's
    start to the robber's cell (the planner's graph without its clearance cost)."""
    count = seeds or (4 if quick else DEFAULT_SEEDS)
    first = first_seed or 0
    rows = []
    with Episode("fleming", EpisodeSettings(steps=1, scheduler="none")) as env:
        layout = env.scene.layout
        cop_x = layout.cop_start[0]  # a robber east of it starts where the cop's first moves leave
        paths = PathPlanner(env.grid, PathSettings(clearance_weight=0.0)).distances_from(layout.cop_start[:2])
        for seed in range(first, first + count):
            env.reset(seed)
            x, y = env.world.robber_pose()[:2]
            room = layout.room_of((x, y)) or "none"
            if room == "Hallway" and x > cop_x:
                room = "Hallway east"
            cell = env.grid.cell_of(np.array([x, y]))
            path = round(float(paths[cell]), 2)
            start = {"seed": seed, "x": round(float(x), 3), "y": round(float(y), 3), "room": room}
            rows.append({**start, "path_m": path})
    return {
        "scene": "fleming",
        "seeds": [first, first + count - 1],
        "cop_start_x": round(float(cop_x), 3),
        "rooms": dict(sorted(Counter(r["room"] for r in rows).items())),
        "starts": rows,
    }
