"""Each package README's parameter table is the one scripts/param_tables.py generates from its parameter table (a
README that differs fails here; the table code itself: tests/unit/test_param_tables.py)."""

import importlib.util
from pathlib import Path

import pytest

from vs_interfaces.params import replace_table

REPO = Path(__file__).resolve().parents[2]


def _script():
    spec = importlib.util.spec_from_file_location("param_tables", REPO / "scripts" / "param_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_readme_table_is_the_one_its_specs_give():
    tables = _script()
    assert set(tables.TABLES) == {
        "vs_sim.params",
        "vs_servo.params",
        "vs_recognition.params",
        "vs_mobile_target.params",
    }
    assert tables.stale() == [], "run .venv/bin/python scripts/param_tables.py --write"


def test_a_readme_that_differs_is_found_and_rewritten():
    tables = _script()
    path = REPO / tables.TABLES["vs_servo.params"]
    text = path.read_text()
    assert "| `k_pp` | `1.2` |" in text
    edited = text.replace("| `k_pp` | `1.2` |", "| `k_pp` | `1.5` |")  # a hand edit of the default
    assert tables.expected("vs_servo.params", edited) == text  # the check sees it; --write restores it
    with pytest.raises(ValueError, match="no marked parameter table"):
        replace_table("# no markers here\n", "vs_servo.params", "| table |")
