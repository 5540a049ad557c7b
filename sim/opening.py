"""`python -m sim.opening`: build an opening book (planning/questions/opening.py) by closed-loop rollouts.

A search starts from the same place and belief on every seed, so its first questions can be chosen
offline by what the issue asks of a teacher: the capture step of the whole closed loop (cop, camera,
guard, filter, and the base rule after the book), on robber hypotheses drawn from the prior: the
episodes of a block of rollout seeds, kept apart from every table's (seeds below 1000 are refused).

The book grows one node at a time, breadth first: at a node (the answers heard so far: '' the first
question, '1' after a yes, '0' after a no) every candidate question (the base rule's best
`--candidates` on the node's belief, its own choice among them) is asked on every rollout seed
that reached the node, the book's earlier questions before it and the base rule after it, and the
candidate of the lowest mean capture step (episodes cut at `--steps` count as that many) becomes the
node's question; the seeds then part by their answer to it into the node's two children. A node that
fewer than `--min-seeds` seeds reach is left to the base rule. Every candidate's figures are kept in
the book (`built.nodes`), so a reader can see how close the choices were.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from estimation.queries import QuerySet
from planning.errors import ModelError
from planning.questions.interface import Decision, Scheduler
from planning.questions.opening import BASES, OpeningBook, OpeningScheduler, book_writer
from sim.environments.episode import Episode
from sim.environments.scenarios import scenario, scenario_names
from sim.environments.settings import MAX_STEPS, MOVES, QUESTION_SETS, STEPS_WHY, EpisodeSettings
from sim.sweeps.runner import Backend, add_backend_arguments, backend_from, episode, run_sweep
from sim.sweeps.stops import SWEEP_ERRORS, sweep_stopped
from world.cli import Parser, UsageError, check_seeds, error, note
from world.errors import SceneError
from world.files import OutputError, PendingFile
from world.stopping import command, interrupted_status, until_stopped

ROLLOUT_SEEDS_FROM = 1000  # the report, tuning and study seeds lie below (benchmarks/protocol.py)
MAX_DEPTH = 4  # questions the book asks at most (15 nodes)


@dataclass(frozen=True)
class Rollout:
    """One rollout episode: the book so far (`tree`, key -> question text), the base rule after it."""

    scene: str
    seed: int
    steps: int
    base: str
    questions: str
    moves: str
    tree: tuple[tuple[str, str], ...]


def settings_of(job: Rollout) -> EpisodeSettings:
    return EpisodeSettings(steps=job.steps, scheduler=job.base, questions=job.questions, moves=job.moves)


def book_of(job: Rollout) -> OpeningBook:
    return OpeningBook(job.scene, job.questions, job.moves, job.base, dict(job.tree))


def rollout(job: Rollout) -> dict:
    """The episode of `job`: its capture step and the answers heard to the book's questions."""
    env = episode(settings_of(job), job.scene)
    if not isinstance(env, Episode):
        raise SceneError(f"scene {job.scene!r} is not a search with a cop")
    own = env.scheduler
    book = OpeningScheduler(book_of(job), env.queries, own) if job.tree else None
    env.scheduler = book or own
    try:
        result = env.run(job.seed)
    finally:
        env.scheduler = own
    answers = [q.answer for q in result.questions[: max(1, len(job.tree))]]
    return {
        "seed": job.seed,
        "captured": result.captured,
        "capture_step": result.capture_step,
        "answers": "".join("1" if a else "0" if a is not None else "-" for a in answers),
    }


def censored_steps(rows: list[dict], steps: int) -> np.ndarray:
    """Each episode's capture step counted from 1, `steps` for an episode cut before its capture."""
    return np.array([r["capture_step"] + 1 if r["captured"] else steps for r in rows], dtype=np.float64)


class Scoring:
    """The base rule, keeping the scores of its first choice (the node's belief)."""

    def __init__(self, base: Scheduler) -> None:
        self.base = base
        self.scores: np.ndarray | None = None

    def reset(self, rng: np.random.Generator) -> None:
        self.scores = None
        self.base.reset(rng)

    def select(self, belief: np.ndarray) -> Decision | None:
        decision = self.base.select(belief)
        if self.scores is None and decision is not None and decision.scores is not None:
            self.scores = np.asarray(decision.scores, dtype=np.float64)
        return decision


def candidates_at(env: Episode, tree: dict[str, str], seed: int, count: int) -> list[int]:
    """The base rule's best `count` questions on the belief of the node that `seed`'s episode
    reaches once the book `tree` has asked its questions (its own choice first)."""
    own = env.scheduler
    scoring = Scoring(own)
    book = (
        OpeningBook(env.scenario.name, env.question_set, env.moves, env.scheduler_name, tree)
        if tree
        else None
    )
    env.scheduler = scoring if book is None else OpeningScheduler(book, env.queries, scoring)
    try:
        env.run(seed, stop=lambda: scoring.scores is not None)
    finally:
        env.scheduler = own
    if scoring.scores is None:
        raise ModelError(f"the base rule {env.scheduler_name} gave no scores to rank the candidates by")
    return distinct(np.argsort(-scoring.scores, kind="stable"), env.queries, count)


def distinct(order: np.ndarray, queries: QuerySet, count: int, most: float = 0.95) -> list[int]:
    """The first `count` questions of `order` whose yes-maps are not nearly the same as (or the
    opposite of) one taken before (|correlation| above `most`: 'outside the kitchen' after 'inside the
    kitchen' asks the same, the answer read the other way)."""
    maps = np.stack([np.asarray(q.p_yes, dtype=np.float64).ravel() for q in queries])
    maps -= maps.mean(axis=1, keepdims=True)
    norms = np.linalg.norm(maps, axis=1)
    taken: list[int] = []
    for i in (int(j) for j in order):
        if len(taken) == count:
            break
        if norms[i] == 0.0:
            continue
        if all(abs(maps[i] @ maps[j]) <= most * norms[i] * norms[j] for j in taken):
            taken.append(i)
    return taken


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="python -m sim.opening", description=__doc__)
    p.add_argument("--scene", default="fleming", help=f"scene name (known: {', '.join(scenario_names())})")
    p.add_argument(
        "--base",
        choices=BASES,
        default="localize",
        help="the rule after the book (default localize)",
    )
    p.add_argument(
        "--questions",
        choices=QUESTION_SETS,
        default="testbed",
        help="question set (default testbed)",
    )
    p.add_argument("--moves", choices=MOVES, default="swift", help="how the cop drives (default swift)")
    p.add_argument("--depth", type=int, default=2, help=f"questions the book asks, 1-{MAX_DEPTH} (default 2)")
    p.add_argument("--candidates", type=int, default=12, help="questions tried at a node (default 12)")
    p.add_argument("--seeds", type=int, default=200, help="rollout episodes (default 200)")
    p.add_argument(
        "--first-seed", type=int, default=40_000, help="first rollout seed, at least 1000 (default 40000)"
    )
    p.add_argument("--steps", type=int, default=200, help="steps a rollout runs at most (default 200)")
    p.add_argument("--min-seeds", type=int, default=30, help="seeds a node needs (default 30)")
    p.add_argument(
        "--results",
        type=Path,
        help="folder that keeps the finished rollouts, kept after the book is written (default: "
        "OUT.rollouts, removed then); a rerun skips the rollouts it holds",
    )
    p.add_argument("--out", type=Path, required=True, help="the book's JSON file")
    add_backend_arguments(p)
    return p


def check(args: argparse.Namespace) -> None:
    if not 1 <= args.depth <= MAX_DEPTH:
        raise UsageError(f"--depth must be between 1 and {MAX_DEPTH}, got {args.depth}")
    if args.candidates < 1:
        raise UsageError(f"--candidates must be at least 1, got {args.candidates}")
    if args.seeds < 1 or args.min_seeds < 1:
        raise UsageError("--seeds and --min-seeds must be at least 1")
    if args.min_seeds > args.seeds:
        raise UsageError(
            f"--min-seeds {args.min_seeds} is more than the {args.seeds} rollout seeds: the book would have "
            "no first question"
        )
    if args.first_seed < ROLLOUT_SEEDS_FROM:
        raise UsageError(
            f"--first-seed must be {ROLLOUT_SEEDS_FROM} or more: the report and tuning seeds lie below, "
            f"got {args.first_seed}"
        )
    check_seeds("--first-seed", args.first_seed, args.seeds)
    if not 1 <= args.steps <= MAX_STEPS:
        raise UsageError(f"--steps must be between 1 and {MAX_STEPS:,} ({STEPS_WHY}), got {args.steps}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    return until_stopped(parser.prog, lambda: _main(parser, argv), "no book written")


def _main(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    try:
        args = parser.parse_args(argv)
        args.argv = list(sys.argv[1:] if argv is None else argv)
        check(args)
        backend = backend_from(args)
        env = Episode(
            scenario(args.scene),
            EpisodeSettings(
                steps=args.steps, scheduler=args.base, questions=args.questions, moves=args.moves
            ),
        )
    except (UsageError, SceneError, ModelError, ValueError) as err:
        error(parser.prog, err)
        return 2
    try:
        out = PendingFile(args.out)  # an unusable --out fails now, not after the rollouts
    except OutputError as err:
        env.close()
        error(parser.prog, err)
        return 2
    try:
        return _build(parser.prog, args, env, backend, out)
    finally:
        out.discard()
        env.close()


def _try_node(
    prog: str,
    args: argparse.Namespace,
    env: Episode,
    backend: Backend,
    folder: Path,
    tree: dict,
    key: str,
    at: list[dict],
) -> tuple[dict, list[dict]]:
    """Every candidate at node `key` on the rollout seeds `at` that reached it: the node's record (its
    choice and every candidate's figures) and the chosen candidate's rollouts."""
    texts = env.queries.texts
    order = candidates_at(env, tree, at[0]["seed"], args.candidates)
    tried: list[tuple[float, int, int, list[dict]]] = []
    for index in order:
        trial = tuple(sorted({**tree, key: texts[index]}.items()))
        jobs = [
            Rollout(env.scenario.name, r["seed"], args.steps, args.base, args.questions, args.moves, trial)
            for r in at
        ]
        rows = run_sweep(rollout, jobs, backend, results=folder, settings={"book": "rollouts"})
        mean = float(censored_steps(rows, args.steps).mean())
        tried.append((mean, len(tried), index, rows))  # ties: the base rule's order
        if sys.stderr.isatty():  # progress for a person watching; a failure or a stop stays one line
            note(prog, f"node {key or 'first'}: {texts[index]!r} {mean:.2f} on {len(rows)} seeds")
    _, _, chosen, rows = min(tried)
    record = {
        "seeds": len(at),
        "chosen": texts[chosen],
        "base_choice": texts[order[0]],
        "candidates": [
            {
                "question": texts[i],
                "mean_capture_step": round(m, 3),
                "uncaught": sum(not r["captured"] for r in rs),
            }
            for m, _, i, rs in sorted(tried)
        ],
    }
    return record, rows


def _grow(
    prog: str, args: argparse.Namespace, env: Episode, backend: Backend, folder: Path
) -> tuple[dict[str, str], dict[str, dict]]:
    """The book's tree, node by node breadth first, and every node's record."""
    tree: dict[str, str] = {}
    nodes: dict[str, dict] = {}
    first = [{"seed": s} for s in range(args.first_seed, args.first_seed + args.seeds)]
    reached: dict[str, list[dict]] = {"": first}  # the rollouts that reached each node
    frontier = [""]
    while frontier:
        key = frontier.pop(0)
        at = reached.get(key, [])
        if len(at) < args.min_seeds:
            nodes[key] = {"seeds": len(at), "chosen": None, "why": f"fewer than {args.min_seeds} seeds"}
            continue
        nodes[key], rows = _try_node(prog, args, env, backend, folder, tree, key, at)
        tree[key] = nodes[key]["chosen"]
        if len(key) + 1 < args.depth:
            for answer in "10":  # the seeds part by their answer to the node's question
                reached[key + answer] = [r for r in rows if r["answers"][len(key) : len(key) + 1] == answer]
                frontier.append(key + answer)
    return tree, nodes


def recorded_command(argv: Sequence[str]) -> str:
    """The command line as the book records it: the options that define the book, with `--out` by its
    file name and without `--results` (where the rollouts were kept), so no path of the machine that
    built it travels with the book."""
    kept: list[str] = []
    words = iter(argv)
    for word in words:
        name, joined, value = word.partition("=")
        if name == "--results":
            if not joined:
                next(words, None)
            continue
        if name == "--out":
            path = value if joined else next(words, "")
            kept += ["--out", Path(path).name]
            continue
        kept.append(word)
    return " ".join(["python -m sim.opening", *kept])


def _build(prog: str, args: argparse.Namespace, env: Episode, backend: Backend, out: PendingFile) -> int:
    folder = args.results or args.out.with_name(args.out.name + ".rollouts")
    started = time.perf_counter()
    try:
        tree, nodes = _grow(prog, args, env, backend, folder)
        book = OpeningBook(
            env.scenario.name,
            args.questions,
            args.moves,
            args.base,
            tree,
            built={
                "command": recorded_command(args.argv),
                "rollout_seeds": [args.first_seed, args.first_seed + args.seeds - 1],
                "steps": args.steps,
                "minutes": round((time.perf_counter() - started) / 60, 1),
                "nodes": nodes,
            },
        )
        out.commit(book_writer(book))
    except SWEEP_ERRORS as err:
        return sweep_stopped(prog, err, folder)
    except OutputError as err:
        error(prog, f"{err}; finished rollouts are kept in {folder}")
        return 1
    except KeyboardInterrupt as err:
        note(prog, f"interrupted; {args.out} not written; finished rollouts are kept in {folder}")
        return interrupted_status(err)
    if args.results is None:
        shutil.rmtree(folder, ignore_errors=True)
    note(prog, f"wrote {out.path}: {len(tree)} questions, depth {book.depth}")
    return 0


if __name__ == "__main__":
    sys.exit(command(main))
