"""The grid world of the paper as an environment: six cameras over a 15 x 18 grid, a randomly walking
target, and a scheduler that picks the one camera to query at each step (Lore et al. 2016, section 2).

The same interface as the search episode (sim.environments.episode.Episode): `reset(seed)`, `step(question)`,
`period`, `run`, `result`, so `python -m sim.run`, its metrics JSON, plots and video, the dataset
and the experiments run it unchanged. There is no cop: the scheduler is the only actor.

One step, for the target in cell X_k and the belief b_k (the prediction of everything before):
the queried camera is rendered offscreen and the OpenCV detector says whether the target is in its
frame; the camera reports yes with its detection rate if so, else with its false-alarm rate; the
belief is updated with the camera's likelihood and measured against X_k; then the target moves to a
neighbouring cell (a draw from the filter's own Markov chain, driven there through its servos) and
the belief is predicted one step: b_{k+1}, the belief the next camera is chosen on.
"""

from __future__ import annotations

import math

import numpy as np

from estimation.belief import Belief, uniform_prior
from estimation.detector import NO_DETECTION, detect_in_view
from estimation.grid import Grid
from estimation.motion import RandomWalk, motion_model
from estimation.patches import CameraReports, camera_queries
from estimation.queries import QuerySet
from planning.questions.interface import Decision, Scheduler, SchedulerInputs
from planning.registry import make_scheduler, spec
from sim.environments.episode import Observation, QuestionLoop
from sim.environments.scenarios import Scenario, scenario
from sim.environments.settings import EpisodeSettings
from sim.environments.task import EpisodeLog, EpisodeResult, QuestionRecord, StepRecord, measure
from world import names
from world.field import FieldSettings, FieldWorld
from world.layout import PatchCamera

PIXELS_PER_M = 24  # a patch camera's frame: 24 pixels per metre of its patch (12 per cell of 0.5 m)


def camera_frame_size(camera: PatchCamera) -> tuple[int, int]:
    """(width, height) of a camera's frame: its patch at PIXELS_PER_M, so the frame shows the patch."""
    hx, hy = camera.patch.half_size
    return max(1, round(2 * hx * PIXELS_PER_M)), max(1, round(2 * hy * PIXELS_PER_M))


class GridworldEpisode(QuestionLoop):
    """The grid world as an environment; built once per scenario, `reset(seed)` per episode.

    Randomness: SeedSequence(seed) spawns a generator for the target's start, its walk, the cameras'
    reports, the scheduler and (with `false_alarm_range`) the cameras' false-alarm rates.
    """

    def __init__(
        self,
        scenario_: Scenario | str = "gridworld",
        settings: EpisodeSettings | None = None,
        *,
        overhead_size: tuple[int, int] | None = None,
    ) -> None:
        self.scenario = scenario(scenario_) if isinstance(scenario_, str) else scenario_
        self.settings = s = settings or EpisodeSettings()
        self.scene = self.scenario.load()
        self.overhead_size = overhead_size
        layout = self.scene.layout
        self.cameras = layout.patch_cameras
        self.grid = grid = Grid.for_layout(layout)
        if not grid.feasible.all():
            raise ValueError(f"every cell of the grid world {self.scenario.name!r} must be open")
        # the target's walk: to a neighbouring cell or staying, each equally likely (the lazy random walk)
        self.motion = motion_model(grid, RandomWalk(radius=grid.resolution, stay=0.0))
        self.scheduler_name = s.scheduler or self.scenario.scheduler
        self.voi_depth = s.voi_depth or self.scenario.horizon
        self.scenario.check_horizon(self.voi_depth)
        self.question_period = s.question_period or self.scenario.question_period
        if self.scenario.prior_for(layout, s.prior) != "uniform":
            raise ValueError("the grid world's prior is uniform")
        self.model = s.model or self._shipped_model()
        self.queries = camera_queries(grid, self.cameras)
        self.scheduler = self._scheduler(self.queries)
        self.world = FieldWorld(self.scene, FieldSettings(decision_dt=s.world.decision_dt))
        self.frame_sizes = {c.name: camera_frame_size(c) for c in self.cameras}
        self.seed: int | None = None
        self.wall_s = 0.0
        self.decision_s: list[float] = []

    def _shipped_model(self) -> str | None:
        if spec(self.scheduler_name).search:  # refused when it is built: the grid world has no cop
            return None
        shipped = self.scenario.shipped_model(self.scheduler_name, self.voi_depth)
        return None if shipped is None else str(shipped)

    def _scheduler(self, queries: QuerySet) -> Scheduler:
        return make_scheduler(
            self.scheduler_name,
            SchedulerInputs(
                queries=queries,
                predict=self.predict_period,
                rng=np.random.default_rng(0),  # replaced at every reset
                depth=self.voi_depth,
                cost=self.settings.question_cost,
                scene=self.scenario.name,
                model=self.model,
            ),
        )

    def predict_period(self, beliefs: np.ndarray) -> np.ndarray:
        """Motion prediction over one question period, for VOI of depth > 1."""
        return self.motion.predict(beliefs, self.question_period)

    # --- the environment ---------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        """A new episode from `seed`: the target on a uniformly drawn cell, the belief uniform."""
        if seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
        placement, walk, reports, scheduler_seed, rates = np.random.SeedSequence(seed).spawn(5)
        self.seed = seed
        s = self.settings
        false_alarm = [c.false_alarm_rate for c in self.cameras]
        if s.false_alarm_range is not None:
            low, high = s.false_alarm_range
            false_alarm = [
                float(r) for r in np.random.default_rng(rates).uniform(low, high, len(self.cameras))
            ]
            self.queries = camera_queries(self.grid, self.cameras, false_alarm)
            self.scheduler = self._scheduler(self.queries)
        self.false_alarm = tuple(false_alarm)
        self.reports = CameraReports(
            [c.detection_rate for c in self.cameras], false_alarm, np.random.default_rng(reports)
        )
        self.walk_rng = np.random.default_rng(walk)
        self.scheduler.reset(np.random.default_rng(scheduler_seed))
        start = uniform_prior(self.grid)
        self.cell = int(np.random.default_rng(placement).choice(self.grid.size, p=start.ravel()))
        self.world.reset(self._cell_centre(self.cell))
        self.belief = Belief.start(self.grid, self.motion, start)
        self.log = EpisodeLog()
        self.step_index = 0
        self.wall_s = 0.0
        return self.observation()

    def _cell_centre(self, cell: int) -> tuple[float, float]:
        return self.grid.centre_of(*divmod(cell, self.grid.cols))

    def target_pose(self) -> tuple[float, float, float]:
        x, y = self.world.target_xy()
        return x, y, 0.0

    def observation(self) -> Observation:
        return Observation(self.step_index, self.world.time, None, self.belief.p)

    @property
    def captured(self) -> bool:
        return False  # nothing to capture: the grid world is tracking only

    @property
    def capture_step(self) -> int | None:
        return None

    @property
    def done(self) -> bool:
        return self.seed is not None and self.step_index >= self.settings.steps

    def step(self, question: Decision | int | None = None) -> tuple[Observation, StepRecord]:
        """One step: the camera `question` (a Decision or an index; None: no camera) is queried on the
        target where it stands, the belief updated and measured; then the target moves and the belief
        is predicted."""
        if self.seed is None:
            raise RuntimeError("reset the episode before stepping it")
        if self.done:
            raise RuntimeError("the episode is over; reset it")
        k = self.step_index
        asked, frame, detection = None, None, NO_DETECTION
        if question is not None:
            index, voi = (
                (question.index, float(question.voi))
                if isinstance(question, Decision)
                else (int(question), math.nan)
            )
            if not 0 <= index < len(self.queries):
                raise ValueError(f"camera index must lie in [0, {len(self.queries)}), got {index}")
            camera = self.cameras[index]
            frame = self.world.render(camera.name, *self.frame_sizes[camera.name])
            detection = detect_in_view(frame)
            answer = self.reports.report(index, detection.detected)
            self.belief = self.belief.update(self.queries[index].likelihood(answer))
            asked = QuestionRecord(k, self.queries[index].text, answer, voi)
        record = self._record(k, asked, detection, frame)
        self.log.add(record)
        self.cell = self.motion.draw_next(self.cell, self.walk_rng)
        self.world.step(self._cell_centre(self.cell))
        self.belief = self.belief.predict()
        self.step_index += 1
        return self.observation(), record

    def _record(self, step: int, asked: QuestionRecord | None, detection, frame) -> StepRecord:  # type: ignore[no-untyped-def]
        target = self.target_pose()
        measures = measure(self.grid, self.belief.p, target[:2])
        overhead = None
        if self.overhead_size is not None:
            overhead = self.world.render(names.OVERHEAD_CAMERA, *self.overhead_size)
        if frame is None:
            frame = np.zeros((48, 48, 3), dtype=np.uint8)  # no camera asked: a dark panel
        return StepRecord(
            step=step,
            time=self.world.time,
            cop_pose=None,
            robber_pose=target,
            detection=detection,
            question=asked,
            entropy=measures.entropy,
            map_error=measures.map_error,
            truth_level=measures.truth_level,
            truth_log_p=measures.truth_log_p,
            captured=False,
            capture_step=None,
            collisions=0,
            belief=self.belief.p,
            camera=frame,
            overhead=overhead,
        )

    def current_record(self) -> StepRecord:
        """A record of the state as it is (after a reset: before any step), for a first frame."""
        return self._record(self.step_index, None, NO_DETECTION, None)

    def result(self) -> EpisodeResult:
        if self.seed is None:
            raise RuntimeError("reset the episode first")
        log = self.log
        return EpisodeResult(
            scene=self.scenario.name,
            seed=self.seed,
            scheduler=self.scheduler_name,
            voi_depth=self.voi_depth,
            settings=self.settings,
            dt_s=self.world.settings.decision_dt,
            steps=self.step_index,
            captured=False,
            capture_step=None,
            entropy=tuple(log.entropy),
            map_error_m=tuple(log.map_error),
            truth_level=tuple(log.truth_level),
            truth_log_p=tuple(log.truth_log_p),
            questions=tuple(log.questions),
            detections=log.detections,
            collisions=0,
            wall_s=self.wall_s,
            model=self.model if spec(self.scheduler_name).checkpoint is not None else None,
            decision_s=tuple(self.decision_s),
        )

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> GridworldEpisode:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
