"""Every generated block of README.md and docs/*.md: where it sits, the JSON it is made from and the
function that makes it (one entry per block; a page's own blocks are listed by its module)."""

from __future__ import annotations

from benchmarks import tables
from benchmarks.documents import benchmarks_page, person_page, search_page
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
    for name in ("evaluate_depth1_reward", "evaluate_depth1_shipped_seeds0-30", "evaluate_depth1_shipped_rerun")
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
    _table("fleming-reward-closed-loop-100", RESULTS, FLEMING_CLOSED_LOOP_100, tables.fleming_closed_loop_table),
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
        (SEARCH, "docs/benchmarks/search_decision_quiet.json"),
        search_page.decision_timing,
    ),
    _text("search-cnn-decision", SEARCH_PAGE, ("docs/benchmarks/decision_cnn.json",), search_page.cnn_decision_data),
    _text("search-cnn-decision-loop", SEARCH_PAGE, (SEARCH,), search_page.cnn_decision_loop),
    _text("search-plan", SEARCH_PAGE, (SEARCH, "docs/benchmarks/plan.json"), search_page.plan_results),
]

BENCHMARKS_PAGE = "docs/benchmarks.md"
BLOCKS += [
    _text("usage-summary", "docs/usage.md", (SEARCH,), search_page.summary_line),
    Block("figure", "web-page", person_page.PAGE, ("docs/benchmarks/web.json",), person_page.screenshot),
    _text("web", person_page.PAGE, ("docs/benchmarks/web.json",), person_page.web),
    _text("web-flood", person_page.PAGE, ("docs/benchmarks/web_flood.json",), person_page.web_flood),
    _table("benchmarks", BENCHMARKS_PAGE, benchmarks_page.BENCHMARK_SOURCES, benchmarks_page.benchmarks_table),
    _text(
        "search-rerun",
        BENCHMARKS_PAGE,
        ("docs/benchmarks/search_after_moves_seeds0-19.json", SEARCH),
        benchmarks_page.search_rerun,
    ),
    _text(
        "belief-rerun",
        BENCHMARKS_PAGE,
        ("docs/benchmarks/belief_after_moves.json", BELIEF_TURN),
        benchmarks_page.belief_rerun,
    ),
]
