"""`python -m sim.experiments gridworld --json`: the paper's grid-world study, end to end.

1. Data (section 4): episodes of the grid world with each camera's false-alarm rate drawn from
   15 +/- 5 % per episode, driven in turn by exact VOI (4 steps ahead) and by random cameras; at every
   step the belief and the exact VOI of all six cameras, myopic and 4 steps ahead.
2. Policy and reward learning (section 5.1): the CNN trained on half of the episodes, early stopping
   on a quarter, best-camera accuracy against exact VOI on the last quarter (held out); the
   confusions between cameras; the same for 0.4, 0.6, 0.8 and 1.0 of the training and validation data.
3. The AMDP (section 5.2): an MDP over (MAP cell, entropy bin) learned from random-camera episodes
   under the scene's rates, solved by value iteration (discount 0.1).
4. Closed loop: 500-step runs with the CNN (policy and reward), AMDP, exact VOI and random
   schedulers on the scene's rates, the same seeds for each: mean entropy and MAP error with 95 %
   intervals over seeds, their course over time and the MAP error's distribution (PNG figures).

Everything is a pure function of the seeds. `--quick` is a smoke run of every stage at a small size.
Every stage's episodes go through the sweep runner: local workers (`--workers`) or Ray (`--ray`).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import shutil
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.environments.by_scenario import open_episode
from sim.environments.settings import EpisodeSettings
from sim.sweeps.runner import Backend, SweepError, add_backend_arguments, backend_from, episode, run_sweep
from world.cli import Parser, UsageError
from world.files import write_atomic, write_json_atomic

DEPTH = 4  # the paper's look-ahead: VOI 4 time steps ahead
FALSE_ALARM_RANGE = (0.10, 0.20)  # the data runs' false-alarm rates: 15 +/- 5 %
FRACTIONS = (0.4, 0.6, 0.8, 1.0)
# chosen on the validation episodes of the data (docs/RESULTS.md): 128 hidden units, soft policy labels
# (near-ties share the label), reward classes over [0, 1 nat] (the largest depth-4 VOI seen is 0.84)
HIDDEN = 128
LABEL_TEMPERATURE = 0.02
VOI_TOP = 1.0
DATA_SEEDS_FROM = 1000  # dataset episodes
AMDP_SEEDS_FROM = 2000  # AMDP exploration episodes
# closed-loop runs use seeds 0, 1, ...: never used for data or for the AMDP
SCHEDULERS = ("cnn_policy", "cnn_reward", "amdp", "exact", "random")
PAIRS = (("cnn_policy", "exact"), ("cnn_policy", "amdp"), ("cnn_reward", "amdp"), ("amdp", "random"))
COLOURS = {
    "cnn_policy": "tab:blue",
    "cnn_reward": "tab:cyan",
    "amdp": "tab:red",
    "exact": "black",
    "random": "0.6",
}
PAPER = {
    "policy_accuracy": "policy learning slightly better than reward learning (figure 'degrade')",
    "confusions": "most errors confuse camera 5 and camera 6",
    "degradation": "accuracy decreases slightly with less data; policy learning degrades less",
    "closed_loop": "the CNN's entropy and MAP error are lower than the AMDP's over 500 steps",
}


@dataclass(frozen=True)
class Sizes:
    """How big each stage is: the full study, or the quick smoke run."""

    data_episodes: int = 20
    data_steps: int = 500  # 20 x 500 = the paper's 10,000 time steps
    amdp_episodes: int = 200
    amdp_steps: int = 500
    loop_seeds: int = 40
    loop_steps: int = 500
    max_epochs: int = 40
    patience: int = 6


QUICK = Sizes(
    data_episodes=4,
    data_steps=40,
    amdp_episodes=3,
    amdp_steps=60,
    loop_seeds=2,
    loop_steps=30,
    max_epochs=2,
    patience=1,
)


# --- stage jobs (module level: they run in worker processes) ----------------------------------------------
@dataclass(frozen=True)
class DataJob:
    scene: str
    seed: int
    scheduler: str
    steps: int


def record_data(job: DataJob) -> dict[str, np.ndarray]:
    """One data episode: at each step, the belief and the exact VOI of every camera at depths 1 and 4,
    on this episode's drawn false-alarm rates."""
    from sim.dataset import record_labels

    settings = EpisodeSettings(
        steps=job.steps, scheduler=job.scheduler, voi_depth=DEPTH, false_alarm_range=FALSE_ALARM_RANGE
    )
    env = episode(settings, job.scene)
    env.reset(job.seed)  # draws the episode's false-alarm rates: the labels are exact on them
    labels = record_labels(env, DEPTH)
    return labels | {"false_alarm": np.asarray(getattr(env, "false_alarm", ()), dtype=np.float64)}


def record_transitions(job: DataJob) -> dict[str, np.ndarray]:
    """One AMDP exploration episode (random cameras, the scene's rates): the feature state of the belief
    each camera was chosen on, the camera, and the feature state after the step."""
    from planning.amdp import BeliefFeatures

    env = episode(EpisodeSettings(steps=job.steps, scheduler=job.scheduler), job.scene)
    features = BeliefFeatures(env.grid.size)
    env.reset(job.seed)
    states, actions = [features.state(env.observation().belief)], []
    while not env.done:
        decision = env.scheduler.select(env.observation().belief)
        assert decision is not None
        actions.append(decision.index)
        for _ in env.period(decision):
            pass
        states.append(features.state(env.observation().belief))
    s = np.asarray(states, dtype=np.int64)
    return {"states": s[:-1], "actions": np.asarray(actions, dtype=np.int64), "next": s[1:]}


@dataclass(frozen=True)
class LoopJob:
    scene: str
    seed: int
    name: str  # the row of the results: cnn_policy, cnn_reward, amdp, exact, random
    scheduler: str
    model: str | None
    steps: int


def closed_loop(job: LoopJob) -> dict[str, np.ndarray | float]:
    """One closed-loop run on the scene's rates: entropy and MAP error per step, and the scheduler's
    time per decision (ms)."""
    settings = EpisodeSettings(steps=job.steps, scheduler=job.scheduler, voi_depth=DEPTH, model=job.model)
    env = episode(settings, job.scene)
    env.reset(job.seed)
    spent = []
    while not env.done:
        belief = env.observation().belief
        started = time.perf_counter()
        decision = env.scheduler.select(belief)
        spent.append(time.perf_counter() - started)
        for _ in env.period(decision):
            pass
    result = env.result()
    return {
        "entropy": np.asarray(result.entropy),
        "map_error": np.asarray(result.map_error_m),
        "decision_ms": 1e3 * float(np.median(spent)),
    }


@dataclass(frozen=True)
class TrainJob:
    data: str
    formulation: str
    fraction: float
    max_epochs: int
    patience: int
    checkpoint: str | None  # where the model goes (the whole data's models only)


def train_model(job: TrainJob) -> dict:
    """Train one network on half of the episodes (early stopping on a quarter) and score it on the last
    quarter, with one torch thread: on a busy 2-core machine more threads wait on each other."""
    import torch

    from planning.training import Trainer, TrainSettings
    from planning.voi_data import load_dataset
    from planning.voimodel import save_checkpoint

    torch.set_num_threads(1)
    data = load_dataset(job.data)
    settings = TrainSettings(
        formulation=job.formulation,
        optimiser="adam",
        validation=0.25,
        test=0.25,
        fraction=job.fraction,
        max_epochs=job.max_epochs,
        patience=job.patience,
        hidden=HIDDEN,
        label_temperature=LABEL_TEMPERATURE if job.formulation == "policy" else 0.0,
        voi_top=VOI_TOP if job.formulation == "reward" else None,
        seed=0,
    )
    trainer = Trainer(data, settings)
    fitted = trainer.fit()
    test = trainer.test()
    summary = {
        "accuracy": test["top1_agreement"],
        "within_1pct": test["within_1pct"],
        "regret": test["regret"],
        "training_beliefs": len(trainer.train_idx),
        "epochs": fitted["epochs_run"],
    }
    if job.checkpoint is not None:
        model = trainer.model(fitted, Path(job.data).name)
        write_atomic(Path(job.checkpoint), functools.partial(save_checkpoint, model=model))
    scores = trainer.scores(trainer.test_idx)
    details = {
        "decisions": int(test["decisions"]),
        "accuracy": test["top1_agreement"],
        "top3": test["top3_agreement"],
        "within_1pct": test["within_1pct"],
        "regret": test["regret"],
        "confusions": confusions(scores, trainer.labels[trainer.test_idx]),
        "split_beliefs": {"train": len(trainer.train_idx), "validation": len(trainer.val_idx),
                          "test": len(trainer.test_idx)},
    }  # fmt: skip
    return {"summary": summary, "test": details}


# --- statistics --------------------------------------------------------------------------------------------
def interval(values: Sequence[float]) -> dict[str, float | list[float]]:
    """Mean and its 95 % t interval over independent runs (seeds)."""
    from scipy import stats

    x = np.asarray(values, dtype=np.float64)
    mean = float(x.mean())
    if len(x) < 2:
        return {"mean": mean, "ci95": [mean, mean], "n": len(x)}
    half = float(stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))
    return {"mean": mean, "ci95": [mean - half, mean + half], "n": len(x)}


def confusions(scores: np.ndarray, exact: np.ndarray) -> dict[str, object]:
    """Where the picks go wrong: counts of (best camera, picked camera) pairs over the wrong picks
    (cameras numbered from 1), and the share of them between cameras 5 and 6."""
    from planning.training import TIE_TOLERANCE

    best = exact.max(axis=1)
    pick = scores.argmax(axis=1)
    wrong = exact[np.arange(len(exact)), pick] < best - TIE_TOLERANCE * np.abs(best)
    pairs: dict[str, int] = {}
    for truth, picked in zip(exact[wrong].argmax(axis=1), pick[wrong], strict=True):
        key = f"{truth + 1}->{picked + 1}"
        pairs[key] = pairs.get(key, 0) + 1
    between = sum(n for k, n in pairs.items() if set(k.split("->")) == {"5", "6"})
    errors = int(wrong.sum())
    return {
        "errors": errors,
        "pairs": dict(sorted(pairs.items(), key=lambda kv: -kv[1])),
        "share_5_6": between / errors if errors else 0.0,
    }


def _save_figure(fig, path: Path) -> None:  # type: ignore[no-untyped-def]
    write_atomic(path, functools.partial(fig.savefig, format="png"))


# --- the study ---------------------------------------------------------------------------------------------
class Study:
    def __init__(
        self,
        scene: str,
        sizes: Sizes,
        work: Path,
        out: Path,
        backend: Backend,
        progress: bool,
        reuse: bool = True,
    ) -> None:
        self.scene, self.sizes, self.work, self.out = scene, sizes, work, out
        self.backend, self.progress, self.reuse = backend, progress, reuse
        self.timing: dict[str, float] = {}

    def _log(self, message: str) -> None:
        if self.progress:
            print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)

    def _run(self, job, jobs: Sequence, what: str) -> list:  # type: ignore[no-untyped-def]
        """The stage's jobs through the sweep runner (local workers or Ray), results in job order."""
        started = time.perf_counter()
        self._log(f"{what}: {len(jobs)} jobs")
        out = run_sweep(job, jobs, self.backend, progress=self.progress)
        self.timing[what] = round(time.perf_counter() - started, 1)
        return out

    def dataset(self):  # type: ignore[no-untyped-def]
        from estimation.patches import patch_maps
        from planning.voi_data import FORMAT, FORMAT_VERSION, DatasetError, VOIDataset, load_dataset
        from sim.dataset import assemble

        s = self.sizes
        drivers = ("exact", "random")
        jobs = [
            DataJob(self.scene, DATA_SEEDS_FROM + i, drivers[i % 2], s.data_steps)
            for i in range(s.data_episodes)
        ]
        path = self.work / "gridworld_data.npz"
        wanted = {"seeds": [jobs[0].seed, jobs[-1].seed], "steps": s.data_steps, "depth": DEPTH}
        if self.reuse and path.is_file():  # the same seeds, steps and depth give the same file
            try:
                data = load_dataset(path)
                if all(data.metadata.get(k) == v for k, v in wanted.items()):
                    self._log(f"reusing {path} (made for the same seeds, steps and depth)")
                    return data
            except DatasetError:
                pass
        records = self._run(record_data, jobs, "data")
        env = open_episode(self.scene, EpisodeSettings(steps=1, scheduler="random"))
        metadata = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "scene": env.scenario.name,
            "grid_shape": list(env.grid.shape),
            "questions": list(env.queries.texts),
            "depth": DEPTH,
            "question_period": env.question_period,
            "steps": s.data_steps,
            "seeds": [jobs[0].seed, jobs[-1].seed],
            "schedulers": list(drivers),
            "model": None,
            "false_alarm_range": list(FALSE_ALARM_RANGE),
            "false_alarms": [r["false_alarm"].tolist() for r in records],
        }
        maps = patch_maps(env.queries)
        env.close()
        data = assemble(jobs, records, metadata)  # type: ignore[arg-type]
        data = VOIDataset(
            beliefs=data.beliefs,
            voi_myopic=data.voi_myopic,
            voi_deep=data.voi_deep,
            episode=data.episode,
            step=data.step,
            scheduler=data.scheduler,
            metadata=metadata,
            question_maps=maps,
        )
        write_atomic(self.work / "gridworld_data.npz", data.write)
        return data

    def _checkpoint(self, formulation: str, fraction: float) -> str | None:
        return str(self.work / f"gridworld_{formulation}.pt") if fraction == 1.0 else None

    def learning(self, data) -> dict:  # type: ignore[no-untyped-def]
        """Policy and reward learning at every data fraction, one training per worker process."""
        data_file, s = str(self.work / "gridworld_data.npz"), self.sizes
        jobs = [
            TrainJob(
                data_file,
                formulation,
                fraction,
                s.max_epochs,
                s.patience,
                self._checkpoint(formulation, fraction),
            )
            for formulation in ("policy", "reward")
            for fraction in FRACTIONS
        ]
        started = time.perf_counter()
        trained = run_sweep(train_model, jobs, self.backend, progress=self.progress)
        self.timing["training"] = round(time.perf_counter() - started, 1)
        results: dict = {"degradation": {"policy": {}, "reward": {}}}
        for job, row in zip(jobs, trained, strict=True):
            results["degradation"][job.formulation][str(job.fraction)] = row["summary"]
            self._log(f"{job.formulation} {job.fraction}: held-out accuracy {row['summary']['accuracy']:.3f}")
            if job.fraction == 1.0:
                results[f"{job.formulation}_accuracy"] = row["summary"]["accuracy"]
                results[f"{job.formulation}_test"] = row["test"]
        return results

    def amdp(self) -> dict:
        from planning.amdp import BeliefFeatures, solve

        s = self.sizes
        jobs = [
            DataJob(self.scene, AMDP_SEEDS_FROM + i, "random", s.amdp_steps) for i in range(s.amdp_episodes)
        ]
        records = self._run(record_transitions, jobs, "amdp")
        started = time.perf_counter()
        env = open_episode(self.scene, EpisodeSettings(steps=1, scheduler="random"))
        features = BeliefFeatures(env.grid.size)
        n_actions = len(env.queries)
        env.close()
        policy = solve(
            np.concatenate([r["states"] for r in records]),
            np.concatenate([r["actions"] for r in records]),
            np.concatenate([r["next"] for r in records]),
            features,
            n_actions,
            metadata={"scene": self.scene, "seeds": [jobs[0].seed, jobs[-1].seed], "steps": s.amdp_steps},
        )
        write_atomic(self.work / "gridworld_amdp.npz", policy.write)
        self.timing["amdp_solve"] = round(time.perf_counter() - started, 1)
        meta = policy.metadata
        return {
            "feature_states": features.n_states,
            "transitions": meta["transitions"],
            "learned_states": meta["learned_states"],
            "value_iterations": meta["iterations"],
            "discount": meta["settings"]["discount"],
        }

    def closed_loop(self) -> dict:
        s = self.sizes
        rows = {
            "cnn_policy": ("cnn", str(self.work / "gridworld_policy.pt")),
            "cnn_reward": ("cnn", str(self.work / "gridworld_reward.pt")),
            "amdp": ("amdp", str(self.work / "gridworld_amdp.npz")),
            "exact": ("exact", None),
            "random": ("random", None),
        }
        jobs = [
            LoopJob(self.scene, seed, name, scheduler, model, s.loop_steps)
            for name, (scheduler, model) in rows.items()
            for seed in range(s.loop_seeds)
        ]
        runs = self._run(closed_loop, jobs, "closed loop")
        by_name: dict[str, list[dict]] = {name: [] for name in rows}
        for job, run in zip(jobs, runs, strict=True):
            by_name[job.name].append(run)
        self.curves = {
            name: {k: np.stack([r[k] for r in rs]) for k in ("entropy", "map_error")}
            for name, rs in by_name.items()
        }
        out = {}
        for name, rs in by_name.items():
            out[name] = {
                "mean_entropy": interval([float(np.mean(r["entropy"])) for r in rs]),
                "mean_map_error": interval([float(np.mean(r["map_error"])) for r in rs]),
                "decision_ms": float(np.median([r["decision_ms"] for r in rs])),
            }
        return out

    def paired(self) -> dict:
        """Scheduler against scheduler on the same seeds (the same target walk): the per-seed
        difference of the mean entropy and MAP error, its 95 % interval, and the difference relative
        to the second scheduler's mean."""
        out = {}
        for a, b in PAIRS:
            row = {}
            for key in ("entropy", "map_error"):
                first, second = self.curves[a][key].mean(axis=1), self.curves[b][key].mean(axis=1)
                diff = interval(first - second)
                row[key] = {"difference": diff, "relative": float((first - second).mean() / second.mean())}
                row[key]["wins"] = int((first < second).sum())  # seeds where the first is lower
            out[f"{a} - {b}"] = row
        return out

    def figures(self, results: dict) -> list[str]:
        """The PNG figures of the closed loop and of the data-size study; their file names."""
        import matplotlib

        matplotlib.use("Agg")
        self.out.mkdir(parents=True, exist_ok=True)
        return [*self._curves(), self._distribution(), self._degradation(results)]

    def _curves(self) -> list[str]:
        import matplotlib.pyplot as plt

        written = []
        for key, label, name in (
            ("entropy", "entropy (nats)", "gridworld_entropy.png"),
            ("map_error", "MAP error (m)", "gridworld_map_error.png"),
        ):
            fig, ax = plt.subplots(figsize=(7.5, 3.6), dpi=110)
            for scheduler, curves in self.curves.items():
                ax.plot(curves[key].mean(axis=0), color=COLOURS[scheduler], lw=1.0, label=scheduler)
            ax.set_xlabel("time step")
            ax.set_ylabel(f"{label}, mean over {self.sizes.loop_seeds} seeds")
            ax.legend(fontsize=8, ncol=5, loc="upper right")
            ax.grid(alpha=0.3)
            fig.tight_layout()
            _save_figure(fig, self.out / name)
            plt.close(fig)
            written.append(name)
        return written

    def _distribution(self) -> str:
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6.5, 3.6), dpi=110)
        edges = [0.25 * k for k in range(33)]
        for scheduler in ("cnn_policy", "amdp", "exact"):
            errors = self.curves[scheduler]["map_error"].ravel()
            ax.hist(errors, bins=edges, density=True, histtype="step", lw=1.5, color=COLOURS[scheduler],
                    label=scheduler)  # fmt: skip
        ax.set_xlabel("MAP error (m)")
        ax.set_ylabel("density over steps and seeds")
        ax.legend(fontsize=8)
        fig.tight_layout()
        name = "gridworld_map_error_distribution.png"
        _save_figure(fig, self.out / name)
        plt.close(fig)
        return name

    def _degradation(self, results: dict) -> str:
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
        _save_figure(fig, self.out / name)
        plt.close(fig)
        return name

    def run(self) -> dict:
        started = time.perf_counter()
        self.work.mkdir(parents=True, exist_ok=True)
        data = self.dataset()
        self._log(f"dataset: {len(data)} beliefs")
        results: dict = {"scene": self.scene, "depth": DEPTH, "sizes": self.sizes.__dict__.copy()}
        results |= self.learning(data)
        results["amdp"] = self.amdp()
        results["schedulers"] = self.closed_loop()
        results["paired"] = self.paired()
        s = results["schedulers"]
        results["cnn_ms"] = s["cnn_policy"]["decision_ms"]
        results["exact_ms"] = s["exact"]["decision_ms"]
        results["figures"] = self.figures(results)
        results["paper"] = PAPER
        self.timing["total"] = round(time.perf_counter() - started, 1)
        results["timing_s"] = self.timing
        return results


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="python -m sim.experiments", description=__doc__.split("\n\n")[0])
    p.add_argument("study", choices=("gridworld",), help="the study to run (the paper's grid world)")
    p.add_argument("--quick", action="store_true", help="a smoke run of every stage at a small size")
    p.add_argument("--json", action="store_true", help="print the results as one JSON object")
    add_backend_arguments(p)
    p.add_argument(
        "--work",
        type=Path,
        help="folder for the dataset, the models and the AMDP policy (default build/<study>)",
    )
    p.add_argument(
        "--out",
        type=Path,
        help="folder for the figures and results.json (default docs/<study>; quick: the work folder)",
    )
    p.add_argument(
        "--fresh", action="store_true", help="generate the dataset again even if the work folder holds one"
    )
    p.add_argument(
        "--ship", action="store_true", help="copy the trained policy CNN and AMDP policy to assets/models"
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        backend = backend_from(args)
        work = args.work or Path("build") / (args.study + ("_quick" if args.quick else ""))
        out = args.out or (work if args.quick else Path("docs") / args.study)
        for folder, flag in ((work, "--work"), (out, "--out")):
            if folder.exists() and not folder.is_dir():
                raise UsageError(f"{flag} {folder} exists and is not a folder")
    except UsageError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2
    sizes = QUICK if args.quick else Sizes()
    study = Study(args.study, sizes, work, out, backend, sys.stderr.isatty(), reuse=not args.fresh)
    try:
        results = study.run()
    except SweepError as err:
        print(f"{parser.prog}: error: {err}", file=sys.stderr)
        return 2
    write_json_atomic(out / "results.json", results)
    if args.ship:
        from sim.environments.scenarios import SCENARIOS

        scenario = SCENARIOS[args.study]
        shutil.copyfile(work / "gridworld_policy.pt", scenario.model_for(DEPTH))
        assert scenario.amdp is not None
        shutil.copyfile(work / "gridworld_amdp.npz", scenario.amdp)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
