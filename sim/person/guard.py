"""A real person as the security guard: the closed loop in real time, the person's replies applied
as they come, between decision steps, while the cop goes on searching."""

from __future__ import annotations

import math
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from estimation.belief import entropy
from estimation.semantic import UnknownStatement
from planning.errors import Stopped
from planning.questions.interface import Decision
from sim.environments.episode import Episode
from sim.environments.task import EpisodeResult, QuestionRecord, StepRecord
from sim.outputs.recording import FrameContext, compose_frame, question_line
from world.layout import CameraSpec, Layout

SECURITY_FRAME = (320, 240)  # width, height of a security-camera frame
MAX_BATCH = 64  # replies taken together between two steps before the loop looks at the time again


@dataclass(frozen=True)
class GuardSettings:
    """How a person takes part: `realtime_factor` simulated seconds per wall-clock second (1: one
    decision step of 1 s per second), `answer_timeout_s` wall-clock seconds to answer a question,
    `supervisor` whether the overhead view with the belief is composed too."""

    realtime_factor: float = 1.0
    answer_timeout_s: float = 15.0
    supervisor: bool = True
    frame_size: tuple[int, int] = SECURITY_FRAME

    def __post_init__(self) -> None:
        if not (math.isfinite(self.realtime_factor) and 0.01 <= self.realtime_factor <= 1000):
            raise ValueError(f"realtime factor must lie between 0.01 and 1000, got {self.realtime_factor}")
        if not (math.isfinite(self.answer_timeout_s) and 0.1 <= self.answer_timeout_s <= 3600):
            raise ValueError(f"answer timeout must lie between 0.1 and 3600 s, got {self.answer_timeout_s}")


def security_cameras(layout: Layout) -> tuple[CameraSpec, ...]:
    """The scene's security cameras (one per room), in the scene's order."""
    return tuple(c for c in layout.cameras if c.room is not None)


def room_of_question(layout: Layout, relation: str, subject: str) -> str | None:
    """The room a question is about: the room itself (inside or near it; outside a room is no one
    room), or the room a landmark stands in (any relation to it)."""
    if any(room.name == subject for room in layout.rooms):
        return None if relation == "outside" else subject
    return layout.landmark(subject).room


@dataclass(frozen=True)
class OpenQuestion:
    """A question put to the person and not answered yet."""

    id: int
    index: int  # in the episode's question set
    text: str
    step: int  # steps run when it was asked
    voi: float
    room: str | None
    camera: str | None  # the security camera of that room
    asked_at: float  # time.monotonic()
    timeout_s: float
    voi_unit: str = "nats"

    @property
    def deadline(self) -> float:
        return self.asked_at + self.timeout_s

    def remaining_s(self, now: float) -> float:
        return max(0.0, self.deadline - now)


@dataclass(frozen=True)
class Reply:
    """What a person sends: an answer to question `question_id` (True, False, or None for "I can't
    tell"), or a free statement."""

    source: str
    question_id: int | None = None
    answer: bool | None = None
    statement: str | None = None


@dataclass(frozen=True)
class Outcome:
    """What came of a reply: accepted or not, a message for the person, the view version that shows it."""

    ok: bool
    message: str
    version: int
    entropy_before: float | None = None
    entropy_after: float | None = None


class Desk:
    """Where a person's replies wait for the episode loop: any thread submits, the loop takes them
    in order and settles each reply's future with its Outcome. Before the search begins (`open`)
    and after it ends (`close`) a reply is refused at once. A reply whose sender stopped waiting
    (its future cancelled: the page was told the episode did not take it) is dropped unapplied."""

    def __init__(self, waiting: str = "the search has not begun yet") -> None:
        """`waiting`: what a reply before the search begins is told (the web page's says when it does)."""
        self.waiting = waiting
        self._queue: queue.Queue[tuple[Reply, Future[Outcome]]] = queue.Queue()
        self._open = False
        self._closed = False
        self._lock = threading.Lock()  # a reply is queued before the desk closes, or refused

    def open(self) -> None:
        """The search has begun: replies are taken from now on."""
        self._open = True

    def submit(self, reply: Reply) -> Future[Outcome]:
        future: Future[Outcome] = Future()
        with self._lock:
            if self._closed:
                future.set_result(Outcome(False, "the episode is over", -1))
            elif not self._open:
                future.set_result(Outcome(False, self.waiting, -1))
            else:
                self._queue.put((reply, future))
        return future

    def take(self, timeout: float) -> tuple[Reply, Future[Outcome]] | None:
        """The next reply still awaited (its future marked running, so it can no longer be
        cancelled), waiting up to `timeout` seconds; None when there is none."""
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            left = deadline - time.monotonic()
            try:
                item = self._queue.get(timeout=left) if left > 0 else self._queue.get_nowait()
            except queue.Empty:
                return None
            if item[1].set_running_or_notify_cancel():
                return item

    def close(self) -> None:
        """No more replies: those still waiting are told the episode is over."""
        with self._lock:
            self._closed = True
        while (item := self.take(0)) is not None:
            item[1].set_result(Outcome(False, "the episode is over", -1))


@dataclass(frozen=True, eq=False)
class GuardView:
    """What the person is shown after each step and after each reply."""

    version: int
    steps_run: int
    steps: int
    time_s: float
    entropy: float
    question: OpenQuestion | None
    cameras: dict[str, np.ndarray] | None  # fresh security frames; None: unchanged since the last view
    frame_version: int  # the view version whose step rendered the security frames shown
    supervisor: np.ndarray | None  # the overhead view with the belief (None unless asked for)
    message: str
    done: bool
    guard_reliability: float = math.nan  # the filter's trust in the person's answers (NaN: none)


class Guard(Protocol):
    """A person's interface (a terminal, a web page): shows views; replies go to the Desk it was given."""

    source: str

    def show(self, view: GuardView) -> None: ...


@dataclass(frozen=True)
class Pace:
    """How well the steps kept real time: the target and measured wall seconds between step starts."""

    realtime_factor: float
    target_step_s: float
    mean_step_s: float | None
    max_step_s: float | None
    max_late_s: float  # the latest a step started after its tick

    @property
    def error(self) -> float | None:
        """|mean - target| / target, or None with fewer than two steps."""
        if self.mean_step_s is None:
            return None
        return abs(self.mean_step_s - self.target_step_s) / self.target_step_s

    def metrics(self) -> dict:
        def r(v: float | None) -> float | None:
            return None if v is None else round(v, 5)

        return {
            "realtime_factor": self.realtime_factor,
            "target_step_s": r(self.target_step_s),
            "mean_step_s": r(self.mean_step_s),
            "max_step_s": r(self.max_step_s),
            "max_late_s": r(self.max_late_s),
            "pace_error": r(self.error),
        }


class GuardLoop:
    """The closed loop with a person answering: one decision step per tick of real time. A question is
    put at the start of a question period when none is open; the person's answer (or statement)
    updates the belief the moment it is taken, between steps, with the same likelihood a simulated
    human's answer would bring; no answer within the timeout is no update."""

    def __init__(self, episode: Episode, guard: Guard, desk: Desk, settings: GuardSettings) -> None:
        if settings.supervisor and episode.overhead_size is None:
            raise ValueError("the supervisor view needs an episode built with overhead_size")
        self.episode, self.guard, self.desk, self.settings = episode, guard, desk, settings
        self.cameras = security_cameras(episode.scene.layout)
        self.context = FrameContext.of(episode)
        self.step_s = episode.world.settings.decision_dt / settings.realtime_factor
        self.open: OpenQuestion | None = None
        self.version = 0
        self.asked = 0
        self.step_starts: list[float] = []
        self._t0 = 0.0
        self._last: StepRecord | None = None
        self._line = "(no question yet)"
        self._frame_version = 0
        self._unshown: str | None = None  # the message of replies taken since the last view
        self._period = -1  # the question period whose statements `_heard` holds
        self._heard: set[tuple[str, str, bool]] = set()  # what the person said this period
        self.repeated = 0  # statements not counted again: said before in their question period

    def run(
        self,
        seed: int,
        on_step: Callable[[StepRecord], None] | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> EpisodeResult:
        ep = self.episode
        ep.reset(seed)
        stopped = stop or (lambda: False)
        self._last = ep.current_record()
        start = time.perf_counter()
        self.desk.open()
        self._show(fresh=True, message="the search begins")
        self._t0 = time.monotonic()
        try:
            while not ep.done and not stopped():
                k = ep.step_index
                self._wait_until(self._t0 + k * self.step_s, stopped)
                if stopped():
                    break
                self.step_starts.append(time.monotonic())
                if k % ep.question_period == 0 and self.open is None:
                    try:
                        with ep.stopping(stopped):
                            self._ask(ep.scheduler.select(ep.observation().belief), k)
                    except Stopped:  # a long decision given up: the run ends here
                        break
                _, self._last = ep.step(None)
                self._line = question_line(self._last, self._line)
                if on_step is not None:
                    on_step(self._last)
                self._show(fresh=True)
        finally:
            ep.wall_s = time.perf_counter() - start
            self._finish()
        return ep.result()

    def pace(self) -> Pace:
        starts = np.asarray(self.step_starts)
        gaps = np.diff(starts)
        late = starts - (self._t0 + self.step_s * np.arange(len(starts))) if len(starts) else np.zeros(1)
        return Pace(
            self.settings.realtime_factor,
            self.step_s,
            float(gaps.mean()) if len(gaps) else None,
            float(gaps.max()) if len(gaps) else None,
            float(max(0.0, late.max())),
        )

    # --- questions and replies -----------------------------------------------------------------
    def _ask(self, decision: Decision | None, step: int) -> None:
        if decision is None:
            return
        query = self.episode.queries[decision.index]
        room = room_of_question(self.episode.scene.layout, query.relation, query.subject)
        camera = next((c.name for c in self.cameras if c.room == room), None)
        self.asked += 1
        self.open = OpenQuestion(
            self.asked,
            decision.index,
            query.text,
            step,
            float(decision.voi),
            room,
            camera,
            time.monotonic(),
            self.settings.answer_timeout_s,
            decision.voi_unit,
        )

    def _wait_until(self, tick: float, stopped: Callable[[], bool]) -> None:
        """Until the next tick: take replies as they come (those waiting together at once, shown in
        one view) and close a question whose time is up."""
        while not stopped():
            now = time.monotonic()
            if self.open is not None and now >= self.open.deadline:
                self._close_open(timed_out=True)
                self._flush()
            left = tick - now
            if self.open is not None:
                left = min(left, self.open.deadline - now)
            item = self.desk.take(min(left, 0.1))
            if item is not None:
                taken = 1
                while item is not None:
                    self._take(*item)
                    item = self.desk.take(0) if taken < MAX_BATCH else None
                    taken += 1
                self._flush()
            elif time.monotonic() >= tick:
                return

    def _flush(self) -> None:
        """One view for the replies taken since the last one."""
        if self._unshown is not None:
            message, self._unshown = self._unshown, None
            self._show(fresh=False, message=message)

    def _said(self, relation: str, subject: str, positive: bool) -> bool:
        """Note a statement (or answer) of this question period; True when it was said before in it."""
        period = self.episode.step_index // self.episode.question_period
        if period != self._period:
            self._period, self._heard = period, set()
        key = (relation, subject, positive)
        if key in self._heard:
            return True
        self._heard.add(key)
        return False

    def _close_open(self, timed_out: bool) -> None:
        q = self.open
        assert q is not None
        self.open = None
        latency = (
            min(time.monotonic() - q.asked_at, q.timeout_s) if timed_out else time.monotonic() - q.asked_at
        )
        record = self.episode.hear_answer(
            QuestionRecord(
                q.step,
                q.text,
                None,
                q.voi,
                self.guard.source,
                latency,
                timed_out=timed_out,
                voi_unit=q.voi_unit,
            )
        )
        self._replied(record, "no answer in time: the cop goes on" if timed_out else "")

    def _take(self, reply: Reply, future: Future[Outcome]) -> None:
        before = entropy(self.episode.belief.p)
        try:
            message = self._apply(reply)
        except UnknownStatement as err:  # it names the nearest known statements, not all of them
            future.set_result(Outcome(False, str(err), self.version))
            return
        if message is None:
            future.set_result(Outcome(False, self._not_open(reply), self.version))
            return
        shown = self.version + (self._unshown is not None)  # the view that will show it
        future.set_result(Outcome(True, message, shown, float(before), self.episode.belief.entropy()))

    def _not_open(self, reply: Reply) -> str:
        """Why an answer was not taken: its question was asked and is closed, or was never asked."""
        if reply.question_id is not None and 1 <= reply.question_id <= self.asked:
            return "that question is closed"
        if self.asked == 0:
            return f"no question {reply.question_id} was asked: none has been asked yet"
        return f"no question {reply.question_id} was asked (the questions asked so far: 1 to {self.asked})"

    def _apply(self, reply: Reply) -> str | None:
        ep = self.episode
        if reply.statement is not None:
            parsed = ep.dictionary.parse(reply.statement)
            if self._said(parsed.relation, parsed.subject, parsed.positive):
                self.repeated += 1  # the same words again are no new evidence: counted once
                return f"already heard this question period (counted once): {parsed.text}"
            heard = ep.hear_statement(reply.statement, reply.source)
            self._replied(heard, f"heard: {heard.statement}")
            return f"heard: {heard.statement}"
        q = self.open
        if q is None or reply.question_id != q.id:
            return None
        self.open = None
        latency = time.monotonic() - q.asked_at
        if reply.answer is not None:
            query = ep.queries[q.index]
            self._said(query.relation, query.subject, reply.answer)
        answered = ep.hear_answer(
            QuestionRecord(
                q.step,
                q.text,
                reply.answer,
                q.voi,
                reply.source,
                latency,
                cant_tell=reply.answer is None,
                voi_unit=q.voi_unit,
            )
        )
        word = "can't tell: no update" if reply.answer is None else ("yes" if reply.answer else "no")
        message = f"{q.text} {word}"
        self._replied(answered, message)
        return message

    def _replied(self, heard: object, message: str) -> None:
        assert self._last is not None
        self._line = question_line(replace(self._last, question=None, heard=(heard,)), self._line)  # type: ignore[arg-type]
        self._unshown = message

    # --- what the person sees ------------------------------------------------------------------
    def _show(self, fresh: bool, message: str = "", done: bool = False) -> None:
        ep = self.episode
        self.version += 1
        cameras = None
        if fresh:
            w, h = self.settings.frame_size
            cameras = {c.name: ep.world.render(c.name, w, h) for c in self.cameras}
            self._frame_version = self.version
        supervisor = None
        if self.settings.supervisor and self._last is not None:
            record = replace(self._last, belief=ep.belief.p)
            supervisor = compose_frame(record, self.context, self._line)
        view = GuardView(
            self.version,
            ep.step_index,
            ep.settings.steps,
            ep.world.time,
            ep.belief.entropy(),
            self.open,
            cameras,
            self._frame_version,
            supervisor,
            message,
            done,
            ep.guard_reliability,
        )
        self.guard.show(view)

    def _finish(self) -> None:
        ep = self.episode
        if self.open is not None:  # the episode ended before an answer: logged, unanswered
            self._close_open(timed_out=False)
        self._unshown = None  # the last view below says what is left to say
        caught = f"captured at step {ep.capture_step}" if ep.captured else "not captured"
        self._show(
            fresh=False, message=f"the search is over: {caught} after {ep.step_index} steps", done=True
        )
        self.desk.close()
