"""Scenarios: a name -> its scene file and the defaults of a search on it (prior, scheduler)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from assets import MODELS_DIR
from planning.registry import spec
from world.errors import SceneError
from world.layout import DEFAULT_QUESTIONS, Layout
from world.scenes import SCENES_DIR, Scene, load_scene_file, scene_path

PRIORS = ("mixture", "uniform")
KINDS = ("search", "gridworld")  # a cop searching for a robber; cameras watching a random walk
MODELS = MODELS_DIR  # the shipped checkpoints (package data of assets/)


@dataclass(frozen=True)
class Scenario:
    """A search task on one scene: its file (the map, the prior's components and the question list)
    and defaults. `prior` is the default belief over the robber's start: 'mixture' (the scene's
    Gaussian mixture), 'uniform', or None for the scene's mixture when it has one, else uniform.
    `scheduler` is the default question scheduler and `horizon` its default look-ahead depth T;
    `models` maps a depth to the shipped checkpoint of the cnn scheduler for it (the paper's question
    set; `set_models` those of the scene's other sets), `amdp` is the shipped
    policy of the amdp scheduler. `kind` says which environment runs it: 'search' (episode.py: the
    cop, the robber, the human) or 'gridworld' (gridworld.py: a target watched by cameras, no cop).
    `question_period` is the default n_q and `max_horizon` the deepest exact VOI it allows.
    `questions` is the default question set (where the scene has it; a learned scheduler asks the set
    its checkpoint was trained on)."""

    name: str
    scene_file: Path
    prior: str | None = None
    scheduler: str = "exact"
    horizon: int = 1
    models: tuple[tuple[int, Path], ...] = ()
    # the cnn checkpoints of the scene's other question sets: (set, depth, file)
    set_models: tuple[tuple[str, int, Path], ...] = ()
    amdp: Path | None = None
    # the cnn-decision scheduler's shipped checkpoints: (question set, file)
    decision_models: tuple[tuple[str, Path], ...] = ()
    opening: Path | None = None  # the opening scheduler's shipped book (sim.opening)
    kind: str = "search"
    question_period: int = 5
    max_horizon: int = 3
    questions: str = "paper"
    moves: str = "steady"  # how the cop drives by default (sim.environments.settings.MOVES)

    def _models_of(self, questions: str) -> tuple[tuple[int, Path], ...]:
        if questions == DEFAULT_QUESTIONS:
            return self.models
        return tuple((d, path) for name, d, path in self.set_models if name == questions)

    def model_for(self, depth: int, questions: str = DEFAULT_QUESTIONS) -> Path:
        """The shipped cnn checkpoint for `depth` and the question set `questions` (the paper's by
        default); SceneError when there is none."""
        table = self._models_of(questions)
        for d, path in table:
            if d == depth:
                return path
        known = ", ".join(str(d) for d, _ in table) or "none"
        of = "" if questions == DEFAULT_QUESTIONS else f" of the {questions} questions"
        sets = dict.fromkeys([DEFAULT_QUESTIONS, *(name for name, _, _ in self.set_models)])
        others = [
            name for name in sets if name != questions and any(d == depth for d, _ in self._models_of(name))
        ]
        hint = "".join(f", or --questions {name}" for name in others)
        raise SceneError(
            f"scenario {self.name!r} ships no cnn model{of} for depth {depth} (depths: {known}); "
            f"give --model{hint}"
        )

    def shipped_model(self, scheduler: str, depth: int, questions: str = DEFAULT_QUESTIONS) -> Path | None:
        """The shipped checkpoint a learned scheduler uses by default (None for the others);
        SceneError when this scenario ships none for it."""
        kind = spec(scheduler)
        if kind.checkpoint == "policy":
            return self.amdp
        if kind.labels == "entropy":
            return self.model_for(depth, questions)
        if kind.checkpoint == "book":
            if self.opening is None:
                raise SceneError(f"scenario {self.name!r} ships no opening book; give --model")
            return self.opening
        if kind.labels == "decision":
            for name, path in self.decision_models:
                if name == questions:
                    return path
            of = "" if questions == DEFAULT_QUESTIONS else f" of the {questions} questions"
            raise SceneError(f"scenario {self.name!r} ships no {scheduler} model{of}; give --model")
        return None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown scenario kind {self.kind!r}; known: {', '.join(KINDS)}")
        if self.prior is not None and self.prior not in PRIORS:
            raise ValueError(f"unknown prior {self.prior!r}; known: {', '.join(PRIORS)}")

    def load(self) -> Scene:
        if self.kind == "gridworld":
            from world.field import load_field_scene

            return load_field_scene(self.scene_file, name=self.name)
        return load_scene_file(self.scene_file, name=self.name)

    def check_horizon(self, depth: int) -> None:
        """ValueError unless 1 <= depth <= max_horizon."""
        if not 1 <= depth <= self.max_horizon:
            raise ValueError(
                f"the horizon of {self.name!r} must be between 1 and {self.max_horizon}, got {depth}"
            )

    def prior_for(self, layout: Layout, requested: str | None = None) -> str:
        """The prior a search uses: the one requested, else the scenario's, else the scene's own."""
        prior = requested or self.prior or ("mixture" if layout.prior is not None else "uniform")
        if prior == "mixture" and layout.prior is None:
            raise SceneError(f"scene {layout.scene!r} defines no mixture prior ({self.scene_file})")
        return prior


# An explicit registry: scenario name -> scenario.
SCENARIOS: dict[str, Scenario] = {
    "fleming": Scenario(
        name="fleming",
        scene_file=scene_path("fleming"),
        prior="mixture",
        # The depth-1 decision VOI with the 68 questions and the steady moves. The protocol's rule chose
        # cnn-decision with the swift moves on the tuning seeds 100-199 (docs/benchmarks/tuning.json),
        # but the report seeds 0-99 did not confirm it (benchmarks/protocol.py `confirmed`;
        # docs/questions.md), so the default stays.
        scheduler="decision",
        horizon=3,
        models=((1, MODELS / "fleming_depth1.pt"), (3, MODELS / "fleming_depth3.pt")),
        set_models=(
            ("testbed", 1, MODELS / "fleming68_depth1.pt"),
            ("testbed", 2, MODELS / "fleming68_depth2.pt"),
        ),
        # cnn-decision's networks per question set; the 68's learned the look-ahead teacher's values
        # (sim.dataset --labels lookahead --moves swift, seeds 20000-20599; docs/questions.md)
        decision_models=(
            ("paper", MODELS / "fleming_decision.pt"),
            ("testbed", MODELS / "fleming68_lookahead.pt"),
        ),
        # the opening scheduler's book: its first questions chosen by rollouts (sim.opening, rollout
        # seeds 40000-40199; docs/questions.md)
        opening=MODELS / "fleming68_opening.json",
        # The decision scheduler catches sooner with the testbed's 68 questions than with the paper's
        # 16 (docs/benchmarks/search.json).
        questions="testbed",
    ),
    # The paper's grid world (section 2, figure 1): a camera every step, exact VOI four steps ahead.
    "gridworld": Scenario(
        name="gridworld",
        scene_file=SCENES_DIR / "gridworld.xml",  # a field scene (world.field), not a search scene
        prior="uniform",
        scheduler="cnn",
        horizon=4,
        models=((4, MODELS / "gridworld_depth4.pt"),),
        amdp=MODELS / "gridworld_amdp.npz",
        kind="gridworld",
        question_period=1,
        max_horizon=4,
    ),
}


def scenario_names() -> tuple[str, ...]:
    return tuple(sorted(SCENARIOS))


def scenario(name_or_file: str | Path) -> Scenario:
    """A registered scenario by name, or an ad hoc one for any MJCF file that follows the scene
    conventions; SceneError for anything else."""
    if isinstance(name_or_file, str) and name_or_file in SCENARIOS:
        return SCENARIOS[name_or_file]
    path = Path(name_or_file)
    if path.suffix.lower() != ".xml":
        raise SceneError(f"unknown scene {str(name_or_file)!r}; known scenes: {', '.join(scenario_names())}")
    return Scenario(name=path.stem, scene_file=path)
