"""One search episode: the world, the belief, both sensors, the scheduler and the cop, in one loop."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from estimation.belief import Belief, gaussian_mixture_prior
from estimation.calibration import true_cell, truth_level, truth_log_p
from estimation.camera import CameraSensor
from estimation.detector import NO_DETECTION, Detection, detect
from estimation.grid import Grid
from estimation.motion import LOCAL_SPREAD, motion_model
from estimation.semantic import Dictionary, HumanErrorModel, SimulatedHuman
from planning.mpc import MPC
from planning.navigation import Navigator
from planning.paths import PathPlanner
from planning.robber import RandomGoalRobber
from planning.schedulers import SCHEDULERS, Decision, SchedulerInputs, make_scheduler
from planning.search import Goal, GoalChooser, SearchSettings
from sim import names
from sim.physics import Pose
from sim.scenes import Scene, load_scene
from sim.world import DEFAULT_COP_POSE, World, WorldSettings

PRIORS = ("mixture", "uniform")
SPREAD_STEPS = 3  # motion-model steps that spread the belief into 'mass worth seeing from a cell'


@dataclass(frozen=True)
class EpisodeSettings:
    """Everything that defines an episode; with the seed, it fixes the run exactly."""

    scene: str = "fleming"
    seed: int = 0
    steps: int = 400
    scheduler: str = "exact"
    horizon: int = 1  # depth T of the exact VOI
    question_period: int = 5  # n_q: one question every this many steps (the first at step 0)
    question_cost: float = 0.0  # nats; a question is asked only when its VOI exceeds it
    prior: str = "mixture"
    camera_size: tuple[int, int] = (320, 240)  # width, height of the cop camera frames (as measured)
    capture_range: float = 1.0  # m: a detection this close is a capture
    continue_after_capture: bool = False
    human: HumanErrorModel = field(default_factory=HumanErrorModel)  # how the simulated person errs
    filter_human: HumanErrorModel | None = None  # what the filter assumes; None: the same model
    look_steps: int = 2  # steps spent turning toward the most likely sector after reaching a goal

    def __post_init__(self) -> None:
        if self.steps < 1:
            raise ValueError(f"steps must be at least 1, got {self.steps}")
        if self.seed < 0:
            raise ValueError(f"seed must be non-negative, got {self.seed}")
        if self.scheduler not in SCHEDULERS:
            raise ValueError(f"unknown scheduler {self.scheduler!r}; known: {', '.join(sorted(SCHEDULERS))}")
        if not 1 <= self.horizon <= 4:
            raise ValueError(f"horizon must be between 1 and 4, got {self.horizon}")
        if self.question_period < 1:
            raise ValueError(f"question period must be at least 1, got {self.question_period}")
        if not (math.isfinite(self.question_cost) and self.question_cost >= 0.0):
            raise ValueError(f"question cost must be a non-negative number, got {self.question_cost}")
        if self.prior not in PRIORS:
            raise ValueError(f"unknown prior {self.prior!r}; known: {', '.join(PRIORS)}")
        if self.capture_range <= 0.0:
            raise ValueError(f"capture range must be positive, got {self.capture_range}")


@dataclass(frozen=True)
class QuestionRecord:
    step: int
    question: str
    answer: bool
    voi: float


@dataclass(frozen=True, eq=False)
class StepRecord:
    """What one decision step saw and did (the camera frame is kept for video only)."""

    step: int
    time: float
    cop_pose: Pose
    robber_pose: Pose
    detection: Detection
    question: QuestionRecord | None
    entropy: float
    map_error: float
    captured: bool
    collisions: int
    belief: np.ndarray = field(repr=False)
    camera: np.ndarray = field(repr=False)
    goal: Goal | None = None
    path: np.ndarray | None = field(default=None, repr=False)


@dataclass(frozen=True)
class EpisodeResult:
    settings: EpisodeSettings
    dt_s: float
    steps: int
    captured: bool
    capture_step: int | None
    entropy: tuple[float, ...]
    map_error_m: tuple[float, ...]
    questions: tuple[QuestionRecord, ...]
    detections: int
    collisions: int
    wall_s: float
    truth_level: tuple[float, ...] = ()
    truth_log_p: tuple[float, ...] = ()

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.wall_s if self.wall_s > 0 else math.inf

    def metrics(self) -> dict:
        """The metrics JSON of DESIGN.md (plus a few extra figures)."""
        s = self.settings
        return {
            "scene": s.scene,
            "seed": s.seed,
            "scheduler": s.scheduler,
            "horizon": s.horizon,
            "steps": self.steps,
            "dt_s": self.dt_s,
            "captured": self.captured,
            "capture_step": self.capture_step,
            "entropy": [round(v, 6) for v in self.entropy],
            "map_error_m": [round(v, 4) for v in self.map_error_m],
            "truth_level": [round(v, 6) for v in self.truth_level],
            "truth_log_p": [round(v, 4) for v in self.truth_log_p],
            "questions": [
                {"step": q.step, "question": q.question, "answer": q.answer, "voi": _finite_or_none(q.voi)}
                for q in self.questions
            ],
            "detections": self.detections,
            "collisions": self.collisions,
            "timing": {"wall_s": round(self.wall_s, 3), "steps_per_s": round(self.steps_per_s, 3)},
        }


def _finite_or_none(value: float) -> float | None:
    return round(value, 6) if math.isfinite(value) else None


class Episode:
    """A cop searching for the robber. Build it, then `run()` (or `step()` by step).

    Randomness: one SeedSequence(seed) spawns a generator for each random part (robber start and
    route, the human's answers, the random scheduler), so a seed reproduces the run exactly.
    """

    def __init__(self, settings: EpisodeSettings, scene: Scene | None = None) -> None:
        self.settings = s = settings
        self.scene = scene if scene is not None else load_scene(s.scene)
        layout = self.scene.layout
        world_seed, robber_seed, human_seed, scheduler_seed = np.random.SeedSequence(s.seed).spawn(4)
        self.grid = grid = Grid.for_layout(layout)
        self.motion = motion_model(grid)
        self.planner = PathPlanner(grid)
        robber = RandomGoalRobber(grid, np.random.default_rng(robber_seed), planner=self.planner)
        self.world = World(
            self.scene, robber, seed=np.random.default_rng(world_seed), settings=WorldSettings()
        )
        self.dictionary = Dictionary(layout, grid)
        self.queries = self.dictionary.query_set(s.filter_human or s.human)
        self.human = SimulatedHuman(self.dictionary, np.random.default_rng(human_seed), s.human)
        self.camera = CameraSensor.of(grid, layout)
        period = s.question_period
        self.scheduler = make_scheduler(
            s.scheduler,
            SchedulerInputs(
                queries=self.queries,
                predict=lambda b: self.motion.predict(b, period),
                rng=np.random.default_rng(scheduler_seed),
                depth=s.horizon,
                cost=s.question_cost,
            ),
        )
        self.navigator = Navigator(grid, MPC(), planner=self.planner)
        self.chooser = GoalChooser(
            grid,
            self.planner,
            spread=lambda b: motion_model(grid, LOCAL_SPREAD).predict(b, SPREAD_STEPS),
            visibility=self.camera.visibility,
            settings=SearchSettings(),
        )
        prior = gaussian_mixture_prior(grid) if s.prior == "mixture" else None
        if prior is not None:  # one world, one model: the robber starts where the filter's prior says
            start = self.world.pose_from_prior(prior, grid.origin, grid.resolution, DEFAULT_COP_POSE[:2])
            self.world.reset(robber_pose=start)
        self.belief = Belief.start(grid, self.motion, prior)
        self.step_index = 0
        self.captured = False
        self.capture_step: int | None = None
        self.goal: Goal | None = None
        self._look_left = 0
        self._look_heading: float | None = None
        self._entropy: list[float] = []
        self._map_error: list[float] = []
        self._truth_level: list[float] = []
        self._truth_log_p: list[float] = []
        self._questions: list[QuestionRecord] = []
        self._detections = 0
        self._collisions = 0
        self.wall_s = 0.0  # wall-clock time spent in run()
        self._plan_goal()

    # --- the cop's behaviour -------------------------------------------------------------------
    def _control(self, pose: Pose) -> tuple[float, float]:
        """The cop's (v, w) at the control rate: look around, or follow the navigator."""
        if self._look_heading is not None:
            error = math.remainder(self._look_heading - pose[2], 2 * math.pi)
            return 0.0, float(np.clip(3.0 * error, -1.5, 1.5))
        return self.navigator.command(pose)

    def _set_goal(self, goal: Goal) -> None:
        self.goal = goal
        self._look_heading = None
        self._look_left = 0
        pose = self.world.cop_pose()
        if not self.navigator.set_goal(goal.point, pose):
            self.goal = None

    def _plan_goal(self, detection: Detection = NO_DETECTION, answered: bool = False) -> None:
        """Choose where to go after this step's evidence: pursue a detection; else the belief's best
        goal when there is none, it was reached, evidence arrived, or a much better one appeared."""
        pose = self.world.cop_pose()
        xy = (pose[0], pose[1])
        if detection.detected and detection.point is not None:
            c, s_ = math.cos(pose[2]), math.sin(pose[2])
            fx, fy = detection.point
            target = (pose[0] + c * fx - s_ * fy, pose[1] + s_ * fx + c * fy)
            self._set_goal(self.chooser.pursuit(xy, target))
            return
        p = self.belief.p
        if self._look_heading is not None:
            self._look_left -= 1
            done = abs(math.remainder(self._look_heading - pose[2], 2 * math.pi)) < 0.2
            if self._look_left > 0 and not done and not answered:
                return
            self._look_heading = None
        elif self.goal is not None and self.navigator.reached and self.settings.look_steps > 0:
            self._look_heading = self.chooser.look_heading(p, pose)
            self._look_left = self.settings.look_steps
            self.goal = None
            return
        if (
            self.goal is None
            or self.goal.pursuit
            or self.navigator.reached
            or self.navigator.unreachable
            or answered
        ):
            self._set_goal(self.chooser.choose(p, xy))
            return
        goal = self.chooser.choose(p, xy, current=self.goal.point)
        if goal.point != self.goal.point:
            self._set_goal(goal)

    # --- one decision step ---------------------------------------------------------------------
    def step(self) -> StepRecord:
        s = self.settings
        k = self.step_index
        report = self.world.step(self._control)
        self._collisions += report.cop_collisions
        cop, robber = self.world.cop_pose(), self.world.robber_pose()
        frame = self.world.render(names.COP_CAMERA, *s.camera_size)
        detection = detect(frame)
        self._detections += detection.detected
        self.belief = self.belief.predict().update(self.camera.likelihood(cop, detection))
        question = None
        if k % s.question_period == 0:
            decision: Decision | None = self.scheduler.select(self.belief.p)
            if decision is not None:
                answer = self.human.answer(decision.query, (robber[0], robber[1]))
                self.belief = self.belief.update(decision.query.likelihood(answer))
                question = QuestionRecord(k, decision.query.text, answer, float(decision.voi))
                self._questions.append(question)
        entropy = self.belief.entropy()
        mx, my = self.belief.map_point()
        map_error = math.hypot(mx - robber[0], my - robber[1])
        self._entropy.append(entropy)
        self._map_error.append(map_error)
        cell = true_cell(self.grid, robber[:2])
        self._truth_level.append(truth_level(self.belief.p, cell))
        self._truth_log_p.append(truth_log_p(self.belief.p, cell))
        captured_now = detection.within(s.capture_range) and not self.captured
        if captured_now:
            self.captured, self.capture_step = True, k
        self._plan_goal(detection, answered=question is not None)
        path = (
            self.navigator.path.points if self.navigator.path is not None and self.goal is not None else None
        )
        self.step_index += 1
        return StepRecord(
            step=k,
            time=self.world.time,
            cop_pose=cop,
            robber_pose=robber,
            detection=detection,
            question=question,
            entropy=entropy,
            map_error=map_error,
            captured=self.captured,
            collisions=report.cop_collisions,
            belief=self.belief.p,
            camera=frame,
            goal=self.goal,
            path=path,
        )

    @property
    def done(self) -> bool:
        s = self.settings
        return self.step_index >= s.steps or (self.captured and not s.continue_after_capture)

    def run(
        self,
        on_step: Callable[[StepRecord], None] | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> EpisodeResult:
        """Step until the step budget is spent, (unless told to go on) the robber is captured, or
        `stop()` says so between two steps; the result covers the steps done."""
        start = time.perf_counter()
        try:
            while not self.done and not (stop is not None and stop()):
                record = self.step()
                if on_step is not None:
                    on_step(record)
        finally:
            self.wall_s = time.perf_counter() - start
        return self.result()

    def result(self) -> EpisodeResult:
        return EpisodeResult(
            settings=self.settings,
            dt_s=self.world.settings.decision_dt,
            steps=self.step_index,
            captured=self.captured,
            capture_step=self.capture_step,
            entropy=tuple(self._entropy),
            map_error_m=tuple(self._map_error),
            questions=tuple(self._questions),
            detections=self._detections,
            collisions=self._collisions,
            wall_s=self.wall_s,
            truth_level=tuple(self._truth_level),
            truth_log_p=tuple(self._truth_log_p),
        )

    def close(self) -> None:
        self.world.close()


def run_episode(
    settings: EpisodeSettings, on_step: Callable[[StepRecord], None] | None = None
) -> EpisodeResult:
    """Run one whole episode: a pure function of its settings (the seed included)."""
    episode = Episode(settings)
    try:
        return episode.run(on_step)
    finally:
        episode.close()
