"""The grid Bayes filter: priors, pure predict/update functions and a thin Belief state object."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from estimation.grid import Grid
from estimation.motion import MotionModel
from world.layout import GaussianComponent

# Probability that a measurement is an outlier that carries no information about the robber.
# Every update mixes it in (robust Bayes): l'(x) = (1 - eps) l(x) / max(l) + eps. It changes an
# ordinary update by at most eps relative, and it turns contradictory evidence (a likelihood that
# is zero wherever the belief has mass) into "this measurement was an outlier": the belief is
# left as it was instead of becoming NaN or all zero.
OUTLIER_PROBABILITY = 1e-9


def normalise(belief: np.ndarray, feasible: np.ndarray) -> np.ndarray:
    """`belief` restricted to the feasible cells and scaled to sum to one (uniform if it is all zero)."""
    b = np.where(feasible, np.asarray(belief, dtype=np.float64), 0.0)
    total = b.sum()
    if not np.isfinite(total) or total <= 0.0:
        return uniform_prior_mask(feasible)
    return b / total


def uniform_prior_mask(feasible: np.ndarray) -> np.ndarray:
    mask = np.asarray(feasible, dtype=np.float64)
    return mask / mask.sum()


def uniform_prior(grid: Grid) -> np.ndarray:
    """Equal mass on every feasible cell."""
    return uniform_prior_mask(grid.feasible)


def gaussian_mixture_prior(grid: Grid, components: tuple[GaussianComponent, ...]) -> np.ndarray:
    """A Gaussian mixture evaluated at the cell centres, restricted to feasible cells, summing to one."""
    xy = grid.centres()
    density = np.zeros(grid.shape)
    for comp in components:
        vx, vy = comp.variance
        d2 = (xy[..., 0] - comp.mean[0]) ** 2 / vx + (xy[..., 1] - comp.mean[1]) ** 2 / vy
        density += comp.weight * np.exp(-0.5 * d2) / (2.0 * np.pi * np.sqrt(vx * vy))
    return normalise(density, grid.feasible)


def predict(belief: np.ndarray, motion: MotionModel, steps: int = 1) -> np.ndarray:
    """The belief (or batch of beliefs) after `steps` motion steps."""
    return motion.predict(belief, steps)


def update(
    belief: np.ndarray, likelihood: np.ndarray | None, outlier: float = OUTLIER_PROBABILITY
) -> np.ndarray:
    """Bayes' rule on the grid: posterior proportional to belief * likelihood, summing to one.

    `likelihood` is P(measurement | robber in cell), any non-negative finite scale; None means "no
    measurement" and returns a copy of the belief. The likelihood is scaled to a maximum of one and
    mixed with the outlier probability (see OUTLIER_PROBABILITY), so the posterior is always finite
    and sums to one: a likelihood that is zero wherever the belief has mass leaves the belief
    unchanged, and an all-zero likelihood carries no information (belief unchanged).
    Works on (rows, cols) or a batch (B, rows, cols) with one likelihood or one per belief.
    """
    b = np.asarray(belief, dtype=np.float64)
    if likelihood is None:
        return b.copy()
    lik = np.asarray(likelihood, dtype=np.float64)
    if not np.all(np.isfinite(lik)) or np.any(lik < 0.0):
        raise ValueError("a likelihood must be finite and non-negative")
    axes = (-2, -1)
    peak = lik.max(axis=axes, keepdims=True)
    scaled = np.divide(lik, peak, out=np.zeros(np.broadcast_shapes(lik.shape, peak.shape)), where=peak > 0.0)
    scaled = np.where(peak > 0.0, (1.0 - outlier) * scaled + outlier, 1.0)
    post = b * scaled
    total = post.sum(axis=axes, keepdims=True)
    # total >= outlier * sum(b) > 0 for any belief with mass; an empty belief stays as it was.
    return np.divide(post, total, out=b.copy(), where=total > 0.0)


def entropy(belief: np.ndarray) -> float | np.ndarray:
    """Shannon entropy in nats (per belief for a batch)."""
    b = np.asarray(belief, dtype=np.float64)
    terms = np.where(b > 0.0, -b * np.log(np.where(b > 0.0, b, 1.0)), 0.0)
    h = terms.sum(axis=(-2, -1))
    return float(h) if h.ndim == 0 else h


def map_cell(belief: np.ndarray) -> tuple[int, int]:
    """(row, col) of the most likely cell (the first one on ties)."""
    b = np.asarray(belief)
    row, col = np.unravel_index(int(np.argmax(b)), b.shape)
    return int(row), int(col)


def map_point(belief: np.ndarray, grid: Grid) -> tuple[float, float]:
    """World (x, y) of the most likely cell's centre."""
    return grid.centre_of(*map_cell(belief))


def room_mass(belief: np.ndarray, grid: Grid) -> dict[str, float]:
    """Probability mass per room (display name); cells outside every room are left out."""
    if grid.layout is None:
        raise ValueError("this grid was not built from a layout")
    b = np.asarray(belief, dtype=np.float64)
    index = grid.room_index
    return {room.name: float(b[index == i].sum()) for i, room in enumerate(grid.layout.rooms)}


class BeliefSummary:
    """What is read off a filter's state `p` over the cells of `grid`: its entropy, MAP cell and point,
    and mass per room (shared by Belief and the guard-learning estimation.trust.TrustBelief)."""

    p: np.ndarray
    grid: Grid

    def entropy(self) -> float:
        return float(entropy(self.p))

    def map_cell(self) -> tuple[int, int]:
        return map_cell(self.p)

    def map_point(self) -> tuple[float, float]:
        return map_point(self.p, self.grid)

    def room_mass(self) -> dict[str, float]:
        return room_mass(self.p, self.grid)


@dataclass(frozen=True, eq=False)
class Belief(BeliefSummary):
    """The filter's state: the current belief `p` and `previous`, the belief before the last update.

    Immutable: predict and update return new Belief objects."""

    grid: Grid
    motion: MotionModel
    p: np.ndarray
    previous: np.ndarray

    def __post_init__(self) -> None:
        for name in ("p", "previous"):
            arr = np.array(getattr(self, name), dtype=np.float64)
            if arr.shape != tuple(self.grid.shape):
                raise ValueError(f"{name} must have shape {self.grid.shape}, got {arr.shape}")
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)

    @classmethod
    def start(cls, grid: Grid, motion: MotionModel, p: np.ndarray | None = None) -> Belief:
        """A belief from a prior array (normalised over feasible cells), uniform when None."""
        p0 = uniform_prior(grid) if p is None else normalise(p, grid.feasible)
        return cls(grid=grid, motion=motion, p=p0, previous=p0)

    def predict(self, steps: int = 1) -> Belief:
        predicted = predict(self.p, self.motion, steps)
        return Belief(self.grid, self.motion, predicted, predicted)

    def update(self, likelihood: np.ndarray | None) -> Belief:
        """Fuse one measurement's likelihood; None is the explicit "no measurement" case."""
        if likelihood is None:
            return self
        return Belief(self.grid, self.motion, update(self.p, likelihood), self.p)
