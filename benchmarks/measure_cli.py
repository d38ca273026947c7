"""The command line the recognition benchmarks share (imported by name: a benchmark's folder is on sys.path):
``--quick`` (short settings, nothing written) and ``--write-docs`` (tables from the result JSON), and the
measurement itself under a ``LoadSampler``, written with its provenance by ``write_result``."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from vs_interfaces.provenance import LoadSampler, write_result


def parser(doc: str | None) -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="short settings; nothing is written")
    ap.add_argument("--write-docs", action="store_true", help="write the tables from the result JSON")
    return ap


def measure_and_write(result: Path, measure: Callable[[], dict[str, Any]], *, quick: bool) -> int:
    """Run ``measure`` under a load sampler, print its wall time, write ``result`` (unless ``quick``)."""
    t0 = time.perf_counter()
    with LoadSampler() as load:
        figures = measure()
    print(f"{time.perf_counter() - t0:.0f} s")
    if not quick:
        write_result(result, figures, load=load, command=sys.argv)
        print(f"wrote {result}")
    return 0
