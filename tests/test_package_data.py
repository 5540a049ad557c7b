"""What a wheel carries besides the code: every data file inside the packages is named by pyproject's
package-data, so an install that is not editable finds its scenes, checkpoints and web page (.ci/run builds a
wheel, installs it in a fresh environment and runs the main command from a temporary folder)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import assets
from sim.environments.scenarios import MODELS
from world.scenes import SCENES_DIR

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
PACKAGES = ("assets", "world", "estimation", "planning", "sim", "benchmarks")


def _data_files(package: str) -> set[Path]:
    """The files under a package that are not Python code (nor what running it leaves behind)."""
    return {
        p.relative_to(ROOT)
        for p in (ROOT / package).rglob("*")
        if p.is_file() and p.suffix not in {".py", ".pyc"} and "__pycache__" not in p.parts
    }


def _shipped(package_data: dict[str, list[str]]) -> set[Path]:
    """The files the package-data patterns name, as paths from the project's root."""
    out: set[Path] = set()
    for package, patterns in package_data.items():
        folder = ROOT / package.replace(".", "/")
        out |= {p.relative_to(ROOT) for pattern in patterns for p in folder.glob(pattern) if p.is_file()}
    return out


def test_every_data_file_in_the_packages_is_package_data() -> None:
    package_data = PYPROJECT["tool"]["setuptools"]["package-data"]
    data = set().union(*(_data_files(p) for p in PACKAGES))
    missing = data - _shipped(package_data)
    assert not missing, f"data files a wheel would leave out: {sorted(map(str, missing))}"
    assert Path("assets/scenes/fleming.xml") in data and Path("sim/person/web/page.html") in data


def test_the_check_would_catch_a_checkpoint_of_a_new_kind(tmp_path: Path) -> None:
    package_data = PYPROJECT["tool"]["setuptools"]["package-data"]
    without_npz = {**package_data, "assets": [p for p in package_data["assets"] if not p.endswith(".npz")]}
    assert Path("assets/models/gridworld_amdp.npz") not in _shipped(without_npz)
    assert Path("assets/models/gridworld_amdp.npz") in _shipped(package_data)


def test_the_data_package_is_installed_and_the_code_finds_its_files_through_it() -> None:
    assert "assets" in PYPROJECT["tool"]["setuptools"]["packages"]["find"]["include"]
    assert SCENES_DIR == assets.SCENES_DIR and MODELS == assets.MODELS_DIR
    assert (SCENES_DIR / "fleming.xml").is_file() and (MODELS / "fleming_depth1.pt").is_file()
