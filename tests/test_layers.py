"""The layers the folders show: imports point downward only (also between the parts of sim/), and the lower
layers import quietly."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# Bottom to top: a module may import its own layer and the layers below it, never one above (assets/ is the
# package data: the scenes and checkpoints, and where they are).
LAYERS = ("assets", "world", "estimation", "planning", "sim")
# Inside sim/, each job's subpackage and the parts of sim/ it may import; the modules at sim/'s top (the
# commands and the Gymnasium env) may import every part, and no part imports them.
SIM_PARTS = {
    "environments": {"environments"},
    "outputs": {"environments", "outputs"},
    "sweeps": {"environments", "sweeps"},
    "person": {"environments", "outputs", "person"},
}
# Inside planning/, each job's folder and the folders it may import (a solver in planners/ imports nothing
# of the problems it is run on); planning/errors.py is imported by every part, and planning/registry.py
# (the table of schedulers) by none.
PLANNING_PARTS = {
    "motion": {"motion"},
    "questions": {"motion", "questions"},
    "voi": {"motion", "questions", "voi"},
    "learned": {"motion", "questions", "learned"},
    "planners": {"questions", "planners"},
    "problems": {"motion", "questions", "voi", "planners", "problems"},
}
PLANNING_TOP = {"errors", "registry"}  # the modules at planning/'s top (besides __init__.py)
MAX_FUNCTION_LINES = 60
MAX_PLANNING_MODULE_LINES = 400


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out |= {f"{node.module}.{alias.name}" for alias in node.names}  # `from sim import run` too
    return out


def _imported_packages(path: Path) -> set[str]:
    return {name.split(".")[0] for name in _imported_modules(path)}


def _sim_part(module: str) -> str:
    """The part of sim/ a module of it belongs to: its subpackage, or 'top' (commands, the Gymnasium env)."""
    part = module.split(".")[1]
    return part if part in SIM_PARTS else "top"


def _sim_parts_imported(path: Path) -> set[str]:
    return {_sim_part(m) for m in _imported_modules(path) if m.startswith("sim.")}


@pytest.mark.parametrize("package", LAYERS)
def test_imports_point_downward_only(package: str) -> None:
    allowed = set(LAYERS[: LAYERS.index(package) + 1])
    for path in _modules(package):
        upward = (_imported_packages(path) & set(LAYERS)) - allowed
        assert not upward, f"{path.relative_to(ROOT)} imports the higher layer(s) {sorted(upward)}"


def test_the_layer_check_would_catch_an_upward_import(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("from sim.environments.episode import Episode\nimport planning.voi.exact\n")
    assert _imported_packages(bad) & set(LAYERS) == {"sim", "planning"}


@pytest.mark.parametrize("part", sorted(SIM_PARTS))
def test_each_part_of_sim_imports_only_the_parts_it_builds_on(part: str) -> None:
    folder = ROOT / "sim" / part
    assert any(folder.rglob("*.py")), f"sim/{part}/ holds no module"
    for path in sorted(folder.rglob("*.py")):
        beyond = _sim_parts_imported(path) - SIM_PARTS[part]
        assert not beyond, f"{path.relative_to(ROOT)} imports sim's part(s) {sorted(beyond)}"


def test_the_sim_check_would_catch_a_part_importing_a_command(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("from sim import run\nfrom sim.person import guard\nimport sim.environments.task\n")
    assert _sim_parts_imported(bad) == {"top", "person", "environments"}
    assert _sim_parts_imported(bad) - SIM_PARTS["outputs"] == {"top", "person"}


def _planning_parts_imported(path: Path) -> set[str]:
    return {m.split(".")[1] for m in _imported_modules(path) if m.startswith("planning.")}


@pytest.mark.parametrize("part", sorted(PLANNING_PARTS))
def test_each_part_of_planning_imports_only_the_parts_it_builds_on(part: str) -> None:
    folder = ROOT / "planning" / part
    assert any(folder.glob("*.py")), f"planning/{part}/ holds no module"
    for path in sorted(folder.rglob("*.py")):
        beyond = _planning_parts_imported(path) - PLANNING_PARTS[part] - {"errors"}
        assert not beyond, f"{path.relative_to(ROOT)} imports planning's part(s) {sorted(beyond)}"


def test_planning_is_folders_by_job_with_small_modules() -> None:
    top = {p.stem for p in (ROOT / "planning").glob("*.py")} - {"__init__"}
    folders = {p.name for p in (ROOT / "planning").iterdir() if p.is_dir() and p.name != "__pycache__"}
    assert top == PLANNING_TOP and folders == set(PLANNING_PARTS)
    long = [
        f"{p.relative_to(ROOT)} ({n} lines)"
        for p in _modules("planning")
        if (n := len(p.read_text().splitlines())) > MAX_PLANNING_MODULE_LINES
    ]
    assert not long, "planning modules over 400 lines: " + "; ".join(long)


def test_the_planning_check_would_catch_a_solver_importing_its_problem(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("from planning.problems.capture import CaptureProblem\nimport planning.motion.paths\n")
    assert _planning_parts_imported(bad) - PLANNING_PARTS["planners"] == {"problems", "motion"}


@pytest.mark.parametrize(
    "package", ["assets", "world", "estimation", pytest.param("planning", marks=pytest.mark.slow)]
)  # planning/ imports torch
def test_importing_a_lower_layer_loads_no_mujoco_and_sets_no_variable(package: str) -> None:
    modules = sorted(
        ".".join((package, *p.relative_to(ROOT / package).with_suffix("").parts)).removesuffix(".__init__")
        for p in _modules(package)
    )
    # Third-party libraries go first (OpenCV's import sets LD_LIBRARY_PATH itself): the check is of the
    # project's own modules.
    script = (
        "import os, sys, importlib\n"
        "import numpy, scipy.sparse, scipy.ndimage, scipy.special, cv2, casadi\n"
        "before = dict(os.environ)\n"
        f"for name in {modules!r}: importlib.import_module(name)\n"
        "assert 'mujoco' not in sys.modules, 'mujoco was imported'\n"
        "assert dict(os.environ) == before, 'the environment changed'\n"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "MUJOCO_GL"}
    result = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_no_import_cycles_between_modules() -> None:
    graph: dict[str, set[str]] = {}
    for package in LAYERS:
        for path in _modules(package):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
            tree = ast.parse(path.read_text())
            deps = {
                n.module
                for n in ast.walk(tree)
                if isinstance(n, ast.ImportFrom) and n.level == 0 and n.module
            }
            graph[name] = {d for d in deps if d.split(".")[0] in LAYERS}
    visiting: set[str] = set()
    done: set[str] = set()

    def visit(node: str, trail: list[str]) -> None:
        if node in done or node not in graph:
            return
        assert node not in visiting, f"import cycle: {' -> '.join([*trail, node])}"
        visiting.add(node)
        for dep in graph[node]:
            visit(dep, [*trail, node])
        visiting.discard(node)
        done.add(node)

    for node in graph:
        visit(node, [])


def test_no_function_is_longer_than_sixty_lines() -> None:
    long = []
    for package in (*LAYERS, "benchmarks"):
        for path in _modules(package):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                    lines = node.end_lineno - node.lineno + 1  # type: ignore[operator]
                    if lines > MAX_FUNCTION_LINES:
                        long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines} lines)")
    assert not long, "functions over 60 lines: " + "; ".join(long)


def _private_names_imported(path: Path) -> set[str]:
    """The underscore names a module takes from another module of the project (`from benchmarks.cnn import
    _digest`): a helper that two modules share is public, or lives where both can name it."""
    tree = ast.parse(path.read_text())
    return {
        f"{node.module}.{alias.name}"
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module
        if node.module.split(".")[0] in (*LAYERS, "benchmarks")
        for alias in node.names
        if alias.name.startswith("_") and alias.name != "__version__"
    }


def test_no_benchmark_imports_a_private_helper_of_another_module() -> None:
    private = [
        f"{p.relative_to(ROOT)}: {sorted(names)}"
        for p in _modules("benchmarks")
        if (names := _private_names_imported(p))
    ]
    assert not private, "private helpers imported across modules: " + "; ".join(private)


def test_the_private_import_check_would_catch_one(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text(
        "from benchmarks.cnn import _digest, inference_ms\nfrom benchmarks._timing import median_ms\n"
    )
    assert _private_names_imported(bad) == {"benchmarks.cnn._digest"}
