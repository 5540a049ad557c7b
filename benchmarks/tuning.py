"""The default's choice on the tuning seeds: the search table of the candidate rows on seeds 100-199 and
the protocol's rule (benchmarks/protocol.py) applied to it, with the commit that last changed the rule."""

from __future__ import annotations

from pathlib import Path

from benchmarks import protocol, search
from sim.sweeps.runner import Backend

INCUMBENT = "decision 68"  # the shipped default's row (the scenario's scheduler and question set)
CANDIDATES = (
    "decision 68",
    "uncertain 68",
    "exact 68",
    "cnn T=1 68",
    "decision",
    "cnn-decision",
    "uncertain",
)


def run(
    quick: bool = False,
    seeds: int | None = None,
    schedulers: str | None = None,
    backend: Backend | None = None,
    results: Path | None = None,
) -> dict:
    """The candidates (`--schedulers`, the incumbent first among them; default CANDIDATES) on the
    tuning seeds (all 100, or the first `seeds` of them), and the rule's choice."""
    candidates = search.parse_schedulers(schedulers or ",".join(CANDIDATES))
    incumbent = INCUMBENT if INCUMBENT in candidates else candidates[0]
    count = len(protocol.seeds_in(protocol.TUNING, seeds or (4 if quick else len(protocol.TUNING)), "tuning"))
    figures = search.run(
        quick=quick,
        seeds=count,
        schedulers=",".join(candidates),
        backend=backend,
        results=results,
        first_seed=protocol.TUNING.start,
    )
    figures["choice"] = {
        **protocol.choose(figures, incumbent, candidates),
        "rule": " ".join((protocol.__doc__ or "").split()),
        "rule_commit": protocol.rule_commit(),
        "seed_block": "tuning",
    }
    return figures
