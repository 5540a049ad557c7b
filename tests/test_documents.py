"""Figures in README.md and docs/RESULTS.md are measurements: each sentence listed here must read, word
for word, with the figures of the JSON it names filled in (a rerun that changes a figure fails here
until the text is updated)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class Claim:
    document: str  # relative to the repository
    text: str  # with one {} per figure
    source: str  # the JSON, relative to the repository
    figures: tuple[tuple[str, str], ...]  # (dotted key path, format spec) per {}

    def expected(self) -> str:
        data = json.loads((ROOT / self.source).read_text())
        values = [format(_lookup(data, path), spec) for path, spec in self.figures]
        return self.text.format(*values)


def _lookup(data: Any, path: str) -> Any:
    for key in path.split("/"):
        data = data[int(key)] if isinstance(data, list) else data[key]
    return data


D1, D3 = "docs/benchmarks/evaluate_depth1.json", "docs/benchmarks/evaluate_depth3.json"
D3_QUIET = "docs/benchmarks/evaluate_depth3_quiet_2026-12-14.json"
BELIEF_BEFORE = "docs/benchmarks/belief_close_range_before.json"
BELIEF_AFTER = "docs/benchmarks/belief_close_range_after.json"
CLOSE = "docs/benchmarks/close_range.json"
GRID = "docs/gridworld/results.json"
F3 = ".3f"

QUESTIONS = "docs/benchmarks/questions.json"
SCALING = "docs/benchmarks/scaling.json"
F2 = ".2f"

CLAIMS = [
    Claim(
        "docs/voi_scaling.md",
        "mean capture step {}\nwith the 16 and {} with the 68; paired over the seeds, the 16 took {} steps "
        "longer (95 %\n"
        "bootstrap interval {} to {}), the 68 were sooner on {} seeds, later on {}, the same on {}\n"
        "(sign test p = {})",
        "docs/benchmarks/search_questions68.json",
        (
            ("table/default/mean_capture_step", ".1f"),
            ("table/default 68/mean_capture_step", ".1f"),
            ("paired/default vs default 68/mean_difference", ".2f"),
            ("paired/default vs default 68/mean_difference_ci95/0", ".2f"),
            ("paired/default vs default 68/mean_difference_ci95/1", ".2f"),
            ("paired/default vs default 68/losses", "d"),
            ("paired/default vs default 68/wins", "d"),
            ("paired/default vs default 68/ties", "d"),
            ("paired/default vs default 68/sign_test_p", ".3f"),
        ),
    ),
    Claim(
        "README.md",
        "captures sooner with the 68 (mean {} steps against {}, paired",
        "docs/benchmarks/search_questions68.json",
        (("table/default 68/mean_capture_step", ".1f"), ("table/default/mean_capture_step", ".1f")),
    ),
    Claim(
        "docs/voi_scaling.md",
        "| 68 | {} | {} | {} ({}) | {} | {} | {} | {} | {} |",
        SCALING,
        (
            ("exact_ms:n68_T1", F2),
            ("exact_ms:n68_T2", F2),
            ("exact_ms:n68_T3", F2),
            ("exact_evaluated_fraction:n68_T3", ".4f"),
            ("reference_ms:n68_T1", F2),
            ("reference_ms:n68_T2", F2),
            ("reference_ms:n68_T3", F2),
            ("cnn_reward_ms:n68", F2),
            ("cnn_policy_ms:n68", F2),
        ),
    ),
    Claim(
        "docs/voi_scaling.md",
        "batched `T1_cpu_ms` {}, `T2_cpu_ms` {},\n`T3_cpu_ms` {} (wall {}, {} and {} ms)",
        "docs/benchmarks/voi_testbed.json",
        (
            ("T1_cpu_ms", F2),
            ("T2_cpu_ms", F2),
            ("T3_cpu_ms", F2),
            ("T1_ms", F2),
            ("T2_ms", F2),
            ("T3_ms", F2),
        ),
    ),
    Claim(
        "docs/estimation.md",
        "(near peaks at {}); a side against a wall or a corner has little floor: 'right of the fridge'\n"
        "  reaches {}",
        QUESTIONS,
        (("max_p:near:desk", ".2f"), ("max_p:right_of:fridge", ".3f")),
    ),
    Claim(
        "docs/RESULTS.md",
        "| depth 1 | {} | {} | {} | {} | {} | {} | {} |",
        D1,
        (
            ("decisions", "d"),
            ("unique_decisions", "d"),
            ("top1_agreement", F3),
            ("regret", ".4f"),
            ("normalised_regret", ".4f"),
            ("all_decisions/top1_agreement", F3),
            ("all_decisions/regret", ".4f"),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "| depth 3 | {} | {} | {} | {} | {} | {} | {} |",
        D3,
        (
            ("decisions", "d"),
            ("unique_decisions", "d"),
            ("top1_agreement", F3),
            ("regret", ".4f"),
            ("normalised_regret", ".4f"),
            ("all_decisions/top1_agreement", F3),
            ("all_decisions/regret", ".4f"),
        ),
    ),
    *[
        Claim(
            "docs/RESULTS.md",
            f"| {depth} | {name} | {{}} | {{}} | {{}} |",
            source,
            (
                (f"baselines/{name}/top1_agreement", F3),
                (f"baselines/{name}/regret", ".4f"),
                (f"baselines/{name}/normalised_regret", ".4f"),
            ),
        )
        for depth, source in (("depth 1", D1), ("depth 3", D3))
        for name in ("constant", "most-mass", "uncertain")
    ],
    Claim(
        "README.md",
        "at depth 1 the shipped network picks the exact best question on {} of {} distinct beliefs",
        D1,
        (("top1_agreement", F3), ("unique_decisions", "d")),
    ),
    Claim(
        "README.md",
        "the question with the most belief mass scores {} (regret {}, against the network's {})",
        D1,
        (
            ("baselines/most-mass/top1_agreement", F3),
            ("baselines/most-mass/regret", ".3f"),
            ("regret", ".3f"),
        ),
    ),
    Claim(
        "README.md",
        "95th percentiles {} deg and {} m for a whole robber ({} detections), {} deg and {} m when the image "
        "side cuts it ({}), {} deg and {} m when the range is guessed ({}; true ranges {}-{} m)",
        CLOSE,
        (
            ("whole/bearing_deg_p95", ".2f"),
            ("whole/range_m_p95", ".3f"),
            ("whole/detections", "d"),
            ("clipped/bearing_deg_p95", ".2f"),
            ("clipped/range_m_p95", ".3f"),
            ("clipped/detections", "d"),
            ("guessed/bearing_deg_p95", ".1f"),
            ("guessed/range_m_p95", ".2f"),
            ("guessed/detections", "d"),
            ("guessed/true_range_m/0", ".2f"),
            ("guessed/true_range_m/1", ".2f"),
        ),
    ),
    Claim(
        "README.md",
        "{} distinct beliefs\n(seeds 0-39, `docs/benchmarks/evaluate_depth1.json`; {} of the {} decisions",
        D1,
        (("unique_decisions", "d"), ("all_decisions/top1_agreement", F3), ("decisions", "d")),
    ),
    Claim(
        "README.md",
        "is {} against {} for the best baseline (most-mass), top-1 {}; the",
        D3,
        (("normalised_regret", F3), ("baselines/most-mass/normalised_regret", F3), ("top1_agreement", F3)),
    ),
    Claim(
        "README.md",
        "({} ms against {} ms a decision on the\nquiet machine",
        D3_QUIET,
        (("cnn_ms", ".3f"), ("exact_ms", ".0f")),
    ),
    Claim(
        "docs/RESULTS.md",
        "| top-1 {}; most-mass {} | **no** (neither;",
        D1,
        (("top1_agreement", F3), ("baselines/most-mass/top1_agreement", F3)),
    ),
    Claim(
        "README.md",
        "on the {} distinct beliefs of the\n15 test episodes reward learning (the paper's settings) "
        "scores {} top-1 and the run best on\nvalidation {}, below the most-mass question's {}; policy "
        "learning on the same 70 training\nepisodes scores {} and the shipped network {}",
        "docs/benchmarks/fleming_reward_100.json",
        (
            ("split/test/beliefs", "d"),
            ("reward_runs/0/test/top1_agreement", F3),
            ("best_reward/test/top1_agreement", F3),
            ("split/test/baselines/most-mass/top1_agreement", F3),
            ("best_policy/test/top1_agreement", F3),
            ("split/test/shipped/top1_agreement", F3),
        ),
    ),
    Claim(
        "docs/voi_scaling.md",
        "it picks the best question on {} of {}\ndistinct beliefs against the shipped network's 0.859 of 85, "
        "with the lower normalised regret ({}\nagainst 0.046) and a later mean capture "
        "({} steps against 26.5)",
        "docs/benchmarks/evaluate68_depth1_finetuned.json",
        (
            ("top1_agreement", F3),
            ("unique_decisions", "d"),
            ("normalised_regret", F3),
            ("mean_capture_step", ".1f"),
        ),
    ),
    Claim(
        "docs/voi_scaling.md",
        "trained afresh, validation\ntop-1 {} against the shipped network's {} on the same beliefs; "
        "fine-tuned from the shipped\nweights (learning rate 0.0003), {}, chosen (test {} against {})",
        "docs/benchmarks/fleming68_search_finetune.json",
        (
            ("runs/2/validation/new", F3),
            ("runs/2/validation/shipped", F3),
            ("runs/3/validation/new", F3),
            ("runs/3/test/new", F3),
            ("runs/3/test/shipped", F3),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "the paper's settings reach {} on test (0.330 with 20 episodes), the run best on\n"
        "  validation (quantile edges, two-hot target, 128 units) {}; both are below most-mass ({})\n"
        "  and far below policy learning on the same episodes ({})",
        "docs/benchmarks/fleming_reward_100.json",
        (
            ("reward_runs/0/test/top1_agreement", F3),
            ("best_reward/test/top1_agreement", F3),
            ("split/test/baselines/most-mass/top1_agreement", F3),
            ("best_policy/test/top1_agreement", F3),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "reaches {} on test, against the best baseline's\n  {} (most-mass) and the shipped network's {} "
        "on the same beliefs",
        "docs/benchmarks/fleming_reward_100.json",
        (
            ("best_policy/test/top1_agreement", F3),
            ("split/test/baselines/most-mass/top1_agreement", F3),
            ("split/test/shipped/top1_agreement", F3),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "exact VOI on {} of its {} distinct beliefs, against most-mass's {} on the same",
        "docs/benchmarks/evaluate_depth1_reward_100.json",
        (("top1_agreement", F3), ("unique_decisions", "d"), ("baselines/most-mass/top1_agreement", F3)),
    ),
    Claim(
        "docs/RESULTS.md",
        "({} on {} distinct\n  beliefs against 0.900 on 90, most-mass {} and 0.900 on the same beliefs)",
        "docs/benchmarks/evaluate_depth1_policy_100.json",
        (("top1_agreement", F3), ("unique_decisions", "d"), ("baselines/most-mass/top1_agreement", F3)),
    ),
    Claim(
        "docs/RESULTS.md",
        "Its normalised regret there, {}, is\n  the baseline's ({})",
        "docs/benchmarks/evaluate_depth1_policy_100.json",
        (("normalised_regret", ".4f"), ("baselines/most-mass/normalised_regret", ".4f")),
    ),
    Claim(
        "docs/RESULTS.md",
        "normalised regret {} against {} for most-mass (0.83 of it; the target was at most half),\n"
        "  top-1 {} against {}, on {} distinct beliefs",
        D3,
        (
            ("normalised_regret", F3),
            ("baselines/most-mass/normalised_regret", F3),
            ("top1_agreement", F3),
            ("baselines/most-mass/top1_agreement", F3),
            ("unique_decisions", "d"),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "On seeds 0-19 alone it had been {} against\n  {} (0.75 of it)",
        "docs/benchmarks/evaluate_depth3_seeds0-19.json",
        (("normalised_regret", F3), ("baselines/most-mass/normalised_regret", F3)),
    ),
    Claim(
        "docs/RESULTS.md",
        "| {} against {} (most-mass) | **no** (0.83 of it) |",
        D3,
        (("normalised_regret", F3), ("baselines/most-mass/normalised_regret", F3)),
    ),
    Claim(
        "README.md",
        "seeds 0-19, going on after the capture; {} of the {:} steps come before it), exact VOI:",
        BELIEF_AFTER,
        (("schedulers/exact/steps_by_capture/before", "d"), ("schedulers/exact/steps", ",d")),
    ),
    *[
        Claim(
            "README.md",
            text,
            source,
            tuple(
                (f"schedulers/{who}/coverage_{when}_capture/{q}", F3)
                for when in ("before", "after")
                for q in ("50", "90")
            ),
        )
        for text, source, who in (
            ("at {} / {} of the steps before the capture and {} / {} after it", BELIEF_AFTER, "exact"),
            (
                "belief_close_range_before.json`): {} / {} before the capture and {} / {} after it",
                BELIEF_BEFORE,
                "exact",
            ),
            ("The lone robot: {} / {} before the capture and {} / {} after it", BELIEF_AFTER, "none"),
            ("(was {} / {} before and {} / {} after)", BELIEF_BEFORE, "none"),
        )
    ],
    Claim(
        "README.md",
        "true cell: {} nats with exact VOI, {} for the\n  lone robot, against {} for",
        BELIEF_AFTER,
        (
            ("schedulers/exact/log_score", F3),
            ("schedulers/none/log_score", F3),
            ("schedulers/exact/uniform_log_score", F3),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "`evaluate_depth1_before_close_range.json`: the same top-1 and\ndistinct beliefs, regret {})",
        "docs/benchmarks/evaluate_depth1_before_close_range.json",
        (("regret", ".4f"),),
    ),
    Claim(
        "docs/RESULTS.md",
        "`evaluate_depth3_before_close_range.json`: top-1 {}, normalised regret\n{}, seeds 0-19)",
        "docs/benchmarks/evaluate_depth3_before_close_range.json",
        (("top1_agreement", F3), ("normalised_regret", ".4f")),
    ),
    Claim(
        "docs/RESULTS.md",
        "The timings of the 40-seed run (`cnn_ms` {}, `exact_ms` {})",
        D3,
        (("cnn_ms", ".1f"), ("exact_ms", ",.0f")),
    ),
    Claim(
        "docs/RESULTS.md",
        "(reward learning performs similarly) | **no**: best-camera accuracy {} against policy learning's {}",
        GRID,
        (("reward_accuracy", F3), ("policy_accuracy", F3)),
    ),
    Claim(
        "README.md",
        "{} cases (seeds {}-{}), exit status 0 in {} and 2 in {}: {} tracebacks, {} changed files, {} failed "
        "cases not in one line",
        "docs/benchmarks/fuzz.json",
        tuple(
            (key, "d")
            for key in (
                "cases",
                "seeds/0",
                "seeds/1",
                "by_exit/0",
                "by_exit/2",
                "tracebacks",
                "changed_files",
                "not_one_line",
            )
        ),
    ),
    Claim(
        "README.md",
        "{} statements ({} distinct) sent {} at a time to a {}-step run at one step a second (seed {}), "
        "the {} after the first answered 200 (median {} ms): mean step {} s (pace error {}; target 0.05), "
        "the longest gap {} s; the same run without a statement: mean step {} s (pace error {}); "
        "the filter counted {} statements and not {} repeated ones",
        "docs/benchmarks/web_flood.json",
        (
            ("statements_sent", "d"),
            ("distinct_statements", "d"),
            ("batch", "d"),
            ("steps", "d"),
            ("seed", "d"),
            ("status_counts/200", "d"),
            ("reply_ms_median", ".0f"),
            ("mean_step_s", F3),
            ("pace_error", F3),
            ("max_step_s", F3),
            ("control_mean_step_s", F3),
            ("control_pace_error", F3),
            ("statements_counted", "d"),
            ("repeated_statements", "d"),
        ),
    ),
    Claim(
        "README.md",
        "On seeds 0-99\n(400 steps at most, the paper's 16 questions), it costs the model guard {} "
        "steps against {}\n"
        "trusted. It brings the liar from {} steps to {} (the lone robot: {}), and the liar's 90 %\n"
        "region from holding the robber at {} of the searching steps to {}. The coin's coverage stays\n"
        "at {}, short of 0.85.",
        "docs/benchmarks/guards_seeds0-99.json",
        (
            ("profiles/model/mean_steps_censored", F2),
            ("no_learning/model/mean_steps_censored", F2),
            ("no_learning/liar/mean_steps_censored", F2),
            ("profiles/liar/mean_steps_censored", F2),
            ("lone_robot/mean_capture_step", F2),
            ("no_learning/liar/coverage_90", F3),
            ("profiles/liar/coverage_90", F3),
            ("profiles/coin/coverage_90", F3),
        ),
    ),
]


AGREE = "agreement/rows"
CLAIMS += [
    Claim(
        "docs/RESULTS.md",
        "counted once: {} beliefs)",
        GRID,
        (("agreement/beliefs", ",d"),),
    ),
    Claim(
        "docs/RESULTS.md",
        "most often best on the 10 training episodes (camera {})",
        GRID,
        (("agreement/constant_camera", "d"),),
    ),
    Claim(
        "docs/RESULTS.md",
        "normalised regret {} against\n  {} for the mass heuristic, its strongest baseline (a fifth of it), "
        "top-1 {} against {}.",
        GRID,
        (
            (f"{AGREE}/cnn_policy/normalised_regret", ".4f"),
            (f"{AGREE}/most_mass/normalised_regret", ".4f"),
            (f"{AGREE}/cnn_policy/top1_agreement", F3),
            (f"{AGREE}/most_mass/top1_agreement", F3),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "far ahead of `uncertain` ({}) and both\n  AMDPs; the stronger AMDP ({}) is under half the "
        "paper's AMDP's ({})",
        GRID,
        (
            (f"{AGREE}/uncertain/normalised_regret", F3),
            (f"{AGREE}/amdp_mass/normalised_regret", F3),
            (f"{AGREE}/amdp/normalised_regret", F3),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "`constant` ({}) is worse than a random camera ({}).",
        GRID,
        ((f"{AGREE}/constant/normalised_regret", F3), (f"{AGREE}/random/normalised_regret", F3)),
    ),
    Claim(
        "docs/RESULTS.md",
        "The labels are near-ties at {} of the steps (the best and second-best camera within 1 %), and\n"
        "the myopic and 4-step-ahead best cameras differ at {} of them",
        GRID,
        (("agreement/labels/near_ties", ".2f"), ("agreement/labels/myopic_best_differs", ".2f")),
    ),
    Claim(
        "docs/RESULTS.md",
        "rates): {} transitions, {} states seen; rewards 1 / H'^2 for a move to a lower\n"
        "entropy bin, -1 / H'^2 otherwise; discount {}; value iteration ({} sweeps)",
        GRID,
        (
            ("amdp/transitions", ",d"),
            ("amdp/learned_states", ",d"),
            ("amdp/discount", ""),
            ("amdp/value_iterations", "d"),
        ),
    ),
    Claim(
        "docs/RESULTS.md",
        "`assets/models/`, {} bytes;",
        GRID,
        (("amdp_mass/policy_bytes", ",d"),),
    ),
    Claim(
        "docs/RESULTS.md",
        "= {} states; the reward of a step is the entropy decrease it brought,\n"
        "H(b) - H(b'), averaged over the simulated steps of each (state, camera); discount {}.",
        GRID,
        (("amdp_mass/feature_states", ",d"), ("amdp_mass/discount", "")),
    ),
    Claim(
        "docs/RESULTS.md",
        "transitions) in 4 rounds of 50 episodes: the first with random cameras, each later one on the\n"
        "beliefs of the policy solved on every step so far, a random camera at 0.2 of the steps; {}\n"
        "states seen ({} after the random round); value iteration ({} sweeps)",
        GRID,
        (
            ("amdp_mass/learned_states", ",d"),
            ("amdp_mass/rounds/0/learned_states", "d"),
            ("amdp_mass/value_iterations", "d"),
        ),
    ),
]


CLAIMS.append(
    Claim(
        "README.md",
        "against exact VOI on the {} distinct held-out beliefs, the normalised regret (0 the best\n"
        "  camera, 1 the worst): policy network {}, the mass heuristic (the camera with the most belief\n"
        "  mass on its patch) {}, the stronger AMDP {}, the paper's AMDP {}, a random camera {};",
        GRID,
        (
            ("agreement/beliefs", ",d"),
            (f"{AGREE}/cnn_policy/normalised_regret", ".4f"),
            (f"{AGREE}/most_mass/normalised_regret", ".4f"),
            (f"{AGREE}/amdp_mass/normalised_regret", F3),
            (f"{AGREE}/amdp/normalised_regret", F3),
            (f"{AGREE}/random/normalised_regret", F3),
        ),
    )
)


CLAIMS += [
    Claim(
        "docs/RESULTS.md",
        "(normalised regret {}, against {} for the mass heuristic). Its features do not carry the",
        GRID,
        ((f"{AGREE}/amdp/normalised_regret", F3), (f"{AGREE}/most_mass/normalised_regret", ".4f")),
    ),
    Claim(
        "docs/RESULTS.md",
        "Its {}\nexploration steps reach {} of its {} feature states",
        GRID,
        (("amdp/transitions", ",d"), ("amdp/learned_states", ",d"), ("amdp/feature_states", ",d")),
    ),
    Claim(
        "docs/RESULTS.md",
        "regret from {} to {}. It still falls short",
        GRID,
        ((f"{AGREE}/amdp/normalised_regret", F3), (f"{AGREE}/amdp_mass/normalised_regret", F3)),
    ),
    Claim(
        "docs/RESULTS.md",
        "decide between two cameras, {} of its\n{} states",
        GRID,
        (("amdp_mass/learned_states", ",d"), ("amdp_mass/feature_states", ",d")),
    ),
]


CLAIMS.append(
    Claim(
        "docs/RESULTS.md",
        "beliefs**, normalised regret {} against {} for the best baseline (most-mass) and "
        "top-1\n  {} against {};",
        GRID,
        (
            (f"{AGREE}/cnn_policy/normalised_regret", ".4f"),
            (f"{AGREE}/most_mass/normalised_regret", ".4f"),
            (f"{AGREE}/cnn_policy/top1_agreement", F3),
            (f"{AGREE}/most_mass/top1_agreement", F3),
        ),
    )
)


@pytest.mark.parametrize("claim", CLAIMS, ids=lambda c: f"{c.document}:{c.text[:40]}")
def test_the_text_holds_the_figures_of_its_json(claim: Claim) -> None:
    assert claim.expected() in (ROOT / claim.document).read_text()


def test_the_shipped_depth3_row_is_the_checkpoints_own_record() -> None:
    from planning.learned.model import load_checkpoint

    v = load_checkpoint(ROOT / "assets/models/fleming_depth3.pt").metadata["validation"]
    v = json.loads(v) if isinstance(v, str) else v
    test = v["test"]
    row = (
        f"| top-1 {v['top1_agreement']:.3f}, regret {v['regret']:.4f} "
        f"(test {test['top1_agreement']:.3f}, {test['regret']:.4f};"
    )
    assert row in (ROOT / "docs/RESULTS.md").read_text()


def test_every_measured_table_is_made_from_its_json(capsys: pytest.CaptureFixture[str]) -> None:
    from benchmarks.tables import main

    assert main(["--check"]) == 0, capsys.readouterr().err


def _copy_documents(to: Path) -> None:
    from benchmarks.tables import TABLES

    for relative in {t.document for t in TABLES} | {s for t in TABLES for s in t.sources}:
        (to / relative).parent.mkdir(parents=True, exist_ok=True)
        (to / relative).write_bytes((ROOT / relative).read_bytes())


@pytest.mark.parametrize("table", ["gridworld-agreement", "gridworld-loop", "formulations", "evaluation"])
def test_the_table_check_fails_when_a_figure_is_edited_by_hand(
    table: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import re

    from benchmarks.tables import TABLES, main

    _copy_documents(tmp_path)
    document = tmp_path / next(t.document for t in TABLES if t.name == table)
    original = document.read_text()
    start, end = original.index(f"<!-- table:{table} -->"), original.index(f"<!-- /table:{table} -->")
    number = re.compile(r"\| (\d+\.\d+)")
    figure = number.search(original, start, end)
    assert figure is not None
    edited = original[: figure.start(1)] + f"{float(figure.group(1)) + 1:.3f}" + original[figure.end(1) :]
    document.write_text(edited)
    assert main(["--check"], root=tmp_path) == 1
    assert (
        document.name in capsys.readouterr().err and document.read_text() == edited
    )  # --check writes nothing
    assert main([], root=tmp_path) == 0 and document.read_text() == original  # put back from the JSON
    assert main(["--check"], root=tmp_path) == 0
    document.write_text(original.replace(f"<!-- /table:{table} -->", ""))  # a lost marker is one line, 2
    assert main(["--check"], root=tmp_path) == 2
    err = capsys.readouterr().err
    assert table in err and len(err.strip().splitlines()) == 1
