#!/usr/bin/env python3
"""The parameter table of each node's README, generated from the node's ``SPECS`` (the single source).

    .venv/bin/python scripts/param_tables.py           # check: exit 1 and name each README that differs
    .venv/bin/python scripts/param_tables.py --write   # rewrite the marked section of each README

Each README holds its table between the markers of ``vs_interfaces.params`` (``TABLE_BEGIN`` / ``TABLE_END``);
nothing outside them is touched. ``tests/docs/test_readme_param_tables.py`` runs the check (make check-docs).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from vs_interfaces.health import HEALTH_SPECS  # noqa: E402
from vs_interfaces.params import markdown_table, replace_table  # noqa: E402

#: params module -> the README that shows its table
TABLES = {
    "vs_sim.params": "vs_sim/README.md",
    "vs_servo.params": "vs_servo/README.md",
    "vs_recognition.params": "vs_recognition/README.md",
    "vs_mobile_target.params": "vs_mobile_target/README.md",
}


def expected(module: str, readme: str) -> str:
    """The README text with the table of ``module`` regenerated (its ``SPECS``, then the parameters every
    node declares: ``vs_interfaces.health.HEALTH_SPECS``)."""
    specs = tuple(importlib.import_module(module).SPECS) + tuple(HEALTH_SPECS)
    try:
        return replace_table(readme, module, markdown_table(specs))
    except ValueError as exc:
        raise SystemExit(f"{TABLES[module]}: {exc}") from None


def stale() -> list[str]:
    """The READMEs whose table differs from their ``SPECS``."""
    out = []
    for module, path in TABLES.items():
        text = (REPO / path).read_text()
        if expected(module, text) != text:
            out.append(path)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--write", action="store_true", help="rewrite the marked tables (default: only check)")
    a = ap.parse_args(argv)
    if a.write:
        for module, path in TABLES.items():
            p = REPO / path
            text = p.read_text()
            new = expected(module, text)
            if new != text:
                p.write_text(new)
                print(f"wrote {path}")
        return 0
    bad = stale()
    for path in bad:
        print(
            f"{path}: the parameter table differs from its SPECS; run scripts/param_tables.py --write", file=sys.stderr
        )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
