"""Two recordings compared message by message: the check behind "a change records the same messages on every topic"
(lockstep runs of the same scenario and seed; ``scripts/compare_recordings.py``) and behind "a replay with the
recorded settings gives the recorded estimates" (``vs-replay``).

Per topic, messages are keyed by header stamp (``/clock`` by its time, a message without a stamp by its order on the
topic) and compared whole, with the wall-clock fields blanked (PoseEstimate.processing_time / dropped_frames; the
/diagnostics and /rosout topics are left out: health is wall-clock driven). A frame re-published at start-up keeps its
first copy; the recordings may stop a few frames apart, so the frames both hold are compared.
"""

from __future__ import annotations

from pathlib import Path

from vs_interfaces.mcap_core import TolerantReader

WALL_CLOCK_TOPICS = frozenset({"/diagnostics", "/rosout"})


def content(path: str | Path, topics: set[str] | None = None) -> dict[str, dict[tuple[int, str], str]]:
    """``{topic: {key: repr of the message}}`` of a recording (of ``topics`` only, default every topic but the
    ``WALL_CLOCK_TOPICS``), wall-clock fields blanked, the first message of each key kept."""
    from mcap_ros2.decoder import DecoderFactory

    factory, out = DecoderFactory(), {}
    for schema, channel, message in TolerantReader(path).messages():
        if channel.topic in WALL_CLOCK_TOPICS or (topics is not None and channel.topic not in topics):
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
    """Per topic of ``a`` (``content``): frames in each, frames both hold, how many of those differ and the first
    that does [s]."""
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
