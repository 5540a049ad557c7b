"""Monte-Carlo tree search over a belief (POMCP): a solver that sees a problem only through its models."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Generic, Protocol, TypeVar

import numpy as np

S = TypeVar("S")


@dataclass(frozen=True)
class Outcome(Generic[S]):
    """One draw of the generative model: the next state, what the agent observes, the reward, and
    whether the problem ended (then the state and observation do not matter)."""

    state: S
    observation: Hashable
    reward: float
    terminal: bool = False


class GenerativeProblem(Protocol[S]):
    """What the solver knows of a problem (the POMDP's generative model, as in POMCP):

    - `sample_state(rng)`: a state drawn from the belief at the root (a fresh particle each
      simulation: the root belief is never depleted);
    - `n_actions(depth)`: actions 0 .. n-1 are available `depth` decisions below the root;
    - `step(state, action, rng)`: (s', o, r, terminal) ~ G(s, a);
    - `estimate(state)`: the value of a state at the search horizon (a rollout or a heuristic)."""

    def sample_state(self, rng: np.random.Generator) -> S: ...

    def n_actions(self, depth: int) -> int: ...

    def step(self, state: S, action: int, rng: np.random.Generator) -> Outcome[S]: ...

    def estimate(self, state: S) -> float: ...


@dataclass(frozen=True)
class MCTSSettings:
    """How long and how deep the search runs. It stops after `simulations` simulations or
    `budget_s` seconds of wall time, whichever comes first (None: no such limit; at least one must
    be set). Only a simulation count makes the search deterministic for a given generator."""

    simulations: int | None = None
    budget_s: float | None = 0.5
    depth: int = 3  # decisions below the root before `estimate` values the state
    exploration: float = 1.0  # UCB1 constant c, in units of the reward
    discount: float = 1.0

    def __post_init__(self) -> None:
        if self.simulations is None and self.budget_s is None:
            raise ValueError("the search needs a simulation count or a time budget")
        if self.simulations is not None and self.simulations < 1:
            raise ValueError(f"the search needs at least one simulation, got {self.simulations}")
        if self.budget_s is not None and not (math.isfinite(self.budget_s) and self.budget_s > 0.0):
            raise ValueError(f"the time budget must be a positive number of seconds, got {self.budget_s}")
        if self.depth < 1:
            raise ValueError(f"the search depth must be at least 1, got {self.depth}")
        if not (math.isfinite(self.exploration) and self.exploration >= 0.0):
            raise ValueError(f"the exploration constant must be non-negative, got {self.exploration}")
        if not 0.0 < self.discount <= 1.0:
            raise ValueError(f"the discount must lie in (0, 1], got {self.discount}")


@dataclass(eq=False)
class _Node:
    """A history node: visit counts and mean returns of its actions, and, per action, the child
    history node of each observation seen after it."""

    n_actions: int
    visits: int = 0
    action_visits: np.ndarray = field(init=False)
    action_values: np.ndarray = field(init=False)
    action_squares: np.ndarray = field(init=False)  # running sums of squared deviations (Welford)
    children: dict[tuple[int, Hashable], _Node] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.action_visits = np.zeros(self.n_actions, dtype=np.int64)
        self.action_values = np.zeros(self.n_actions, dtype=np.float64)
        self.action_squares = np.zeros(self.n_actions, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class SearchResult:
    """The search's answer at the root: the best action (highest mean return), every action's mean
    return, standard error of that mean (inf below two visits) and visit count, and the number of
    simulations run."""

    action: int
    values: np.ndarray
    errors: np.ndarray
    visits: np.ndarray
    simulations: int


class POMCP:
    """Partially observable UCT (Silver and Veness 2010) with a fresh root particle per simulation.

    Each simulation draws a state from the root belief and walks down the tree: at a history node
    it takes the untried action of lowest index, else the UCB1 action argmax_a Q(h, a) +
    c sqrt(ln N(h) / N(h, a)); the generative model gives (s', o, r); the child history is keyed by
    (a, o), so the states that reach a node are a sample of the belief after that history (the
    particle filter of POMCP, done by simulation). A new node, or the depth limit, ends the walk
    with the problem's `estimate`; the returns are backed up as running means. The observation
    space must be small (every distinct observation gets its own child): answer-keyed children,
    not progressive widening."""

    def __init__(self, settings: MCTSSettings | None = None) -> None:
        self.settings = settings or MCTSSettings()

    def search(
        self,
        problem: GenerativeProblem[S],
        rng: np.random.Generator,
        budget_s: float | None = None,
        stop: Callable[[], bool] | None = None,
    ) -> SearchResult:
        """Search from the root belief; `budget_s`, where given, replaces the settings' time budget
        for this search (at least one simulation runs whatever the budget; the last one starts only
        if a simulation of the mean length so far still fits). `stop`, polled after each
        simulation, ends the search early with what it has (the run was asked to stop)."""
        s = self.settings
        budget = s.budget_s if budget_s is None else budget_s
        root = _Node(problem.n_actions(0))
        if root.n_actions < 1:
            raise ValueError("the problem offers no action at the root")
        start = now = time.perf_counter()
        count = 0
        while True:
            self._simulate(problem, problem.sample_state(rng), root, 0, rng)
            count += 1
            if s.simulations is not None and count >= s.simulations:
                break
            if stop is not None and stop():
                break
            # Stop where another simulation as long as the mean one would overrun the budget.
            now = time.perf_counter()
            if budget is not None and now - start + (now - start) / count >= budget:
                break
        tried = root.action_visits > 0
        values = np.where(tried, root.action_values, -np.inf)
        n = root.action_visits
        with np.errstate(divide="ignore", invalid="ignore"):
            errors = np.where(
                n > 1, np.sqrt(root.action_squares / np.maximum(n - 1, 1) / np.maximum(n, 1)), np.inf
            )
        return SearchResult(
            action=int(np.argmax(values)),
            values=root.action_values.copy(),
            errors=errors,
            visits=root.action_visits.copy(),
            simulations=count,
        )

    def _select(self, node: _Node) -> int:
        untried = np.flatnonzero(node.action_visits == 0)
        if untried.size:
            return int(untried[0])
        bonus = self.settings.exploration * np.sqrt(math.log(node.visits) / node.action_visits)
        return int(np.argmax(node.action_values + bonus))

    def _simulate(
        self, problem: GenerativeProblem[S], state: S, node: _Node, depth: int, rng: np.random.Generator
    ) -> float:
        action = self._select(node)
        outcome = problem.step(state, action, rng)
        total = outcome.reward
        if not outcome.terminal:
            if depth + 1 >= self.settings.depth:
                later = problem.estimate(outcome.state)
            else:
                key = (action, outcome.observation)
                child = node.children.get(key)
                if child is None:
                    node.children[key] = _Node(problem.n_actions(depth + 1))
                    later = problem.estimate(outcome.state)
                else:
                    later = self._simulate(problem, outcome.state, child, depth + 1, rng)
            total += self.settings.discount * later
        node.visits += 1
        node.action_visits[action] += 1
        before = node.action_values[action]
        node.action_values[action] += (total - before) / node.action_visits[action]
        node.action_squares[action] += (total - before) * (total - node.action_values[action])
        return total
