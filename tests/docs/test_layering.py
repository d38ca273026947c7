"""The layering rules of pyproject.toml ([tool.importlinter]) fail the build when broken: between the packages,
and inside each node package (the parameter table a leaf: a table that imports its package's core back, or a
core that imports the settings, is a cycle).

The suite's packages and pyproject.toml are copied into a temporary directory and the real checker
(``lint-imports``, what ``make lint`` runs) is run on the copy twice: as it is (every contract kept), and with
every case's one added import at once (each case then finds its own violation reported under its own contract)."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

pytestmark = pytest.mark.process

REPO = Path(__file__).resolve().parents[2]
LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"
PACKAGES = sorted(p.name for p in REPO.glob("vs_*") if (p / "__init__.py").is_file())
CONTRACTS = [
    c["name"] for c in tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["importlinter"]["contracts"]
]
PACKAGES_CONTRACT = "Packages depend one way: contract <- nodes (independent) <- analysis <- bringup <- test harness"
RCLPY_CONTRACT = "Pure cores import no rclpy (the node modules are the only ROS side)"


def _inside(package: str) -> str:
    return f"{package} inside: params <- cores <- settings <- node"


#: (module, the added import, the contract it breaks, the importer and imported its report names)
CASES = [
    # a node package imports another
    ("vs_servo.tuning_probe", "import vs_sim.core", PACKAGES_CONTRACT, "vs_servo", "vs_sim"),
    ("vs_sim.world", "from vs_mobile_target import drive", PACKAGES_CONTRACT, "vs_sim", "vs_mobile_target"),
    # the contract imports up; analysis -> bringup; runtime -> test harness
    ("vs_interfaces.se3", "import vs_servo.control", PACKAGES_CONTRACT, "vs_interfaces", "vs_servo"),
    ("vs_analysis.metrics", "from vs_bringup import run", PACKAGES_CONTRACT, "vs_analysis", "vs_bringup"),
    ("vs_bringup.run", "import vs_testing.harness", PACKAGES_CONTRACT, "vs_bringup", "vs_testing"),
    ("vs_servo.control", "import rclpy", RCLPY_CONTRACT, "vs_servo.control", "rclpy"),  # a pure core imports rclpy
    # inside a node package: the table imports its core back (a cycle), a core imports the settings or the node
    ("vs_sim.params", "import vs_sim.core", _inside("vs_sim"), "vs_sim.params", "vs_sim.core"),
    (
        "vs_recognition.params",
        "from vs_recognition import mff",
        _inside("vs_recognition"),
        "vs_recognition.params",
        "vs_recognition.mff",
    ),
    (
        "vs_mobile_target.params",
        "import vs_mobile_target.target",
        _inside("vs_mobile_target"),
        "vs_mobile_target.params",
        "vs_mobile_target.target",
    ),
    ("vs_servo.control", "from vs_servo import settings", _inside("vs_servo"), "vs_servo.control", "vs_servo.settings"),
    ("vs_sim.settings", "import vs_sim.node", _inside("vs_sim"), "vs_sim.settings", "vs_sim.node"),
]


def _copy(tmp: Path) -> Path:
    for name in PACKAGES:
        shutil.copytree(REPO / name, tmp / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(REPO / "pyproject.toml", tmp / "pyproject.toml")
    return tmp


def _lint(root: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(root), COLUMNS="500")  # wide: a contract's name on one line
    return subprocess.run(
        [str(LINT_IMPORTS), "--no-cache"], cwd=root, env=env, capture_output=True, text=True, timeout=120
    )


def _add_import(root: Path, module: str, line: str) -> None:
    f = root / (module.replace(".", "/") + ".py")
    if not f.exists():
        f.write_text('"""A new module of the package."""\n')
    f.write_text(f.read_text() + f"\n{line}  # deliberate violation\n")


def broken_sections(stdout: str) -> dict[str, str]:
    """Each broken contract's part of the report (after "Broken contracts"), by contract name."""
    tail = stdout.partition("Broken contracts")[2]
    headings = ((n, re.search(rf"^{re.escape(n)}\n-+$", tail, re.M)) for n in CONTRACTS)
    starts = sorted((m.start(), n) for n, m in headings if m)
    ends = [s for s, _ in starts[1:]] + [len(tail)]
    return {n: tail[s:e] for (s, n), e in zip(starts, ends, strict=True)}


@pytest.fixture(scope="module")
def every_rule_broken(tmp_path_factory) -> subprocess.CompletedProcess:
    root = _copy(tmp_path_factory.mktemp("broken"))
    for module, line, *_ in CASES:
        _add_import(root, module, line)
    return _lint(root)


def test_the_tree_keeps_every_contract(tmp_path):
    r = _lint(_copy(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"Contracts: {len(CONTRACTS)} kept, 0 broken." in r.stdout, r.stdout
    assert PACKAGES_CONTRACT in CONTRACTS and RCLPY_CONTRACT in CONTRACTS


def test_every_contract_has_a_case_that_breaks_it():
    assert {contract for _m, _l, contract, *_ in CASES} == set(CONTRACTS)


@pytest.mark.parametrize("module, line, contract, importer, imported", CASES, ids=[f"{c[0]}:{c[1]}" for c in CASES])
def test_a_broken_rule_fails_the_check(every_rule_broken, module, line, contract, importer, imported):
    r = every_rule_broken
    assert r.returncode != 0, f"lint-imports passed with the deliberate violations:\n{r.stdout}"
    assert f"{contract} BROKEN" in r.stdout, r.stdout
    section = broken_sections(r.stdout).get(contract, "")
    # the contract's report has a paragraph for this importer, and its first chain starts at the added import
    m = re.search(
        rf"^{re.escape(importer)} is not allowed to import {re.escape(imported)}:\n\n-\s+(\S+) -> (\S+)", section, re.M
    )
    assert m, f"`{line}` in {module} is not reported under {contract!r}:\n{section or r.stdout}"
    target = line.split()[1] if line.startswith("import ") else f"{line.split()[1]}.{line.split()[3]}"
    assert (m[1], m[2]) == (module, target), m[0]
