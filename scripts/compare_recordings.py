#!/usr/bin/env python3
"""Compare two recordings message by message: the check behind "a change records the same messages on every
topic" (lockstep runs of the same scenario and seed, one before and one after a change).

    .venv/bin/python scripts/compare_recordings.py before/run.mcap after/run.mcap [--json out.json]

Per topic of the first recording, messages are keyed by header stamp (``/clock`` by its time, a message without a
stamp by its order on the topic) and compared
whole, with the wall-clock fields blanked (PoseEstimate.processing_time / dropped_frames, the /diagnostics
counters and levels: health is wall-clock driven). A frame re-published at start-up keeps its first copy; the
runs may stop a few frames apart, so the frames both recordings hold are compared. Exit 1 when a common frame
differs or a topic of the first recording is missing from the second. The comparison itself: vs_analysis/compare.py.
"""

from __future__ import annotations

import argparse
import sys

from vs_analysis.compare import WALL_CLOCK_TOPICS, compare, content  # noqa: F401 - the script's API


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--json", help="write the per-topic report here (with provenance)")
    ap.add_argument("--note", default="", help="what a and b are (e.g. the commits they ran at), kept in the JSON")
    args = ap.parse_args(argv)
    report = compare(content(args.a), content(args.b))
    ok = True
    for topic, r in report.items():
        bad = r["differ"] > 0 or r["common"] == 0
        ok &= not bad
        print(
            f"{'DIFF' if bad else 'same'}  {topic:40s} common {r['common']:5d} (a {r['frames_a']}, b {r['frames_b']})"
            + (f", {r['differ']} differ, first at {r['first_difference_s']:.4f} s" if r["differ"] else "")
        )
    if args.json:
        from vs_interfaces.provenance import write_result

        write_result(
            args.json,
            {"a": args.a, "b": args.b, "note": args.note, "identical_on_common_frames": ok, "topics": report},
            command=sys.argv,
        )
    print("identical on every common frame of every topic" if ok else "recordings DIFFER")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
