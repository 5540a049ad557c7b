"""Decision time of exact VOI and of the CNN as the question set grows: n in {16, 32, 68} questions
(the paper's 16, a documented 32 of the testbed's, the testbed's 68), depth T in {1, 2, 3}; peak
memory; the break-even point; and with `--figure docs/scaling.png` the figure docs/voi_scaling.md shows.

Exact: the batched kernel (planning.voi.batched, depth 3 pruned, the exact scheduler's at more than
16 questions) and planning.voi.exact's (the 16-question scheduler's); a cell that would take more than
LIMIT_S is estimated from a measured sample and marked so. CNN: the paper's reward formulation with
one action map per question (the question's own likelihood map, a `sensor` map: it takes any
number of questions without a new output layer) and the policy formulation (one output per
question); their time does not depend on T (the network is the same, only its labels differ), so one
measurement per n stands for every T. The networks are untrained (seeded weights): time does not
depend on the weights. Times are CPU milliseconds of this process (single-threaded: a quiet machine's
wall time; `exact_wall_ms` keeps the wall time of the batched kernel beside them).
"""

from __future__ import annotations

import math
from functools import partial
from itertools import pairwise
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only
import matplotlib.pyplot as plt
import torch
from matplotlib.ticker import NullFormatter

from benchmarks._voi_kernels import (
    N_Q,
    Decision,
    fleming_decision,
    peak_rss_delta_mb,
    reference_depth3_ms_estimated,
    timed,
)
from planning.learned.model import CNNVOI, TrainedModel
from planning.learned.network import NetConfig, VOINet
from planning.voi.batched import BatchedVOI
from planning.voi.exact import ExactVOI
from sim.outputs.plots import save_figure

SIZES = (16, 32, 68)
DEPTHS = (1, 2, 3)
LIMIT_S = 60.0


def _decision(n: int) -> Decision:
    return fleming_decision("paper") if n == 16 else fleming_decision("testbed", n)


def _exact_cells(d: Decision, n: int, quick: bool) -> dict:
    out: dict[str, object] = {}
    for depth in DEPTHS:
        key = f"n{n}_T{depth}"
        kernel = BatchedVOI.for_motion(d.queries, d.motion, N_Q, depth)
        repeats = 1 if quick or depth == 3 else 3
        out[f"exact_peak_rss_delta_mb:{key}"] = peak_rss_delta_mb(partial(kernel, d.belief))  # a first call
        out[f"exact_wall_ms:{key}"], out[f"exact_ms:{key}"] = timed(partial(kernel, d.belief), repeats)
        if kernel.last_stats is not None:
            out[f"exact_evaluated_fraction:{key}"] = round(kernel.last_stats.fraction, 4)
        if depth < 3:
            reference = ExactVOI(d.queries, d.predict, depth)
            out[f"reference_ms:{key}"] = timed(partial(reference, d.belief), repeats)[1]
            continue
        estimate = reference_depth3_ms_estimated(d)
        if estimate > LIMIT_S * 1e3 or quick:
            out[f"reference_ms_estimated:{key}"] = round(estimate, 0)
        else:
            out[f"reference_ms:{key}"] = timed(partial(ExactVOI(d.queries, d.predict, 3), d.belief), 1)[1]
    return out


def _cnn_ms(d: Decision, formulation: str, quick: bool) -> float:
    torch.manual_seed(0)
    n = len(d.queries)
    config = NetConfig(formulation, d.grid.shape, n, depth=1, action_map="sensor")
    actions = d.queries.p_yes if formulation == "reward" else None
    net = VOINet(config, actions=actions).eval()
    estimator = CNNVOI(TrainedModel(net, {"scene": "fleming"}))
    return timed(partial(estimator.scores, d.belief), 5 if quick else 30)[1]


def break_even(exact: dict[int, float], cnn: dict[int, float]) -> float | str:
    """The n at which exact VOI takes as long as the CNN (log-log interpolation between measured n)."""
    ratios = [(n, math.log(exact[n] / cnn[n])) for n in SIZES]
    if ratios[0][1] >= 0.0:
        return f"<= {SIZES[0]} (exact is slower at every n measured)"
    for (n0, r0), (n1, r1) in pairwise(ratios):
        if r0 < 0.0 <= r1:
            t = -r0 / (r1 - r0)
            return round(math.exp(math.log(n0) + t * (math.log(n1) - math.log(n0))), 1)
    return f"> {SIZES[-1]} (exact is faster at every n measured)"


def _reference(figures: dict, n: int, depth: int) -> float:
    """planning.voi.exact's time of a cell, measured or estimated."""
    key = f"n{n}_T{depth}"
    return float(figures.get(f"reference_ms:{key}", figures.get(f"reference_ms_estimated:{key}", math.nan)))


def _figure(figures: dict, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    colours = {1: "tab:blue", 2: "tab:orange", 3: "tab:red"}
    for depth in DEPTHS:
        ms = [figures[f"exact_ms:n{n}_T{depth}"] for n in SIZES]
        ax.plot(SIZES, ms, "o-", color=colours[depth], label=f"exact, batched (T={depth})")
        ref = [_reference(figures, n, depth) for n in SIZES]
        guessed = [n for n in SIZES if f"reference_ms_estimated:n{n}_T{depth}" in figures]
        note = f", estimated at n = {', '.join(map(str, guessed))}" if guessed else ""
        ax.plot(
            SIZES,
            ref,
            "x:",
            color=colours[depth],
            alpha=0.6,
            label=f"exact, planning.voi.exact (T={depth}{note})",
        )
    for formulation, style in (("reward", "s--"), ("policy", "d--")):
        cnn = [figures[f"cnn_{formulation}_ms:n{n}"] for n in SIZES]
        ax.plot(SIZES, cnn, style, color="0.3", label=f"CNN {formulation} (any T)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(SIZES, [str(n) for n in SIZES])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("questions n")
    ax.set_ylabel("decision time (CPU ms, log)")
    ax.set_title("One Fleming decision: exact VOI against the CNN (python -m benchmarks scaling)", fontsize=8)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)


def run(quick: bool, figure: Path | None = None) -> dict:
    torch.set_num_threads(1)
    figures: dict[str, object] = {"sizes": list(SIZES), "depths": list(DEPTHS), "limit_s": LIMIT_S}
    for n in SIZES:
        d = _decision(n)
        figures.update(_exact_cells(d, n, quick))
        for formulation in ("reward", "policy"):
            figures[f"cnn_{formulation}_ms:n{n}"] = round(_cnn_ms(d, formulation, quick), 3)
    for depth in DEPTHS:
        exact = {n: float(figures[f"exact_ms:n{n}_T{depth}"]) for n in SIZES}  # type: ignore[arg-type]
        for formulation in ("reward", "policy"):
            cnn = {n: float(figures[f"cnn_{formulation}_ms:n{n}"]) for n in SIZES}  # type: ignore[arg-type]
            figures[f"break_even_n:{formulation}_T{depth}"] = break_even(exact, cnn)
            figures[f"speedup_at_68:{formulation}_T{depth}"] = round(exact[68] / cnn[68], 1)
    figures["subset_32"] = (
        "the testbed's 68 less each landmark's behind, left of, right of and each room's outside"
    )
    figures["cnn"] = (
        "untrained (seed 0) reward network with the questions' likelihood maps as action maps, and policy"
    )
    if figure is not None:
        _figure(figures, figure)
        figures["figure"] = str(figure)
    return figures
