"""What ``vs-bag`` knows about an MCAP recording, without rclpy: its summary (``ros2 bag info``) and the
play schedule (which message goes out when, with which QoS).

Both read the file record by record (``TolerantReader``), so a recording whose recorder was killed (no
summary section) is described and played up to its last complete chunk.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from vs_interfaces.mcap_core import TolerantReader


@dataclass
class TopicInfo:
    topic: str
    type_name: str
    encoding: str
    count: int = 0
    latched: bool = False  # offered transient local in the recording (ros2 bag's offered_qos_profiles)


@dataclass
class BagInfo:
    path: Path
    size: int
    topics: dict[str, TopicInfo] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int | None = None
    truncated: bool = False

    @property
    def messages(self) -> int:
        return sum(t.count for t in self.topics.values())

    @property
    def duration_s(self) -> float:
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) * 1e-9


def offered_latched(metadata: dict) -> bool:
    """Whether a channel's ``offered_qos_profiles`` (rosbag2's YAML) says transient local (durability 1)."""
    text = metadata.get("offered_qos_profiles", "")
    return bool(re.search(r"durability:\s*1\b", text)) or "transient_local" in text


def read_info(path: str | Path) -> BagInfo:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no such MCAP file: {path}")
    info = BagInfo(path, path.stat().st_size)
    reader = TolerantReader(path)
    for schema, channel, message in reader.messages():
        t = info.topics.get(channel.topic)
        if t is None:
            t = info.topics[channel.topic] = TopicInfo(
                channel.topic,
                schema.name if schema else "?",
                channel.message_encoding,
                latched=offered_latched(dict(channel.metadata)),
            )
        t.count += 1
        lt = message.log_time
        info.start_ns = lt if info.start_ns is None else min(info.start_ns, lt)
        info.end_ns = lt if info.end_ns is None else max(info.end_ns, lt)
    info.truncated = reader.truncated
    return info


def _utc(ns: int | None) -> str:
    if ns is None:
        return "-"
    return datetime.fromtimestamp(ns * 1e-9, tz=UTC).strftime("%b %d %Y %H:%M:%S.%f")[:-3] + f" ({ns * 1e-9:.9f})"


def format_info(info: BagInfo) -> str:
    """The summary in the layout of ``ros2 bag info``."""
    width = max((len(t) for t in info.topics), default=0)
    lines = [
        f"Files:             {info.path.name}",
        f"Bag size:          {info.size / 2**20:.1f} MiB",
        "Storage id:        mcap",
        f"Duration:          {info.duration_s:.9f}s",
        f"Start:             {_utc(info.start_ns)}",
        f"End:               {_utc(info.end_ns)}",
        f"Messages:          {info.messages}",
    ]
    if info.truncated:
        lines.append(
            "Note:              the file ends without a footer (recorder killed?): read up to its last complete chunk"
        )
    head = "Topic information: "
    for i, t in enumerate(sorted(info.topics.values(), key=lambda x: x.topic)):
        lines.append(
            (head if i == 0 else " " * len(head))
            + f"Topic: {t.topic:<{width}} | Type: {t.type_name} | Count: {t.count} | "
            f"Serialization Format: {t.encoding}" + (" | latched" if t.latched else "")
        )
    return "\n".join(lines)


@dataclass(frozen=True)
class PlayItem:
    offset_ns: int  # log time since the recording's first message
    topic: str
    data: bytes


def play_schedule(path: str | Path, topics: set[str] | None = None) -> tuple[BagInfo, list[PlayItem]]:
    """Every message (of ``topics``, default all) in log-time order, with its offset from the start."""
    info = read_info(path)
    items = []
    for _schema, channel, message in TolerantReader(path).messages():
        if topics is not None and channel.topic not in topics:
            continue
        items.append((message.log_time, channel.topic, bytes(message.data)))
    items.sort(key=lambda x: x[0])  # stable: file order within one log time
    t0 = info.start_ns or 0
    return info, [PlayItem(lt - t0, topic, data) for lt, topic, data in items]
