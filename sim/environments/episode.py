"""The search episode as an environment: build it once per scenario, then `reset(seed)` and `step`."""

from __future__ import annotations

import dataclasses
import math
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from estimation.belief import Belief, gaussian_mixture_prior, uniform_prior
from estimation.camera import CameraSensor
from estimation.detector import Detection, DetectorSettings, detect
from estimation.grid import Grid
from estimation.guards import GuardProfile, ProfiledGuard, guard_profile
from estimation.motion import LOCAL_SPREAD, motion_model
from estimation.queries import Query
from estimation.semantic import Dictionary, Human, SimulatedHuman
from estimation.trust import TrustBelief
from planning.errors import ModelError, Stopped
from planning.motion.cop import CopAgent
from planning.motion.goals import GoalChooser
from planning.motion.intercept import InterceptCop
from planning.motion.mpc import MPC
from planning.motion.navigation import Navigator
from planning.motion.paths import PathPlanner
from planning.motion.robber import RandomGoalRobber
from planning.questions.context import SearchContext
from planning.questions.interface import Decision, Scheduler, SchedulerInputs
from planning.questions.opening import OpeningBook, load_book
from planning.questions.trust import TrustingScheduler
from planning.registry import make_scheduler, spec
from sim.environments.scenarios import Scenario, scenario
from sim.environments.settings import MOVES, EpisodeSettings
from sim.environments.task import (
    EpisodeLog,
    EpisodeResult,
    QuestionRecord,
    SearchTask,
    StatementRecord,
    StepRecord,
)
from world import names
from world.errors import SceneError
from world.geometry import Point, Pose
from world.layout import Layout
from world.simulation import World
from world.stopping import signals_held

SPREAD_STEPS = 3  # motion-model steps that spread the belief into 'mass worth seeing from a cell'
PROXIMITY_RANGE = 1.0  # m: the cop's short-range sensor (a sonar ring) finds the robber this close


@dataclass(frozen=True, eq=False)
class Observation:
    """What the cop knows after a decision step: the belief (read-only), its own pose (None in a
    scenario without a cop), the step count."""

    step: int  # decision steps run so far
    time: float  # simulated seconds since the reset
    cop_pose: Pose | None
    belief: np.ndarray = field(repr=False)


def sighting(cop: Pose, detection: Detection) -> Point | None:
    """World (x, y) of a detected robber, from the detection's position in the cop frame."""
    if not detection.detected or detection.point is None:
        return None
    c, s = math.cos(cop[2]), math.sin(cop[2])
    fx, fy = detection.point
    return cop[0] + c * fx - s * fy, cop[1] + s * fx + c * fy


class QuestionLoop(ABC):
    """The closed loop every environment shares (the search episode, the grid world's): one question
    period after another, the scheduler choosing on the observed belief."""

    question_period: int
    scheduler: Scheduler
    wall_s: float
    decision_s: list[float]  # wall seconds of each scheduler decision in the last `run`
    _stop: Callable[[], bool] | None = None  # the run's stop check, while a run is under way

    def stop_requested(self) -> bool:
        """Whether the run under way was asked to stop: the check a scheduler's long computations
        poll (SchedulerInputs.stop)."""
        return self._stop is not None and self._stop()

    @contextmanager
    def stopping(self, stop: Callable[[], bool] | None) -> Iterator[None]:
        """While the block runs, `stop` is the run's stop check (`stop_requested`)."""
        self._stop = stop
        try:
            yield
        finally:
            self._stop = None

    @abstractmethod
    def reset(self, seed: int) -> Observation: ...

    @abstractmethod
    def observation(self) -> Observation: ...

    @property
    @abstractmethod
    def done(self) -> bool: ...

    @abstractmethod
    def step(self, question: Decision | int | None = None) -> tuple[Observation, StepRecord]: ...

    @abstractmethod
    def result(self) -> EpisodeResult: ...

    def period(self, question: Decision | int | None) -> Iterator[tuple[Observation, StepRecord]]:
        """One question period: up to n_q decision steps, `question` asked at the first; it ends
        early when the episode does."""
        for i in range(self.question_period):
            if self.done:
                return
            yield self.step(question if i == 0 else None)

    def run(
        self,
        seed: int,
        on_step: Callable[[StepRecord], None] | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> EpisodeResult:
        """Reset with `seed`, then one question period after another (the scheduler choosing on the
        observed belief) until the episode is done or `stop()` says so between two steps, or during
        a decision whose computation is long (a search ends with what it has; an exact VOI gives up,
        and the run ends with the steps it finished)."""
        self.reset(seed)
        self.decision_s = []
        start = time.perf_counter()
        try:
            while not self.done and not (stop is not None and stop()):
                chosen_at = time.perf_counter()
                try:
                    with self.stopping(stop):
                        decision = self.scheduler.select(self.observation().belief)
                except Stopped:
                    break
                self.decision_s.append(time.perf_counter() - chosen_at)
                for _, record in self.period(decision):
                    if on_step is not None:
                        on_step(record)
                    if stop is not None and stop():
                        break
        finally:
            self.wall_s = time.perf_counter() - start
        return self.result()


def _search_scenario(chosen: Scenario) -> Scenario:
    """The scenario, if it is a search; SceneError (one line) for one that runs in another environment."""
    if chosen.kind != "search":
        raise SceneError(
            f"scenario {chosen.name!r} runs in the grid-world environment (GridworldEpisode), not in the "
            f"search episode; its study is python -m sim.experiments {chosen.name}"
        )
    return chosen


def network_question_set(layout: Layout, model: str | Path) -> str | None:
    """The scene's question set with as many questions as the checkpoint at `model` scores (the set
    it was trained on); None when no one set fits. ModelError for a checkpoint that does not read."""
    from planning.learned.model import checkpoint_questions  # torch: on demand

    n = checkpoint_questions(model)
    fits = [name for name, questions in layout.named_question_sets().items() if len(questions) == n]
    return fits[0] if len(fits) == 1 else None


def scenario_question_set(chosen: Scenario, layout: Layout) -> str:
    """The scenario's default question set where its scene has it, else the scene's first (the paper's)."""
    sets = layout.named_question_sets()
    return chosen.questions if chosen.questions in sets else next(iter(sets))


def _dictionary(layout: Layout, grid: Grid, questions: str) -> Dictionary:
    """The scene's dictionary of the named question set; SceneError for a set the scene lacks."""
    try:
        return Dictionary(layout, grid, questions=questions)
    except KeyError as err:
        raise SceneError(str(err.args[0])) from None


class Episode(QuestionLoop):
    """A cop searching a scenario for the robber, as an environment.

    Built once per scenario (the scene, the grid, the motion model, the path graph, the question
    tables, the scheduler's VOI tables, the MPC and the renderers); `reset(seed)` starts a new
    episode and reuses all of them; `step(question)` advances one decision step. `run(seed)` is the
    closed loop with the episode's own scheduler, one question period at a time (`period`), the same
    loop the Gymnasium environment runs.

    Randomness: one SeedSequence(seed) spawns a generator for each random part (the robber's start,
    its route, the human's answers, the scheduler), so a seed reproduces the run exactly. With
    `overhead_size` (width, height), every step record carries an overhead render for video.
    """

    def __init__(
        self,
        scenario_: Scenario | str = "fleming",
        settings: EpisodeSettings | None = None,
        *,
        overhead_size: tuple[int, int] | None = None,
    ) -> None:
        self.scenario = _search_scenario(scenario(scenario_) if isinstance(scenario_, str) else scenario_)
        self.settings = s = settings or EpisodeSettings()
        self.scene = self.scenario.load()
        self.overhead_size = overhead_size
        layout = self.scene.layout
        if overhead_size is not None and all(c.name != names.OVERHEAD_CAMERA for c in layout.cameras):
            raise SceneError(
                f"scene file {self.scene.path} has no camera named {names.OVERHEAD_CAMERA!r}, which "
                "the video's overhead view needs"
            )
        self.grid = grid = Grid.for_layout(layout)
        self.motion = motion_model(grid)
        self.spread_motion = motion_model(grid, LOCAL_SPREAD)  # the goal chooser's smoothing
        self.planner = PathPlanner(grid)
        self.dictionary = self._choose_questions(layout, grid, s)
        self.filter_human = s.filter_human or s.human
        self.queries = self.dictionary.query_set(self.filter_human)
        self.camera = CameraSensor.of(grid, layout, frame_size=s.camera_size)
        self.detector = DetectorSettings.for_layout(layout, *s.camera_size)
        self.prior_name = self.scenario.prior_for(layout, s.prior)
        mixture = layout.prior if self.prior_name == "mixture" else None
        prior = gaussian_mixture_prior(grid, mixture) if mixture else uniform_prior(grid)
        self.task = SearchTask(grid, layout, prior, s)
        self.question_period = s.question_period or self.scenario.question_period
        self.world = World(self.scene, seed=0, settings=s.world)  # robots are placed at each reset
        chooser = GoalChooser(grid, self.planner, self._spread, self.camera.visibility, s.search)
        self.moves = s.moves or self._default_moves()
        navigator = Navigator(grid, MPC(s.mpc), s.navigator_for(self.moves), self.planner)
        self.cop: CopAgent | InterceptCop = CopAgent(navigator, chooser, s.cop, proximity=self._robber_near)
        self.search_context = SearchContext(
            grid=grid,
            cop_pose=self.world.cop_pose,
            chooser=chooser,
            planner=self.planner,
            camera=self.camera,
            motion=self.motion,
            question_period=self.question_period,
            step_s=s.world.decision_dt,
            cop_speed=navigator.settings.cruise_speed,
            capture_range=s.capture_range,
        )
        try:
            self.scheduler = self._make_scheduler(s)
            if getattr(self.scheduler, "intercepts", False):  # the oracle's cop drives at the robber
                self.cop = self._intercepting_cop(s)
        except BaseException:
            self.world.close()  # a scheduler that cannot be built (a bad model file) leaves nothing open
            raise
        self.seed: int | None = None
        self.wall_s = 0.0
        self.decision_s: list[float] = []
        self._heard: list[QuestionRecord | StatementRecord] = []
        self._predictor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="belief-predict")

    def _intercepting_cop(self, s: EpisodeSettings) -> InterceptCop:
        """The oracle's cop: it knows where the robber is and will be, and drives to intercept it at
        the robot's top speed and takes turns as fast as the fastest moves do (a cop that need not
        search need not slow down to look, and no row's cop may out-drive the limit)."""
        corner = max(moves.get("corner_speed", s.navigator.corner_speed) for moves in MOVES.values())
        fast = dataclasses.replace(s.navigator, cruise_speed=s.mpc.v_max, corner_speed=corner)
        return InterceptCop(
            Navigator(self.grid, MPC(s.mpc), fast, self.planner),
            self.world.robber_pose,
            fast.cruise_speed,
            s.world.decision_dt,
            forecast=self._robber_forecast,
        )

    def _choose_questions(self, layout: Layout, grid: Grid, s: EpisodeSettings) -> Dictionary:
        """The scheduler, its depth and the question set of the settings or the scenario's defaults;
        the dictionary of that set."""
        self.scheduler_name = s.scheduler or self.scenario.scheduler
        self.voi_depth = s.voi_depth or self.scenario.horizon
        self.scenario.check_horizon(self.voi_depth)
        self.book = self._book(s)  # read once: it names the question set and moves it was built for
        self.question_set = s.questions or self._default_questions(layout, s)
        return _dictionary(layout, grid, self.question_set)

    def _default_questions(self, layout: Layout, s: EpisodeSettings) -> str:
        """The question set of a run that names none: the scenario's default where the scene has it,
        else the scene's first (the paper's); for a network scheduler the set its checkpoint was
        trained on (the scene's set with as many questions as it scores): the given checkpoint's, else
        the shipped one's for the paper's questions (the paper's networks; the shipped networks of
        another set are asked for by naming the set). The scenario's own default scheduler asks the
        scenario's set, as `python -m sim.run` with no options does."""
        preferred = scenario_question_set(self.scenario, layout)
        if self.book is not None:
            return self.book.questions
        if spec(self.scheduler_name).checkpoint != "network":
            return preferred
        if s.model is None and self.scheduler_name == self.scenario.scheduler:
            return preferred
        model = s.model or self.scenario.shipped_model(self.scheduler_name, self.voi_depth)
        trained = None if model is None else network_question_set(layout, model)
        return preferred if trained is None else trained  # no fit: the checkpoint's check refuses it

    def _book(self, s: EpisodeSettings) -> OpeningBook | None:
        """The opening book the scheduler reads (the given one, else the scenario's), or None for a
        scheduler that reads none."""
        if spec(self.scheduler_name).checkpoint != "book":
            return None
        path = s.model or self.scenario.shipped_model(self.scheduler_name, self.voi_depth)
        return None if path is None else load_book(path)

    def _default_moves(self) -> str:
        """How the cop drives when the run names no moves: as the opening book was built to, else as
        the scenario does."""
        return self.scenario.moves if self.book is None else self.book.moves

    def _make_scheduler(self, s: EpisodeSettings) -> Scheduler:
        if spec(self.scheduler_name).checkpoint == "policy" and s.model is None:
            raise ModelError(
                f"{self.scheduler_name} is the grid world's scheduler (--scene gridworld); scene "
                f"{self.scenario.name!r} has no AMDP policy of its own (give one with --model)"
            )
        shipped = (
            None
            if s.model
            else self.scenario.shipped_model(self.scheduler_name, self.voi_depth, self.question_set)
        )
        model = s.model or (None if shipped is None else str(shipped))
        self.model_file = model if spec(self.scheduler_name).checkpoint is not None else None
        scheduler = make_scheduler(
            self.scheduler_name,
            SchedulerInputs(
                queries=self.queries,
                predict=self.predict_period,
                rng=np.random.default_rng(0),  # replaced at every reset
                depth=self.voi_depth,
                cost=s.question_cost,
                scene=self.scenario.name,
                model=model,
                search=self.search_context,
                truth=self.world.robber_pose if spec(self.scheduler_name).truth else None,
                options=s.plan,
                stop=self.stop_requested,
            ),
        )
        if self.book is not None and self.book.moves != self.moves:  # built for one way of driving
            raise ModelError(
                f"the opening book {model} was built for the {self.book.moves} moves, not {self.moves}; "
                f"give --moves {self.book.moves}"
            )
        if s.learn_guard:  # the VOI of a question reads the guard's learned reliability
            return TrustingScheduler(scheduler, self.queries, self._trusted_p_yes)
        return scheduler

    def predict_period(self, beliefs: np.ndarray) -> np.ndarray:
        """Motion prediction over one question period (n_q steps), for VOI of depth > 1."""
        return self.motion.predict(beliefs, self.question_period)

    def _cop_xy(self) -> Point:
        """Where the robber senses the cop (it gives way to it)."""
        x, y, _ = self.world.cop_pose()
        return x, y

    def _robber_forecast(self, horizon_s: float, dt_s: float) -> np.ndarray:
        """Where the robber will be every dt_s s from now (the oracle's perfect information); where
        it stands, for a robber that cannot be played forward."""
        robber, pose = self.world.robber, self.world.robber_pose()
        if not isinstance(robber, RandomGoalRobber):
            return np.asarray([pose[:2]])
        return robber.forecast(pose, self.world.time, horizon_s, dt_s, self.world.settings.control_dt)

    def _robber_near(self) -> Point | None:
        """The cop's short-range sensor: the robber's position when it is within PROXIMITY_RANGE
        and no wall or furniture stands between the two, else None."""
        cx, cy, _ = self.world.cop_pose()
        rx, ry, _ = self.world.robber_pose()
        if math.hypot(rx - cx, ry - cy) > PROXIMITY_RANGE:
            return None
        between = np.linspace((cx, cy), (rx, ry), 9)[1:-1]
        return (rx, ry) if bool(np.all(self.scene.layout.is_clear(between, 0.0))) else None

    @property
    def reveals_truth(self) -> bool:
        """The reference cop (`oracle`): its belief is the robber's true cell at every step."""
        return bool(getattr(self.scheduler, "reveals_truth", False))

    def _truth(self) -> Belief:
        """All belief mass on the robber's true cell (the nearest feasible one)."""
        x, y, _ = self.world.robber_pose()
        p = np.zeros(self.grid.shape)
        p[self.task.true_cell((x, y))] = 1.0
        return Belief(self.grid, self.motion, p, p)

    def _predicted(self) -> Belief | TrustBelief:
        return self.belief.predict()

    def _trusted_p_yes(self) -> np.ndarray:
        """The questions' P(yes | cell) with the guard's reliability as the filter has learned it."""
        if isinstance(self.belief, TrustBelief):
            return self.belief.answer_p_yes(self.queries.p_yes)
        return self.queries.p_yes

    @property
    def guard(self) -> GuardProfile:
        """The simulated guard's profile."""
        return guard_profile(self.settings.guard)

    @property
    def guard_reliability(self) -> float:
        """The filter's posterior mean probability that the guard's answer is right (with the learning
        off: the accuracy of its human model, which it trusts fully)."""
        if isinstance(self.belief, TrustBelief):
            return self.belief.reliability_mean(self.filter_human)
        h = self.filter_human
        return 0.5 * (h.hit_rate + 1.0 - h.false_alarm_rate)

    def _spread(self, belief: np.ndarray) -> np.ndarray:
        return self.spread_motion.predict(belief, SPREAD_STEPS)

    # --- the environment ---------------------------------------------------------------------
    def reset(self, seed: int) -> Observation:
        """A new episode from `seed`: robots placed, belief at the prior, the cop's first goal chosen."""
        if seed < 0:
            raise ValueError(f"seed must be non-negative, got {seed}")
        placement, robber_seed, human_seed, scheduler_seed = np.random.SeedSequence(seed).spawn(4)
        self.seed = seed
        s = self.settings
        self.world.robber = RandomGoalRobber(
            self.grid, np.random.default_rng(robber_seed), s.robber, self.planner, cop=self._cop_xy
        )
        self.world.reset(self.task.cop_start, self.task.robber_start(np.random.default_rng(placement)))
        human_rng = np.random.default_rng(human_seed)
        self.human: Human = (
            SimulatedHuman(self.dictionary, human_rng, s.human)
            if self.guard.name == "model"
            else ProfiledGuard(self.dictionary, human_rng, self.guard)
        )
        self._heard = []
        self._late: list[tuple[int, Query, bool]] = []  # a late guard's answers: (due step, question, answer)
        self.scheduler.reset(np.random.default_rng(scheduler_seed))
        self.belief: Belief | TrustBelief = (
            TrustBelief.start(self.grid, self.motion, self.task.start_distribution, s.reliability)
            if s.learn_guard
            else Belief.start(self.grid, self.motion, self.task.start_distribution)
        )
        if self.reveals_truth:
            self.belief = self._truth()
        self.cop.reset(self.world.cop_pose(), self.belief.p)
        self.log = EpisodeLog()
        self.step_index = 0
        self.captured = False
        self.capture_step: int | None = None
        self.wall_s = 0.0
        return self.observation()

    def observation(self) -> Observation:
        return Observation(self.step_index, self.world.time, self.world.cop_pose(), self.belief.p)

    @property
    def done(self) -> bool:
        """The episode is over: the step limit, or the capture (unless told to go on)."""
        return self.seed is not None and self.task.done(self.step_index, self.captured)

    def step(self, question: Decision | int | None = None) -> tuple[Observation, StepRecord]:
        """One decision step: the question (a scheduler's Decision, or a question index) is asked and
        answered on the current belief; then the world advances, the camera frame is rendered and
        detected, the belief is predicted and updated, and the cop chooses where to go."""
        if self.seed is None:
            raise RuntimeError("reset the episode before stepping it")
        if self.done:
            raise RuntimeError("the episode is over; reset it")
        k = self.step_index
        self._deliver_late(k)
        asked = None if question is None else self._ask(question, k)
        also = tuple(self._ask(i, k) for i in question.also) if isinstance(question, Decision) else ()
        if isinstance(question, Decision) and question.goal is not None:
            self.cop.direct(question.goal, self.world.cop_pose())
        # The motion prediction needs nothing of this step's world: it runs on the other core (the
        # sparse product releases the GIL) while MuJoCo advances. Handing it over and taking it back
        # go through the executor's locks with the stop signals held: a stop that came inside one
        # of those `with` blocks could leave its lock held, and the worker (and the exit that joins
        # it) would wait for it forever.
        with signals_held():
            predicted = self._predictor.submit(self._predicted)
        report = self.world.step(self.cop.command)
        cop = self.world.cop_pose()
        frame = self.world.render(names.COP_CAMERA, *self.settings.camera_size)
        detection = detect(frame, self.detector)
        with signals_held():  # a wait for a prediction that began before the world step
            prior = predicted.result()
        self.belief = prior.update(self.camera.likelihood(cop, detection))
        if self.reveals_truth:
            self.belief = self._truth()
        if self.task.is_capture(detection) and not self.captured:
            self.captured, self.capture_step = True, k
        self.cop.observe(self.belief.p, cop, sighting(cop, detection))
        record = self._record(k, asked, detection, frame, report.cop_touches, also)
        self._heard.clear()
        self.log.add(record)
        self.step_index += 1
        return self.observation(), record

    def _record(
        self,
        step: int,
        asked: QuestionRecord | None,
        detection: Detection,
        frame: np.ndarray,
        collisions: int,
        also: tuple[QuestionRecord, ...] = (),
    ) -> StepRecord:
        cop, robber = self.world.cop_pose(), self.world.robber_pose()
        measures = self.task.measure(self.belief.p, (robber[0], robber[1]))
        overhead = None
        if self.overhead_size is not None:
            overhead = self.world.render(names.OVERHEAD_CAMERA, *self.overhead_size)
        return StepRecord(
            step=step,
            time=self.world.time,
            cop_pose=cop,
            robber_pose=robber,
            detection=detection,
            question=asked,
            entropy=measures.entropy,
            map_error=measures.map_error,
            truth_level=measures.truth_level,
            truth_log_p=measures.truth_log_p,
            guard_reliability=self.guard_reliability,
            captured=self.captured,
            capture_step=self.capture_step,
            collisions=collisions,
            belief=self.belief.p,
            camera=frame,
            overhead=overhead,
            goal=self.cop.goal,
            path=self.cop.path,
            heard=tuple(self._heard),
            also=also,
        )

    def current_record(self) -> StepRecord:
        """A record of the state as it is (after a reset: before any step), for a first frame."""
        frame = self.world.render(names.COP_CAMERA, *self.settings.camera_size)
        return self._record(self.step_index, None, detect(frame, self.detector), frame, 0)

    def _ask(self, question: Decision | int, step: int) -> QuestionRecord:
        if isinstance(question, Decision):
            index, voi, unit = question.index, float(question.voi), question.voi_unit
        else:
            index, voi, unit = int(question), math.nan, "nats"
        if not 0 <= index < len(self.queries):
            raise ValueError(f"question index must lie in [0, {len(self.queries)}), got {index}")
        query = self.queries[index]
        robber = self.world.robber_pose()
        answer = self.human.answer(query, (robber[0], robber[1]))
        delay = self.human.delay_steps() if isinstance(self.human, ProfiledGuard) else 0
        if answer is not None and delay > 0:  # a late guard: the answer reaches the filter later
            self._late.append((step + delay, query, answer))
        elif answer is not None:  # "can't tell" is no measurement
            self._answered(query, answer)
        due = None if delay == 0 else step + delay
        return QuestionRecord(
            step, query.text, answer, voi, cant_tell=answer is None, answer_step=due, voi_unit=unit
        )

    def _deliver_late(self, step: int) -> None:
        """The late guard's answers due by this step, in the order they were given."""
        due = [item for item in self._late if item[0] <= step]
        self._late = [item for item in self._late if item[0] > step]
        for _, query, answer in due:
            self._answered(query, answer)

    def _answered(self, query: Query, answer: bool) -> None:
        if isinstance(self.belief, TrustBelief):
            self.belief = self.belief.hear(query.p_yes, answer)
        else:
            self.belief = self.belief.update(query.likelihood(answer))
        self.cop.observe(self.belief.p, self.world.cop_pose(), answered=True)
        heard = getattr(self.scheduler, "heard", None)  # a scheduler that follows the answers (opening)
        if heard is not None:
            heard(query.text, answer)

    # --- a person's replies, which come between steps ------------------------------------------
    def hear_answer(self, asked: QuestionRecord) -> QuestionRecord:
        """A person's answer to a question asked earlier (`asked.step`, its text one of the scene's
        questions), applied now, between steps, exactly as a simulated human's answer: the query's
        likelihood under the filter's human error model. None (can't tell, no answer in time)
        changes nothing. Returns the record as logged, with `answer_step` set."""
        if self.seed is None:
            raise RuntimeError("reset the episode before answering")
        record = dataclasses.replace(asked, answer_step=self.step_index)
        if record.answer is not None:
            self._answered(self.queries[self.queries.index(record.question)], record.answer)
        self._heard.append(record)
        self.log.hear(record)
        return record

    def hear_statement(self, text: str, source: str) -> StatementRecord:
        """A free statement ("The robber is not inside the kitchen"), parsed by the scene's
        dictionary and applied now as the answer it amounts to; UnknownStatement for a sentence
        outside the dictionary (the belief is then untouched)."""
        if self.seed is None:
            raise RuntimeError("reset the episode before telling it anything")
        parsed = self.dictionary.parse(text)
        query = self.dictionary.query(parsed.relation, parsed.subject, self.filter_human)
        self._answered(query, parsed.positive)
        record = StatementRecord(
            self.step_index, text, parsed.relation, parsed.subject, parsed.positive, parsed.text, source
        )
        self._heard.append(record)
        self.log.hear(record)
        return record

    def result(self) -> EpisodeResult:
        """The figures of the steps run so far."""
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
            captured=self.captured,
            capture_step=self.capture_step,
            entropy=tuple(log.entropy),
            map_error_m=tuple(log.map_error),
            truth_level=tuple(log.truth_level),
            truth_log_p=tuple(log.truth_log_p),
            guard=self.guard.name,
            guard_reliability=tuple(log.guard_reliability),
            question_set=self.question_set,
            questions=tuple(log.questions),
            statements=tuple(log.statements),
            detections=log.detections,
            collisions=log.collisions,
            wall_s=self.wall_s,
            model=self.model_file,
            moves=self.moves,
            decision_s=tuple(self.decision_s),
        )

    def close(self) -> None:
        self._predictor.shutdown(wait=True)
        self.world.close()

    def __enter__(self) -> Episode:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_episode(
    scenario_: Scenario | str,
    seed: int,
    settings: EpisodeSettings | None = None,
    on_step: Callable[[StepRecord], None] | None = None,
) -> EpisodeResult:
    """Run one whole episode: a pure function of (scenario, seed, settings)."""
    with Episode(scenario_, settings) as episode:
        return episode.run(seed, on_step)
