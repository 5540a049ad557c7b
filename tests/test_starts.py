"""Where the robber starts, by room, and the questions page's capture steps by start room."""

from __future__ import annotations

import pytest

from benchmarks import starts
from benchmarks.documents.questions_page import (
    start_distance_reading,
    start_distance_table,
    start_rooms_reading,
    start_rooms_table,
    wide_blocks_reading,
    wide_blocks_table,
)
from sim.environments.episode import Episode
from sim.environments.settings import EpisodeSettings
from sim.sweeps.statistics import paired_comparison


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


def test_each_starts_path_is_at_least_its_straight_line_and_equals_it_down_the_open_hallway() -> None:
    figures = starts.run(seeds=3, first_seed=50)
    for row in figures["starts"]:
        assert row["path_m"] >= (row["x"] ** 2 + row["y"] ** 2) ** 0.5 - 0.15  # within a cell of it
    east = figures["starts"][1]  # seed 51: 1.4 m east of the cop's start, nothing in between
    assert east["path_m"] == pytest.approx((east["x"] ** 2 + east["y"] ** 2) ** 0.5, abs=0.2)


def test_the_table_by_start_distance_is_the_mean_of_each_bands_seeds() -> None:
    paths = (1.0, 2.9, 4.0, 9.5)
    where = {"seeds": [0, 3], "starts": [{"seed": s, "path_m": p} for s, p in enumerate(paths)]}
    episodes = [_episode("decision 68", s, c) for s, c in ((0, 9), (1, 19), (2, 39), (3, 4))]
    episodes += [_episode("oracle", s, c) for s, c in ((0, 1), (1, 2), (2, 5), (3, None))]
    figures = {"schedulers": {"oracle": {}, "decision 68": {}}, "episodes": episodes}
    lines = start_distance_table(where, figures).splitlines()
    assert lines[0] == "| start path from the cop | seeds | `oracle` | `decision 68` |"
    assert lines[2] == "| 0-3 m | 2 | 2.5 | 15.0 |"  # capture steps count from 1
    assert lines[3] == "| 3-5 m | 1 | 6.0 | 40.0 |"
    assert lines[4] == "| 7 m and more | 1 | - | 5.0 |"  # no seed in 5-7 m: no line
    assert lines[5] == "| all | 4 | - | 18.8 |"  # (10 + 20 + 40 + 5) / 4
    said = " ".join(start_distance_reading(where, figures, {"schedulers": {}, "episodes": []}).split())
    assert "2 of the 4 starts lie within 3 m" in said and "`decision 68` 15.0 against 5.0" in said
    assert "`oracle`" not in said.split("report seeds")[1]  # its far start was not caught: no mean


def test_blocks_of_the_wide_run_are_each_judged_alone() -> None:
    network, incumbent = "cnn-decision 68 swift", "decision 68"
    # Seeds 0-99: the network 5 steps sooner on every seed but one; 100-199: the same steps as the
    # incumbent on every seed; 200-249: a part block, left out.
    mine = [20 - 5 * (s != 7) if s < 100 else 20 for s in range(250)]
    episodes = [_episode(network, s, c - 1) for s, c in enumerate(mine)]
    episodes += [_episode(incumbent, s, 19) for s in range(250)]
    paired = {f"{network} vs {incumbent}": paired_comparison(mine, [20] * 250)}
    wide = {"seeds": 250, "schedulers": {network: {}, incumbent: {}}, "episodes": episodes, "paired": paired}
    lines = wide_blocks_table(wide).splitlines()
    assert lines[2].startswith("| 0-99 | -5.0 [") and lines[2].endswith("(99/0, p = 3.2e-30): sooner |")
    assert lines[3] == "| 100-199 | +0.0 [+0.0, +0.0] (0/0, p = 1): no worse |"
    assert lines[4] == "| blocks sooner / no worse (of them) | 1 / 2 of 2 |"
    said = " ".join(wide_blocks_reading(wide).split())
    assert "sooner on 1 of its 2 blocks alone, no worse on 2" in said
    assert "about 25 % of the time" in said and "about 100 % of the time" in said


def test_the_gain_three_blocks_confirm_with_even_odds_and_the_tail_share_match_hand_figures() -> None:
    from benchmarks.documents.questions_page import _capture_steps, _even_odds_gain, _tail_share

    per = [(0, {"mean_difference_ci95": [-6.4, 2.4]}), (100, {"mean_difference_ci95": [-4.4, 4.4]})]
    # half-width 4.4, so se = 4.4 / 1.96; Phi(g / se - 1.96) ** 3 = 1/2 at g / se = 1.96 + 0.8193,
    # the normal quantile of 0.5 ** (1 / 3) = 0.7937
    assert _even_odds_gain(per) == pytest.approx(2.7793 * 4.4 / 1.96, abs=1e-3)
    network, incumbent = "cnn-decision 68 swift", "decision 68"
    episodes = [_episode(network, s, 9 + 20 * (s == 19)) for s in range(20)]
    episodes += [_episode(incumbent, s, 9) for s in range(20)]
    # differences 0 x 19 and 20: mean 1, squared deviations 19 x 1 and 361; the top 5 % (1 seed): 361 / 380
    assert _tail_share(_capture_steps({"episodes": episodes}), network) == pytest.approx(361 / 380)
