#!/usr/bin/env python3
"""Compare two recordings message by message: the check behind "a change records the same messages on every
topic" (lockstep runs of the same scenario and seed, one before and one after a change).

    .venv/bin/python scripts/compare_recordings.py before/run.mcap after/run.mcap [--json out.json]

Per topic of the first recording, messages are keyed by header stamp (``/clock`` by its time, a message without a
stamp by its order on the topic) and compared
whole, with the wall-clock fields blanked (PoseEstimate.processing_time / dropped_frames, the /diagnostics
counters and levels: health is wall-clock driven). A frame re-published at start-up keeps its first copy; the
runs may stop a few frames apart, so the frames both recordings hold are compared. Exit 1 when a common frame
differs or a topic of the first recording is missing from the second.
"""

from __future__ import annotations

import argparse
import sys

WALL_CLOCK_TOPICS = {"/diagnostics", "/rosout"}


def content(path: str) -> dict[str, dict[tuple[int, str], str]]:
    from mcap_ros2.decoder import DecoderFactory

    from vs_interfaces.mcap_core import TolerantReader

    factory, out = DecoderFactory(), {}
    for schema, channel, message in TolerantReader(path).messages():
        if channel.topic in WALL_CLOCK_TOPICS:
            continue
        m = factory.decoder_for("cdr", schema)(message.data)
        if hasattr(m, "processing_time"):
            m.processing_time, m.dropped_frames = 0.0, 0
        topic = out.setdefault(channel.topic, {})
        topic.setdefault(_key(m, len(topic)), repr(m))
    return out


def _key(m, ordinal: int) -> tuple[int, str]:
    """(frame stamp [ns], which publisher): the header's stamp (/clock: its time). A tf2_msgs/TFMessage is keyed by
    its first transform's stamp and its child frames (several nodes publish /tf for the same frame, in an order
    that depends on timing); a message without a stamp (std_msgs/String such as /robot_description) by its order
    on the topic."""
    t = getattr(m, "clock", None) or getattr(getattr(m, "header", None), "stamp", None)
    who = ""
    if t is None and getattr(m, "transforms", None):
        t = m.transforms[0].header.stamp
        who = ",".join(tf.child_frame_id for tf in m.transforms)
    return (ordinal, "") if t is None else (t.sec * 1_000_000_000 + t.nanosec, who)


def compare(a: dict, b: dict) -> dict[str, dict]:
    report = {}
    for topic in sorted(a):
        common = sorted(set(a[topic]) & set(b.get(topic, {})))
        diff = [t for t in common if a[topic][t] != b[topic][t]]
        report[topic] = {
            "frames_a": len(a[topic]),
            "frames_b": len(b.get(topic, {})),
            "common": len(common),
            "differ": len(diff),
            "first_difference_s": diff[0][0] * 1e-9 if diff else None,
        }
    return report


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
