"""Where an answer moves the belief: the bits it moves, the bits it was expected to carry, and the belief it
brings near the robber, for each row's questions.

Each answer's own update is measured alone: the prior is the belief the scheduler chose on, the posterior
that belief times the answer's likelihood (the filter's model of the guard), normalised. Per answer:

- `bits`: KL(posterior || prior) in bits, how far the answer moved the belief;
- `expected_bits`: the mutual information of the question's answer and the robber's cell under the prior,
  what a scheduler that reads only the belief can expect an answer to carry (at most 1 bit);
- `near_gain`: the posterior's mass within `NEAR_M` of the robber's true position less the prior's, how
  much belief the answer brought to where the robber is.

A rule that reads only the belief cannot choose its question by where the robber is; the clairvoyant
reference can. Run on the report seeds: it explains the search table, it chooses nothing.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from benchmarks.protocol import REPORT, seeds_in
from benchmarks.search import parse_schedulers, row_settings
from planning.questions.interface import Decision, Scheduler
from sim.environments.task import StepRecord
from sim.sweeps.runner import Backend, episode, run_sweep
from sim.sweeps.statistics import bootstrap_interval, steps_to_capture

ROWS = ("clairvoyant", "decision 68", "localize 68", "uncertain 68")
SEEDS = 40  # the first of the report seeds
STEPS = 400
NEAR_M = 1.5  # m around the robber: the clairvoyant's radius


@dataclass(frozen=True)
class AnswerJob:
    """One episode of a row."""

    row: str
    seed: int


def binary_entropy_bits(p: np.ndarray) -> np.ndarray:
    """H(p) in bits, elementwise (0 at p = 0 and p = 1)."""
    q = np.clip(np.asarray(p, dtype=np.float64), 1e-15, 1.0 - 1e-15)
    return -(q * np.log2(q) + (1.0 - q) * np.log2(1.0 - q))


def answer_figures(prior: np.ndarray, p_yes: np.ndarray, answer: bool, near: np.ndarray) -> dict:
    """The figures of the module docstring for one answer: `prior` the belief the question was chosen
    on, `p_yes` the question's P(yes | cell), `near` the cells within NEAR_M of the robber."""
    b = np.asarray(prior, dtype=np.float64)
    b = b / b.sum()
    likelihood = p_yes if answer else 1.0 - p_yes
    posterior = b * likelihood
    posterior = posterior / posterior.sum()
    moved = posterior > 0.0
    bits = float((posterior[moved] * np.log2(posterior[moved] / b[moved])).sum())
    expected = float(binary_entropy_bits((b * p_yes).sum()) - (b * binary_entropy_bits(p_yes)).sum())
    return {
        "bits": bits,
        "expected_bits": expected,
        "near_gain": float(posterior[near].sum() - b[near].sum()),
    }


class Recording:
    """The scheduler, keeping the belief and the decision of its last choice."""

    def __init__(self, inner: Scheduler) -> None:
        self.inner = inner
        self.last: tuple[np.ndarray, Decision] | None = None

    def reset(self, rng: np.random.Generator) -> None:
        self.inner.reset(rng)
        self.last = None

    def select(self, belief: np.ndarray) -> Decision | None:
        decision = self.inner.select(belief)
        self.last = None if decision is None else (np.array(belief, dtype=np.float64), decision)
        return decision


def _episode(job: AnswerJob) -> dict:
    env = episode(row_settings(job.row, STEPS))
    inner = env.scheduler
    env.scheduler = recording = Recording(inner)
    centres = env.grid.centres()
    answers: list[dict] = []

    def on_step(record: StepRecord) -> None:
        asked = record.question
        if asked is None or asked.answer is None or recording.last is None:
            return
        prior, decision = recording.last
        x, y = record.robber_pose[0], record.robber_pose[1]
        near = np.hypot(centres[..., 0] - x, centres[..., 1] - y) <= NEAR_M
        answers.append(answer_figures(prior, env.queries.p_yes[decision.index], asked.answer, near))

    try:
        result = env.run(job.seed, on_step=on_step)
    finally:
        env.scheduler = inner
    return {
        "row": job.row,
        "seed": job.seed,
        "steps_to_capture": steps_to_capture(vars(result)),
        "answers": answers,
    }


def summary(rows: list[dict], row: str) -> dict:
    """One row's answers pooled over its episodes: the mean of each figure (the near gain with its
    bootstrap interval), the share of answers that brought belief nearer the robber, and the mean
    capture step (counted from 1; episodes without a capture left out and counted)."""
    mine = [r for r in rows if r["row"] == row]
    answers = [a for r in mine for a in r["answers"]]
    caught = [r["steps_to_capture"] for r in mine if r["steps_to_capture"] is not None]
    gains = [a["near_gain"] for a in answers]
    interval = bootstrap_interval(gains, np.mean) if gains else None
    return {
        "episodes": len(mine),
        "uncaught": len(mine) - len(caught),
        "mean_capture_step": round(float(np.mean(caught)), 2) if caught else None,
        "answers": len(answers),
        "mean_bits": round(float(np.mean([a["bits"] for a in answers])), 3) if answers else None,
        "mean_expected_bits": round(float(np.mean([a["expected_bits"] for a in answers])), 3)
        if answers
        else None,
        "mean_near_gain": round(float(np.mean(gains)), 4) if gains else None,
        "near_gain_ci95": None if interval is None else [round(v, 4) for v in interval],
        "share_nearer": round(float(np.mean([g > 0.0 for g in gains])), 3) if gains else None,
    }


def run(
    quick: bool = False,
    seeds: int | None = None,
    schedulers: str | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
) -> dict:
    """The first `seeds` report seeds (default 40) per row (`schedulers`: rows of the search table that
    ask one question a period; default ROWS)."""
    names = parse_schedulers(schedulers or ",".join(ROWS))
    block = seeds_in(REPORT, seeds or (2 if quick else SEEDS), "report")
    jobs = [AnswerJob(n, s) for s in block for n in names]
    rows = run_sweep(
        _episode, jobs, backend, results=results, settings={"benchmark": "answers", "steps": STEPS}
    )
    return {
        "seeds": [block.start, block.stop - 1],
        "steps": STEPS,
        "near_m": NEAR_M,
        "rows": {n: summary(rows, n) for n in names},
    }
