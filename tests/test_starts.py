"""Where the robber starts, by room, and the questions page's capture steps by start room."""

from __future__ import annotations

import pytest

from benchmarks import starts
from benchmarks.documents.questions_page import start_rooms_reading, start_rooms_table
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings


def test_each_seeds_start_is_the_robbers_pose_at_the_reset_and_its_room() -> None:
    figures = starts.run(seeds=3, first_seed=50)
    assert figures["seeds"] == [50, 52] and [s["seed"] for s in figures["starts"]] == [50, 51, 52]
    with Episode("fleming", EpisodeSettings(steps=1, scheduler="decision")) as env:
        layout = env.scene.layout
        for row in figures["starts"]:
            env.reset(row["seed"])
            x, y = env.world.robber_pose()[:2]
            assert (row["x"], row["y"]) == pytest.approx((x, y), abs=1e-3)
            room = layout.room_of((x, y))
            assert row["room"] == ("Hallway east" if room == "Hallway" and x > 0 else room)
    assert figures["starts"][1]["room"] == "Hallway east"  # seed 51: 1.4 m east of the cop's start
    assert sum(figures["rooms"].values()) == 3


def _episode(name: str, seed: int, step: int | None) -> dict:
    return {"scheduler": name, "seed": seed, "captured": step is not None, "capture_step": step}


def test_the_table_by_start_room_is_the_mean_of_each_rooms_seeds() -> None:
    where = {"starts": [{"seed": 0, "room": "Kitchen"}, {"seed": 1, "room": "Kitchen"}]}
    where["starts"].append({"seed": 2, "room": "Billiard Room"})
    where["seeds"] = [0, 2]
    episodes = [_episode("decision 68", s, c) for s, c in ((0, 9), (1, 19), (2, 39))]
    episodes += [_episode("oracle", s, c) for s, c in ((0, 1), (1, 2), (2, None))]
    figures = {"schedulers": {"oracle": {}, "decision 68": {}}, "episodes": episodes}
    lines = start_rooms_table(where, figures).splitlines()
    assert lines[0] == "| start room | seeds | `oracle` | `decision 68` |"
    assert lines[2] == "| Billiard Room | 1 | - | 40.0 |"  # capture steps count from 1; uncaught: -
    assert lines[3] == "| Kitchen | 2 | 2.5 | 15.0 |"
    assert lines[4] == "| all | 3 | - | 23.3 |"
    said = start_rooms_reading(where, figures, {"schedulers": {}, "episodes": []})
    assert "1 of 3 robbers start east of the cop" in said and "`decision 68` 40.0 steps there, 15.0" in said
