"""The two question sets' likelihood images (docs/questions_paper.png, docs/questions_testbed.png)
and the figures of each relation's softmax: its largest P(statement holds) and the area where it
exceeds one half."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt
import numpy as np

from estimation.grid import Grid
from estimation.semantic import Dictionary
from sim.outputs.plots import draw_layout, save_figure
from world.scenes import load_scene

DOCS = Path(__file__).resolve().parent.parent / "docs"
SHOWN = ("Fridge", "Desk", "Kitchen")  # the testbed figure: two landmarks (all five relations), one room


def _image(ax: plt.Axes, grid: Grid, p: np.ndarray, title: str) -> matplotlib.image.AxesImage:
    xmin, ymin = grid.origin
    extent = (xmin, xmin + grid.shape[1] * grid.resolution, ymin, ymin + grid.shape[0] * grid.resolution)
    shown = np.where(grid.feasible, p, np.nan)
    image = ax.imshow(shown, origin="lower", extent=extent, vmin=0.0, vmax=1.0, cmap="viridis")
    ax.set_title(title, fontsize=7)
    ax.set_xticks([])
    ax.set_yticks([])
    return image


def _figure(path: Path, grid: Grid, layout, panels: list[tuple[str, np.ndarray]], cols: int) -> None:  # type: ignore[no-untyped-def]
    rows = -(-len(panels) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 1.55 * rows + 0.4), dpi=110, squeeze=False)
    image = None
    for ax, (title, p) in zip(axes.ravel(), panels, strict=False):
        image = _image(ax, grid, p, title)
        draw_layout(ax, layout)
    for ax in axes.ravel()[len(panels) :]:
        ax.axis("off")
    fig.suptitle("p(x): the statement holds with the robber at x (before the human error model)", fontsize=8)
    fig.tight_layout()
    if image is not None:
        fig.colorbar(image, ax=axes.ravel().tolist(), shrink=0.6, pad=0.01)
    save_figure(fig, path)


def run(quick: bool) -> dict:
    layout = load_scene("fleming").layout
    grid = Grid.for_layout(layout)
    xy = grid.centres()
    paper = Dictionary(layout, grid)
    testbed = Dictionary(layout, grid, questions="testbed")
    panels_paper = [(f"{rel} {subj.lower()}", paper.truth(rel, subj, xy)) for rel, subj in paper.subjects]
    panels_testbed = [
        (f"{rel} {subj.lower()}", testbed.truth(rel, subj, xy))
        for rel, subj in testbed.subjects
        if subj in SHOWN
    ]
    figures: dict[str, object] = {}
    cell_area = grid.resolution**2
    for rel, subj in testbed.subjects:
        p = testbed.truth(rel, subj, xy)[grid.feasible]
        key = f"{rel.replace(' ', '_')}:{subj.lower().replace(' ', '_')}"
        figures[f"max_p:{key}"] = round(float(p.max()), 3)
        figures[f"area_above_half_m2:{key}"] = round(float((p > 0.5).sum() * cell_area), 2)
    if not quick:
        _figure(DOCS / "questions_paper.png", grid, layout, panels_paper, cols=4)
        _figure(DOCS / "questions_testbed.png", grid, layout, panels_testbed, cols=5)
        figures["images"] = ["docs/questions_paper.png", "docs/questions_testbed.png"]
    figures["questions_paper"] = len(paper.subjects)
    figures["questions_testbed"] = len(testbed.subjects)
    return figures
