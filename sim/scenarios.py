"""Scenarios: a name -> its scene file and the defaults of a search on it (prior, scheduler)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from world.errors import SceneError
from world.layout import Layout
from world.scenes import Scene, load_scene_file, scene_path

PRIORS = ("mixture", "uniform")
MODELS = Path(__file__).resolve().parent.parent / "assets" / "models"  # the shipped cnn checkpoints


@dataclass(frozen=True)
class Scenario:
    """A search task on one scene: its file (the map, the prior's components and the question list)
    and defaults. `prior` is the default belief over the robber's start: 'mixture' (the scene's
    Gaussian mixture), 'uniform', or None for the scene's mixture when it has one, else uniform.
    `scheduler` is the default question scheduler and `horizon` its default look-ahead depth T;
    `models` maps a depth to the shipped checkpoint of the cnn scheduler for it."""

    name: str
    scene_file: Path
    prior: str | None = None
    scheduler: str = "exact"
    horizon: int = 1
    models: tuple[tuple[int, Path], ...] = ()

    def model_for(self, depth: int) -> Path:
        """The shipped cnn checkpoint for `depth`; SceneError when there is none."""
        for d, path in self.models:
            if d == depth:
                return path
        known = ", ".join(str(d) for d, _ in self.models) or "none"
        raise SceneError(
            f"scenario {self.name!r} ships no cnn model for depth {depth} (depths: {known}); give --model"
        )

    def __post_init__(self) -> None:
        if self.prior is not None and self.prior not in PRIORS:
            raise ValueError(f"unknown prior {self.prior!r}; known: {', '.join(PRIORS)}")

    def load(self) -> Scene:
        return load_scene_file(self.scene_file, name=self.name)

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
        scheduler="cnn",
        horizon=3,
        models=((1, MODELS / "fleming_depth1.pt"), (3, MODELS / "fleming_depth3.pt")),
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
