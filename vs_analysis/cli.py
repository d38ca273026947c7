"""``vs-analyze RUN.mcap [more.mcap ...] [--out DIR] [--no-plots]``: the paper's figures from recorded runs.

For each file it writes ``<stem>_figures.json``, ``<stem>_summary.md`` and PNG plots into ``--out``
(default: an ``analysis`` folder next to the file) and prints a short summary. A recording split by a respawned
recorder is read whole from its first file (``run.mcap``, then ``run.1.mcap`` ...). Exit code 1 when a file
cannot be analysed, with one line saying why: it does not exist, it is no MCAP file, it holds no topic of the suite
(the line lists the topics it has and the ones the analysis needs), or a needed topic is missing (named, with what
the file has). A truncated file (recorder killed) is analysed up to its last complete chunk and a warning says so.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vs_interfaces.mcap_core import NotMcapError

from .history import ForeignRecordingError, MissingTopicError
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
        except (MissingTopicError, ForeignRecordingError, NotMcapError, FileNotFoundError) as exc:
            print(f"vs-analyze: {exc}", file=sys.stderr)
            code = 1
            continue
        print(f"== {f}")
        print(short_summary(fig))
        print(f"written to {out}")
    return code


if __name__ == "__main__":
    sys.exit(main())
