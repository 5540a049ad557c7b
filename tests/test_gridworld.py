"""The grid world: its scene and cameras, the camera queries and reports, the target's walk, the
environment, the sensor-map encoding, the command line and the experiments' smoke run."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from estimation.detector import detect_in_view
from estimation.grid import Grid
from estimation.patches import CameraReports, camera_queries, in_patch, patch_maps
from estimation.queries import QuerySet
from planning.learned.encoding import PADDING_ROWS, belief_images, question_images
from planning.learned.network import NetConfig, VOINet, trunk_for
from sim.environments.by_scenario import open_episode
from sim.environments.gridworld import GridworldEpisode, camera_frame_size
from sim.environments.scenarios import SCENARIOS
from sim.environments.settings import EpisodeSettings
from sim.experiments import __main__ as experiments
from sim.experiments.design import SCHEDULERS, Sizes
from sim.run import main as run_main
from world.errors import SceneError
from world.field import FieldWorld, load_field_scene

ROOT = Path(__file__).resolve().parent.parent
PAPER_FALSE_ALARMS = (1e-4, 0.1504, 0.1585, 0.1992, 0.1510, 0.1593)


@pytest.fixture(scope="module")
def field():  # type: ignore[no-untyped-def]
    return SCENARIOS["gridworld"].load()


@pytest.fixture(scope="module")
def field_grid(field) -> Grid:  # type: ignore[no-untyped-def]
    return Grid.for_layout(field.layout)


def test_the_scene_is_the_papers_grid_world(field, field_grid: Grid) -> None:  # type: ignore[no-untyped-def]
    layout = field.layout
    assert field_grid.shape == (15, 18) and field_grid.feasible.all()
    cameras = layout.patch_cameras
    assert [c.name for c in cameras] == [f"camera_{k}" for k in range(1, 7)]
    assert all(c.detection_rate == 0.99 for c in cameras)
    assert [c.false_alarm_rate for c in cameras] == pytest.approx(PAPER_FALSE_ALARMS)
    # every patch is whole cells of the grid, and cameras 5 and 6 sit side by side
    for c in cameras:
        assert in_patch(field_grid, c).sum() == round(4 * c.patch.half_size[0] * c.patch.half_size[1] / 0.25)
    gap = (cameras[5].patch.center[0] - cameras[5].patch.half_size[0]) - (
        cameras[4].patch.center[0] + cameras[4].patch.half_size[0]
    )
    assert abs(gap) < 1e-9


@pytest.mark.slow
def test_each_camera_sees_the_target_exactly_when_it_is_in_the_patch(field, field_grid: Grid) -> None:  # type: ignore[no-untyped-def]
    world = FieldWorld(field)
    cameras = field.layout.patch_cameras
    masks = [in_patch(field_grid, c) for c in cameras]
    try:
        for row in range(field_grid.rows):
            for col in range(field_grid.cols):
                world.reset(field_grid.centre_of(row, col))
                for camera, mask in zip(cameras, masks, strict=True):
                    frame = world.render(camera.name, *camera_frame_size(camera))
                    assert detect_in_view(frame).detected == bool(mask[row, col]), (camera.name, row, col)
    finally:
        world.close()


def test_the_target_drives_to_the_next_cell_within_a_step(field, field_grid: Grid) -> None:  # type: ignore[no-untyped-def]
    world = FieldWorld(field)
    try:
        world.reset(field_grid.centre_of(7, 8))
        for goal in [(7, 9), (8, 9), (8, 8), (7, 8)]:
            target = field_grid.centre_of(*goal)
            world.step(target)
            assert math.dist(world.target_xy(), target) < 0.02
        with pytest.raises(ValueError, match="finite"):
            world.step((math.nan, 1.0))
    finally:
        world.close()


def test_camera_queries_and_maps(field_grid: Grid, field) -> None:  # type: ignore[no-untyped-def]
    cameras = field.layout.patch_cameras
    queries = camera_queries(field_grid, cameras)
    assert queries.texts == tuple(f"Camera {k}" for k in range(1, 7))
    for q, c in zip(queries, cameras, strict=True):
        mask = in_patch(field_grid, c)
        assert np.all(q.p_yes[mask] == 0.99) and np.all(q.p_yes[~mask] == c.false_alarm_rate)
    maps = patch_maps(queries)
    assert maps.shape == (6, 15, 18)
    assert np.array_equal(maps, np.stack([in_patch(field_grid, c) for c in cameras]).astype(np.float32))
    # the map is the patch whatever the rates
    other = camera_queries(field_grid, cameras, [0.2] * 6)
    assert np.array_equal(patch_maps(other), maps)
    with pytest.raises(ValueError):
        camera_queries(field_grid, cameras, [0.1] * 5)


def test_camera_reports_follow_the_rates() -> None:
    reports = CameraReports([0.99, 0.9], [0.2, 0.05], np.random.default_rng(4))
    n = 20_000
    for index, in_view, p in [(0, True, 0.99), (0, False, 0.2), (1, True, 0.9), (1, False, 0.05)]:
        share = np.mean([reports.report(index, in_view) for _ in range(n)])
        assert abs(share - p) < 4 * math.sqrt(p * (1 - p) / n)


def test_the_target_walks_the_filters_own_chain() -> None:
    env = GridworldEpisode("gridworld", EpisodeSettings(steps=1, scheduler="random"))
    try:
        rng = np.random.default_rng(3)
        grid, motion = env.grid, env.motion
        for row, col in [(7, 8), (0, 0), (14, 5)]:
            cell = row * grid.cols + col
            column = motion.transition[:, cell].toarray().ravel()
            draws = (
                np.bincount([motion.draw_next(cell, rng) for _ in range(6000)], minlength=grid.size) / 6000
            )
            assert set(np.flatnonzero(draws)) <= set(np.flatnonzero(column))
            assert np.abs(draws - column).max() < 0.03
            # stay, or a neighbouring cell, each equally likely
            moves = np.flatnonzero(column)
            assert np.allclose(column[moves], 1.0 / len(moves))
            assert all(abs(m // grid.cols - row) + abs(m % grid.cols - col) <= 1 for m in moves)
    finally:
        env.close()


@pytest.mark.slow
def test_a_seed_reproduces_an_episode_and_the_drawn_rates() -> None:
    settings = EpisodeSettings(steps=25, scheduler="exact", voi_depth=2, false_alarm_range=(0.1, 0.2))
    with open_episode("gridworld", settings) as a, open_episode("gridworld", settings) as b:
        first, second = a.run(3), b.run(3)
        assert first.metrics()["entropy"] == second.metrics()["entropy"]
        assert first.questions == second.questions and len(first.questions) == 25
        assert a.false_alarm == b.false_alarm and all(0.1 <= r <= 0.2 for r in a.false_alarm)
        third = a.run(4)
        assert third.questions != first.questions
        assert a.false_alarm != b.false_alarm
        assert isinstance(a, GridworldEpisode) and not first.captured


def test_the_belief_update_is_the_camera_likelihood() -> None:
    with GridworldEpisode("gridworld", EpisodeSettings(steps=3, scheduler="none")) as env:
        env.reset(0)
        prior = env.belief.p.copy()
        _, record = env.step(2)
        assert record.question is not None
        expected = prior * env.queries[2].likelihood(record.question.answer)
        assert np.allclose(record.belief, expected / expected.sum(), atol=1e-12)
        assert np.allclose(env.observation().belief, env.motion.predict(record.belief))


@pytest.mark.slow
def test_gymnasium_checks_the_grid_world() -> None:
    env = gymnasium.make("deepvoi/GridworldSearch-v0", settings=EpisodeSettings(steps=6))
    check_env(env.unwrapped)
    obs, _ = env.reset(seed=1)
    assert set(obs) == {"belief", "step"} and obs["belief"].shape == (15, 18)
    assert env.action_space.n == 7  # six cameras and 'none'
    env.close()


def test_sensor_maps_share_the_belief_computation_like_the_plain_network() -> None:
    conv1, conv2 = trunk_for((15, 18))
    assert conv1[1:] == (3, 3) and conv2[1:] == (3, 3)
    rng = np.random.default_rng(0)
    maps = (rng.random((6, 15, 18)) < 0.2).astype(np.float32)
    beliefs = rng.random((3, 15, 18))
    beliefs /= beliefs.sum(axis=(1, 2), keepdims=True)
    images = question_images(beliefs, maps)
    assert images.shape == (3, 6, 15 + PADDING_ROWS + 15, 18) == (3, 6, 40, 18)  # the paper's 40 x 18
    assert np.array_equal(images[:, :, 25:], np.broadcast_to(maps, (3, 6, 15, 18)))
    assert not images[:, :, 15:25].any()
    for formulation in ("reward", "regression"):
        torch.manual_seed(1)
        config = NetConfig(
            formulation, (15, 18), 6, depth=4, hidden=8, conv1=conv1, conv2=conv2, action_map="sensor"
        )
        net = VOINet(config, maps).eval()
        with torch.no_grad():
            plain = net.forward_images(torch.from_numpy(images).flatten(0, 1).unsqueeze(1)).view(3, 6, -1)
            shared = net(torch.from_numpy(belief_images(beliefs)))
        assert torch.allclose(shared, plain, atol=1e-6, rtol=1e-5)
        # the maps travel with the weights
        again = VOINet(NetConfig.from_dict(config.as_dict()))
        again.load_state_dict(net.state_dict())
        assert torch.equal(again.actions, net.actions)


def test_a_broken_field_scene_is_one_line(tmp_path: Path) -> None:
    text = (ROOT / "assets/scenes/gridworld.xml").read_text()
    broken = tmp_path / "scenes" / "nocams.xml"
    broken.parent.mkdir()
    (tmp_path / "scenes" / "include").symlink_to(ROOT / "assets/scenes/include")
    broken.write_text(
        text.replace('name="camera_false_alarm" data="1e-4 ', 'name="camera_false_alarm" data="')
    )
    with pytest.raises(SceneError, match="camera_false_alarm"):
        load_field_scene(broken)


def _cli(module: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", module, *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )


@pytest.mark.slow
def test_sim_run_runs_the_grid_world(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    metrics = tmp_path / "m.json"
    done = _cli("sim.run", "--scene", "gridworld", "--scheduler", "exact", "--horizon", "2", "--steps", "12",
                "--metrics", str(metrics), "--plots", str(tmp_path / "plots"))  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert "tracking; 12 steps, 12 questions" in done.stdout
    m = json.loads(metrics.read_text())
    assert m["scene"] == "gridworld" and m["horizon"] == 2 and m["captured"] is False
    assert len(m["entropy"]) == 12 and all(q["question"].startswith("Camera ") for q in m["questions"])
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == [
        "belief_snapshots.png",
        "entropy.png",
        "map_error.png",
    ]
    fleming_model = str(ROOT / "assets/models/fleming_depth3.pt")
    neither = tmp_path / "neither.npz"  # an archive that is neither AMDP policy
    np.savez(neither, actions=np.zeros(3, np.int16), metadata=np.array('{"format": "something else"}'))
    for args, message in [
        (["--horizon", "5"], "--horizon"),
        (["--scheduler", "amdp", "--model", "nothing.npz"], "does not exist"),
        (["--scheduler", "amdp", "--model", str(neither)], "is not a deepvoi-amdp-policy file"),
        (["--scheduler", "cnn", "--model", fleming_model, "--horizon", "3"], "fleming"),
    ]:  # the command in this process
        capsys.readouterr()
        assert run_main(["--scene", "gridworld", "--steps", "2", *args]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1, err


STRONGER_AMDP = ROOT / "assets/models/gridworld_amdp_mass.npz"


def _model_choice(scheduler: str, model: Path | None, queries: QuerySet) -> Callable[[np.ndarray], int]:
    """The question a scheduler's model file gives a belief, read from the file, not through the scheduler."""
    from planning.learned.model import CNNVOI, load_checkpoint
    from planning.planners.amdp import load_policy
    from planning.questions.baselines import most_mass_scores

    scenario = SCENARIOS["gridworld"]
    if scheduler == "cnn":
        cnn = CNNVOI(load_checkpoint(model or scenario.model_for(4)))
        return lambda b: int(np.argmax(cnn.scores(b)))
    if scheduler == "amdp":
        n_cells = queries.p_yes.shape[1] * queries.p_yes.shape[2]
        path = model or scenario.amdp
        assert path is not None
        return load_policy(path, n_cells, len(queries), queries.subject_maps()).action
    return lambda b: int(np.argmax(most_mass_scores(b, queries)))


@pytest.mark.slow
def test_the_shipped_grid_world_models_drive_it() -> None:
    """Each question the episode asks is the one its model file gives on that step's belief, and the two
    AMDP files ask differently."""
    asked = []
    for scheduler, model in (("cnn", None), ("amdp", None), ("amdp", STRONGER_AMDP), ("most-mass", None)):
        settings = EpisodeSettings(steps=8, scheduler=scheduler, model=None if model is None else str(model))
        with open_episode("gridworld", settings) as env:
            choose, expected = _model_choice(scheduler, model, env.queries), []
            env.reset(0)
            while not env.done:  # the file's choices, asked by index
                expected.append(choose(env.observation().belief))
                env.step(expected[-1])
            asked.append([q.question for q in env.run(0).questions])
            assert asked[-1] == [env.queries.texts[i] for i in expected], (scheduler, model)
    assert asked[1] != asked[2]  # --model picks the stronger AMDP's policy


# Every stage at a smaller size than --quick's (whose 40-step data episodes at depth 4 take most of a minute)
TINY = Sizes(data_episodes=4, data_steps=12, amdp_episodes=2, amdp_steps=20, amdp_rounds=2, loop_seeds=2,
             loop_steps=12, max_epochs=1, patience=1)  # fmt: skip


@pytest.mark.slow
def test_the_experiments_smoke_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(experiments, "QUICK", TINY)
    threads = torch.get_num_threads()  # the study's trainings run with one torch thread each
    try:  # in this process, one worker: the scene and the models stay loaded
        status = experiments.main(["gridworld", "--quick", "--json", "--workers", "1", "--work",
                                   str(tmp_path / "w"), "--out", str(tmp_path / "out")])  # fmt: skip
    finally:
        torch.set_num_threads(threads)
    done = capsys.readouterr()
    assert status == 0, done.err
    results = json.loads(done.out)
    for key in ("policy_accuracy", "reward_accuracy", "degradation", "schedulers", "cnn_ms", "exact_ms"):
        assert key in results
    assert set(results["degradation"]["policy"]) == {"0.4", "0.6", "0.8", "1.0"}
    assert list(results["schedulers"]) == list(SCHEDULERS)
    for name in SCHEDULERS:
        row = results["schedulers"][name]
        low, high = row["mean_entropy"]["ci95"]
        assert low <= row["mean_entropy"]["mean"] <= high
        assert 0.0 < row["mean_entropy"]["mean"] <= math.log(270) + 1e-9
    assert json.loads((tmp_path / "out" / "results.json").read_text()) == results
    assert {p.name for p in (tmp_path / "out").glob("*.png")} == set(results["figures"])
    assert results["sizes"]["data_steps"] == TINY.data_steps
    assert [r["seeds"] for r in results["amdp_mass"]["rounds"]] == [[2000, 2000], [2001, 2001]]
    rows = results["agreement"]["rows"]
    assert set(rows) == {"cnn_policy", "cnn_reward", "amdp", "amdp_mass", "constant", "most_mass",
                         "uncertain", "random"}  # fmt: skip
    assert all(
        0.0 <= r["top1_agreement"] <= 1.0 and 0.0 <= r["normalised_regret"] <= 1.0 for r in rows.values()
    )
    assert all("sign_test_p" in row["entropy"] for row in results["paired"].values())
    # the closed loop again alone: the other stages' results are kept from results.json
    again = [
        "gridworld",
        "--quick",
        "--workers",
        "1",
        "--work",
        str(tmp_path / "w"),
        "--out",
        str(tmp_path / "out"),
    ]
    assert experiments.main([*again, "--stages", "closed-loop"]) == 0
    rerun = json.loads((tmp_path / "out" / "results.json").read_text())
    assert rerun["agreement"] == results["agreement"] and rerun["amdp_mass"] == results["amdp_mass"]
    for name, row in rerun["schedulers"].items():  # the same seeds, the same runs
        assert row["mean_entropy"] == results["schedulers"][name]["mean_entropy"]
    (tmp_path / "w" / "gridworld_reward.pt").unlink()  # without the reward network its row is left out
    assert experiments.main([*again, "--stages", "agreement"]) == 0
    rows = json.loads((tmp_path / "out" / "results.json").read_text())["agreement"]["rows"]
    assert "cnn_reward" not in rows and "cnn_policy" in rows
    capsys.readouterr()
    assert experiments.main([*again, "--stages", "closed-loop,bogus"]) == 2
    assert experiments.main([*again, "--work", str(tmp_path / "empty"), "--stages", "agreement"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "--stages takes" in err[0] and "the agreement stage needs" in err[1]
    bad = _cli("sim.experiments", "atlantis")
    assert bad.returncode == 2 and "atlantis" in bad.stderr


def test_a_random_cameras_expected_figures_are_the_mean_over_fixed_cameras() -> None:
    from planning.learned.scoreboard import choice_quality, constant_scores
    from sim.experiments.agreement import label_statistics, random_quality

    rng = np.random.default_rng(5)
    exact = rng.random((40, 6)) * 0.1
    exact[3] = 0.0  # a belief where no camera is worth anything: every pick is best, no regret counted
    exact[4, :2] = exact[4].max()  # a tie for the best
    expected = random_quality(exact)
    fixed = [choice_quality(constant_scores(40, 6, j), exact) for j in range(6)]
    for key in ("top1_agreement", "within_1pct", "regret", "normalised_regret"):
        assert expected[key] == pytest.approx(np.mean([f[key] for f in fixed]), rel=1e-12)
    # the labels' near-ties and the depth-1 / depth-4 disagreement, by hand on three steps
    deep = np.array([[1.0, 0.995, 0.2], [1.0, 0.5, 0.2], [0.1, 0.3, 0.2]])
    myopic = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    assert label_statistics(myopic, deep) == {"steps": 3, "near_ties": 1 / 3, "myopic_best_differs": 1 / 3}
