"""Motion model against the robber: its measured k-step displacements in the MuJoCo world and the
model's k-step spread and calibration from the same start cells."""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
from functools import partial

import numpy as np

from benchmarks._timing import median_ms
from estimation.calibration import coverage, randomised_level, true_cell, truth_log_p
from estimation.grid import Grid
from estimation.motion import MotionModel, RandomWalk, build_transition, motion_model
from planning.motion.robber import RandomGoalRobber
from world.scenes import load_scene
from world.simulation import World

SEEDS = range(100, 116)  # robber routes measured (one world per seed); the episodes use seeds 0..19
STEPS = 300  # 1 s decision steps per route
KS = tuple(range(1, 31))
REPORT_KS = (1, 2, 3, 5, 10, 15, 20, 30)
START_EVERY = 5  # model checks start at every 5th step of a route
FIT_KS = tuple(range(1, 31))  # the fit matches the RMS displacement over these k
FIT_RADII = (0.6, 0.8, 1.0, 1.2, 1.4)  # m: candidate jump radii (uniform disc)
PREDICT_BUDGET_MS = 2.0  # one prediction step of one belief may cost at most this


def robber_route(seed: int, steps: int) -> np.ndarray:
    """(steps + 1, 2) positions of the random-goal robber in the Fleming world, the cop parked at
    its start; the robber starts where World.reset puts it."""
    scene = load_scene("fleming")
    grid = Grid.for_layout(scene.layout)
    world_seed, robber_seed = np.random.SeedSequence(seed).spawn(2)
    robber = RandomGoalRobber(grid, np.random.default_rng(robber_seed))
    with World(scene, robber, seed=np.random.default_rng(world_seed)) as world:
        xy = [world.robber_pose()[:2]]
        for _ in range(steps):
            world.step((0.0, 0.0))
            xy.append(world.robber_pose()[:2])
    return np.array(xy)


def routes(seeds: range, steps: int) -> np.ndarray:
    """(seeds, steps + 1, 2) robber positions, simulated in up to two worker processes."""
    workers = min(2, os.cpu_count() or 1)
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
        return np.stack(list(pool.map(robber_route, seeds, [steps] * len(seeds))))


def measured_spread(xy: np.ndarray, ks: tuple[int, ...] = KS) -> dict[int, dict[str, float]]:
    """Per k: RMS, mean, median and 90th percentile of |x(t + k) - x(t)| (m) over every t of every
    route, the per-axis variance of the displacement (m^2) and the fraction that moved under 5 cm."""
    out = {}
    for k in ks:
        d = (xy[:, k:] - xy[:, :-k]).reshape(-1, 2)
        r = np.hypot(d[:, 0], d[:, 1])
        out[k] = {
            "rms_m": float(np.sqrt(np.mean(r**2))),
            "mean_m": float(np.mean(r)),
            "median_m": float(np.median(r)),
            "p90_m": float(np.quantile(r, 0.9)),
            "axis_var_m2": float(np.mean(d**2)),
            "still": float(np.mean(r < 0.05)),
        }
    return out


def model_spread(
    model: MotionModel, xy: np.ndarray, ks: tuple[int, ...] = KS, every: int = START_EVERY
) -> dict[int, dict[str, float]]:
    """Per k: from a point mass on the robber's cell at t, the model's k-step prediction: its RMS
    distance from the start (m), and how it scores the robber's cell at t + k (coverage of the 50%
    and 90% highest-density regions, mean log p)."""
    grid = model.grid
    starts = [(i, t) for i in range(xy.shape[0]) for t in range(0, xy.shape[1] - max(ks), every)]
    cells = np.array([true_cell(grid, xy[i, t]) for i, t in starts])
    flat = np.zeros((len(starts), grid.size))
    flat[np.arange(len(starts)), cells[:, 0] * grid.cols + cells[:, 1]] = 1.0
    beliefs: np.ndarray = flat.reshape(len(starts), *grid.shape)
    centres = grid.centres()
    origin = centres[cells[:, 0], cells[:, 1]]  # (n, 2)
    rng = np.random.default_rng(0)
    out, done = {}, 0
    for k in sorted(ks):
        beliefs = model.predict(beliefs, k - done)
        done = k
        d2 = ((centres[None] - origin[:, None, None]) ** 2).sum(axis=-1)
        rms = float(np.sqrt(np.mean((beliefs * d2).sum(axis=(1, 2)))))
        ends = [true_cell(grid, xy[i, t + k]) for i, t in starts]
        levels = [randomised_level(b, c, rng) for b, c in zip(beliefs, ends, strict=True)]
        log_p = [truth_log_p(b, c) for b, c in zip(beliefs, ends, strict=True)]
        out[k] = {
            "rms_m": rms,
            "coverage_50": coverage(levels, 0.5),
            "coverage_90": coverage(levels, 0.9),
            "log_score": float(np.mean(log_p)),
        }
    return out


def model_rms(model: MotionModel, xy: np.ndarray, ks: tuple[int, ...], every: int) -> dict[int, float]:
    """Per k, the RMS distance (m) of the model's k-step prediction from point masses on the robber's
    cells every `every` steps of each route."""
    grid = model.grid
    starts = [(i, t) for i in range(xy.shape[0]) for t in range(0, xy.shape[1] - max(ks), every)]
    cells = np.array([true_cell(grid, xy[i, t]) for i, t in starts])
    flat = np.zeros((len(starts), grid.size), dtype=np.float32)
    flat[np.arange(len(starts)), cells[:, 0] * grid.cols + cells[:, 1]] = 1.0
    beliefs: np.ndarray = flat.reshape(len(starts), *grid.shape)
    centres = grid.centres()
    d2 = ((centres[None] - centres[cells[:, 0], cells[:, 1]][:, None, None]) ** 2).sum(axis=-1)
    out, done = {}, 0
    for k in sorted(ks):
        beliefs = model.predict(beliefs, k - done)
        done = k
        out[k] = float(np.sqrt(np.mean((beliefs * d2).sum(axis=(1, 2)))))
    return out


def fit(xy: np.ndarray, grid: Grid, measured: dict[int, dict[str, float]], every: int) -> dict:
    """The walk fitted to the routes: `stay` is the measured fraction of 1-step displacements under
    5 cm; the radius, among FIT_RADII within the prediction budget, minimises the sum over FIT_KS
    of log(model RMS / measured RMS)^2."""
    stay = round(measured[1]["still"], 2)
    rows = []
    for radius in FIT_RADII:
        walk = RandomWalk(radius=radius, stay=stay)
        model = MotionModel(
            grid=grid, walk=walk, transition=build_transition(grid.feasible, walk, grid.resolution)
        )
        belief = grid.feasible / grid.feasible.sum()
        ms = median_ms(partial(model.predict, belief), 20)
        rms = model_rms(model, xy, FIT_KS, every)
        loss = sum(np.log(rms[k] / measured[k]["rms_m"]) ** 2 for k in FIT_KS)
        rows.append({"radius": radius, "loss": round(float(loss), 3), "predict_ms": round(ms, 3)})
    ok = [r for r in rows if r["predict_ms"] <= PREDICT_BUDGET_MS]
    best = min(ok or rows, key=lambda r: r["loss"])
    return {"stay": stay, "candidates": rows, "radius": best["radius"]}


def run(quick: bool = False) -> dict:
    seeds = range(SEEDS.start, SEEDS.start + (2 if quick else len(SEEDS)))
    steps = 80 if quick else STEPS
    xy = routes(seeds, steps)
    measured = measured_spread(xy)
    grid = Grid.for_layout(load_scene("fleming").layout)
    model = motion_model(grid)
    predicted = model_spread(model, xy, REPORT_KS)
    table = {
        str(k): {
            "measured": {key: round(v, 4) for key, v in measured[k].items()},
            "model": {key: round(v, 4) for key, v in predicted[k].items()},
        }
        for k in REPORT_KS
    }
    figures: dict = {}
    if not quick:
        figures["fit"] = fit(xy, grid, measured, every=10)
    return figures | {
        "seeds": [seeds.start, seeds.stop - 1],
        "steps_per_route": steps,
        "walk": repr(model.walk),
        "transitions": int(model.transition.nnz),
        "measured_rms_m": [round(measured[k]["rms_m"], 3) for k in KS],
        "k": table,
    }
