"""What every stage of a study shares: its scene, sizes and folders, the sweep backend, the progress log
and the time each stage took."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim.experiments.design import Sizes
from sim.sweeps.runner import Backend, run_sweep


@dataclass
class Study:
    scene: str
    sizes: Sizes
    work: Path  # the dataset, the models and the AMDP policy
    out: Path  # the figures and results.json
    backend: Backend
    progress: bool
    reuse: bool = True  # a dataset in the work folder made for the same seeds, steps and depth is kept
    timing: dict[str, float] = field(default_factory=dict)  # seconds per stage

    def log(self, message: str) -> None:
        if self.progress:
            print(f"[{time.strftime('%H:%M:%S')}] {message}", file=sys.stderr, flush=True)

    def sweep(self, job: Callable[[Any], Any], jobs: Sequence, what: str, *, log: bool = True) -> list:
        """The stage's jobs through the sweep runner (local workers or Ray), results in job order."""
        started = time.perf_counter()
        if log:
            self.log(f"{what}: {len(jobs)} jobs")
        out = run_sweep(job, jobs, self.backend, progress=self.progress)
        self.timing[what] = round(time.perf_counter() - started, 1)
        return out
