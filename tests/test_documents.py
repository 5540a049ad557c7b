"""The documents are measurements: every table, figure-bearing paragraph and plot of README.md and docs/*.md
is a generated block made from named JSON (benchmarks/documents), `python -m benchmarks tables --check`
holds the tree to its JSON and fails when one figure of a JSON changes, and no page names a figure
outside its blocks but the parameters listed here."""

from __future__ import annotations

import copy
import json
import re
import shutil
from pathlib import Path
from typing import Any

import pytest

from benchmarks.documents.blocks import Block, BlockError
from benchmarks.documents.command import documents, main
from benchmarks.documents.registry import BLOCKS

ROOT = Path(__file__).resolve().parent.parent
MARKED = re.compile(r"<!-- ([a-z]+:[\w.+-]+) -->.*?<!-- /\1 -->", re.S)
FENCED = re.compile(r"```.*?```", re.S)
CODE = re.compile(r"`[^`\n]*`")
DECIMAL = re.compile(r"(?<![\w.])\d+\.\d+(?![\w.])")
# Decimals that name a setting, a model parameter or a cited figure, not a measurement of this project.
PARAMETERS = {
    "0.00018", "0.001", "0.01", "0.02", "0.03", "0.033", "0.04", "0.05", "0.055", "0.08", "0.1", "0.15",
    "0.1504", "0.1510", "0.1585", "0.1593", "0.1992", "0.2", "0.21", "0.22", "0.24", "0.25", "0.26",
    "0.288", "0.3", "0.35", "0.36", "0.4", "0.45", "0.49", "0.5", "0.53", "0.55", "0.6", "0.69", "0.7",
    "0.713", "0.75", "0.8", "0.85", "0.925", "0.95", "0.968", "0.99", "1.0", "1.1", "1.18", "1.2", "1.4",
    "1.5", "3.11", "5.1", "5.5", "44.3", "91.33",
}  # fmt: skip


def _copy_tree(to: Path) -> None:
    """README.md and docs/ (pages, plots, JSON) under `to`: a tree the generator can render."""
    shutil.copy2(ROOT / "README.md", to / "README.md")
    shutil.copytree(ROOT / "docs", to / "docs", ignore=shutil.ignore_patterns("*.mp4"))
    for source in {s for b in BLOCKS for s in b.sources if not s.startswith("docs/")}:  # shipped data
        (to / source).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / source, to / source)


def _texts(root: Path) -> dict[str, str]:
    return {page: (root / page).read_text() for page in documents(root)}


def test_every_block_of_the_tree_is_made_from_its_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--check"]) == 0, capsys.readouterr().err


def test_check_fails_in_one_line_when_one_json_figure_changes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _copy_tree(tmp_path)
    search = tmp_path / "docs" / "benchmarks" / "search.json"
    figures = json.loads(search.read_text())
    figures["schedulers"]["none"]["mean_capture_step"] += 7.0  # one figure the README's table shows
    search.write_text(json.dumps(figures))
    before = _texts(tmp_path)
    assert main(["--check"], root=tmp_path) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "table:search in README.md" in err[0] and "docs/benchmarks/search.json" in err[0]
    assert _texts(tmp_path) == before  # --check writes nothing
    assert main([], root=tmp_path) == 0  # the generator rewrites the blocks from the JSON
    shown = f"{figures['schedulers']['none']['mean_capture_step']:.1f}"
    assert f"| none | {shown} [" in (tmp_path / "README.md").read_text()
    assert main(["--check"], root=tmp_path) == 0


def test_a_figure_edited_by_hand_is_put_back(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _copy_tree(tmp_path)
    page = tmp_path / "docs" / "estimation.md"
    original = page.read_text()
    edited = original.replace("2.13 ms with a detection", "2.6 ms with a detection")  # the drift of issue 30
    assert edited != original
    page.write_text(edited)
    assert main(["--check"], root=tmp_path) == 1
    assert "text:estimation-costs in docs/estimation.md" in capsys.readouterr().err
    assert main([], root=tmp_path) == 0 and page.read_text() == original


@pytest.mark.parametrize("argv", [["--bogus"], ["--check", "extra"], ["check"]])
def test_unknown_arguments_are_refused_in_one_line_and_write_nothing(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _copy_tree(tmp_path)
    page = tmp_path / "README.md"
    page.write_text(page.read_text().replace("| none | ", "| none (edited) | "))
    before = _texts(tmp_path)
    assert main(argv, root=tmp_path) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "error" in err[0]
    assert _texts(tmp_path) == before


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (lambda t: t.replace("<!-- /table:search -->", ""), "table:search"),  # a lost marker
        (lambda t: t + "\n<!-- text:nobody -->\n<!-- /text:nobody -->\n", "text:nobody"),  # no renderer
        (lambda t: t + "\n<!-- table:search -->\n<!-- /table:search -->\n", "table:search"),  # twice
    ],
)
def test_markers_that_do_not_fit_the_registry_are_one_line(
    change: Any, named: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _copy_tree(tmp_path)
    readme = tmp_path / "README.md"
    readme.write_text(change(readme.read_text()))
    assert main(["--check"], root=tmp_path) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and named in err[0]


def test_a_plot_that_is_not_there_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _copy_tree(tmp_path)
    (tmp_path / "docs" / "scaling.png").unlink()
    assert main(["--check"], root=tmp_path) == 2
    err = capsys.readouterr().err
    assert "figure:scaling" in err and "scaling.png" in err and len(err.strip().splitlines()) == 1


def _moved(data: Any, mode: str) -> Any:
    """Every number of a parsed JSON moved: floats scaled and shifted, integers incremented (`all`); or
    only the integers from 10 up and the floats that are not whole (`large`: a renderer may look rows up
    by depth or fraction); or only those floats (`fractions`: it may count seeds or list items)."""
    if isinstance(data, dict):
        return {k: _moved(v, mode) for k, v in data.items()}
    if isinstance(data, list):
        return [_moved(v, mode) for v in data]
    if isinstance(data, bool) or not isinstance(data, int | float):
        return data
    if isinstance(data, float) and (mode == "all" or not data.is_integer()):
        return data * 1.37 + 0.71
    if isinstance(data, int) and (mode == "all" or (mode == "large" and data >= 10)):
        return data + 1
    return data


def _loaded(source: str) -> Any:
    return json.loads((ROOT / source).read_text())


def _moves_with_its_json(block: Block) -> bool:
    """Whether moving the figures of one of the block's JSON files changes what the block says."""
    made = block.render(_loaded)
    for source in block.sources:
        for mode in ("all", "large", "fractions"):

            def read(name: str, mode: str = mode, source: str = source) -> Any:
                return _moved(_loaded(name), mode) if name == source else _loaded(name)

            try:
                if block.render(read) != made:
                    return True
            except BlockError:  # the moved integers broke a look-up: move fewer
                continue
    return False


@pytest.mark.parametrize("block", BLOCKS, ids=lambda b: b.marker)
def test_each_block_shows_figures_of_its_own_json(block: Block) -> None:
    """A block whose text holds figures changes when its JSON's figures do: none is typed by hand."""
    made = block.render(_loaded)
    assert made.strip()
    if re.search(r"\d", re.sub(r"\]\([^)]*\)", "]", made)):  # figures, a plot's file name aside
        assert _moves_with_its_json(block)


def test_the_block_check_would_catch_a_figure_typed_by_hand() -> None:
    typed = Block("text", "typed", "README.md", ("docs/benchmarks/env.json",), lambda env: "built in 2.5 s")
    made = Block("text", "made", "README.md", ("docs/benchmarks/env.json",), lambda env: f"{env['build_ms']}")
    assert not _moves_with_its_json(typed) and _moves_with_its_json(made)


def test_every_json_of_the_benchmarks_is_named_by_a_page_and_read_by_a_block() -> None:
    text = "".join(_texts(ROOT).values())
    read = {s for b in BLOCKS for s in b.sources}
    kept = sorted((ROOT / "docs" / "benchmarks").glob("*.json"))
    assert kept
    unnamed = [p.name for p in kept if p.name not in text]
    assert not unnamed, f"JSON no page names: {unnamed}"
    merged = {"search_networks68.json"}  # merged into search.json, which the blocks read
    unread = [p.name for p in kept if p.relative_to(ROOT).as_posix() not in read and p.name not in merged]
    assert not unread, f"JSON no block reads: {unread}"
    assert all((ROOT / s).is_file() for s in read)


def test_no_page_types_a_measured_decimal_outside_its_blocks() -> None:
    """Outside the generated blocks (and code), a decimal is a parameter of the model or a citation."""
    loose = {}
    for page, text in _texts(ROOT).items():
        prose = CODE.sub("", FENCED.sub("", MARKED.sub("", text)))
        found = {m.group(0) for m in DECIMAL.finditer(prose)} - PARAMETERS
        if found:
            loose[page] = sorted(found)
    assert not loose, f"hand-typed figures (make them a block, or list a parameter): {loose}"


def test_the_figure_check_would_catch_a_typed_figure() -> None:
    text = "The camera likelihood takes 2.13 ms.\n<!-- text:x -->\n0.544\n<!-- /text:x -->\n"
    prose = CODE.sub("", FENCED.sub("", MARKED.sub("", text)))
    assert {m.group(0) for m in DECIMAL.finditer(prose)} - PARAMETERS == {"2.13"}


def test_the_search_table_shows_the_rows_the_json_holds_and_the_new_fields() -> None:
    """Rows absent from the JSON are not shown; share_of_gap is a dash until the JSON holds it, and the
    oracle's seeds are counted once it lists them."""
    from benchmarks.documents.search_page import notes, oracle_seeds
    from benchmarks.tables import search_summary_table

    figures = _loaded("docs/benchmarks/search.json")
    table = search_summary_table(figures)
    assert len(table.splitlines()) == 2 + len(figures["schedulers"])
    fewer = copy.deepcopy(figures)
    del fewer["schedulers"]["random"]
    assert "| random |" in table and "| random |" not in search_summary_table(fewer)
    fewer["schedulers"]["decision"]["share_of_gap"] = 0.4567
    fewer["oracle_beaten_on"] = [{"seed": 3, "oracle": 9, "sooner": {"decision": 7}}]
    assert "| 0.46 |" in search_summary_table(fewer)
    assert "on 1 of the 100 seeds some row catches the robber sooner than it" in " ".join(
        notes(fewer).split()
    )
    then = {"step": 7, "distance_m": 1.01, "bearing_deg": -5.3, "detected": True, "missed": "range"}
    fewer["oracle_beaten_on"][0]["oracle_then"] = then
    listed = " ".join(oracle_seeds(fewer).split())
    assert "seed 3: the oracle 9; `decision` 7. At step 7 the robber stood 1.01 m from the oracle" in listed
    assert "farther than the capture range" in listed


def test_the_rows_to_come_fit_the_readme() -> None:
    """The README's 110 columns hold the longest row name to come, a share of the gap, slow decisions
    and wide pairings."""
    from benchmarks.tables import search_summary_table

    figures = _loaded("docs/benchmarks/search.json")
    row = {**copy.deepcopy(figures["schedulers"]["decision 68"]), "share_of_gap": 0.712}
    row["decision_ms"] = {**row["decision_ms"], "median": 1234.5}
    figures["schedulers"]["lookahead 68 swift"] = row
    pair = {**figures["paired"]["decision 68 vs random 68"], "wins": 100, "losses": 100}
    figures["paired"]["lookahead 68 swift vs none"] = {**pair, "mean_difference": -33.33}
    figures["paired"]["decision 68 vs lookahead 68 swift"] = {**pair, "mean_difference_ci95": [10.23, 13.46]}
    lines = search_summary_table(figures).splitlines()
    assert any(line.startswith("| lookahead 68 swift | 21.9 [") and "| 0.71 |" in line for line in lines)
    assert max(len(line) for line in lines) <= 110


def test_the_power_rows_pair_the_seeds_both_rows_caught_across_both_tuning_runs() -> None:
    from benchmarks.documents import questions_page as q
    from sim.sweeps.statistics import detectable

    def run(rows: dict[str, list[int | None]], first: int) -> dict:
        return {
            "episodes": [
                {"scheduler": row, "seed": first + i, "captured": s is not None, "capture_step": s or 0}
                for row, steps in rows.items()
                for i, s in enumerate(steps)
            ]
        }

    tuning = run({q.INCUMBENT: [10, 20, 30], q.NETWORK: [8, 16, None]}, 100)
    localize = run({q.INCUMBENT: [10, 20, 30], q.LOCALIZE: [5, 25, 27]}, 100)  # the incumbent's again
    search = run({q.INCUMBENT: [4, 6], q.LOCALIZE: [3, 9]}, 0)
    rows = {(row, other): (t, r) for row, other, t, r in q.power_rows(search, tuning, localize)}
    tuned, reported = rows[(q.LOCALIZE, q.INCUMBENT)]
    assert tuned == detectable([-5, 5, -3]) and reported == detectable([-1, 3])
    assert rows[(q.NETWORK, q.INCUMBENT)] == (detectable([-2, -4]), None)  # seed 102: the network missed
    assert rows[(q.TEACHER, q.INCUMBENT)] == (None, None)  # a row that ran on neither block
    table = q.power_table(search, tuning, localize)
    line = next(x for x in table.splitlines() if x.startswith(f"| `{q.NETWORK}` vs `{q.INCUMBENT}`"))
    assert line.endswith("| -3.0 ± 2.0 | 1.4 | - | - | - |")  # s.d. sqrt(2), 1.96 s.d. / sqrt(2 seeds)


def test_the_wide_block_says_which_way_rule_3s_criterion_goes() -> None:
    from benchmarks.documents import questions_page as q
    from benchmarks.search import figures_from

    rows = []
    for seed in range(40):  # the network 3 steps sooner on every seed but one; the rule 1 step later on all
        base = 10 + seed % 7
        for row, step in ((q.INCUMBENT, base), (q.NETWORK, base - 3 + 9 * (seed == 0)), (q.RULE, base + 1)):
            rows.append({"scheduler": row, "seed": seed, "captured": True, "capture_step": step, "steps": 60,
                         "mean_entropy": 1.0, "mean_map_error_m": 1.0, "questions": 1, "collisions": 0,
                         "decision_ms": [1.0]})  # fmt: skip
    wide = figures_from(rows, [q.INCUMBENT, q.NETWORK, q.RULE], 40, 200, 60)
    lines = q.wide_table(wide).splitlines()
    verdict = {line.split(" | ")[0][2:]: line.rsplit(" | ", 1)[1][:-2] for line in lines if " vs " in line}
    assert verdict[f"`{q.NETWORK}` vs `{q.INCUMBENT}`"] == "sooner"
    assert verdict[f"`{q.RULE}` vs `{q.INCUMBENT}`"] == "later"
    assert verdict[f"`{q.NETWORK}` vs `{q.RULE}`"] == "sooner"
    assert "seeds 200-239" in q.wide_reading(wide)
