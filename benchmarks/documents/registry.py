"""Every generated block of README.md and docs/*.md: where it sits, the JSON it is made from and the
function that makes it (one entry per block; a page's own blocks are listed by its module)."""

from __future__ import annotations

from benchmarks import tables
from benchmarks.documents import (
    benchmarks_page,
    estimation_page,
    gridworld_page,
    guards_page,
    person_page,
    questions_page,
    results_page,
    scaling_page,
    search_page,
)
from benchmarks.documents.blocks import Block

README = "README.md"
RESULTS = "docs/RESULTS.md"
SEARCH = "docs/benchmarks/search.json"
CNN = "docs/benchmarks/cnn.json"
EVALUATE = ("docs/benchmarks/evaluate_depth1.json", "docs/benchmarks/evaluate_depth3.json")
GRID = "docs/gridworld/results.json"
FLEMING_REWARD = "docs/benchmarks/fleming_reward.json"
FLEMING_CLOSED_LOOP = tuple(
    f"docs/benchmarks/{name}.json"
    for name in (
        "evaluate_depth1_reward",
        "evaluate_depth1_shipped_seeds0-30",
        "evaluate_depth1_shipped_rerun",
    )
)
# the same study on the paper's 100 episodes (seeds 5000-5099), and its networks in the closed loop
FLEMING_100 = "docs/benchmarks/fleming_reward_100.json"
FLEMING_CLOSED_LOOP_100 = tuple(
    f"docs/benchmarks/{name}.json"
    for name in ("evaluate_depth1_reward_100", "evaluate_depth1_policy_100", "evaluate_depth1")
)


def _table(name: str, document: str, sources: tuple[str, ...], make: object) -> Block:
    return Block("table", name, document, sources, make)  # type: ignore[arg-type]


TABLES = [
    _table("search", README, (SEARCH,), tables.search_summary_table),
    _table("formulations", RESULTS, (CNN,), tables.formulations_table),
    _table("evaluation", RESULTS, EVALUATE, tables.evaluation_table),
    _table("evaluation-baselines", RESULTS, EVALUATE, tables.evaluation_baselines_table),
    _table("datasize", RESULTS, (CNN,), tables.datasize_table),
    _table("gridworld-heldout", RESULTS, (GRID,), tables.grid_heldout_table),
    _table("gridworld-datasize", RESULTS, (GRID,), tables.grid_datasize_table),
    _table("gridworld-agreement", RESULTS, (GRID,), tables.grid_agreement_table),
    _table("gridworld-loop", RESULTS, (GRID,), tables.grid_loop_table),
    _table("gridworld-paired", RESULTS, (GRID,), tables.grid_paired_table),
    _table("fleming-reward", RESULTS, (FLEMING_REWARD,), tables.fleming_reward_table),
    _table("fleming-reward-runs", RESULTS, (FLEMING_REWARD,), tables.fleming_reward_runs_table),
    _table("fleming-reward-closed-loop", RESULTS, FLEMING_CLOSED_LOOP, tables.fleming_closed_loop_table),
    _table("fleming-reward-100", RESULTS, (FLEMING_100,), tables.fleming_reward_table),
    _table("fleming-reward-runs-100", RESULTS, (FLEMING_100,), tables.fleming_reward_runs_table),
    _table(
        "fleming-reward-closed-loop-100", RESULTS, FLEMING_CLOSED_LOOP_100, tables.fleming_closed_loop_table
    ),
]

BLOCKS: list[Block] = [*TABLES]


def _text(name: str, document: str, sources: tuple[str, ...], make: object) -> Block:
    return Block("text", name, document, sources, make)  # type: ignore[arg-type]


BLOCKS += [
    _text("search-runs", README, (SEARCH,), search_page.runs),
    _text("search-notes", README, (SEARCH,), search_page.notes),
]

SEARCH_PAGE = "docs/search.md"
BELIEF_TURN = "docs/benchmarks/belief_keep_clear_turn.json"
BELIEF_AFTER = "docs/benchmarks/belief_close_range_after.json"
BLOCKS += [
    _text("search-method", SEARCH_PAGE, (SEARCH,), search_page.method),
    _table("search-full", SEARCH_PAGE, (SEARCH,), tables.search_table),
    _text("search-findings", SEARCH_PAGE, (SEARCH,), search_page.findings),
    _text("search-keep-clear", SEARCH_PAGE, (SEARCH, BELIEF_TURN, BELIEF_AFTER), search_page.keep_clear),
    _text("search-oracle-seeds", SEARCH_PAGE, (SEARCH,), search_page.oracle_seeds),
    _text(
        "search-decision-timing",
        SEARCH_PAGE,
        (
            SEARCH,
            "docs/benchmarks/search_decision_quiet.json",
            "docs/benchmarks/search_decision68_quiet.json",
        ),
        search_page.decision_timing,
    ),
    _text(
        "search-cnn-decision",
        SEARCH_PAGE,
        ("docs/benchmarks/decision_cnn.json",),
        search_page.cnn_decision_data,
    ),
    _text("search-cnn-decision-loop", SEARCH_PAGE, (SEARCH,), search_page.cnn_decision_loop),
    _text(
        "search-plan",
        SEARCH_PAGE,
        ("docs/benchmarks/search_plan.json", "docs/benchmarks/plan.json"),
        search_page.plan_results,
    ),
]

BENCHMARKS_PAGE = "docs/benchmarks.md"
BLOCKS += [
    _text("usage-summary", "docs/usage.md", (SEARCH,), search_page.summary_line),
    Block("figure", "web-page", person_page.PAGE, ("docs/benchmarks/web.json",), person_page.screenshot),
    _text("web", person_page.PAGE, ("docs/benchmarks/web.json",), person_page.web),
    _text("web-flood", person_page.PAGE, ("docs/benchmarks/web_flood.json",), person_page.web_flood),
    _table(
        "benchmarks", BENCHMARKS_PAGE, benchmarks_page.BENCHMARK_SOURCES, benchmarks_page.benchmarks_table
    ),
    _text(
        "search-rerun",
        BENCHMARKS_PAGE,
        ("docs/benchmarks/search_after_moves_seeds0-19.json", SEARCH, "docs/benchmarks/search_plan.json"),
        benchmarks_page.search_rerun,
    ),
    _text(
        "belief-rerun",
        BENCHMARKS_PAGE,
        ("docs/benchmarks/belief_after_moves.json", BELIEF_TURN),
        benchmarks_page.belief_rerun,
    ),
]

ESTIMATION = "docs/benchmarks/estimation.json"
QUESTIONS = "docs/benchmarks/questions.json"
MOTION = "docs/benchmarks/motion.json"
BELIEF_BEFORE_FIT, BELIEF_AFTER_FIT = (
    "docs/benchmarks/belief_before.json",
    "docs/benchmarks/belief_after.json",
)
BELIEF_BEFORE = "docs/benchmarks/belief_close_range_before.json"
E = estimation_page
BLOCKS += [
    _text("estimation-costs", E.PAGE, (ESTIMATION,), E.costs),
    _text("question-peaks", E.PAGE, (QUESTIONS,), E.question_peaks),
    Block("figure", "questions", E.PAGE, (QUESTIONS,), E.question_images),
    _text("detector", E.PAGE, (ESTIMATION,), E.detector),
    _text("close-range", E.PAGE, ("docs/benchmarks/close_range.json",), E.close_range),
    _text("motion-measured", E.PAGE, (MOTION,), E.motion_measured),
    _text("motion-fit", E.PAGE, (MOTION,), E.motion_fit),
    _text("belief-before-after-runs", E.PAGE, (BELIEF_BEFORE_FIT, BELIEF_AFTER_FIT), E.before_after_runs),
    _table("belief-before-after", E.PAGE, (BELIEF_BEFORE_FIT, BELIEF_AFTER_FIT), E.before_after),
    _text("belief-before-after", E.PAGE, (BELIEF_AFTER_FIT,), E.before_after_notes),
    Block("figure", "reliability-before", E.PAGE, (BELIEF_BEFORE_FIT,), E.reliability_before),
    _text("calibration", E.PAGE, (BELIEF_AFTER, BELIEF_BEFORE), E.calibration),
    Block("figure", "reliability", E.PAGE, (BELIEF_AFTER,), E.reliability),
    _text("belief-testbed", E.PAGE, ("docs/benchmarks/belief_testbed.json", BELIEF_TURN), E.testbed),
]

G = guards_page
GUARDS_40, GUARDS_100 = "docs/benchmarks/guards.json", "docs/benchmarks/guards_seeds0-99.json"
SHIFTS = "docs/benchmarks/guards_with_shifts.json"
SHIFTS_VALIDATION = "docs/benchmarks/guards_hypotheses_validation.json"
PRIOR_COIN = "docs/benchmarks/guards_prior_coin_seeds0-99.json"
PRIOR_VALIDATION = "docs/benchmarks/guards_prior_validation.json"
COST = "docs/benchmarks/guards_cost.json"
BLOCKS += [
    _text("guards-hypotheses-validation", G.PAGE, (SHIFTS_VALIDATION,), G.validation),
    _table("guards-hypotheses", G.PAGE, (GUARDS_40, SHIFTS), G.hypotheses),
    _text("guards-hypotheses-verdict", G.PAGE, (GUARDS_40, SHIFTS), G.hypotheses_verdict),
    _text("guards-long-search", G.PAGE, (SHIFTS_VALIDATION,), G.long_search),
    _text("guards-prior-intro", G.PAGE, (GUARDS_40,), G.prior_intro),
    _text("guards-prior-validation", G.PAGE, (PRIOR_VALIDATION,), G.prior_validation),
    _table("guards-prior", G.PAGE, (GUARDS_100, PRIOR_COIN), G.prior),
    _text("guards-prior-result", G.PAGE, (GUARDS_100, PRIOR_COIN, PRIOR_VALIDATION), G.prior_result),
    _text("guards-model-reading", G.PAGE, (GUARDS_100,), G.model_reading),
    _table("guards-seeds0-39", G.PAGE, (GUARDS_40,), G.block),
    _text("guards-hundred", G.PAGE, (GUARDS_40, GUARDS_100), G.hundred_intro),
    _table("guards-seeds0-99", G.PAGE, (GUARDS_100,), G.block),
    _text("guards-cost-intro", G.PAGE, (COST,), G.cost_intro),
    _table("guards-cost", G.PAGE, (COST,), G.cost_table),
    _text("guards-cost-notes", G.PAGE, (COST, GUARDS_40), G.cost_notes),
    _text("guards-figures", G.PAGE, (GUARDS_40, GUARDS_100), G.figures_say),
]

S = scaling_page
SCALING = "docs/benchmarks/scaling.json"
VOI_QUIET = "docs/benchmarks/voi_after.json"
EVALUATE68 = ("docs/benchmarks/evaluate68_depth1.json", "docs/benchmarks/evaluate68_depth2.json")
BLOCKS += [
    _text("scaling-intro", S.PAGE, (SCALING, VOI_QUIET), S.scaling_intro),
    _table("scaling", S.PAGE, (SCALING,), S.scaling_table),
    _text("scaling-notes", S.PAGE, (SCALING,), S.scaling_notes),
    Block("figure", "scaling", S.PAGE, (SCALING,), S.scaling_figure),
    _text("voi-testbed", S.PAGE, ("docs/benchmarks/voi_testbed.json", SCALING), S.voi_testbed),
    _text(
        "voi-paper-batched", S.PAGE, ("docs/benchmarks/voi_paper_with_batched.json", VOI_QUIET), S.voi_paper
    ),
    _text("questions68", S.PAGE, ("docs/benchmarks/search_questions68.json",), S.questions68),
    _table("evaluate68", S.PAGE, EVALUATE68, S.evaluate68),
    _text(
        "finetune",
        S.PAGE,
        (
            "docs/benchmarks/fleming68_search_finetune.json",
            "docs/benchmarks/evaluate68_depth1_finetuned.json",
            EVALUATE68[0],
        ),
        S.finetune,
    ),
    _text("targets68", S.PAGE, (*EVALUATE68, SCALING), S.targets68),
    _text("networks68-loop", S.PAGE, (SEARCH,), S.networks68_loop),
    _text("reward68", S.PAGE, ("docs/benchmarks/evaluate68_depth1_reward.json",), S.reward68),
]

R, W = results_page, gridworld_page
D1, D3 = EVALUATE
QUIET = (
    "docs/benchmarks/evaluate_depth1_quiet_2026-12-14.json",
    "docs/benchmarks/evaluate_depth3_quiet_2026-12-14.json",
)
SEARCH40 = "docs/benchmarks/search_seeds40.json"
BLOCKS += [
    _text("study-split", RESULTS, (CNN,), R.study_split),
    _text("study-notes", RESULTS, (CNN,), R.study_notes),
    _text(
        "closed-loop-runs",
        RESULTS,
        (
            *EVALUATE,
            "docs/benchmarks/evaluate_depth1_before_close_range.json",
            "docs/benchmarks/evaluate_depth3_before_close_range.json",
            "docs/benchmarks/evaluate_depth3_seeds0-19.json",
        ),
        R.closed_loop_runs,
    ),
    _text(
        "closed-loop-notes",
        RESULTS,
        (*EVALUATE, "docs/benchmarks/evaluate_depth3_seeds0-19.json"),
        R.closed_loop_notes,
    ),
    _table(
        "targets",
        RESULTS,
        (*EVALUATE, SEARCH40, EVALUATE68[0], "docs/benchmarks/evaluate68_depth1_finetuned.json"),
        R.targets,
    ),
    _text("earlier", RESULTS, (*QUIET, SEARCH40, CNN), R.earlier),
    _text("comparison-split", RESULTS, (FLEMING_REWARD,), R.comparison_split),
    _text("comparison20", RESULTS, (FLEMING_REWARD, *FLEMING_CLOSED_LOOP), R.comparison20),
    _text("comparison-split-100", RESULTS, (FLEMING_100,), R.comparison_split),
    _text("comparison100", RESULTS, (FLEMING_100, *FLEMING_CLOSED_LOOP_100), R.comparison100),
    Block("figure", "datasize", RESULTS, (CNN,), R.datasize_figure),
    _text("gridworld-study", RESULTS, (GRID,), W.study),
    _text("gridworld-labels", RESULTS, (GRID,), W.labels),
    _text("gridworld-agreement", RESULTS, (GRID,), W.agreement_intro),
    _text("gridworld-agreement-notes", RESULTS, (GRID,), W.agreement_notes),
    _text("gridworld-amdp", RESULTS, (GRID,), W.amdp),
    _text("gridworld-loop", RESULTS, (GRID,), W.loop_intro),
    Block("figure", "gridworld", RESULTS, (GRID,), W.figures),
    _table("gridworld-paper", RESULTS, (GRID, CNN), W.paper_table),
    _text("gridworld-targets", RESULTS, (GRID,), W.targets),
    _text("gridworld-amdp-discussion", RESULTS, (GRID,), W.amdp_discussion),
]
BLOCKS.append(
    _text(
        "learned-summary",
        "docs/learned.md",
        (*EVALUATE, QUIET[1], FLEMING_100, FLEMING_REWARD),
        R.learned_summary,
    )
)

Q = questions_page
TUNING = "docs/benchmarks/tuning.json"
NETWORKS = "docs/benchmarks/questions_networks.json"
DRIVING = "docs/benchmarks/driving.json"
DRIVING_ALL = "docs/benchmarks/driving_all_tuning.json"
LOCALIZE = "docs/benchmarks/tuning_localize.json"
ANSWERS = "docs/benchmarks/answers.json"
SECONDS = "docs/benchmarks/seconds_saved.json"
WIDE = "docs/benchmarks/search_wide.json"
STARTS = "docs/benchmarks/starts.json"
BOOK = Q.OPENING_BOOK
OPENING = "docs/benchmarks/tuning_opening.json"
OPENING_ROLLOUTS = "docs/benchmarks/search_opening_rollout_seeds.json"
BLOCKS += [
    _text("questions-tuning-runs", Q.PAGE, (TUNING,), Q.tuning_runs),
    _table("questions-tuning", Q.PAGE, (TUNING,), Q.tuning_table),
    _text("questions-tuning-reading", Q.PAGE, (TUNING,), Q.tuning_reading),
    _text("questions-report", Q.PAGE, (SEARCH, TUNING), Q.report_reading),
    _text("questions-localize-runs", Q.PAGE, (LOCALIZE,), Q.localize_runs),
    _table("questions-localize", Q.PAGE, (LOCALIZE,), Q.tuning_table),
    _text("questions-localize-report", Q.PAGE, (SEARCH, LOCALIZE), Q.localize_report),
    _text("questions-power", Q.PAGE, (SEARCH, TUNING, LOCALIZE), Q.power_reading),
    _table("questions-power", Q.PAGE, (SEARCH, TUNING, LOCALIZE), Q.power_table),
    _text("questions-wide", Q.PAGE, (WIDE,), Q.wide_reading),
    _table("questions-wide", Q.PAGE, (WIDE,), Q.wide_table),
    _text("questions-wide-blocks", Q.PAGE, (WIDE,), Q.wide_blocks_reading),
    _table("questions-wide-blocks", Q.PAGE, (WIDE,), Q.wide_blocks_table),
    _text("questions-rooms", Q.PAGE, (STARTS, SEARCH, WIDE), Q.start_rooms_reading),
    _table("questions-rooms", Q.PAGE, (STARTS, SEARCH), Q.start_rooms_table),
    _table("questions-rooms-wide", Q.PAGE, (STARTS, WIDE), Q.start_rooms_table),
    _text("questions-distance", Q.PAGE, (STARTS, SEARCH, WIDE), Q.start_distance_reading),
    _table("questions-distance", Q.PAGE, (STARTS, SEARCH), Q.start_distance_table),
    _table("questions-distance-wide", Q.PAGE, (STARTS, WIDE), Q.start_distance_table),
    _text("questions-opening-runs", Q.PAGE, (BOOK, OPENING, LOCALIZE), Q.opening_runs),
    _table("questions-opening-book", Q.PAGE, (BOOK,), Q.opening_book_table),
    _table("questions-opening", Q.PAGE, (OPENING,), Q.tuning_table),
    _text("questions-opening-reading", Q.PAGE, (OPENING, BOOK), Q.opening_reading),
    _text("questions-opening-report", Q.PAGE, (SEARCH, OPENING, OPENING_ROLLOUTS), Q.opening_report),
    _text("questions-answers", Q.PAGE, (ANSWERS,), Q.answers_reading),
    _table("questions-answers", Q.PAGE, (ANSWERS,), Q.answers_table),
    _text("questions-networks-reading", Q.PAGE, (NETWORKS,), Q.networks_reading),
    _table("questions-networks", Q.PAGE, (NETWORKS,), Q.networks_table),
    _text("questions-seconds", Q.PAGE, (SECONDS,), Q.seconds_saved_reading),
    Block("figure", "seconds-saved", Q.PAGE, (SECONDS,), Q.seconds_saved_figure),
    _text("questions-driving", Q.PAGE, (DRIVING,), Q.driving_reading),
    _table("questions-driving", Q.PAGE, (DRIVING,), Q.driving_table),
    _text("questions-driving-all", Q.PAGE, (DRIVING_ALL,), Q.driving_all_reading),
    _table("questions-driving-all", Q.PAGE, (DRIVING_ALL,), Q.driving_table),
]
