"""The study's PNG figures: the closed loop's entropy and MAP error over time, the MAP error's
distribution, and the accuracy against the fraction of the data."""

from __future__ import annotations

import functools
from pathlib import Path

from sim.experiments.closed_loop import Curves
from world.files import write_atomic

COLOURS = {
    "cnn_policy": "tab:blue",
    "cnn_reward": "tab:cyan",
    "amdp": "tab:red",
    "amdp_mass": "tab:orange",
    "most_mass": "tab:green",
    "uncertain": "tab:purple",
    "exact": "black",
    "random": "0.6",
}


def figures(out: Path, curves: Curves, results: dict, seeds: int) -> list[str]:
    """The PNG figures of the closed loop (means over `seeds` seeds) and of the data-size study; their
    file names."""
    import matplotlib

    matplotlib.use("Agg")
    out.mkdir(parents=True, exist_ok=True)
    return [*_curves(out, curves, seeds), _distribution(out, curves), _degradation(out, results)]


def _save_figure(fig, path: Path) -> None:  # type: ignore[no-untyped-def]
    write_atomic(path, functools.partial(fig.savefig, format="png"))


def _curves(out: Path, curves: Curves, seeds: int) -> list[str]:
    import matplotlib.pyplot as plt

    written = []
    for key, label, name in (
        ("entropy", "entropy (nats)", "gridworld_entropy.png"),
        ("map_error", "MAP error (m)", "gridworld_map_error.png"),
    ):
        fig, ax = plt.subplots(figsize=(7.5, 3.6), dpi=110)
        for scheduler, runs in curves.items():
            ax.plot(runs[key].mean(axis=0), color=COLOURS[scheduler], lw=1.0, label=scheduler)
        ax.set_xlabel("time step")
        ax.set_ylabel(f"{label}, mean over {seeds} seeds")
        ax.legend(fontsize=7, ncol=4, loc="upper right")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        _save_figure(fig, out / name)
        plt.close(fig)
        written.append(name)
    return written


def _distribution(out: Path, curves: Curves) -> str:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 3.6), dpi=110)
    edges = [0.25 * k for k in range(33)]
    for scheduler in ("cnn_policy", "amdp", "amdp_mass", "most_mass", "exact"):
        errors = curves[scheduler]["map_error"].ravel()
        ax.hist(errors, bins=edges, density=True, histtype="step", lw=1.5, color=COLOURS[scheduler],
                label=scheduler)  # fmt: skip
    ax.set_xlabel("MAP error (m)")
    ax.set_ylabel("density over steps and seeds")
    ax.legend(fontsize=8)
    fig.tight_layout()
    name = "gridworld_map_error_distribution.png"
    _save_figure(fig, out / name)
    plt.close(fig)
    return name


def _degradation(out: Path, results: dict) -> str:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6), dpi=110)
    for formulation in ("policy", "reward"):
        points = results["degradation"][formulation]
        ax.plot([float(f) for f in points], [v["accuracy"] for v in points.values()], "o-",
                color=COLOURS[f"cnn_{formulation}"], label=f"{formulation} learning")  # fmt: skip
    ax.set_xlabel("fraction of the training and validation data")
    ax.set_ylabel("held-out best-camera accuracy")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    name = "gridworld_degradation.png"
    _save_figure(fig, out / name)
    plt.close(fig)
    return name
