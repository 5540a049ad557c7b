"""Estimation figures: filter timings and the detector's recall / false alarms on rendered frames."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from benchmarks._timing import median_ms
from estimation.belief import gaussian_mixture_prior, update
from estimation.camera import CameraSensor
from estimation.detector import NO_DETECTION, Detection, DetectorSettings, detect
from estimation.grid import Grid
from estimation.motion import motion_model
from estimation.pinhole import CameraGeometry
from estimation.semantic import Dictionary
from world import names
from world.backend import load_mujoco
from world.scenes import Scene, load_scene
from world.simulation import World

WIDTH, HEIGHT = 320, 240
MAX_RANGE = 3.0  # the ground truth's range, the detector's useful range
TOWER_CENTRE_Z = 0.31  # ground truth aims at the tower's middle


class Frames:
    """Cop-camera frames of a scene from world.simulation.World, robots placed at reset."""

    def __init__(self, scene: Scene) -> None:
        self.world = World(scene, seed=0)
        self.model = self.world.physics.model
        self.data = self.world.physics.data
        self.mj = mujoco = load_mujoco()
        self.cop_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, names.COP_BODY)
        self.robber_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, names.ROBBER_BODY)
        self.camera = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, names.COP_CAMERA)

    def place(self, cop: tuple[float, float, float], robber: tuple[float, float, float]) -> None:
        self.world.reset(cop_pose=cop, robber_pose=robber)

    def render(self) -> np.ndarray:
        return self.world.render(names.COP_CAMERA, WIDTH, HEIGHT)

    def robber_visible(self, hfov: float) -> bool:
        """Ground truth from MuJoCo: the robber's centre in the horizontal field of view, within
        MAX_RANGE of the camera, and the first thing a ray from the camera to it hits is the robber."""
        cam = self.data.cam_xpos[self.camera].copy()
        target = self.data.xpos[self.robber_body].copy()
        target[2] = TOWER_CENTRE_Z
        cop_yaw = self.world.cop_pose()[2]
        dx, dy = target[0] - cam[0], target[1] - cam[1]
        bearing = np.angle(np.exp(1j * (np.arctan2(dy, dx) - cop_yaw)))
        if abs(bearing) > hfov / 2.0 or np.hypot(dx, dy) > MAX_RANGE:
            return False
        return self.line_of_sight()

    def line_of_sight(self) -> bool:
        """The first geom on the ray from the camera to the robber's tower centre is the robber's."""
        cam = self.data.cam_xpos[self.camera].copy()
        target = self.data.xpos[self.robber_body].copy()
        target[2] = TOWER_CENTRE_Z
        geom = np.array([-1], dtype=np.int32)
        self.mj.mj_ray(self.model, self.data, cam, target - cam, None, 1, self.cop_body, geom)
        return geom[0] >= 0 and self.model.geom_bodyid[geom[0]] == self.robber_body

    def close(self) -> None:
        self.world.close()


@dataclass(frozen=True)
class Placement:
    cop: tuple[float, float, float]
    robber: tuple[float, float, float]


def sample_placements(
    grid: Grid, n: int, rng: np.random.Generator, hfov: float, clear: Callable[[Placement], bool]
) -> list[Placement]:
    """Seeded random placements on feasible cells; half of them put the robber in the cop's view
    cone (range 0.4-3.3 m, bearing up to 3 deg beyond the edges) with a clear line of sight
    (retried up to 20 times, then taken as drawn), the rest anywhere."""
    cells = np.argwhere(grid.feasible)
    assert grid.layout is not None
    geometry = CameraGeometry.of(grid.layout.mounted_camera())
    out: list[Placement] = []

    def random_point() -> np.ndarray:
        row, col = cells[rng.integers(len(cells))]
        return np.array(grid.centre_of(row, col)) + rng.uniform(-0.05, 0.05, 2)

    tries = 0
    while len(out) < n:
        cop = random_point()
        cop_yaw = float(rng.uniform(-np.pi, np.pi))
        if len(out) % 2 == 0:
            cam = np.array(geometry.position((cop[0], cop[1], cop_yaw)))
            rho = rng.uniform(0.4, MAX_RANGE + 0.3)
            beta = cop_yaw + rng.uniform(-1.0, 1.0) * (hfov / 2.0 + np.radians(3.0))
            robber = cam + rho * np.array([np.cos(beta), np.sin(beta)])
        else:
            robber = random_point()
        if not grid.is_feasible(robber) or np.hypot(*(robber - cop)) < 0.36:
            continue
        robber_yaw = float(rng.uniform(-np.pi, np.pi))
        placement = Placement(
            (float(cop[0]), float(cop[1]), cop_yaw), (float(robber[0]), float(robber[1]), robber_yaw)
        )
        tries += 1
        if len(out) % 2 == 0 and tries < 20 and not clear(placement):
            continue
        out.append(placement)
        tries = 0
    return out


@dataclass
class Tally:
    """The detector's outcomes against the ground truth over the frames, and the errors of its true
    detections."""

    tp: int = 0
    fn: int = 0
    fp: int = 0
    tn: int = 0
    bearing_err: list[float] = field(default_factory=list)
    range_err: list[float] = field(default_factory=list)
    ranges: list[float] = field(default_factory=list)
    clipped: list[bool] = field(default_factory=list)
    missed_ranges: list[float] = field(default_factory=list)
    detect_ms: list[float] = field(default_factory=list)

    def count(
        self, placement: Placement, geometry: CameraGeometry, truth: bool, detection: Detection
    ) -> None:
        """One frame: its outcome, and for a true detection the bearing and range errors from the camera,
        as the likelihood uses them."""
        yaw = placement.cop[2]
        cam = np.array(geometry.position(placement.cop))
        d = np.array(placement.robber[:2]) - cam
        true_range = float(np.hypot(*d))
        if truth and detection.detected:
            self.tp += 1
            assert detection.point is not None
            px, py = detection.point
            mx, my = px - geometry.forward, py
            true_bearing = np.arctan2(d[1], d[0]) - yaw
            self.bearing_err.append(float(np.angle(np.exp(1j * (np.arctan2(my, mx) - true_bearing)))))
            self.range_err.append(float(np.hypot(mx, my)) - true_range)
            self.ranges.append(true_range)
            self.clipped.append(detection.clipped)
        elif truth:
            self.fn += 1
            self.missed_ranges.append(round(true_range, 2))
        elif detection.detected:
            self.fp += 1
        else:
            self.tn += 1

    def errors(self, clipped: bool) -> dict:
        """The bearing and range errors of the true detections of the clipped robber, or of the whole one."""
        b, r, rho = np.abs(self.bearing_err), np.abs(self.range_err), np.asarray(self.ranges)
        sel = np.asarray(self.clipped, dtype=bool)
        sel = sel if clipped else ~sel
        if not sel.any():
            return {"detections": 0}
        return {
            "detections": int(sel.sum()),
            "bearing_deg_median": float(np.degrees(np.median(b[sel]))),
            "bearing_deg_p95": float(np.degrees(np.percentile(b[sel], 95))),
            "range_m_median": float(np.median(r[sel])),
            "range_m_p95": float(np.percentile(r[sel], 95)),
            "range_rel_p95": float(np.percentile(r[sel] / rho[sel], 95)),
        }


def detector_figures(scene: Scene, grid: Grid, n_frames: int, seed: int = 0) -> dict:
    """Recall and false-positive rate of the detector against MuJoCo's ground truth, plus the
    bearing and range errors of its true detections (from the camera, as the likelihood uses them)."""
    geometry = CameraGeometry.of(scene.layout.mounted_camera())
    detector = DetectorSettings.for_layout(scene.layout)
    hfov = geometry.hfov
    frames = Frames(scene)
    rng = np.random.default_rng(seed)
    tally = Tally()
    try:

        def clear(p: Placement) -> bool:
            frames.place(p.cop, p.robber)
            return frames.line_of_sight()

        for placement in sample_placements(grid, n_frames, rng, hfov, clear):
            frames.place(placement.cop, placement.robber)
            truth = frames.robber_visible(hfov)
            rgb = frames.render()
            start = time.perf_counter()
            detection: Detection = detect(rgb, detector)
            tally.detect_ms.append(1000.0 * (time.perf_counter() - start))
            tally.count(placement, geometry, truth, detection)
    finally:
        frames.close()
    return {
        "frames": n_frames,
        "width": WIDTH,
        "height": HEIGHT,
        "positives": tally.tp + tally.fn,
        "negatives": tally.fp + tally.tn,
        "recall": tally.tp / max(1, tally.tp + tally.fn),
        "false_positive_rate": tally.fp / max(1, tally.fp + tally.tn),
        "missed_at_range_m": sorted(tally.missed_ranges),
        "errors_whole_robber": tally.errors(clipped=False),
        "errors_clipped": tally.errors(clipped=True),
        "detect_ms": float(np.median(tally.detect_ms)),
    }


def run(quick: bool = False) -> dict:
    scene = load_scene("fleming")
    grid = Grid.for_layout(scene.layout)
    repeats = 20 if quick else 200
    start = time.perf_counter()
    motion = motion_model(grid)
    build_ms = 1000.0 * (time.perf_counter() - start)
    belief = gaussian_mixture_prior(grid, scene.layout.prior or ())
    batch = np.repeat(belief[None], 16, axis=0).astype(np.float32)
    queries = Dictionary(scene.layout, grid).query_set()
    likelihood = queries[0].likelihood(True)
    sensor = CameraSensor.of(grid)
    cop = (-4.0, 0.0, 0.3)
    seen = Detection(
        True, point=(1.5, 0.2), bearing=float(np.arctan2(0.2, 1.5)), range=float(np.hypot(1.5, 0.2))
    )
    figures = {
        "grid": list(grid.shape),
        "transitions": int(motion.transition.nnz),
        "motion_build_ms": build_ms,
        "predict_ms": median_ms(lambda: motion.predict(belief), repeats),
        "predict_batch16_5steps_ms": median_ms(lambda: motion.predict(batch, 5), max(5, repeats // 10)),
        "update_ms": median_ms(lambda: update(belief, likelihood), repeats),
        "camera_likelihood_ms": median_ms(lambda: sensor.likelihood(cop, seen), repeats),
        "camera_likelihood_no_detection_ms": median_ms(lambda: sensor.likelihood(cop, NO_DETECTION), repeats),
        "query_set_build_ms": median_ms(lambda: Dictionary(scene.layout, grid).query_set(), 5),
    }
    figures["detector"] = detector_figures(scene, grid, n_frames=200 if quick else 1000)
    return figures
