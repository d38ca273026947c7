"""Write benchmarks/results/setup_py312.json from the two timed set-up runs with CPython 3.12 (pyenv 3.12.1).

The runs were timed by a shell wrapper (`start=$(date +%s); CMD; echo rc seconds loadavg > result.txt`):
  1. `pip wheel --no-deps pybullet==3.2.7` in a fresh 3.12 venv (the sdist build; pip caches the wheel)
  2. `make setup PYTHON=/root/.pyenv/versions/3.12.1/bin/python3.12` in a clean clone (pybullet from the cache)
This script only parses their result lines (rc=.. seconds=.. loadavg=..) and records them with provenance.

    .venv/bin/python scripts/record_py312_setup.py /tmp/fox312/result.txt /tmp/fox312/clone/setup_result.txt
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from vs_interfaces.provenance import write_result


def parse(path: str) -> dict:
    text = Path(path).read_text()
    m = re.search(r"rc=(\d+) seconds=(\d+) loadavg=([\d.]+) ([\d.]+) ([\d.]+)", text)
    if not m:
        raise SystemExit(f"{path}: no result line")
    return {
        "exit_code": int(m.group(1)),
        "seconds": int(m.group(2)),
        "loadavg_at_end": [float(m.group(3)), float(m.group(4)), float(m.group(5))],
    }


def main() -> None:
    wheel, setup = parse(sys.argv[1]), parse(sys.argv[2])
    figures = {
        "python": "CPython 3.12.1 (pyenv)",
        "pybullet_sdist_build": {**wheel, "command": "pip wheel --no-deps pybullet==3.2.7"},
        "make_setup_with_cached_pybullet": {
            **setup,
            "command": "make setup PYTHON=/root/.pyenv/versions/3.12.1/bin/python3.12 (clean clone)",
        },
        "note": "measured on the shared 2-core machine with up to 8 other sessions building and testing "
        "(load average 10-28 during the runs); not a quiet-machine figure",
    }
    write_result(
        Path(__file__).resolve().parent.parent / "benchmarks" / "results" / "setup_py312.json",
        figures,
        command=sys.argv,
    )


if __name__ == "__main__":
    main()
