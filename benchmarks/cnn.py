"""The deep VOI estimator's study: every formulation and optimiser trained on one dataset, scored on
its held-out test episodes, and the data-size study (0.4 .. 1.0 of the training data).

`python -m benchmarks cnn --data FILE.npz --json` (a dataset of `python -m sim.dataset`). Each run's
checkpoint and figures are kept under `build/cnn_study/`, keyed by the dataset's content, so an
interrupted study goes on where it stopped. `--figure docs/datasize.png` draws the data-size plot the
results page shows. `--quick` makes a tiny
dataset and trains one epoch of each run: a smoke test of the study itself.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import numpy as np

from world.cli import UsageError

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "build" / "cnn_study"
FRACTIONS = (0.4, 0.6, 0.8, 1.0)
# name -> (formulation, optimiser, encoding); the paper's SGD (lr 0.01, batch 10) and Adam (lr 0.001,
# batch 32); the paper's grayscale image (max), the density image and its logarithm
RUNS = {
    "policy adam": ("policy", "adam", "max"),
    "policy adam density": ("policy", "adam", "density"),
    "policy adam log": ("policy", "adam", "log"),
    "vector adam": ("vector", "adam", "max"),
    "regression adam": ("regression", "adam", "max"),
    "reward adam": ("reward", "adam", "max"),
    "policy sgd": ("policy", "sgd", "max"),
}
DEEP_RUNS = tuple(RUNS)  # at the dataset's depth T: every run
MYOPIC_RUNS = ("policy adam", "policy adam density", "policy adam log")  # at depth 1 (a CPU-time budget)
MAX_EPOCHS, PATIENCE = 15, 3


def data_digest(path: Path) -> str:
    """The first 12 hex digits of a file's SHA-256: the key of what is trained on it, kept under build/."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:12]


def inference_ms(checkpoint: Path, beliefs: np.ndarray, repeats: int = 200) -> float:
    """Median time of one decision (all questions of one belief, one batched call), in ms."""
    from planning.learned.model import CNNVOI, load_checkpoint

    cnn = CNNVOI(load_checkpoint(checkpoint))
    times = []
    for i in range(repeats):
        started = time.perf_counter()
        cnn.scores(beliefs[i % len(beliefs)])
        times.append(time.perf_counter() - started)
    return 1000.0 * float(np.median(times))


def train_one(data_file: Path, depth: int, name: str, fraction: float, epochs: int | None) -> dict:
    """Train (or read back) one run; its validation and test figures, time and size."""
    from planning.learned.data import load_dataset
    from planning.learned.model import save_checkpoint
    from planning.learned.training import Trainer, TrainSettings

    formulation, optimiser, encoding = RUNS[name]
    key = f"{data_digest(data_file)}-d{depth}-{name.replace(' ', '-')}-f{fraction}-e{epochs}"
    figures_file, checkpoint = STUDY / f"{key}.json", STUDY / f"{key}.pt"
    if figures_file.is_file() and checkpoint.is_file():
        return json.loads(figures_file.read_text())
    dataset = load_dataset(data_file)
    settings = TrainSettings(
        formulation=formulation,
        depth=depth,
        optimiser=optimiser,
        encoding=encoding,
        fraction=fraction,
        max_epochs=epochs or MAX_EPOCHS,
        patience=PATIENCE,
    )
    trainer = Trainer(dataset, settings)
    summary = trainer.fit()
    test = trainer.test()
    model = trainer.model({**summary, "test": test}, str(data_file))
    STUDY.mkdir(parents=True, exist_ok=True)
    with checkpoint.open("wb") as f:
        save_checkpoint(f, model)
    figures = {
        "depth": depth,
        "run": name,
        "fraction": fraction,
        "train_beliefs": len(trainer.train_idx),
        "test_beliefs": len(trainer.test_idx),
        "epochs_run": summary["epochs_run"],
        "best_epoch": summary["epoch"],
        "train_s": round(summary["train_s"], 1),
        "validation": {k: round(summary[k], 4) for k in ("top1_agreement", "top3_agreement", "regret")},
        "test": {k: round(v, 4) for k, v in test.items() if k != "loss"},
        "test_seeds": model.metadata["test_seeds"],
        "cnn_ms": round(inference_ms(checkpoint, dataset.beliefs[trainer.test_idx]), 3),
        "checkpoint": str(checkpoint.relative_to(ROOT)),
        "checkpoint_mb": round(checkpoint.stat().st_size / 2**20, 2),
    }
    figures_file.write_text(json.dumps(figures))
    return figures


def plot(rows: list[dict], out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sim.outputs.plots import save_figure

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4))
    for depth in sorted({r["depth"] for r in rows}):
        for name in sorted({r["run"] for r in rows if r["depth"] == depth}):
            mine = sorted(
                (r for r in rows if r["depth"] == depth and r["run"] == name), key=lambda r: r["fraction"]
            )
            if len(mine) < 2:
                continue
            x = [r["fraction"] for r in mine]
            axes[0].plot(x, [r["test"]["top1_agreement"] for r in mine], "o-", label=f"T={depth} {name}")
            axes[1].plot(x, [r["test"]["regret"] for r in mine], "o-", label=f"T={depth} {name}")
    axes[0].axhline(0.9133, color="grey", ls="--", lw=1, label="the paper (T=1)")
    axes[0].set(xlabel="fraction of the training data", ylabel="top-1 agreement (test episodes)")
    axes[1].set(xlabel="fraction of the training data", ylabel="regret (test episodes)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, out, dpi=110)


def _quick_data() -> Path:
    from sim.dataset import main as make_dataset

    out = STUDY / "quick.npz"
    STUDY.mkdir(parents=True, exist_ok=True)
    args = ["--episodes", "8", "--steps", "20", "--depth", "2", "--workers", "1", "--quiet"]
    if make_dataset([*args, "--out", str(out)]) != 0:
        raise RuntimeError("the quick dataset could not be made")
    return out


def run(quick: bool = False, data: str | None = None, figure: Path | None = None) -> dict:
    if data is None and not quick:
        raise UsageError("the cnn study needs --data FILE.npz (python -m sim.dataset), or --quick")
    data_file = _quick_data() if quick else Path(data or "")
    from planning.learned.data import load_dataset

    deep = load_dataset(data_file).depth
    epochs = 1 if quick else None
    plan = {deep: DEEP_RUNS} if deep == 1 else {deep: DEEP_RUNS, 1: MYOPIC_RUNS}
    rows = [train_one(data_file, d, name, 1.0, epochs) for d, names in plan.items() for name in names]
    best: dict[int, str] = {}
    for d in plan:
        mine = [r for r in rows if r["depth"] == d]
        best[d] = min(mine, key=lambda r: r["validation"]["regret"])["run"]  # chosen on validation
    # the data-size study: each depth's best run on 0.4 .. 0.8 of the training and validation data
    rows += [train_one(data_file, d, best[d], f, epochs) for d in plan for f in FRACTIONS[:-1]]
    if figure is not None:
        plot(rows, figure)
    return {"data": str(data_file), "depths": sorted(plan), "best_on_validation": best, "runs": rows}
