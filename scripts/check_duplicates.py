"""Fail (exit 1) when the `duplicates` tool finds a pair of places in production code (used by `make lint`).

`duplicates` always exits 0 and reads the whole tree; this keeps the rows whose two sides are both in
production code (paths starting with one of the given prefixes, default ``vs_``) and fails if any remain, or
if the tool could not read everything. Rows the tool marks ``boilerplate`` (what they share is mostly thin:
punctuation, keywords, a shape that recurs across a folder) are listed but do not fail the check. Without the
tool installed the check says so and fails.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys

ROW = re.compile(r"^D\d+ (\S+?):\d+-\d+ ~ (\S+?):\d+-\d+")


def main(argv: list[str]) -> int:
    prefixes = tuple(argv) or ("vs_",)
    tool = shutil.which("duplicates")
    if tool is None:
        print("duplicates: the tool is not installed on this machine (see the README, Tooling)", file=sys.stderr)
        return 1
    out = subprocess.run([tool, "--most", "200", "--seconds", "120"], capture_output=True, text=True, check=False)
    lines = out.stdout.splitlines()
    production = [ln for ln in lines
                  if (m := ROW.match(ln)) and m[1].startswith(prefixes) and m[2].startswith(prefixes)]
    rows = [ln for ln in production if "boilerplate" not in ln]
    incomplete = [ln for ln in lines if ln.startswith("incomplete:")]
    for ln in production + incomplete:
        print(ln)
    if rows or incomplete:
        print(f"duplicates: {len(rows)} pair(s) in production code", file=sys.stderr)
        return 1
    print("duplicates: none in production code")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
