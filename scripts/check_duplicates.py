"""Fail (exit 1) when the `duplicates` tool finds a pair of places in production code (used by `make lint`).

`duplicates` always exits 0 and reads the whole tree; this keeps the rows whose two sides are both in
production code (paths starting with one of the given prefixes, default ``vs_``) and fails if any remain, or
if the tool could not read everything. Rows the tool marks ``boilerplate`` (what they share is mostly thin:
punctuation, keywords, a shape that recurs across a folder) are listed but do not fail the check, and so are
the reviewed file pairs of ``scripts/duplicates_baseline.txt`` (each with its reason: a list to burn down). Without
the tool installed the check says so and fails.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

ROW = re.compile(r"^D\d+ (\S+?):\d+-\d+ ~ (\S+?):\d+-\d+")
BASELINE = Path(__file__).with_name("duplicates_baseline.txt")


def pair_of(row: str) -> frozenset[str]:
    m = ROW.match(row)
    return frozenset((m[1], m[2])) if m else frozenset()


def baseline() -> set[frozenset[str]]:
    """The reviewed file pairs (order-free) that are listed but do not fail."""
    pairs = set()
    for line in BASELINE.read_text().splitlines():
        words = line.split("#", 1)[0].split()
        if len(words) == 2:
            pairs.add(frozenset(words))
    return pairs


def main(argv: list[str]) -> int:
    prefixes = tuple(argv) or ("vs_",)
    tool = shutil.which("duplicates")
    if tool is None:
        print("duplicates: the tool is not installed on this machine (see the README, Tooling)", file=sys.stderr)
        return 1
    out = subprocess.run([tool, "--most", "200", "--seconds", "120"], capture_output=True, text=True, check=False)
    lines = out.stdout.splitlines()
    production = [
        ln for ln in lines if (m := ROW.match(ln)) and m[1].startswith(prefixes) and m[2].startswith(prefixes)
    ]
    known = baseline()
    rows = [ln for ln in production if "boilerplate" not in ln and pair_of(ln) not in known]
    incomplete = [ln for ln in lines if ln.startswith("incomplete:")]
    for ln in production + incomplete:
        print(ln)
    if rows or incomplete:
        print(f"duplicates: {len(rows)} pair(s) in production code", file=sys.stderr)
        return 1
    print(f"duplicates: no pair outside the reviewed baseline ({len(production)} listed above)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
