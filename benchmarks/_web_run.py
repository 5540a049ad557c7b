"""`python -m sim.run --scene fleming --human web ...` as a child process, for the benchmarks and tests
that play the guard on its page: started, its page address read from its output."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def start_web_run(*options: str) -> tuple[subprocess.Popen, str]:
    """The running command and the page address it printed; RuntimeError (the child killed) when it
    ends without printing one."""
    command = [sys.executable, "-m", "sim.run", "--scene", "fleming", "--human", "web", *options]
    proc = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("security desk ("):
            return proc, line.split(": ", 1)[1].strip()
    proc.kill()
    raise RuntimeError(f"the run printed no address: {proc.communicate()[1]}")
