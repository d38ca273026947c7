"""The layering rules of pyproject.toml ([tool.importlinter]) fail the build when broken.

Each case copies the suite's packages and pyproject.toml into a temporary directory, breaks one rule there
with one added import, and runs the real checker (``lint-imports``, what ``make lint`` runs) on the copy."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"
PACKAGES = sorted(p.name for p in REPO.glob("vs_*") if (p / "__init__.py").is_file())


def _copy(tmp: Path) -> Path:
    for name in PACKAGES:
        shutil.copytree(REPO / name, tmp / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp / "pyproject.toml")
    return tmp


def _lint(root: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run(
        [str(LINT_IMPORTS), "--no-cache"], cwd=root, env=env, capture_output=True, text=True, timeout=120
    )


def _add_import(root: Path, module: str, line: str) -> None:
    f = root / (module.replace(".", "/") + ".py")
    f.write_text(f.read_text() + f"\n{line}  # deliberate violation\n")


def test_the_tree_keeps_every_contract(tmp_path):
    r = _lint(_copy(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 broken" in r.stdout and "broken" in r.stdout


@pytest.mark.parametrize(
    "module, line, importer, imported",
    [
        ("vs_servo.tuning_probe", "import vs_sim.core", "vs_servo", "vs_sim"),  # a node package imports another
        ("vs_sim.world", "from vs_mobile_target import drive", "vs_sim", "vs_mobile_target"),
        ("vs_interfaces.se3", "import vs_servo.control", "vs_interfaces", "vs_servo"),  # the contract imports up
        ("vs_analysis.metrics", "from vs_bringup import run", "vs_analysis", "vs_bringup"),  # analysis -> bringup
        ("vs_bringup.run", "import vs_testing.harness", "vs_bringup", "vs_testing"),  # runtime -> test harness
        ("vs_servo.control", "import rclpy", "vs_servo.control", "rclpy"),  # a pure core imports rclpy
    ],
)
def test_a_broken_rule_fails_the_check(tmp_path, module, line, importer, imported):
    root = _copy(tmp_path)
    f = root / (module.replace(".", "/") + ".py")
    if not f.exists():
        f.write_text('"""A new module of the package."""\n')
    _add_import(root, module, line)
    r = _lint(root)
    assert r.returncode != 0, f"lint-imports passed with `{line}` in {module}:\n{r.stdout}"
    assert "BROKEN" in r.stdout and importer in r.stdout and imported in r.stdout, r.stdout
