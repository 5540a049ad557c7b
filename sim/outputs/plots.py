"""PNG figures of a run: entropy and MAP error over time, and belief snapshots over the map."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display on this machine
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from world.files import OutputError, PendingFile, reason, write_atomic
from world.layout import Layout

PLOT_NAMES = ("entropy.png", "map_error.png", "belief_snapshots.png")


@dataclass(frozen=True, eq=False)
class Snapshot:
    """The belief at one step with the two robots' true positions."""

    step: int
    belief: np.ndarray
    cop_xy: tuple[float, float] | None  # None in a scenario without a cop
    robber_xy: tuple[float, float]  # whatever is searched for (the grid world's target)


def _mark_events(ax: plt.Axes, question_steps: Sequence[int], capture_step: int | None) -> None:
    for i, step in enumerate(question_steps):
        ax.axvline(step, color="0.8", lw=0.6, zorder=0, label="question" if i == 0 else None)
    if capture_step is not None:
        ax.axvline(capture_step, color="tab:green", lw=1.5, label=f"capture (step {capture_step})")


def save_figure(fig: Figure, target: Path | PendingFile, dpi: float | None = None) -> Path:
    """Write the figure as PNG (at `dpi`, default the figure's) through a temporary file (a reserved
    one, or one made now), and close it."""
    options = {"format": "png"} if dpi is None else {"format": "png", "dpi": dpi}
    try:
        if isinstance(target, PendingFile):
            return target.commit(lambda f: fig.savefig(f, **options))
        return write_atomic(target, lambda f: fig.savefig(f, **options))
    finally:
        plt.close(fig)


def save_series(
    path: Path | PendingFile,
    values: Sequence[float],
    ylabel: str,
    title: str,
    question_steps: Sequence[int] = (),
    capture_step: int | None = None,
) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.2), dpi=110)
    ax.plot(np.arange(len(values)), values, color="tab:blue", lw=1.4)
    _mark_events(ax, question_steps, capture_step)
    ax.set_xlabel("decision step")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if question_steps or capture_step is not None:
        ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def draw_layout(ax: plt.Axes, layout: Layout) -> None:
    """Walls and landmarks as outlines on map axes."""
    for wall in layout.walls:
        ax.fill(*wall.footprint.corners().T, color="0.25", lw=0)
    for camera in layout.patch_cameras:
        ax.fill(*camera.patch.corners().T, facecolor="none", edgecolor="tab:cyan", lw=0.8, ls="--")
    for landmark in layout.landmarks:
        ax.fill(*landmark.footprint.corners().T, facecolor="none", edgecolor="tab:cyan", lw=0.8)


def save_snapshots(
    path: Path | PendingFile, snapshots: Sequence[Snapshot], layout: Layout, resolution: float
) -> Path:
    """A row of belief maps (log scale) with the cop (blue) and the robber (magenta)."""
    count = max(1, len(snapshots))
    cols = min(count, 3)
    rows = int(np.ceil(count / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.0 * rows), dpi=110, squeeze=False)
    xmin, _, ymin, _ = layout.bounds
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, snap in zip(axes.ravel(), snapshots, strict=False):
        b = np.asarray(snap.belief, dtype=float)
        extent = (xmin, xmin + b.shape[1] * resolution, ymin, ymin + b.shape[0] * resolution)
        shown = np.log10(np.maximum(b, 1e-8))
        ax.imshow(shown, origin="lower", extent=extent, cmap="inferno", vmin=-6, vmax=max(-1.0, shown.max()))
        draw_layout(ax, layout)
        if snap.cop_xy is not None:
            ax.plot(*snap.cop_xy, "o", color="tab:blue", ms=7, mec="white", label="cop")
        target = "robber" if snap.cop_xy is not None else "target"
        ax.plot(*snap.robber_xy, "o", color="magenta", ms=7, mec="white", label=target)
        ax.set_title(f"step {snap.step}", fontsize=10)
        ax.set_axis_on()
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    if snapshots:  # a run stopped before its first step has none
        axes.ravel()[0].legend(loc="lower left", fontsize=7)
    fig.suptitle("belief over the robber's position (log10 probability)", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, path)


class PlotFolder:
    """Where a run's plots go: the folder is made now (with missing parents) and each plot's
    temporary file reserved, so an unusable folder fails before the run, with OutputError.
    `discard()` removes the reservations and the folders this made, if still empty."""

    def __init__(self, folder: Path | str) -> None:
        self.folder = Path(folder)
        try:
            missing = [p for p in (self.folder, *self.folder.parents) if not p.exists()]  # deepest first
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as err:  # a name too long, a parent that is a file, no permission
            raise OutputError(f"cannot make the plots folder {self.folder}: {reason(err)}") from None
        self._made = missing
        self.files: dict[str, PendingFile] = {}
        try:
            for name in PLOT_NAMES:
                self.files[name] = PendingFile(self.folder / name)
        except OutputError:
            self.discard()
            raise

    def discard(self) -> None:
        for pending in self.files.values():
            pending.discard()
        for made in self._made:
            try:
                made.rmdir()
            except OSError:
                break
        self._made = []
