"""`python -m sim.dataset`: closed-loop episodes that record, at every question time, the belief and
the exact VOI of every question at depth 1 and at depth T: the learned estimator's training data.

With `--labels decision` (a scene with a cop) each episode ends at the capture and every belief also
gets the decision VOI of every question (the seconds its answer is expected to save the cop's search,
planning/voi/decision.py) for the cop where it stands and at `--cop-samples` other places drawn from
its reachable goal cells, with the cop's reach at each: the data of the `cnn-decision` scheduler.
`--labels lookahead` gives the same data with the look-ahead teacher's values instead
(planning/voi/lookahead.py: decision VOI two questions deep, about 1.6 s a belief)."""

from __future__ import annotations

import argparse
import os
import shutil
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from planning.errors import ModelError
from planning.learned.data import (
    FORMAT,
    FORMAT_VERSION,
    DatasetError,
    VOIDataset,
    combine,
    load_dataset,
    select_questions,
)
from planning.registry import SCHEDULERS, registered, spec
from sim.environments.by_scenario import Environment, exact_voi
from sim.environments.episode import Episode, network_question_set
from sim.environments.scenarios import scenario, scenario_names
from sim.environments.settings import (
    MAX_STEPS,
    MAX_VOI_DEPTH,
    MOVES,
    QUESTION_SETS,
    STEPS_WHY,
    EpisodeSettings,
)
from sim.sweeps.runner import (
    Backend,
    add_backend_arguments,
    backend_from,
    episode,
    run_sweep,
)
from sim.sweeps.stops import SWEEP_ERRORS, sweep_stopped
from world.cli import Parser, UsageError, check_seeds, error, note
from world.errors import SceneError
from world.files import OutputError, PendingFile, is_folder, part_path
from world.stopping import command, interrupted_status, until_stopped

DECISION_LABELS = ("decision", "lookahead")  # labels of the seconds an answer saves the cop's search
DEFAULT_SCHEDULERS = ("exact", "random", "none")  # asking and not asking shape the beliefs differently
MAX_EPISODES = 100_000  # a sweep's jobs are listed up front
TRAINING_SEEDS_FROM = 1000  # evaluation uses seeds below this (python -m sim.run and the benchmarks: 0..)


@dataclass(frozen=True)
class Job:
    """One episode of the dataset: its scenario, seed, scheduler and settings."""

    scene: str
    seed: int
    scheduler: str
    steps: int
    depth: int
    model: str | None = None  # the cnn scheduler's checkpoint, when it drives
    drive_depth: int = 1  # the depth the driving scheduler runs at (the model's, for cnn)
    labels: str = (
        "entropy"  # "decision" / "lookahead": also the decision VOI (of that depth), until the capture
    )
    cop_samples: int = 0  # decision labels: other places of the cop drawn per belief
    questions: str | None = None  # the scene's question set (--questions); None: the scenario's
    moves: str | None = None  # how the cop drives (--moves); None: the scenario's


def drive_settings(job: Job) -> EpisodeSettings:
    """How the episode is driven: exact VOI at depth 1 (cheap; the labels are exact at both depths
    whoever drives), the cnn scheduler at its model's depth, random and none as they are."""
    return EpisodeSettings(
        steps=job.steps,
        scheduler=job.scheduler,
        voi_depth=job.drive_depth if spec(job.scheduler).horizon and spec(job.scheduler).checkpoint else 1,
        model=job.model,
        continue_after_capture=job.labels not in DECISION_LABELS,  # after the capture nothing is decided
        questions=job.questions,
        moves=job.moves,
    )


def record_episode(job: Job) -> dict[str, np.ndarray]:
    """Run one episode; at each question time, the belief and both VOI labels of every question.
    The episode goes on after the capture, so every episode gives steps / n_q beliefs."""
    env = episode(drive_settings(job), job.scene)
    env.reset(job.seed)
    if job.labels in DECISION_LABELS:
        rng = np.random.default_rng([job.seed, 7])
        return record_decision_labels(env, job.depth, job.cop_samples, rng, job.labels)
    return record_labels(env, job.depth)


def decision_teacher(
    env: Environment, labels: str
) -> Callable[[np.ndarray, tuple[float, float]], np.ndarray]:
    """The decision labels of a belief for the cop at a place: the depth-1 decision VOI (`decision`)
    or the look-ahead teacher's (`lookahead`; the driving scheduler's own values where it is the
    teacher and the place is the cop's, so that they are computed once)."""
    from planning.voi.lookahead import Lookahead, LookaheadScheduler
    from planning.voi.tour import SearchTour, tour_values

    context = env.search_context  # type: ignore[union-attr]
    tour = SearchTour(context)
    if labels == "decision":
        return lambda belief, xy: np.maximum(tour_values(belief, env.queries.p_yes, tour, xy), 0.0)
    teacher = Lookahead(env.queries, tour)

    def lookahead(belief: np.ndarray, xy: tuple[float, float]) -> np.ndarray:
        driver = env.scheduler
        if isinstance(driver, LookaheadScheduler) and xy == tuple(context.cop_pose()[:2]):
            return np.maximum(driver.values(belief), 0.0)
        return np.maximum(teacher.values(belief, xy), 0.0)

    return lookahead


def record_decision_labels(
    env: Environment, depth: int, cop_samples: int, rng: np.random.Generator, labels: str = "decision"
) -> dict[str, np.ndarray]:
    """`record_labels` until the capture, each belief with its decision labels (`decision_teacher`)
    of every question and the cop's reach, where the cop stands (pose sample 0) and at `cop_samples`
    reachable goal cells drawn by `rng` (samples 1..k; the belief and entropy labels repeated)."""
    context = env.search_context  # type: ignore[union-attr]
    teacher = decision_teacher(env, labels)
    rows: dict[str, list] = {k: [] for k in ("beliefs", "voi_myopic", "voi_deep", "step")}
    rows |= {"voi_decision": [], "cop_maps": [], "cop_xy": [], "pose_sample": []}
    grid = context.grid
    for belief, voi1, voi_t in question_times(env, depth):
        x, y, _ = context.cop_pose()
        here = (x, y)
        reach = context.chooser.reach(here)
        cells = np.flatnonzero(reach > 0.0)
        places = [here] + [
            grid.centre_of(*divmod(int(c), grid.shape[1])) for c in rng.choice(cells, size=cop_samples)
        ]
        for k, xy in enumerate(places):
            rows["beliefs"].append(belief.astype(np.float32))
            rows["voi_myopic"].append(voi1)
            rows["voi_deep"].append(voi_t)
            rows["step"].append(env.step_index)
            rows["voi_decision"].append(teacher(belief, xy))
            rows["cop_maps"].append((reach if k == 0 else context.chooser.reach(xy)).astype(np.float16))
            rows["cop_xy"].append(xy)
            rows["pose_sample"].append(k)
    types: dict[str, type] = {
        "beliefs": np.float32,
        "voi_myopic": np.float32,
        "voi_deep": np.float32,
        "step": np.int32,
    }
    types |= {
        "voi_decision": np.float32,
        "cop_maps": np.float16,
        "cop_xy": np.float32,
        "pose_sample": np.int8,
    }
    return {k: np.asarray(v, dtype=types[k]) for k, v in rows.items()}  # step 0 is always a question time


def question_times(env: Environment, depth: int) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The rest of a reset episode driven by its own scheduler: at each question time, the belief and
    the exact VOI of every question at depth 1 and at `depth` (on the episode's own question set);
    the episode runs on to the next question time once the caller has taken them."""
    myopic, deep = exact_voi(env, 1), exact_voi(env, depth)
    while not env.done:
        belief = env.observation().belief
        voi1 = myopic(belief).per_question
        yield belief, voi1, deep(belief).per_question if depth > 1 else voi1
        for _ in env.period(env.scheduler.select(belief)):
            pass


def record_labels(env: Environment, depth: int) -> dict[str, np.ndarray]:
    """The beliefs and VOI labels of every question time (`question_times`), with their steps."""
    beliefs, voi1, voi_t, steps = [], [], [], []
    for belief, myopic, deep in question_times(env, depth):
        beliefs.append(belief.astype(np.float32))
        voi1.append(myopic)
        voi_t.append(deep)
        steps.append(env.step_index)
    return {
        "beliefs": np.stack(beliefs),
        "voi_myopic": np.stack(voi1).astype(np.float32),
        "voi_deep": np.stack(voi_t).astype(np.float32),
        "step": np.asarray(steps, dtype=np.int32),
    }


def generate(
    jobs: Sequence[Job],
    backend: Backend,
    progress: bool,
    results: Path | None = None,
    settings: dict | None = None,
) -> list[dict[str, np.ndarray]]:
    """Every job's records, in job order, from the backend; each finished episode kept in `results`."""
    return run_sweep(record_episode, jobs, backend, results=results, settings=settings, progress=progress)


def assemble(
    jobs: Sequence[Job],
    records: Sequence[dict[str, np.ndarray]],
    metadata: dict,
    question_maps: np.ndarray | None = None,
) -> VOIDataset:
    """One dataset from the episodes' records (episode index and scheduler index per belief), with
    each question's likelihood map where the questions are too many for the reward network's node
    strip (it takes them as its action maps)."""
    schedulers = list(metadata["schedulers"])
    counts = [len(r["beliefs"]) for r in records]
    decision = {
        name: np.concatenate([r[name] for r in records])
        for name in ("voi_decision", "cop_maps", "cop_xy", "pose_sample")
        if all(name in r for r in records)
    }
    return VOIDataset(
        beliefs=np.concatenate([r["beliefs"] for r in records]),
        voi_myopic=np.concatenate([r["voi_myopic"] for r in records]),
        voi_deep=np.concatenate([r["voi_deep"] for r in records]),
        episode=np.repeat(np.arange(len(jobs), dtype=np.int32), counts),
        step=np.concatenate([r["step"] for r in records]),
        scheduler=np.repeat(np.array([schedulers.index(j.scheduler) for j in jobs], dtype=np.int8), counts),
        metadata=metadata,
        question_maps=question_maps,
        **decision,
    )


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="python -m sim.dataset", description=__doc__)
    p.add_argument("--scene", default="fleming", help=f"scene name (known: {', '.join(scenario_names())})")
    p.add_argument("--episodes", type=int, default=100, help="episodes (default 100, the paper's)")
    p.add_argument("--steps", type=int, default=400, help="decision steps per episode (default 400)")
    p.add_argument(
        "--depth",
        type=int,
        default=3,
        help="depth T of the deep labels, 1 up to the scene's limit (Fleming 3; default 3)",
    )
    p.add_argument("--seed", type=int, default=TRAINING_SEEDS_FROM, help="first episode seed (default 1000)")
    p.add_argument(
        "--schedulers",
        default=",".join(DEFAULT_SCHEDULERS),
        help="comma-separated schedulers that drive the episodes, in turn (default exact,random,none)",
    )
    p.add_argument(
        "--questions",
        choices=QUESTION_SETS,
        help="the scene's question set the labels are of: paper (the 16) or testbed (the 68) "
        "(default: the scene's, testbed in fleming)",
    )
    p.add_argument(
        "--model", type=Path, help="checkpoint for the cnn scheduler among --schedulers (dataset aggregation)"
    )
    p.add_argument(
        "--labels",
        choices=("entropy", *DECISION_LABELS),
        default="entropy",
        help="entropy: the exact VOI labels only, episodes going on after the capture (default); "
        "decision: also the decision VOI and the cop's reach, each episode until its capture; "
        "lookahead: the same with the look-ahead teacher's values (about 1.6 s a belief)",
    )
    p.add_argument("--moves", choices=tuple(MOVES), help="how the cop drives (default: the scene's)")
    p.add_argument(
        "--cop-samples",
        type=int,
        default=0,
        help="--labels decision: other places of the cop drawn per belief (default 0)",
    )
    p.add_argument(
        "--from",
        dest="sources",
        type=Path,
        nargs="+",
        metavar="FILE",
        help="run no episodes: write the depth-1 labels of the --questions set from these dataset "
        "files of a larger set (the paper's 16 from the testbed's 68)",
    )
    add_backend_arguments(p)
    p.add_argument("--out", type=Path, required=True, help="the dataset file to write (.npz)")
    p.add_argument(
        "--results",
        type=Path,
        help="keep each finished episode in this folder, and keep the folder (default: OUT.episodes/, "
        "removed once the dataset is written); a rerun resumes from it",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    return p


def jobs_from(args: argparse.Namespace) -> tuple[list[Job], tuple[str, ...]]:
    names = tuple(n.strip() for n in args.schedulers.split(",") if n.strip())
    unknown = [n for n in names if n not in SCHEDULERS]
    if not names or unknown:
        raise UsageError(
            f"--schedulers: unknown {', '.join(unknown) or '(none given)'}; "
            f"known: {', '.join(sorted(SCHEDULERS))}"
        )
    for flag, value, low in (("--episodes", args.episodes, 1), ("--steps", args.steps, 1)):
        if value < low:
            raise UsageError(f"{flag} must be at least {low}, got {value}")
    if args.episodes > MAX_EPISODES:
        raise UsageError(f"--episodes must be at most {MAX_EPISODES:,}, got {args.episodes}")
    if args.steps > MAX_STEPS:
        raise UsageError(f"--steps must be at most {MAX_STEPS:,} ({STEPS_WHY}), got {args.steps}")
    limit = min(MAX_VOI_DEPTH, scenario(args.scene).max_horizon)  # the scene's own limit (Fleming: 3)
    if not 1 <= args.depth <= limit:
        raise UsageError(f"--depth must be between 1 and {limit} for scene {args.scene}, got {args.depth}")
    check_seeds("--seed", args.seed, args.episodes)
    check_out(args)
    if not 0 <= args.cop_samples <= 64:
        raise UsageError(f"--cop-samples must be between 0 and 64, got {args.cop_samples}")
    if args.cop_samples and args.labels not in DECISION_LABELS:
        raise UsageError("--cop-samples goes with --labels decision or lookahead")
    networks = [n for n in names if spec(n).checkpoint == "network"]
    if bool(networks) != (args.model is not None) or len(networks) > 1:
        raise UsageError(
            "--model goes with one network scheduler in --schedulers "
            f"({' or '.join(registered(checkpoint='network'))}), and it needs one"
        )
    model, drive_depth, questions = None, 1, args.questions
    if args.model is not None:
        from planning.learned.model import load_checkpoint

        model, drive_depth = str(args.model), load_checkpoint(args.model).config.depth  # read once
        if questions is None:  # the set the checkpoint was trained on, as sim.run takes it
            questions = network_question_set(scenario(args.scene).load().layout, model)
    seeds = range(args.seed, args.seed + args.episodes)
    return [
        Job(
            args.scene,
            s,
            names[i % len(names)],
            args.steps,
            args.depth,
            model,
            drive_depth,
            args.labels,
            args.cop_samples,
            questions,
            args.moves,
        )
        for i, s in enumerate(seeds)
    ], names


def check_out(args: argparse.Namespace) -> None:
    """UsageError for an --out that is no .npz file in an existing folder, or one path with --results."""
    if args.out.suffix != ".npz" or not is_folder(args.out.parent):
        raise UsageError(f"--out {args.out} must be an .npz file in an existing folder")
    if args.results is not None:
        out, results = (Path(os.path.abspath(p)) for p in (args.out, args.results))
        if results in (out, part_path(out)) or results in out.parents:
            raise UsageError(f"--out {args.out} and the --results folder {args.results} are one path")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    return until_stopped(parser.prog, lambda: _main(parser, argv), "no dataset written")


def _main(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    try:
        args = parser.parse_args(argv)
        if args.sources is not None:
            return select(parser.prog, args)
        jobs, names = jobs_from(args)
        backend = backend_from(args)
        env = Episode(
            scenario(args.scene), EpisodeSettings(steps=1, scheduler="none", questions=jobs[0].questions)
        )
        if args.model is not None:
            network = next(n for n in names if spec(n).checkpoint == "network")
            Episode(scenario(args.scene), drive_settings(replace(jobs[0], scheduler=network))).close()
    except (UsageError, SceneError, ModelError) as err:
        error(parser.prog, err)
        return 2
    try:
        out = PendingFile(args.out)  # an unusable --out fails now, not after the whole sweep
    except OutputError as err:
        env.close()
        error(parser.prog, err)
        return 2
    try:
        return _generate(parser.prog, args, jobs, names, env, backend, out)
    finally:
        out.discard()  # nothing, once the dataset is written


def _generate(
    prog: str,
    args: argparse.Namespace,
    jobs: list[Job],
    names: tuple[str, ...],
    env: Environment,
    backend: Backend,
    out: PendingFile,
) -> int:
    """Run the sweep and write the dataset into `out`; the command's exit status."""
    metadata = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "scene": env.scenario.name,
        "grid_shape": list(env.grid.shape),
        "questions": list(env.queries.texts),
        "depth": args.depth,
        "question_period": env.question_period,
        "steps": args.steps,
        "seeds": [args.seed, args.seed + args.episodes - 1],
        "schedulers": list(names),
        "model": None if args.model is None else str(args.model),
        "labels": args.labels,
        "cop_samples": args.cop_samples,
        "moves": args.moves,
    }
    maps = question_maps(env)
    env.close()
    folder = args.results or args.out.with_name(args.out.name + ".episodes")
    progress = not args.quiet and sys.stderr.isatty()
    try:
        dataset = make(jobs, metadata, backend, folder, progress, maps)
        out.commit(dataset.write)
    except SWEEP_ERRORS as err:
        return sweep_stopped(prog, err, folder)
    except (OutputError, DatasetError) as err:
        error(prog, f"{err}; finished episodes are kept in {folder}")
        return 1
    except KeyboardInterrupt as err:
        note(prog, f"interrupted; {args.out} not written; finished episodes are kept in {folder}")
        return interrupted_status(err)
    if args.results is None:
        shutil.rmtree(folder, ignore_errors=True)
    if not args.quiet:
        seeds = metadata["seeds"]
        print(f"{args.out}: {len(dataset)} beliefs, {len(jobs)} episodes (seeds {seeds}), depth {args.depth}")
    return 0


def select(prog: str, args: argparse.Namespace) -> int:
    """`--from`: the named question set's labels from existing dataset files (select_questions),
    with the action maps that set needs; the command's exit status."""
    try:
        if args.questions is None:
            raise UsageError("--from needs --questions, the set to write")
        if args.out.suffix != ".npz" or not is_folder(args.out.parent):
            raise UsageError(f"--out {args.out} must be an .npz file in an existing folder")
        names = [str(p) for p in args.sources]
        data = combine([load_dataset(p) for p in args.sources], names)
        env = Episode(
            scenario(data.metadata["scene"]),
            EpisodeSettings(steps=1, scheduler="none", questions=args.questions),
        )
        try:
            data.check_fits(env.scenario.name, env.grid.shape, tuple(data.metadata["questions"]))
            maps = question_maps(env)
            selected = select_questions(data, env.queries.texts, maps)
        finally:
            env.close()
        out = PendingFile(args.out)
    except (UsageError, SceneError, DatasetError, OutputError) as err:
        error(prog, err)
        return 2
    try:
        out.commit(selected.write)
    except OutputError as err:
        error(prog, err)
        return 1
    finally:
        out.discard()
    if not args.quiet:
        print(
            f"{args.out}: {len(selected)} beliefs, {len(selected.metadata['questions'])} questions, depth 1"
        )
    return 0


def question_maps(env: Environment) -> np.ndarray | None:
    """Each question's P(yes | cell) map, (n, rows, cols), when the questions do not fit the reward
    network's strip of question nodes (the testbed's 68): its action maps; else None."""
    from planning.learned.network import nodes_fit  # torch: on demand

    if nodes_fit(len(env.queries), env.grid.shape[1]):
        return None
    return np.asarray(env.queries.p_yes, dtype=np.float32)


def make(
    jobs: Sequence[Job],
    metadata: dict,
    backend: Backend,
    folder: Path,
    progress: bool,
    question_maps: np.ndarray | None = None,
) -> VOIDataset:
    """The dataset of `jobs`, each finished episode kept in `folder` (a rerun resumes from it)."""
    settings = {"command": "sim.dataset", **{k: v for k, v in metadata.items() if k != "seeds"}}
    return assemble(jobs, generate(jobs, backend, progress, folder, settings), metadata, question_maps)


if __name__ == "__main__":
    sys.exit(command(main))
