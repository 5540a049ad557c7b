"""Simulated guards unlike the filter's human model: profiles that err, guess, lie, see the rooms
differently or answer late, each documented by the probability it answers yes given the truth."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimation.queries import Query
from estimation.semantic import (
    Dictionary,
    HumanErrorModel,
    SimulatedHuman,
    Softmax,
)
from world.layout import Footprint


@dataclass(frozen=True)
class GuardProfile:
    """How a simulated guard answers: the statement holds, as the guard sees it, with the semantic
    probability p'(x) at the robber's true position; the guard then says yes with probability
    `hit_rate` if it holds and `false_alarm_rate` if not: P(yes | x) = f + (h - f) p'(x).

    p'(x) is the filter's softmax model unless `softmax` (a softer one) or `grow_m` (every footprint
    grown by that many metres on each side) say otherwise; `delay` is the range of decision steps
    (inclusive) between the question and the moment the answer reaches the filter (the answer is
    about where the robber was when asked). `accuracy` is the balanced probability that an answer is
    right by the guard's own view: (P(yes | holds) + P(no | does not hold)) / 2."""

    name: str
    hit_rate: float
    false_alarm_rate: float
    description: str
    softmax: Softmax | None = None
    grow_m: float = 0.0
    delay: tuple[int, int] = (0, 0)

    def __post_init__(self) -> None:
        HumanErrorModel(self.hit_rate, self.false_alarm_rate)  # its own checks of the two rates
        low, high = self.delay
        if not 0 <= low <= high:
            raise ValueError(f"a guard's delay must satisfy 0 <= low <= high, got {self.delay}")
        if self.grow_m < 0.0:
            raise ValueError(f"a guard's footprint growth must be non-negative, got {self.grow_m}")

    @property
    def error(self) -> HumanErrorModel:
        return HumanErrorModel(self.hit_rate, self.false_alarm_rate)

    @property
    def accuracy(self) -> float:
        return 0.5 * (self.hit_rate + 1.0 - self.false_alarm_rate)

    @property
    def sees_as_filter(self) -> bool:
        """The guard's semantics are the filter's (no softer softmax, no grown footprints)."""
        return self.softmax is None and self.grow_m == 0.0


MODEL = HumanErrorModel()
# The registry: name -> profile. `model` is the filter's own human model (the default guard).
PROFILES: dict[str, GuardProfile] = {
    p.name: p
    for p in (
        GuardProfile("model", MODEL.hit_rate, MODEL.false_alarm_rate, "the filter's own model"),
        GuardProfile("careful", 0.99, 0.02, "fewer errors than the model"),
        GuardProfile("careless", 0.7, 0.3, "right 70% of the time"),
        GuardProfile("coin", 0.5, 0.5, "random answers"),
        GuardProfile("liar", 0.0, 1.0, "always the wrong answer"),
        GuardProfile("yes-sayer", MODEL.hit_rate, 0.5, "says yes half the time when the truth is no"),
        GuardProfile(
            "fuzzy",
            MODEL.hit_rate,
            MODEL.false_alarm_rate,
            "the model's rates on blurred rooms and landmarks: a softmax half as steep, footprints "
            "grown by 0.5 m",
            softmax=Softmax(s_near=5.0, s_outside=5.5, bias=0.5),
            grow_m=0.5,
        ),
        GuardProfile(
            "late",
            MODEL.hit_rate,
            MODEL.false_alarm_rate,
            "the model's answers, 1-3 decision steps late",
            delay=(1, 3),
        ),
    )
}


def guard_profile(name: str) -> GuardProfile:
    """The registered profile; ValueError (one line) naming the known ones."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ValueError(f"unknown guard {name!r}; known: {', '.join(PROFILES)}") from None


def grown(footprint: Footprint, margin: float) -> Footprint:
    """The footprint with every side moved out by `margin` m."""
    hx, hy = footprint.half_size
    return Footprint(footprint.center, (hx + margin, hy + margin), footprint.yaw)


@dataclass(frozen=True, eq=False)
class SeenDictionary(Dictionary):
    """A scene's dictionary as a guard with blurred boundaries sees it: its own softmax, and every
    footprint grown by `grow_m` m."""

    grow_m: float = 0.0

    def footprint(self, relation: str, subject: str) -> Footprint:
        return grown(super().footprint(relation, subject), self.grow_m)


class ProfiledGuard(SimulatedHuman):
    """A simulated guard who answers by a profile (see GuardProfile) from the robber's true position,
    with its own seeded generator: one uniform draw per answer, then one per delay where the profile
    has a range of delays. The `model` profile answers exactly as SimulatedHuman does."""

    def __init__(self, dictionary: Dictionary, rng: np.random.Generator, profile: GuardProfile) -> None:
        super().__init__(dictionary, rng, profile.error)
        self.profile = profile
        self.seen = dictionary
        if not profile.sees_as_filter:
            softmax = profile.softmax or dictionary.softmax
            self.seen = SeenDictionary(
                dictionary.layout,
                dictionary.grid,
                softmax,
                questions=dictionary.questions,
                grow_m=profile.grow_m,
            )

    def semantic(self, query: Query, robber_xy: tuple[float, float]) -> float:
        """p'(x): the probability that the statement holds at the robber's position as this guard sees it."""
        relation, subject = query.relation, query.subject
        if not relation or not subject:
            relation, subject = self.dictionary.parse_question(query.text)
        return float(self.seen.truth(relation, subject, np.asarray(robber_xy, dtype=float)[:2]))

    def probability_yes(self, query: Query, robber_xy: tuple[float, float]) -> float:
        return float(self.error.p_yes(np.asarray(self.semantic(query, robber_xy))))

    def delay_steps(self) -> int:
        """Decision steps until the answer just drawn reaches the filter (0: at once)."""
        low, high = self.profile.delay
        return low if low == high else int(self._rng.integers(low, high + 1))
