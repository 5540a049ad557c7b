"""Everything that defines a search episode but the scenario and the seed, as frozen dataclasses."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from estimation.guards import PROFILES
from estimation.semantic import HumanErrorModel
from estimation.trust import Reliability
from planning.motion.cop import CopSettings
from planning.motion.goals import SearchSettings
from planning.motion.mpc import MPCSettings
from planning.motion.navigation import NavigatorSettings
from planning.motion.robber import RobberSettings
from planning.problems.capture import PlanSettings
from planning.registry import SCHEDULERS
from sim.environments.scenarios import PRIORS
from world.simulation import WorldSettings

QUESTION_SETS = ("paper", "testbed")  # the Fleming scene's question sets (--questions)
# How the cop drives (--moves): each a set of NavigatorSettings fields laid over `navigator`. `steady` is
# the navigator as it was measured until 2026-12-21 (0.45 m/s on straights, 0.15 m/s at a right-angle
# turn); `swift` drives at the robot's top speed (0.5 m/s, the MPC's limit) and takes turns at 0.25
# m/s, chosen on tuning seeds 100-139 (docs/search.md, "Moves").
MOVES: dict[str, dict[str, float]] = {
    "steady": {},
    "swift": {"cruise_speed": 0.5, "corner_speed": 0.25},
}
MAX_VOI_DEPTH = 4  # the deepest look-ahead of any scenario (each scenario has its own limit, `max_horizon`)
MAX_QUESTION_PERIOD = 1_000  # steps: VOI of depth > 1 predicts the belief over whole periods
MAX_STEPS = 100_000  # decision steps of one episode (the default is 400, the soak benchmark's 10,000)
STEPS_WHY = "a search that long runs for hours, its per-step metrics kept in memory"


@dataclass(frozen=True)
class EpisodeSettings:
    """The settings of one search; with the scenario and the seed, they fix the run exactly.

    `scheduler`, `voi_depth`, `model` and `prior` left at None take the scenario's defaults. The
    nested settings (world timing, goal scoring, MPC, navigation, the robber's driving, the cop's
    looking round) are the components' own frozen dataclasses, so any of them can be set or swept
    from here."""

    steps: int = 400
    scheduler: str | None = None
    voi_depth: int | None = None  # look-ahead depth T of VOI (the CLI's --horizon); None: the scenario's
    model: str | None = None  # the cnn scheduler's checkpoint; None: the scenario's shipped one for T
    question_period: int | None = None  # n_q: one question every this many steps (the first at step 0);
    # None: the scenario's (5 in Fleming, the paper's; 1 in the grid world, a camera every step)
    question_cost: float = 0.0  # in the VOI's units (s: decision VOI; nats); asked only above it
    prior: str | None = None
    # the scene's question set: 'paper' (the 16) or 'testbed' (the 68); None: the scenario's default,
    # or for a learned scheduler the set its checkpoint was trained on (Episode.question_set)
    questions: str | None = None
    moves: str | None = None  # how the cop drives (MOVES); None: the scenario's
    camera_size: tuple[int, int] = (320, 240)  # width, height of the cop camera frames (as measured)
    capture_range: float = 1.0  # m: a detection this close is a capture
    continue_after_capture: bool = False
    # the grid world: each camera's false-alarm rate drawn uniformly from [low, high] at every reset (the
    # paper's data-generation runs, 15 +/- 5 %); None: the scene's rates
    false_alarm_range: tuple[float, float] | None = None
    human: HumanErrorModel = field(default_factory=HumanErrorModel)  # how the simulated person errs
    filter_human: HumanErrorModel | None = None  # what the filter assumes; None: the same model
    # the simulated guard's profile (estimation/guards.py); `model` answers by `human` above
    guard: str = "model"
    # the filter learns the guard's reliability (estimation/trust.py) and the scheduler's VOI uses it
    learn_guard: bool = False
    reliability: Reliability = field(default_factory=Reliability)  # the hypotheses it learns among
    world: WorldSettings = field(default_factory=WorldSettings)
    search: SearchSettings = field(default_factory=SearchSettings)
    mpc: MPCSettings = field(default_factory=MPCSettings)
    navigator: NavigatorSettings = field(default_factory=NavigatorSettings)
    robber: RobberSettings = field(default_factory=RobberSettings)
    cop: CopSettings = field(default_factory=CopSettings)
    plan: PlanSettings = field(default_factory=PlanSettings)  # the plan scheduler's search

    def navigator_for(self, moves: str) -> NavigatorSettings:
        """The navigator's settings with the named moves laid over them."""
        return dataclasses.replace(self.navigator, **MOVES[moves])

    def __post_init__(self) -> None:
        if not 1 <= self.steps <= MAX_STEPS:
            raise ValueError(f"steps must be between 1 and {MAX_STEPS:,} ({STEPS_WHY}), got {self.steps}")
        if self.moves is not None and self.moves not in MOVES:
            raise ValueError(f"unknown moves {self.moves!r}; known: {', '.join(MOVES)}")
        if self.scheduler is not None and self.scheduler not in SCHEDULERS:
            raise ValueError(f"unknown scheduler {self.scheduler!r}; known: {', '.join(sorted(SCHEDULERS))}")
        if self.voi_depth is not None and not 1 <= self.voi_depth <= MAX_VOI_DEPTH:
            raise ValueError(
                f"voi depth (--horizon) must be between 1 and {MAX_VOI_DEPTH}, got {self.voi_depth}"
            )
        if self.question_period is not None and not 1 <= self.question_period <= MAX_QUESTION_PERIOD:
            raise ValueError(
                f"question period must be between 1 and {MAX_QUESTION_PERIOD:,} steps, "
                f"got {self.question_period}"
            )
        if not (math.isfinite(self.question_cost) and self.question_cost >= 0.0):
            raise ValueError(f"question cost must be a non-negative number, got {self.question_cost}")
        if self.questions is not None and not self.questions:
            raise ValueError("the question set needs a name (paper, testbed)")
        if self.guard not in PROFILES:
            raise ValueError(f"unknown guard {self.guard!r}; known: {', '.join(PROFILES)}")
        if self.prior is not None and self.prior not in PRIORS:
            raise ValueError(f"unknown prior {self.prior!r}; known: {', '.join(PRIORS)}")
        if self.capture_range <= 0.0:
            raise ValueError(f"capture range must be positive, got {self.capture_range}")
        if self.false_alarm_range is not None:
            low, high = self.false_alarm_range
            if not 0.0 <= low <= high <= 1.0:
                raise ValueError(
                    f"false-alarm range must satisfy 0 <= low <= high <= 1, got {self.false_alarm_range}"
                )
        if min(self.camera_size) < 16:
            raise ValueError(f"camera size must be at least 16 x 16 pixels, got {self.camera_size}")
