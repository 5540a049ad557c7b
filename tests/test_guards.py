"""Simulated guards unlike the model: each profile's P(yes | truth), the late guard's delays, the model
guard without learning exactly as before the profiles, and the learned trust in the commands."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from estimation.grid import Grid
from estimation.guards import PROFILES, ProfiledGuard
from estimation.motion import RandomWalk, motion_model
from estimation.queries import Query, QuerySet
from estimation.semantic import Dictionary, HumanErrorModel, SimulatedHuman
from estimation.trust import Reliability, TrustBelief
from planning.questions.trust import TrustingScheduler
from planning.voi.schedulers import ExactVOIScheduler
from sim.environments.episode import run_episode
from sim.environments.settings import EpisodeSettings
from sim.run import main
from world.scenes import Scene

DATA = Path(__file__).resolve().parent / "data"
PAGE = DATA.parent.parent / "docs" / "guards.md"  # its blocks are made by benchmarks/documents from the JSON
IN_KITCHEN = (-5.0, 2.6)  # well inside the kitchen: 'inside the kitchen' holds with p ~ 1
IN_LIBRARY = (2.0, -2.6)  # ... and does not hold at all


def kitchen(scene: Scene, grid: Grid) -> tuple[Dictionary, Query]:
    dictionary = Dictionary(scene.layout, grid)
    return dictionary, dictionary.query("inside", "Kitchen")


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_each_profile_says_yes_as_documented(name: str, scene: Scene, grid: Grid) -> None:
    dictionary, query = kitchen(scene, grid)
    profile = PROFILES[name]
    guard = ProfiledGuard(dictionary, np.random.default_rng(0), profile)
    assert guard.probability_yes(query, IN_KITCHEN) == pytest.approx(profile.hit_rate, abs=1e-3)
    assert guard.probability_yes(query, IN_LIBRARY) == pytest.approx(profile.false_alarm_rate, abs=1e-3)
    assert profile.accuracy == pytest.approx(0.5 * (profile.hit_rate + 1.0 - profile.false_alarm_rate))


def test_answers_are_drawn_with_those_probabilities(scene: Scene, grid: Grid) -> None:
    dictionary, query = kitchen(scene, grid)
    for name, expected in (("careless", 0.7), ("coin", 0.5), ("liar", 0.0), ("careful", 0.99)):
        guard = ProfiledGuard(dictionary, np.random.default_rng(1), PROFILES[name])
        said_yes = np.mean([guard.answer(query, IN_KITCHEN) for _ in range(1500)])
        assert abs(said_yes - expected) < 0.05, name
    yes_sayer = ProfiledGuard(dictionary, np.random.default_rng(2), PROFILES["yes-sayer"])
    assert abs(np.mean([yes_sayer.answer(query, IN_LIBRARY) for _ in range(1500)]) - 0.5) < 0.05


def test_the_model_profile_draws_as_the_simulated_human(scene: Scene, grid: Grid) -> None:
    dictionary = Dictionary(scene.layout, grid)
    queries = dictionary.query_set()
    plain = SimulatedHuman(dictionary, np.random.default_rng(7))
    profiled = ProfiledGuard(dictionary, np.random.default_rng(7), PROFILES["model"])
    rng = np.random.default_rng(8)
    for _ in range(200):
        q = queries[int(rng.integers(len(queries)))]
        xy = (float(rng.uniform(-9, 3.5)), float(rng.uniform(-3, 3.3)))
        assert plain.answer(q, xy) == profiled.answer(q, xy)


def test_the_fuzzy_guard_sees_the_rooms_bigger_and_softer(scene: Scene, grid: Grid) -> None:
    dictionary, query = kitchen(scene, grid)
    model = ProfiledGuard(dictionary, np.random.default_rng(0), PROFILES["model"])
    fuzzy = ProfiledGuard(dictionary, np.random.default_rng(0), PROFILES["fuzzy"])
    just_outside = (-5.0, 1.1)  # 0.3 m into the hallway
    assert model.semantic(query, just_outside) < 0.1 < 0.5 < fuzzy.semantic(query, just_outside)
    assert fuzzy.semantic(query, IN_KITCHEN) == pytest.approx(1.0, abs=1e-3)


def test_the_late_guard_answers_one_to_three_steps_late(scene: Scene, grid: Grid) -> None:
    dictionary = Dictionary(scene.layout, grid)
    late = ProfiledGuard(dictionary, np.random.default_rng(3), PROFILES["late"])
    assert {late.delay_steps() for _ in range(300)} == {1, 2, 3}
    on_time = ProfiledGuard(dictionary, np.random.default_rng(3), PROFILES["careless"])
    assert {on_time.delay_steps() for _ in range(20)} == {0}


@pytest.mark.slow
def test_the_model_guard_without_learning_is_todays_run() -> None:
    """The default search of seed 1 (with the paper's 16 questions, the default then) as main's code ran
    it before the profiles (the stored run). The figures are held to 1e-12, not to the bit: the
    stored run's last digit can differ on another machine (seen once: 0.9624423462372388 against the
    stored ...389), while every answer, step and capture is the same."""
    before = json.loads((DATA / "model_guard_seed1.json").read_text())
    settings = EpisodeSettings(steps=before["steps"], guard="model", questions="paper")
    result = run_episode("fleming", 1, settings)
    assert result.capture_step == before["capture_step"]
    for name in ("entropy", "truth_log_p", "map_error_m"):
        assert np.allclose(getattr(result, name), before[name], rtol=0.0, atol=1e-12), name
    assert [[q.step, q.question, q.answer, q.voi] for q in result.questions] == before["questions"]
    # it trusts the model: its accuracy, throughout
    assert result.guard_reliability == pytest.approx([0.925] * result.steps)


@pytest.mark.slow
def test_a_late_guards_answers_reach_the_filter_later() -> None:
    result = run_episode("fleming", 4, EpisodeSettings(steps=12, guard="late", continue_after_capture=True))
    delays = [q.answer_step - q.step for q in result.questions if q.answer_step is not None]
    assert len(delays) == len(result.questions) == 3 and set(delays) <= {1, 2, 3}


@pytest.mark.slow
def test_the_liar_is_trusted_less_and_the_metrics_say_so(tmp_path: Path) -> None:
    metrics = tmp_path / "liar.json"
    args = ["--guard", "liar", "--learn-guard", "--seed", "0", "--steps", "12", "--quiet"]
    assert main([*args, "--metrics", str(metrics)]) == 0
    data = json.loads(metrics.read_text())
    trust = data["guard_reliability"]
    assert data["guard"] == "liar" and len(trust) == data["steps"] == 12
    assert all(0.0 <= r <= 1.0 for r in trust)
    prior = float(Reliability().weights @ Reliability().accuracies(HumanErrorModel()))
    assert trust[-1] < prior - 0.1  # three answers in, the camera has contradicted enough of them


@pytest.mark.parametrize(
    "args, expected",
    [
        (["--guard", "nobody"], "unknown --guard 'nobody'; known: model, careful"),
        (["--guard", "liar", "--human", "terminal"], "--guard is the simulated guard's profile"),
        (["--scene", "gridworld", "--guard", "coin"], "--guard and --learn-guard need a search scenario"),
    ],
)
def test_bad_guard_options_exit_2_with_one_line(
    args: list[str], expected: str, capsys: pytest.CaptureFixture[str]
) -> None:
    capsys.readouterr()
    assert main(args) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and expected in err, err


def test_unknown_guard_in_the_settings() -> None:
    with pytest.raises(ValueError, match="unknown guard 'nobody'"):
        EpisodeSettings(guard="nobody")


def test_a_question_to_a_guard_it_cannot_trust_is_worth_nothing() -> None:
    """With every hypothesis weight on the coin the VOI of every question is zero, so with a cost
    nothing is asked; the same scheduler asks the guard it trusts."""
    feasible = np.ones((4, 6), dtype=bool)
    grid = Grid(origin=(0.0, 0.0), resolution=0.5, shape=(4, 6), feasible=feasible)
    motion = motion_model(grid, RandomWalk(radius=0.6, stay=0.3))
    left = np.zeros(grid.shape)
    left[:, :3] = 1.0
    queries = QuerySet.of([Query("Is it on the left?", HumanErrorModel().p_yes(left))])
    inner = ExactVOIScheduler(queries, cost=0.01)
    for weights, asks in (((1.0, 0.0), False), ((0.0, 1.0), True)):
        belief = TrustBelief.start(grid, motion, None, Reliability(levels=(0.0, 1.0), prior=weights))
        scheduler = TrustingScheduler(inner, queries, lambda b=belief: b.answer_p_yes(queries.p_yes))
        decision = scheduler.select(belief.p)
        assert (decision is not None) == asks
        if decision is not None:
            assert decision.query is queries[0] and decision.voi > 0.1


@pytest.mark.slow
def test_the_gymnasium_env_takes_a_guard_and_reports_the_trust() -> None:
    from sim.gym_env import SearchEnv

    env = SearchEnv("fleming", EpisodeSettings(steps=10), guard="coin", learn_guard=True)
    try:
        assert env.episode.settings.guard == "coin" and env.episode.settings.learn_guard
        env.reset(seed=0)
        _, _, _, _, info = env.step(3)
        assert 0.0 <= info["guard_reliability"] <= 1.0
        assert info["guard_reliability"] != pytest.approx(0.925)  # learned, not the model's accuracy
    finally:
        env.close()


def test_the_guards_page_is_made_from_its_json() -> None:
    from benchmarks.guards import page_block

    figures = json.loads((DATA.parent.parent / "docs" / "benchmarks" / "guards.json").read_text())
    assert page_block(figures) in PAGE.read_text()
    assert set(figures["profiles"]) == set(figures["no_learning"]) == set(PROFILES)
    for row in (*figures["profiles"].values(), *figures["no_learning"].values()):
        assert {"mean_capture_step", "capture_steps", "coverage_90", "reliability_error"} <= set(row)


def test_the_hypotheses_comparison_on_the_page_is_made_from_its_json() -> None:
    from benchmarks.guards import hypotheses_comparison

    bench = DATA.parent.parent / "docs" / "benchmarks"
    adopted = json.loads((bench / "guards.json").read_text())
    tried = json.loads((bench / "guards_with_shifts.json").read_text())
    assert "\n".join(hypotheses_comparison(adopted, tried)) in PAGE.read_text()
    # the two runs differ only where the learning is on: the same episodes without it
    for name in adopted["no_learning"]:
        assert adopted["no_learning"][name]["capture_steps"] == tried["no_learning"][name]["capture_steps"]
    with pytest.raises(ValueError, match="same seeds"):
        hypotheses_comparison(adopted, {**tried, "seeds": 20})


def test_the_hypotheses_validation_on_the_page_is_its_json() -> None:
    """docs/guards.md's account of the validation run: how many profiles each set won, from its JSON."""

    figures = json.loads(
        (DATA.parent.parent / "docs" / "benchmarks" / "guards_hypotheses_validation.json").read_text()
    )
    six, eight = figures["results"]["six_levels"], figures["results"]["eight_with_shifts"]
    sooner = [p for p in PROFILES if eight[p]["mean_steps_censored"] < six[p]["mean_steps_censored"]]
    covered = [p for p in PROFILES if eight[p]["coverage_90"] > six[p]["coverage_90"]]
    assert (len(sooner), len(covered)) == (7, 7)
    assert set(PROFILES) - set(sooner) == {"liar"} and set(PROFILES) - set(covered) == {"careful"}
    text = " ".join(PAGE.read_text().split())
    liar, careful = (eight["liar"], six["liar"]), (eight["careful"], six["careful"])
    assert (
        f"(all but the liar: {liar[0]['mean_steps_censored']:.1f} steps against "
        f"{liar[1]['mean_steps_censored']:.1f})" in text
    )
    covers = (careful[0]["coverage_90"], careful[1]["coverage_90"])
    assert f"(all but the careful guard: {covers[0]:.3f} against {covers[1]:.3f})" in text
    assert (
        f"was {eight['mean_reliability_error']:.3f} against {six['mean_reliability_error']:.3f}, over" in text
    )


def test_the_hundred_seed_run_on_the_page_is_its_json_and_extends_the_forty() -> None:
    """docs/guards.md's seeds 0-99 block is made from its JSON, whose first 40 seeds are the 40-seed
    run episode for episode; and the page's account of it (the learning's cost seed by seed, what
    the answers teach with the cells known) is those figures."""
    from benchmarks.guards import page_block
    from sim.sweeps.statistics import paired_comparison

    bench = DATA.parent.parent / "docs" / "benchmarks"
    forty = json.loads((bench / "guards.json").read_text())
    hundred = json.loads((bench / "guards_seeds0-99.json").read_text())
    page = PAGE.read_text()
    assert page_block(hundred) in page
    assert (hundred["first_seed"], hundred["seeds"], forty["seeds"]) == (0, 100, 40)
    for key in ("profiles", "no_learning"):
        for name, row in forty[key].items():
            assert hundred[key][name]["capture_steps"][:40] == row["capture_steps"]
    text = " ".join(page.split())

    def paired(name: str) -> str:
        on, off = hundred["profiles"][name], hundred["no_learning"][name]
        c = paired_comparison(on["capture_steps"], off["capture_steps"])
        low, high = c["mean_difference_ci95"]
        return (
            f"{on['mean_steps_censored']:.1f} steps learned against {off['mean_steps_censored']:.1f} "
            f"trusted ({c['mean_difference']:+.1f} [{low:+.1f}, {high:+.1f}])"
        )

    assert f"careless takes {paired('careless')}" in text
    on, off = hundred["profiles"]["model"], hundred["no_learning"]["model"]
    ratio = on["mean_steps_censored"] / off["mean_steps_censored"] - 1.0
    assert (
        f"is {on['mean_steps_censored']:.2f} steps with the learning against "
        f"{off['mean_steps_censored']:.2f} without ({100 * ratio:.1f} %;" in text
    )
    known = {
        name: [f["profiles"][name]["known_cells_after_answers_median"] for f in (forty, hundred)]
        for name in ("liar", "yes-sayer")
    }
    liar, yes_sayer = known["liar"], known["yes-sayer"]
    assert f"learn the liar to {liar[0]:.3f} ({liar[1]:.3f}) after ten answers" in text
    assert f"the six hypotheses learn {yes_sayer[0]:.3f} ({yes_sayer[1]:.3f})" in text


def test_the_share_of_question_periods_asked_by_hand() -> None:
    """benchmarks.guards_cost.asked_share: periods of 5 steps; one episode of 30 steps asked at 0, 5 and
    25 (6 periods, 2 of them from step 10), one of 12 steps asked at 0 (3 periods, 1 from step 10)."""
    from benchmarks.guards_cost import asked_share

    rows = [
        {"steps": 30, "period": 5, "asked_at": [0, 5, 25]},
        {"steps": 12, "period": 5, "asked_at": [0]},
    ]
    assert asked_share(rows, 0) == round(4 / 9, 4)
    assert asked_share(rows, 10) == round(1 / 5, 4)  # from step 10: 10, 15, 20, 25 and 10
    assert asked_share(rows, 0, 10) == round(3 / 4, 4)  # steps 0 and 5 of each
    assert asked_share(rows, 40) is None


def test_the_prior_tried_on_the_page_is_its_json() -> None:
    """docs/guards.md's comparison of the default prior with coin+ on seeds 0-99 is made from the two
    JSONs, which differ only where the learning is on; and the validation's account is its JSON."""
    from benchmarks.guards import hypotheses_comparison, targets

    bench = DATA.parent.parent / "docs" / "benchmarks"
    adopted = json.loads((bench / "guards_seeds0-99.json").read_text())
    tried = json.loads((bench / "guards_prior_coin_seeds0-99.json").read_text())
    page = PAGE.read_text()
    names = ("default prior", "coin+", "default", "coin+")
    assert "\n".join(hypotheses_comparison(adopted, tried, names)) in page
    for name in adopted["no_learning"]:
        assert adopted["no_learning"][name]["capture_steps"] == tried["no_learning"][name]["capture_steps"]
    missed = [sum("not met" in line for line in targets(f)) for f in (adopted, tried)]
    text = " ".join(page.split())
    on, off = tried["profiles"]["model"], tried["no_learning"]["model"]
    cost = 100 * (on["mean_steps_censored"] / off["mean_steps_censored"] - 1.0)
    assert f"the model guard pays {cost:.1f} %" in text
    assert missed == [4, 9] and "Nine targets are missed instead of four" in text
    validation = json.loads((bench / "guards_prior_validation.json").read_text())["results"]
    five = ("model", "coin", "liar", "careless", "yes-sayer")
    steps = {k: [validation[k][p]["mean_steps_censored"] for p in five] for k in validation}
    for k in ("coin+", "hostile+"):
        assert all(a < b for a, b in zip(steps[k], steps["default"], strict=True))
    assert [a < b for a, b in zip(steps["coin+"], steps["hostile+"], strict=True)] == [
        False,
        True,
        True,
        True,
        True,
    ]


@pytest.mark.slow
def test_a_question_that_costs_more_than_any_is_worth_is_never_asked() -> None:
    """benchmarks.guards_cost runs the real search with the cost: at 0 the cop asks at every period,
    at a cost above any decision VOI it asks nothing."""
    from benchmarks.guards_cost import CostJob, cost_episode

    free = cost_episode(CostJob("liar", True, 0, 12, 0.0))
    dear = cost_episode(CostJob("liar", True, 0, 12, 1e9))
    assert free["asked_at"] == list(range(0, free["steps"], free["period"]))
    assert dear["asked_at"] == []


def test_the_question_cost_table_on_the_page_is_its_json() -> None:
    from benchmarks.guards_cost import table

    figures = json.loads((DATA.parent.parent / "docs" / "benchmarks" / "guards_cost.json").read_text())
    page = PAGE.read_text()
    assert "\n".join(table(figures)) in page
    on, off = figures["learning"], figures["no_learning"]
    text = " ".join(page.split())
    assert (
        f"asks it in {on['coin']['asked_share_after']:.3f} of the periods with the learning, against "
        f"{off['coin']['asked_share_after']:.3f}" in text
    )
    assert f"asks the liar in {on['liar']['asked_share_after']:.3f} of the periods" in text
    assert on["coin"]["asked_share_after"] < off["coin"]["asked_share_after"]
    assert on["liar"]["mean_steps_censored"] < off["liar"]["mean_steps_censored"]
