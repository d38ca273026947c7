"""The experiment layer's two tables.

``History`` — time × signals, Corke-style: one row per camera frame (``t`` [s]) and named signals whose first
axis is time (``h.q``, ``h.e0_dpsi``, ...). Both experiment kinds produce it — the pure-kinematic closed loop
(``kinematic_loop.KinematicLoop.run``) and a recorded run (``metrics.hand_pose_error``) — and the metrics
(``metrics.settling``, ``rms``, ...) take it, so the tuning's figures and the analysis' figures are the same
definitions on the same signals.

``Recording`` — a run's MCAP (ROS 2 profile) decoded per topic (``load_recording``). Decoding uses ``mcap_ros2``
(the MCAP project's ROS 2 decoder) on top of a record-by-record reader that also reads files whose recorder was
killed (no summary or footer): such a file is analysed up to where it ends, and ``Recording.truncated`` says so.
Every stream is indexed by the *frame stamp* (sim time of the camera frame it belongs to), which vs_sim,
vs_recognition and vs_servo all copy into their headers.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from vs_interfaces.contract import IMAGE_TOPICS, TOPICS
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
    def __init__(self, topic: str, path: Path):
        super().__init__(f"{path}: topic {topic} is not in the recording (needed for this figure)")
        self.topic = topic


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


@dataclass
class Recording:
    """A run's topics as recorded: ``streams[topic]``, the MCAP metadata, whether the file was cut short."""

    path: Path
    streams: dict[str, Stream]
    metadata: dict[str, dict[str, str]]
    truncated: bool
    warnings: list[str] = field(default_factory=list)
    repeats: dict[str, int] = field(default_factory=dict)  #: per-frame messages of an already seen stamp, dropped

    def has(self, topic: str) -> bool:
        return topic in self.streams and len(self.streams[topic]) > 0

    def stream(self, topic: str) -> Stream:
        if not self.has(topic):
            raise MissingTopicError(topic, self.path)
        return self.streams[topic]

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
        return sorted(t for t in self.streams if len(self.streams[t]))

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


def load_recording(path: str | Path, *, topics: set[str] | None = None, images: bool = False) -> Recording:
    """Decode a run's MCAP into a ``Recording`` (images are skipped unless ``images``). On the
    ``PER_FRAME_TOPICS`` a repeated frame stamp keeps its first message (``Recording.repeats`` counts the rest)."""
    from mcap_ros2.decoder import DecoderFactory

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such MCAP file: {path}")
    reader = TolerantReader(path)
    factory = DecoderFactory()
    decoders: dict[int, object] = {}
    raw: dict[str, list] = {}
    for schema, channel, message in reader.messages():
        topic = channel.topic
        if (topics is not None and topic not in topics) or (not images and topic in IMAGE_TOPICS):
            continue
        dec = decoders.get(channel.id)
        if dec is None:
            dec = decoders[channel.id] = factory.decoder_for(channel.message_encoding, schema)
        msg = dec(message.data)
        raw.setdefault(topic, []).append((message.log_time, message.publish_time, msg))
    streams = {}
    repeats: dict[str, int] = {}
    for topic, rows in raw.items():
        if topic in PER_FRAME_TOPICS and hasattr(rows[0][2], "header"):
            seen: set[int] = set()
            first = [r for r in rows if not (_stamp(r[2].header) in seen or seen.add(_stamp(r[2].header)))]
            if len(first) < len(rows):
                repeats[topic] = len(rows) - len(first)
            rows = first
        msgs = [r[2] for r in rows]
        if hasattr(msgs[0], "header"):
            stamps = np.array([_stamp(m.header) for m in msgs], dtype=np.int64)
        elif hasattr(msgs[0], "clock"):
            stamps = np.array([int(m.clock.sec) * 1_000_000_000 + int(m.clock.nanosec) for m in msgs], dtype=np.int64)
        else:
            stamps = np.array([r[0] for r in rows], dtype=np.int64)
        streams[topic] = Stream(
            stamps, np.array([r[0] for r in rows], dtype=np.int64), np.array([r[1] for r in rows], dtype=np.int64), msgs
        )
    rec = Recording(path, streams, reader.metadata, reader.truncated, repeats=repeats)
    if reader.truncated:
        rec.warnings.append(
            f"{path}: the recording ends without a footer (recorder killed?); analysed up to its last complete chunk"
        )
    return rec
