"""The registry of question schedulers: one entry per scheduler, saying what it is and how it is built.

Every list of schedulers in the project reads this table: the commands' options and help, the
scenarios' shipped checkpoints, the environments, the benchmarks and the conformance test. A new
scheduler is a module with a factory `make(inputs: SchedulerInputs) -> Scheduler` and one line here.
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass

from planning.questions.interface import Scheduler, SchedulerFactory, SchedulerInputs

# a torch checkpoint of the deep VOI estimator; an AMDP policy file; an opening book (JSON)
CHECKPOINTS = ("network", "policy", "book")
LABELS = ("entropy", "decision")  # the VOI a network was trained on


@dataclass(frozen=True)
class SchedulerSpec:
    """What a scheduler is. `factory` is 'module:function', imported when the scheduler is first
    built (so the registry loads neither torch nor CasADi). `horizon`: its choice depends on the
    look-ahead depth T (--horizon). `checkpoint`: the kind of file it reads (--model), with `labels`
    the VOI a network of it was trained on. `search`: it reads the search context (the cop's pose,
    goal chooser, paths), so it runs only in a scenario with a cop. `truth`: it reads the robber's
    true pose, a reference that bounds what question policies can do and is never one itself.
    `cost`: it weighs a question's cost (--question-cost) against the question's value.
    `home` is the registered scenario that ships what it needs (where the conformance test runs it)."""

    factory: str
    summary: str
    horizon: bool = False
    checkpoint: str | None = None
    labels: str | None = None
    search: bool = False
    truth: bool = False
    cost: bool = False
    home: str = "fleming"

    def __post_init__(self) -> None:
        if self.factory.count(":") != 1:
            raise ValueError(f"a scheduler's factory is 'module:function', got {self.factory!r}")
        if self.checkpoint is not None and self.checkpoint not in CHECKPOINTS:
            raise ValueError(f"unknown checkpoint kind {self.checkpoint!r}; known: {', '.join(CHECKPOINTS)}")
        if (self.labels is not None) != (self.checkpoint == "network") or (
            self.labels is not None and self.labels not in LABELS
        ):
            raise ValueError("a network scheduler names the VOI it was trained on (labels), no other does")
        if self.truth and not self.search:
            raise ValueError("a reference that reads the truth drives a cop: it reads the search too")

    def load(self) -> SchedulerFactory:
        """The factory function itself."""
        module, name = self.factory.split(":")
        factory: SchedulerFactory = getattr(importlib.import_module(module), name)
        return factory

    @property
    def reference(self) -> bool:
        """A reference, not a question policy: it reads the truth."""
        return self.truth


SCHEDULERS: dict[str, SchedulerSpec] = {
    "exact": SchedulerSpec(
        "planning.voi.schedulers:make_exact", "exact entropy VOI, T questions ahead", horizon=True, cost=True
    ),
    "cnn": SchedulerSpec(
        "planning.learned.scheduler:make_cnn",
        "the deep VOI network trained on exact entropy VOI of depth T (the paper's)",
        horizon=True,
        checkpoint="network",
        labels="entropy",
        cost=True,
    ),
    "decision": SchedulerSpec(
        "planning.voi.decision:make_tour",
        "decision VOI: the seconds an answer is expected to save the cop's search",
        search=True,
        cost=True,
    ),
    "lookahead": SchedulerSpec(
        "planning.voi.lookahead:make_lookahead",
        "decision VOI two questions deep: expectimax over both answers, the tour re-planned on each",
        search=True,
    ),
    "decision-goal": SchedulerSpec(
        "planning.voi.decision:make_goal",
        "decision VOI valued by the cop's next goal alone",
        search=True,
        cost=True,
    ),
    "cnn-decision": SchedulerSpec(
        "planning.learned.scheduler:make_cnn_decision",
        "a network trained on decision VOI, reading the cop's reach as well",
        checkpoint="network",
        labels="decision",
        search=True,
        cost=True,
    ),
    "plan": SchedulerSpec(
        "planning.problems.plan:make_plan", "POMCP over the cop's goals and questions", search=True
    ),
    "uncertain": SchedulerSpec(
        "planning.questions.baselines:make_uncertain", "the question whose P(yes) is nearest 1/2"
    ),
    "localize": SchedulerSpec(
        "planning.questions.localize:make_localize",
        "the question whose answer is expected to leave the most belief near the robber",
        search=True,
    ),
    "opening": SchedulerSpec(
        "planning.questions.opening:make_opening",
        "the first questions from an opening book chosen by closed-loop rollouts, then its base rule",
        checkpoint="book",
        search=True,
    ),
    "most-mass": SchedulerSpec(
        "planning.questions.baselines:make_most_mass", "the question whose subject holds the most mass"
    ),
    "likely-room": SchedulerSpec(
        "planning.questions.baselines:make_likely_room",
        "the likeliest room, then landmark, not yet asked in the round",
    ),
    "random": SchedulerSpec("planning.questions.basic:make_random", "a uniformly random question"),
    "none": SchedulerSpec("planning.questions.basic:make_none", "never asks: the lone robot"),
    "amdp": SchedulerSpec(
        "planning.planners.amdp_scheduler:make_amdp",
        "the grid world's AMDP policy (the paper's, or another with --model)",
        checkpoint="policy",
        home="gridworld",
    ),
    "oracle": SchedulerSpec(
        "planning.questions.references:make_oracle",
        "reference: the belief is the truth at every step and the cop drives to intercept the robber",
        search=True,
        truth=True,
    ),
    "all-questions": SchedulerSpec(
        "planning.questions.references:make_all_questions",
        "reference: the guard answers every question of the set every period",
        search=True,
        truth=True,
    ),
    "clairvoyant": SchedulerSpec(
        "planning.questions.references:make_clairvoyant",
        "reference: the one question whose truthful answer puts the most belief near the robber",
        search=True,
        truth=True,
    ),
}


def spec(name: str) -> SchedulerSpec:
    """The registry entry of `name`; ValueError (one line) for a name it lacks."""
    try:
        return SCHEDULERS[name]
    except KeyError:
        raise ValueError(f"unknown scheduler {name!r}; known: {', '.join(sorted(SCHEDULERS))}") from None


def registered(
    *, reference: bool | None = None, checkpoint: str | None = None, cost: bool | None = None
) -> tuple[str, ...]:
    """The registered names, in the table's order, optionally only the references (or the policies),
    only those that read a given kind of checkpoint, and only those that weigh a question cost (or not)."""
    return tuple(
        name
        for name, s in SCHEDULERS.items()
        if (reference is None or s.reference == reference)
        and (checkpoint is None or s.checkpoint == checkpoint)
        and (cost is None or s.cost == cost)
    )


def make_scheduler(name: str, inputs: SchedulerInputs) -> Scheduler:
    """The scheduler registered under `name`, built from `inputs` (whose `build` makes another)."""
    return spec(name).load()(dataclasses.replace(inputs, build=lambda other: make_scheduler(other, inputs)))


def scheduler_label(name: str, depth: int) -> str:
    """'cnn (T=3)' for a scheduler that looks T questions ahead, else just its name."""
    known = SCHEDULERS.get(name)
    return f"{name} (T={depth})" if known is not None and known.horizon else name
