"""The rules of the search, in one place: where the robots start, what counts as a capture, when an
episode ends, and what is measured at every step."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from estimation.belief import entropy, map_point, normalise
from estimation.calibration import true_cell, truth_level, truth_log_p
from estimation.detector import Detection
from estimation.grid import Grid
from planning.motion.goals import Goal
from sim.environments.settings import EpisodeSettings
from world.geometry import Pose
from world.layout import Layout

ANSWER_SOURCES = ("simulated", "terminal", "web")


@dataclass(frozen=True)
class QuestionRecord:
    """A question and what came of it. `answer` is None when none came: the person could not tell
    (`cant_tell`) or the time ran out (`timed_out`); then the belief was not updated. `answer_step`
    is the number of steps run when the answer reached the belief (a simulated human answers at
    once: `step`; a person later), `latency_s` the wall-clock seconds the answer took."""

    step: int
    question: str
    answer: bool | None
    voi: float
    source: str = "simulated"
    latency_s: float = 0.0
    cant_tell: bool = False
    timed_out: bool = False
    answer_step: int | None = None
    voi_unit: str = "nats"  # 's' for the decision VOI (seconds of search saved)

    def metrics(self) -> dict:
        return {
            "step": self.step,
            "question": self.question,
            "answer": self.answer,
            "voi": _rounded((self.voi,), 6)[0],
            "voi_unit": self.voi_unit,
            "source": self.source,
            "latency_s": round(self.latency_s, 4),
            "cant_tell": self.cant_tell,
            "timed_out": self.timed_out,
            "answer_step": self.step if self.answer_step is None else self.answer_step,
        }


@dataclass(frozen=True)
class StatementRecord:
    """A free statement a person made ("The robber is not inside the kitchen"), as typed and as
    parsed; it updated the belief when `step` steps had run."""

    step: int
    text: str
    relation: str
    subject: str
    positive: bool
    statement: str  # the parsed statement in the dictionary's words
    source: str

    def metrics(self) -> dict:
        parsed = {
            "relation": self.relation,
            "subject": self.subject,
            "positive": self.positive,
            "statement": self.statement,
        }
        return {"step": self.step, "text": self.text, "parsed": parsed, "source": self.source}


@dataclass(frozen=True, eq=False)
class StepRecord:
    """What one decision step saw and did: everything a video frame, a plot or the metrics need.

    `camera` is the cop camera's frame (in the grid world: the frame of the camera asked, `detection`
    what the detector made of it); `overhead` the overhead view (rendered only when the episode
    records frames, else None). `cop_pose` is None in a scenario without a cop; `robber_pose` is the
    pose of whatever is searched for (the grid world's target)."""

    step: int
    time: float
    cop_pose: Pose | None
    robber_pose: Pose
    detection: Detection
    question: QuestionRecord | None
    entropy: float
    map_error: float
    truth_level: float
    truth_log_p: float
    captured: bool
    capture_step: int | None
    collisions: int
    belief: np.ndarray = field(repr=False)
    camera: np.ndarray = field(repr=False)
    overhead: np.ndarray | None = field(default=None, repr=False)
    goal: Goal | None = None
    path: np.ndarray | None = field(default=None, repr=False)
    heard: tuple[QuestionRecord | StatementRecord, ...] = ()  # a person's replies since the last step
    also: tuple[QuestionRecord, ...] = ()  # more questions asked at this step (the all-questions reference)
    guard_reliability: float = math.nan  # the filter's trust in the guard's answers (NaN: no guard)


def _rounded(values: tuple[float, ...], digits: int) -> list[float | None]:
    return [round(v, digits) if math.isfinite(v) else None for v in values]


@dataclass(frozen=True)
class EpisodeResult:
    """The figures of one episode (the steps run), and the metrics JSON made from them."""

    scene: str
    seed: int
    scheduler: str
    voi_depth: int
    settings: EpisodeSettings
    dt_s: float
    steps: int
    captured: bool
    capture_step: int | None
    entropy: tuple[float, ...]
    map_error_m: tuple[float, ...]
    truth_level: tuple[float, ...]
    truth_log_p: tuple[float, ...]
    questions: tuple[QuestionRecord, ...]
    detections: int
    collisions: int
    wall_s: float
    statements: tuple[StatementRecord, ...] = ()
    guard: str | None = None  # the simulated guard's profile (None: an environment without one)
    guard_reliability: tuple[float, ...] = ()  # per step, the filter's trust in the guard's answers
    question_set: str | None = None  # the scene's question set asked from (None: one without sets)
    model: str | None = None  # the checkpoint or policy file the scheduler read (None: none)
    moves: str | None = None  # how the cop drove (None: an environment without a cop)
    decision_s: tuple[float, ...] = ()  # wall seconds of each of the scheduler's decisions

    def _guard_metrics(self) -> dict:
        if self.guard is None:
            return {}
        return {"guard": self.guard, "guard_reliability": _rounded(self.guard_reliability, 4)}

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.wall_s if self.wall_s > 0 else math.inf

    def metrics(self) -> dict:
        """The metrics JSON of DESIGN.md (plus detections and collisions)."""
        return {
            "scene": self.scene,
            "seed": self.seed,
            "scheduler": self.scheduler,
            "horizon": self.voi_depth,
            **({} if self.question_set is None else {"question_set": self.question_set}),
            "model": self.model,
            **({} if self.moves is None else {"moves": self.moves}),
            "steps": self.steps,
            "dt_s": self.dt_s,
            "captured": self.captured,
            "capture_step": self.capture_step,
            "entropy": _rounded(self.entropy, 6),
            "map_error_m": _rounded(self.map_error_m, 4),
            "truth_level": _rounded(self.truth_level, 6),
            "truth_log_p": _rounded(self.truth_log_p, 4),
            **self._guard_metrics(),
            "questions": [q.metrics() for q in self.questions],
            "statements": [s.metrics() for s in self.statements],
            "detections": self.detections,
            "collisions": self.collisions,
            "timing": {
                "wall_s": round(self.wall_s, 3),
                "steps_per_s": round(self.steps_per_s, 3),
                "decision_ms_median": (
                    round(1000.0 * float(np.median(self.decision_s)), 3) if self.decision_s else None
                ),
            },
        }


@dataclass(frozen=True)
class Measures:
    """The per-step figures of a belief against the truth."""

    entropy: float
    map_error: float
    truth_level: float
    truth_log_p: float


class SearchTask:
    """Placements, capture, termination and measurement for one scenario's grid.

    The robber's start is drawn from `start_distribution`, which is also the filter's prior: the
    scenario's prior (mixture or uniform) without the cells within the world's `start_separation` of the cop's
    start, so that the simulated world and the filter agree from step 0."""

    def __init__(self, grid: Grid, layout: Layout, prior: np.ndarray, settings: EpisodeSettings):
        self.grid = grid
        self.layout = layout
        self.settings = settings
        self.cop_start: Pose = layout.cop_start
        centres = grid.centres()
        near = np.hypot(centres[..., 0] - self.cop_start[0], centres[..., 1] - self.cop_start[1])
        start = normalise(np.where(near >= settings.world.start_separation, prior, 0.0), grid.feasible)
        start.flags.writeable = False
        self.start_distribution = start

    def robber_start(self, rng: np.random.Generator) -> Pose:
        """A start drawn from the start distribution: a cell, then a uniform point in it where the
        robber fits (the cell centre if no draw fits), and a uniform heading."""
        grid, res = self.grid, self.grid.resolution
        flat = self.start_distribution.ravel()
        row, col = divmod(int(rng.choice(flat.size, p=flat)), grid.cols)
        cx, cy = grid.centre_of(row, col)
        x, y = cx, cy
        for _ in range(20):
            px, py = cx + res * (rng.random() - 0.5), cy + res * (rng.random() - 0.5)
            if self.layout.is_clear((px, py), self.layout.robot_radius):
                x, y = px, py
                break
        return float(x), float(y), float(rng.uniform(-math.pi, math.pi))

    def is_capture(self, detection: Detection) -> bool:
        """A capture: the camera sees the robber within the capture range."""
        return detection.within(self.settings.capture_range)

    def done(self, steps_run: int, captured: bool) -> bool:
        """The episode ends at the step limit, or at the capture unless told to go on."""
        s = self.settings
        return steps_run >= s.steps or (captured and not s.continue_after_capture)

    def true_cell(self, robber_xy: tuple[float, float]) -> tuple[int, int]:
        """The grid cell of the robber (the nearest feasible one, where its cell is not)."""
        return true_cell(self.grid, robber_xy)

    def measure(self, belief: np.ndarray, robber_xy: tuple[float, float]) -> Measures:
        return measure(self.grid, belief, robber_xy)


def measure(grid: Grid, belief: np.ndarray, truth_xy: tuple[float, float]) -> Measures:
    """Entropy, MAP error and the calibration figures of a belief against the true position."""
    mx, my = map_point(belief, grid)
    cell = true_cell(grid, truth_xy)
    return Measures(
        entropy=float(entropy(belief)),
        map_error=math.hypot(mx - truth_xy[0], my - truth_xy[1]),
        truth_level=truth_level(belief, cell),
        truth_log_p=truth_log_p(belief, cell),
    )


class EpisodeLog:
    """The per-step figures of the episode under way, turned into its result."""

    def __init__(self) -> None:
        self.entropy: list[float] = []
        self.map_error: list[float] = []
        self.truth_level: list[float] = []
        self.truth_log_p: list[float] = []
        self.guard_reliability: list[float] = []
        self.questions: list[QuestionRecord] = []
        self.statements: list[StatementRecord] = []
        self.detections = 0
        self.collisions = 0

    def add(self, record: StepRecord) -> None:
        self.entropy.append(record.entropy)
        self.map_error.append(record.map_error)
        self.truth_level.append(record.truth_level)
        self.truth_log_p.append(record.truth_log_p)
        self.guard_reliability.append(record.guard_reliability)
        if record.question is not None:
            self.questions.append(record.question)
        self.questions.extend(record.also)
        self.detections += record.detection.detected
        self.collisions += record.collisions

    def hear(self, reply: QuestionRecord | StatementRecord) -> None:
        """A person's reply that came between two steps."""
        if isinstance(reply, QuestionRecord):
            self.questions.append(reply)
        else:
            self.statements.append(reply)
