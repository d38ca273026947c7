"""The experiment layer's two tables.

``History`` — time × signals, Corke-style: one row per camera frame (``t`` [s]) and named signals whose first
axis is time (``h.q``, ``h.e0_dpsi``, ...). Both experiment kinds produce it — the pure-kinematic closed loop
(``kinematic_loop.KinematicLoop.run``) and a recorded run (``metrics.hand_pose_error``) — and the metrics
(``metrics.settling``, ``rms``, ...) take it, so the tuning's figures and the analysis' figures are the same
definitions on the same signals.

``Recording`` — a run's MCAP (ROS 2 profile) decoded per topic (``load_recording``). Decoding uses ``mcap_ros2``
(the MCAP project's ROS 2 decoder) on top of a record-by-record reader that also reads files whose recorder was
killed (no summary or footer): such a file is analysed up to where it ends, and ``Recording.truncated`` says so.
A recording a respawned recorder split (``run.mcap``, then ``run.1.mcap``, ``run.2.mcap`` ...: ``recording_parts``)
is read whole, part after part; ``Recording.parts`` lists them and a warning says where the recorder was down.
Every stream is indexed by the *frame stamp* (sim time of the camera frame it belongs to), which vs_sim,
vs_recognition and vs_servo all copy into their headers.
The per-frame topics are decoded at load; every other topic (/tf, /clock, the markers ...) when first asked for
(``LazyStreams``), so the analysis' memory grows with what it reads, not with every topic recorded.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from vs_interfaces.contract import IMAGE_TOPICS, TOPIC_TYPES, TOPICS
from vs_interfaces.mcap_core import TolerantReader
from vs_interfaces.se3 import quat_xyzw_to_se3


@dataclass
class History:
    """Time × signals: ``t`` (n,) [s] and ``signals[name]`` (n, ...), read as ``h.name`` or ``h["name"]``."""

    t: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float).reshape(-1)
        self.signals = {k: np.asarray(v) for k, v in self.signals.items()}
        for name, v in self.signals.items():
            if v.shape[:1] != self.t.shape:
                raise ValueError(f"signal {name!r} has {v.shape[0] if v.ndim else 0} rows, t has {len(self.t)}")

    @classmethod
    def from_rows(cls, t: list[float], rows: Mapping[str, list[Any]]) -> History:
        return cls(np.array(t, dtype=float), {k: np.array(v) for k, v in rows.items()})

    def __len__(self) -> int:
        return len(self.t)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def __getattr__(self, name: str) -> np.ndarray:
        signals = self.__dict__.get("signals")
        if signals is not None and name in signals:
            return signals[name]  # type: ignore[no-any-return]
        raise AttributeError(f"History has no signal {name!r} (signals: {sorted(signals or {})})")

    def select(self, mask: np.ndarray) -> History:
        """The rows where ``mask`` is true (e.g. ``h.select(h.t >= 8.0)``)."""
        return History(self.t[mask], {k: v[mask] for k, v in self.signals.items()})


class MissingTopicError(ValueError):
    def __init__(self, topic: str, path: Path, has: Mapping[str, str] | None = None):
        where = "" if has is None else f"; it has {_topic_list(has)}"
        super().__init__(f"{path}: topic {topic} is not in the recording (needed for this figure){where}")
        self.topic = topic


class ForeignRecordingError(ValueError):
    """An MCAP file with no topic of the suite's contract (another robot's, another program's)."""

    def __init__(self, path: Path, has: Mapping[str, str], needs: Mapping[str, str], wants: Mapping[str, str]):
        also = f"; its other figures want {_topic_list(wants)}" if wants else ""
        super().__init__(
            f"{path}: no topic of this suite is in the recording (another robot's?); it has {_topic_list(has)}; "
            f"the analysis needs {_topic_list(needs)}{also}"
        )


def _topic_list(types: Mapping[str, str]) -> str:
    """``/a (pkg/msg/A), /b (...)`` or ``no topics``."""
    return ", ".join(f"{t} ({types[t]})" for t in sorted(types)) if types else "no topics"


def _stamp(h) -> int:
    return int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)


def _se3(p) -> pin.SE3:
    return quat_xyzw_to_se3(
        (p.position.x, p.position.y, p.position.z),
        (p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w),
        tol=1e-2,
    )


@dataclass
class Stream:
    """One topic: frame stamps [ns], receive (log) and source (publish) wall times [ns], decoded messages."""

    stamps: np.ndarray
    log_ns: np.ndarray
    pub_ns: np.ndarray
    msgs: list

    def __len__(self) -> int:
        return len(self.msgs)


def _stream(rows: list[tuple[int, int, Any]]) -> Stream:
    """A topic's (log time, publish time, decoded message) rows as a ``Stream``: stamped by header, by the clock
    it carries (/clock), else by log time."""
    msgs = [r[2] for r in rows]
    if hasattr(msgs[0], "header"):
        stamps = np.array([_stamp(m.header) for m in msgs], dtype=np.int64)
    elif hasattr(msgs[0], "clock"):
        stamps = np.array([int(m.clock.sec) * 1_000_000_000 + int(m.clock.nanosec) for m in msgs], dtype=np.int64)
    else:
        stamps = np.array([r[0] for r in rows], dtype=np.int64)
    log = np.array([r[0] for r in rows], dtype=np.int64)
    return Stream(stamps, log, np.array([r[1] for r in rows], dtype=np.int64), msgs)


class LazyStreams(Mapping[str, Stream]):
    """``topic -> Stream``; a topic outside ``PER_FRAME_TOPICS`` is kept as its serialized messages and decoded
    when first asked for (a decoded MarkerArray or TFMessage takes ten times its bytes, and the analysis reads
    neither). Iterating, ``in`` and ``count`` decode nothing."""

    def __init__(self, raw: dict[str, list], decoded: dict[str, Stream]):
        self._raw = raw  # topic -> [(log_ns, publish_ns, data, decoder)]
        self._decoded = decoded

    def __getitem__(self, topic: str) -> Stream:
        if topic not in self._decoded:
            rows = self._raw.pop(topic)  # KeyError: not in the recording
            self._decoded[topic] = _stream([(log, pub, dec(data)) for log, pub, data, dec in rows])
        return self._decoded[topic]

    def __iter__(self):
        return iter([*self._decoded, *self._raw])

    def __len__(self) -> int:
        return len(self._decoded) + len(self._raw)

    def __contains__(self, topic: object) -> bool:
        return topic in self._decoded or topic in self._raw

    def count(self, topic: str) -> int:
        """Messages on ``topic`` (after the per-frame topics' repeats are dropped), without decoding them."""
        if topic in self._decoded:
            return len(self._decoded[topic])
        return len(self._raw.get(topic, ()))


@dataclass
class Recording:
    """A run's topics as recorded: ``streams[topic]``, the MCAP metadata, whether the file was cut short."""

    path: Path
    streams: Mapping[str, Stream]  #: a ``LazyStreams`` from ``load_recording``
    metadata: dict[str, dict[str, str]]
    truncated: bool
    warnings: list[str] = field(default_factory=list)
    repeats: dict[str, int] = field(default_factory=dict)  #: per-frame messages of an already seen stamp, dropped
    types: dict[str, str] = field(default_factory=dict)  #: every channel's topic -> message type (empty ones too)
    parts: list[Path] = field(default_factory=list)  #: the files read, in order (more than one: a split recording)

    def _count(self, topic: str) -> int:
        st = self.streams
        if isinstance(st, LazyStreams):
            return st.count(topic)
        return len(st[topic]) if topic in st else 0

    def has(self, topic: str) -> bool:
        return self._count(topic) > 0

    def stream(self, topic: str) -> Stream:
        if not self.has(topic):
            raise MissingTopicError(topic, self.path, self.types)
        return self.streams[topic]

    def require(self, needs: Mapping[str, str], wants: Mapping[str, str] | None = None) -> None:
        """Raise ``ForeignRecordingError`` when the recording holds no topic of the suite at all (saying which
        topics it has, which of ``needs`` (topic -> type) the analysis cannot do without and which ``wants`` its
        other figures use), ``MissingTopicError`` (naming what it has) when it lacks one of ``needs``."""
        if not set(self.types) & set(TOPIC_TYPES):
            raise ForeignRecordingError(self.path, self.types, needs, wants or {})
        for topic in needs:
            self.stream(topic)

    @property
    def run_info(self) -> dict:
        run = dict(self.metadata.get("run", {}))
        for k in ("parameters", "goal"):
            if k in run:
                try:
                    run[k] = json.loads(run[k])
                except ValueError:
                    pass
        return run

    # -- tables for notebooks ---------------------------------------------------------------------------
    def table(self, topic: str, max_array: int = 16) -> dict[str, np.ndarray]:
        """One topic as columns: ``stamp_ns``, ``log_ns``, ``publish_ns`` and every numeric or string field of the
        message, flattened (``pose.position.x``; arrays up to ``max_array`` long as ``q_dot_d[0]`` …)."""
        st = self.stream(topic)
        rows = [_flatten(m, "", max_array) for m in st.msgs]
        keys = list(dict.fromkeys(k for r in rows for k in r))
        cols = {"stamp_ns": st.stamps, "log_ns": st.log_ns, "publish_ns": st.pub_ns}
        for k in keys:
            cols[k] = np.array([r.get(k) for r in rows])
        return cols

    def dataframe(self, topic: str, max_array: int = 16) -> Any:
        """``table(topic)`` as a pandas DataFrame indexed by the sim-time stamp in seconds (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "History.dataframe needs pandas (pip install pandas); History.table gives the same "
                "columns as numpy arrays"
            ) from None
        cols = self.table(topic, max_array)
        df = pd.DataFrame(cols)
        df.index = pd.Index(cols["stamp_ns"] * 1e-9, name="t_s")
        return df

    def topics(self) -> list[str]:
        return sorted(t for t in self.streams if self._count(t))

    # -- pose tables ------------------------------------------------------------------------------------
    def poses(self, topic: str) -> tuple[np.ndarray, list[pin.SE3]]:
        """(frame stamps [ns], SE3 list) of a PoseStamped topic."""
        st = self.stream(topic)
        return st.stamps, [_se3(m.pose) for m in st.msgs]

    def estimates(self) -> tuple[np.ndarray, list[pin.SE3], np.ndarray, np.ndarray]:
        """PoseEstimate: (stamps, c_T_m estimates, fitness, valid)."""
        st = self.stream(TOPICS.pose_estimate)
        return (
            st.stamps,
            [_se3(m.pose) for m in st.msgs],
            np.array([m.fitness for m in st.msgs]),
            np.array([bool(m.valid) for m in st.msgs]),
        )


def _flatten(msg: Any, prefix: str, max_array: int) -> dict[str, Any]:
    out: dict[str, Any] = {}
    slots = getattr(type(msg), "__slots__", None) or [k for k in vars(msg) if not k.startswith("_")]
    for name in slots:
        v = getattr(msg, name)
        key = prefix + name
        if isinstance(v, (bool, int, float, str)):
            out[key] = v
        elif isinstance(v, (bytes, bytearray)):
            out[key] = f"<{len(v)} bytes>"
        elif isinstance(v, (list, tuple, np.ndarray)):
            if len(v) <= max_array and all(isinstance(x, (bool, int, float, str, np.number)) for x in v):
                out.update({f"{key}[{i}]": x for i, x in enumerate(v)})
            elif len(v) <= max_array:
                for i, x in enumerate(v):
                    out.update(_flatten(x, f"{key}[{i}].", max_array))
            else:
                out[key] = f"<{len(v)} values>"
        elif v is not None and (hasattr(type(v), "__slots__") or hasattr(v, "__dict__")):
            out.update(_flatten(v, key + ".", max_array))
    return out


#: Topics with one message per camera frame, stamped with the frame. In lockstep vs-sim publishes frame 0 again
#: until the loop first answers it, and each node answers each copy: a recording holds a start-up's worth of
#: repeats, as many as the graph took to come up. ``load_recording`` keeps the first message of each stamp
#: (the one the loop acted on), so the figures do not depend on how fast the graph started.
PER_FRAME_TOPICS = frozenset(
    {
        TOPICS.frame_joint_states,
        TOPICS.joint_command,
        TOPICS.left_image,
        TOPICS.left_info,
        TOPICS.right_image,
        TOPICS.right_info,
        TOPICS.pose_estimate,
        TOPICS.servo_status,
        TOPICS.servo_active_goal,
        TOPICS.gt_w_T_c,
        TOPICS.gt_w_T_m,
        TOPICS.gt_c_T_m,
    }
)


def recording_parts(path: str | Path) -> list[Path]:
    """``path`` and the parts a respawned recorder wrote after it (``run.mcap`` -> ``run.1.mcap``,
    ``run.2.mcap`` ... as long as they exist), in order."""
    path = Path(path)
    parts = [path]
    while (nxt := path.with_name(f"{path.stem}.{len(parts)}{path.suffix}")).is_file():
        parts.append(nxt)
    return parts


def _merge_lost(metas: list[dict[str, dict[str, str]]]) -> dict[str, str] | None:
    """The parts' ``lost`` records as one: the gaps within each part added, and what the first part lacks at
    its start (``before_first``); a later part's ``before_first`` is what the earlier parts and the outage between
    them hold, not a loss of its own: left out (the outage shows as missing stamps). None when a part has no
    record (its recorder was killed: what it missed is unknown)."""
    if any("lost" not in m for m in metas):
        return None
    by_topic: dict[str, dict[str, int]] = {}
    not_counted: set[str] = set()
    for i, m in enumerate(metas):
        for t, v in m["lost"].items():
            if t == "not_counted":
                not_counted.update(json.loads(v))
            elif t != "total":
                acc = by_topic.setdefault(t, {"before_first": 0, "gaps": 0})
                counts = json.loads(v)
                acc["gaps"] += int(counts.get("gaps", 0))
                if i == 0:
                    acc["before_first"] += int(counts.get("before_first", 0))
    by_topic = {t: v for t, v in by_topic.items() if v["before_first"] or v["gaps"]}
    return {
        **{t: json.dumps(v) for t, v in by_topic.items()},
        "total": str(sum(v["before_first"] + v["gaps"] for v in by_topic.values())),
        "not_counted": json.dumps(sorted(not_counted)),
    }


def load_recording(path: str | Path, *, topics: set[str] | None = None, images: bool = False) -> Recording:
    """Decode a run's MCAP into a ``Recording`` (images are skipped unless ``images``), with the parts a
    respawned recorder wrote after it (``recording_parts``), in order. On the ``PER_FRAME_TOPICS`` a repeated
    frame stamp keeps its first message (``Recording.repeats`` counts the rest). A file that is no MCAP raises
    ``vs_interfaces.mcap_core.NotMcapError``."""
    from mcap_ros2.decoder import DecoderFactory

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such MCAP file: {path}")
    parts = recording_parts(path)
    raw: dict[str, list] = {}
    types: dict[str, str] = {}
    readers: list[TolerantReader] = []
    spans: list[tuple[int, int] | None] = []  # each part's first and last log time [ns]
    for part in parts:
        reader = TolerantReader(part)
        readers.append(reader)
        factory = DecoderFactory()  # per part: it caches by schema id, and each part numbers its schemas anew
        decoders: dict[int, object] = {}
        first_ns = last_ns = None
        for schema, channel, message in reader.messages():
            topic = channel.topic
            first_ns = message.log_time if first_ns is None else first_ns
            last_ns = message.log_time
            if (topics is not None and topic not in topics) or (not images and topic in IMAGE_TOPICS):
                continue
            dec = decoders.get(channel.id)
            if dec is None:
                dec = decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
            # decoded now (per-frame topics) or when first asked for (LazyStreams)
            raw.setdefault(topic, []).append((message.log_time, message.publish_time, message.data, dec))
        spans.append(None if first_ns is None or last_ns is None else (first_ns, last_ns))
        for topic, type_name in reader.topics.items():
            types.setdefault(topic, type_name)
    decoded: dict[str, Stream] = {}
    repeats: dict[str, int] = {}
    for topic in [t for t in raw if t in PER_FRAME_TOPICS]:
        rows = [(log, pub, dec(data)) for log, pub, data, dec in raw.pop(topic)]
        if hasattr(rows[0][2], "header"):
            seen: set[int] = set()
            first = [r for r in rows if not (_stamp(r[2].header) in seen or seen.add(_stamp(r[2].header)))]
            if len(first) < len(rows):
                repeats[topic] = len(rows) - len(first)
            rows = first
        decoded[topic] = _stream(rows)
    streams = LazyStreams(raw, decoded)
    metadata = dict(readers[0].metadata)
    if len(parts) > 1:
        lost = _merge_lost([r.metadata for r in readers])
        if lost is None:
            metadata.pop("lost", None)
        else:
            metadata["lost"] = lost
    truncated = any(r.truncated for r in readers)
    rec = Recording(path, streams, metadata, truncated, repeats=repeats, types=types, parts=parts)
    for part, reader in zip(parts, readers):
        if reader.truncated:
            why = f" ({reader.stopped})" if reader.stopped else ""
            rec.warnings.append(
                f"{part}: the recording ends without a footer{why} (recorder killed?); analysed up to its last "
                f"complete chunk"
            )
    if len(parts) > 1:
        gaps = [
            f"{(b[0] - a[1]) * 1e-9:.3f} s wall between {p.name} and {q.name}"
            for p, q, a, b in zip(parts, parts[1:], spans, spans[1:])
            if a is not None and b is not None
        ]
        rec.warnings.append(
            f"the recording is split in {len(parts)} parts (the recorder was respawned): "
            f"{', '.join(p.name for p in parts)}; nothing was recorded in the gaps ({'; '.join(gaps) or 'unknown'})"
        )
    return rec
