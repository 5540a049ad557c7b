"""The scheduler registry: every registered scheduler built in the episode it needs, deciding the same on
the same seed, refusing a bad option in one line; a new scheduler is one file and one registry line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from planning.problems.capture import PlanSettings
from planning.questions.interface import Decision
from planning.registry import SCHEDULERS, SchedulerSpec, registered, scheduler_label, spec
from sim.environments.by_scenario import open_episode
from sim.environments.settings import EpisodeSettings
from sim.run import main as run_main
from tests.test_run import one_line_exit_2

CHECK_SEED = 7


def first_choices(name: str, periods: int = 2) -> list[tuple[int, ...] | None]:
    """The scheduler's choices in the first `periods` question periods of seed CHECK_SEED, twice over
    on one environment: the two lists must agree."""
    kind = spec(name)
    settings = EpisodeSettings(
        steps=12,
        scheduler=name,
        # the paper's 16 keep the check quick; an opening book asks the set it was built for
        questions="paper" if kind.home == "fleming" and kind.checkpoint != "book" else None,
        # a search of wall-clock seconds differs with the machine's load: the reproducible plan is one
        # of a simulation count alone (PlanSettings)
        plan=PlanSettings(budget_s=None, simulations=100) if name == "plan" else PlanSettings(),
    )
    runs = []
    with open_episode(kind.home, settings) as env:
        for _ in range(2):
            env.reset(CHECK_SEED)
            chosen: list[tuple[int, ...] | None] = []
            for _ in range(periods):
                decision = env.scheduler.select(env.observation().belief)
                assert decision is None or isinstance(decision, Decision), name
                if decision is not None:
                    n = len(env.queries)
                    assert 0 <= decision.index < n and decision.query.text == env.queries[decision.index].text
                    assert all(0 <= i < n for i in decision.also)
                chosen.append(None if decision is None else (decision.index, *decision.also))
                for _ in env.period(decision):
                    pass
            runs.append(chosen)
    assert runs[0] == runs[1], f"{name}: the same seed chose {runs[0]} and then {runs[1]}"
    return runs[0]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCHEDULERS))
def test_every_registered_scheduler_runs_in_its_episode_and_reproduces(name: str) -> None:
    chosen = first_choices(name)
    if name in ("none", "oracle"):
        assert chosen == [None, None]  # they never ask
    elif name == "all-questions":
        assert all(c is not None and len(c) == 16 for c in chosen)  # the paper's 16, every period
    else:
        assert all(c is not None for c in chosen), f"{name} asked nothing on a fresh search"


def bad_option(name: str, tmp_path: Path) -> tuple[list[str], str]:
    """A command line that is wrong for this scheduler, and what its one line must say."""
    kind = spec(name)
    base = ["--scheduler", name, "--steps", "3", "--quiet"]
    if kind.checkpoint is not None:
        junk = tmp_path / "junk.pt"
        junk.write_text("not a checkpoint")
        return [*base, "--scene", kind.home, "--model", str(junk)], str(junk)
    if kind.search:
        return [*base, "--scene", "gridworld"], "needs a search scenario"
    if kind.horizon:
        return [*base, "--horizon", "9"], "--horizon"
    return [*base, "--model", str(tmp_path / "any.pt")], "--model"


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCHEDULERS))
def test_every_registered_scheduler_refuses_a_bad_option_in_one_line(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args, said = bad_option(name, tmp_path)
    line = one_line_exit_2(args, capsys)
    assert said in line


def test_the_registry_is_one_table_that_says_what_each_scheduler_is() -> None:
    assert set(registered(reference=True)) == {"oracle", "all-questions", "clairvoyant"}
    assert set(registered(checkpoint="network")) == {"cnn", "cnn-decision"}
    assert registered(checkpoint="policy") == ("amdp",)
    assert scheduler_label("cnn", 3) == "cnn (T=3)" and scheduler_label("decision", 3) == "decision"
    for name, entry in SCHEDULERS.items():
        assert callable(entry.load()), name
        assert entry.summary and len(entry.summary) <= 100, name
    with pytest.raises(ValueError, match="module:function"):
        SchedulerSpec("no_colon", "a scheduler")
    with pytest.raises(ValueError, match="reads the search too"):
        SchedulerSpec("a:b", "a reference without a cop", truth=True)
    with pytest.raises(ValueError, match="labels"):
        SchedulerSpec("a:b", "a network that names no VOI", checkpoint="network")


TOY = '''"""A toy scheduler: always the question whose subject holds the most belief."""

import numpy as np

from planning.problems.capture import PlanSettings
from planning.questions.interface import Decision


class MostLikely:
    def __init__(self, queries):
        self.queries = queries

    def reset(self, rng):
        pass

    def select(self, belief):
        index = int(np.argmax(np.tensordot(self.queries.p_yes, belief, axes=2)))
        return Decision(query=self.queries[index], index=index)


def make(inputs):
    return MostLikely(inputs.queries)
'''


@pytest.mark.slow
def test_a_new_scheduler_is_one_file_and_one_registry_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "toy_scheduler.py").write_text(TOY)  # the one file
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(SCHEDULERS, "toy", SchedulerSpec("toy_scheduler:make", "a toy"))  # the one line
    metrics = tmp_path / "m.json"
    args = [
        "--scheduler",
        "toy",
        "--steps",
        "6",
        "--quiet",
        "--questions",
        "paper",
        "--metrics",
        str(metrics),
    ]
    assert run_main(args) == 0
    asked = json.loads(metrics.read_text())["questions"]
    assert json.loads(metrics.read_text())["scheduler"] == "toy"
    assert len(asked) == 2 and all(isinstance(q["question"], str) for q in asked)  # steps 0 and 5


def test_the_registry_loads_no_torch_until_a_network_is_built() -> None:
    import subprocess
    import sys

    script = (
        "import sys\nimport planning.registry as r\nassert 'torch' not in sys.modules\n"
        "assert all(s.factory for s in r.SCHEDULERS.values())\nprint('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=False)
    assert out.stdout.strip() == "ok", out.stderr
