"""``vs-analyze RUN.mcap [more.mcap ...] [--out DIR] [--no-plots]``: the paper's figures from recorded runs.

For each file it writes ``<stem>_figures.json``, ``<stem>_summary.md`` and PNG plots into ``--out``
(default: an ``analysis`` folder next to the file) and prints a short summary. Exit code 1 when a file
cannot be analysed (e.g. a needed topic is missing: the message names it).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .history import MissingTopicError
from .report import analyze_to, short_summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="vs-analyze", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", type=Path)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args(argv)
    code = 0
    for f in a.files:
        out = a.out or f.parent / "analysis"
        try:
            fig = analyze_to(f, out, plots=not a.no_plots)
        except (MissingTopicError, FileNotFoundError) as exc:
            print(f"vs-analyze: {exc}", file=sys.stderr)
            code = 1
            continue
        print(f"== {f}")
        print(short_summary(fig))
        print(f"written to {out}")
    return code


if __name__ == "__main__":
    sys.exit(main())
