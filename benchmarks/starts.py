"""Where the robber starts on each seed (its drawn start, before any step), by room: the key that the
questions page's table of capture steps by start room joins with the search figures. The start is drawn
from the prior, the same on every row of a seed, so one reset per seed tells it."""

from __future__ import annotations

from collections import Counter

from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings

DEFAULT_SEEDS = 800  # the report and tuning seeds and the 600-seed block after them (0-799)


def run(quick: bool = False, seeds: int | None = None, first_seed: int | None = None) -> dict:
    """Each seed's robber start: x, y (m) and the room it lies in ('hallway east' for the hallway
    beyond the cop's start, where no room question can tell it apart from the rest of the hallway)."""
    count = seeds or (4 if quick else DEFAULT_SEEDS)
    first = first_seed or 0
    rows = []
    with Episode("fleming", EpisodeSettings(steps=1, scheduler="none")) as env:
        layout = env.scene.layout
        cop_x = layout.cop_start[0]  # a robber east of it starts where the cop's first moves leave
        for seed in range(first, first + count):
            env.reset(seed)
            x, y = env.world.robber_pose()[:2]
            room = layout.room_of((x, y)) or "none"
            if room == "Hallway" and x > cop_x:
                room = "Hallway east"
            rows.append({"seed": seed, "x": round(float(x), 3), "y": round(float(y), 3), "room": room})
    return {
        "scene": "fleming",
        "seeds": [first, first + count - 1],
        "cop_start_x": round(float(cop_x), 3),
        "rooms": dict(sorted(Counter(r["room"] for r in rows).items())),
        "starts": rows,
    }
