"""How well a question scorer picks questions against exact VOI, beside the cheap baselines' picks.

A decision is a belief with the exact VOI of every question. The figures are counted once per
distinct belief (every episode starts from the same prior; it is one decision, not one per seed).
The baselines score from the belief alone: `constant` (one fixed question: the one most often best
on the data it is fitted on), `most-mass` and `uncertain` (`planning.questions.baselines`).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence

import numpy as np

TIE_TOLERANCE = 1e-6  # relative: a pick within this of the best VOI is the best (ties count)
BASELINES = ("constant", "most-mass", "uncertain")


def choice_quality(scores: np.ndarray, exact: np.ndarray) -> dict[str, float | int]:
    """How well `scores` (B, n) pick questions, against exact VOI (B, n) of the same beliefs.

    `top1_agreement`: the pick's exact VOI equals the best (within TIE_TOLERANCE; ties count);
    `top3_agreement`: a best question is among the three highest scores; `regret`: mean of
    (best - VOI of the pick) / best over the decisions whose best VOI is positive; `within_1pct`: the
    pick's exact VOI is at least 0.99 of the best (at depth T > 1 the first questions' scores lie
    close together, since any first question can be followed by the best sequence's);
    `normalised_regret`: mean of (best - pick) / (best - worst) over the decisions whose VOI spread
    is positive (0 for the best question, 1 for the worst, whatever the scale of the belief's VOI);
    `mean_loss`: mean of best - VOI of the pick, in the labels' own units (nats, or seconds for
    decision VOI), every decision weighed by what is at stake on it."""
    scores, exact = np.asarray(scores, dtype=np.float64), np.asarray(exact, dtype=np.float64)
    best, worst = exact.max(axis=1), exact.min(axis=1)
    threshold = best - TIE_TOLERANCE * np.abs(best)
    pick = scores.argmax(axis=1)
    picked = exact[np.arange(len(exact)), pick]
    top3 = np.argsort(-scores, axis=1, kind="stable")[:, :3]
    in_top3 = (np.take_along_axis(exact, top3, axis=1) >= threshold[:, None]).any(axis=1)
    positive, spread = best > 0.0, best - worst
    regret = (best[positive] - picked[positive]) / best[positive]
    spread_ok = spread > 0.0
    normalised = (best[spread_ok] - picked[spread_ok]) / spread[spread_ok]
    some = len(exact) > 0
    return {
        "decisions": len(exact),
        "top1_agreement": float(np.mean(picked >= threshold)) if some else float("nan"),
        "top3_agreement": float(np.mean(in_top3)) if some else float("nan"),
        "within_1pct": float(np.mean(picked >= 0.99 * best)) if some else float("nan"),
        "regret": float(regret.mean()) if positive.any() else 0.0,
        "normalised_regret": float(normalised.mean()) if spread_ok.any() else 0.0,
        "mean_loss": float(np.mean(best - picked)) if some else float("nan"),
    }


def belief_key(belief: np.ndarray) -> str:
    """A digest of a belief's values (float64), equal for equal beliefs in any process."""
    b = np.ascontiguousarray(belief, dtype=np.float64)
    return hashlib.sha256(repr(b.shape).encode() + b.tobytes()).hexdigest()[:16]


def first_of_each(keys: Sequence[str]) -> np.ndarray:
    """Indices of the first decision on each distinct belief, in order."""
    seen: set[str] = set()
    keep = []
    for i, key in enumerate(keys):
        if key not in seen:
            seen.add(key)
            keep.append(i)
    return np.asarray(keep, dtype=np.int64)


def most_often_best(exact: np.ndarray) -> int:
    """The question that is best (ties count) on the most decisions; the lowest index of a tie."""
    exact = np.asarray(exact, dtype=np.float64)
    best = exact.max(axis=1, keepdims=True)
    return int(np.argmax((exact >= best - TIE_TOLERANCE * np.abs(best)).sum(axis=0)))


def constant_scores(n_decisions: int, n_questions: int, index: int) -> np.ndarray:
    """Scores that pick question `index` on every decision."""
    scores = np.zeros((n_decisions, n_questions))
    scores[:, index] = 1.0
    return scores


def baseline_board(
    exact: np.ndarray, baseline_scores: Mapping[str, np.ndarray], constant: int
) -> dict[str, dict[str, float]]:
    """`{name: {top1_agreement, regret, normalised_regret}}` for the constant question `constant` and
    each named score array (B, n) of `baseline_scores`."""
    n_decisions, n_questions = np.shape(exact)
    scored = {"constant": constant_scores(n_decisions, n_questions, constant), **baseline_scores}
    keys = ("top1_agreement", "regret", "normalised_regret")
    return {name: {k: choice_quality(s, exact)[k] for k in keys} for name, s in scored.items()}
