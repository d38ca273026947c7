"""MCAP writing in the ROS 2 profile (no rclpy): schemas with full embedded ``ros2msg`` definitions,
``cdr`` messages written as received (never re-encoded), zstd chunks flushed by size and by time.

The ``ros2msg`` schema text is what rosbag2 writes: the type's own ``.msg`` file, then every type it
depends on, each after a line of 80 ``=`` and ``MSG: pkg/Type``. The ``.msg`` files come from the
installed interface packages (``<prefix>/share/<pkg>/msg/<Type>.msg``), the suite's own included.
"""

from __future__ import annotations

import os
import re
import struct
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from mcap.data_stream import RecordBuilder
from mcap.writer import CompressionType, Writer

PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}


def _share_dirs() -> list[Path]:
    dirs = [Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    dirs.append(Path(sys.prefix) / "share")
    return dirs


def msg_file(type_name: str) -> Path:
    pkg, _, name = _split(type_name)
    for d in _share_dirs():
        f = d / pkg / "msg" / f"{name}.msg"
        if f.is_file():
            return f
    raise FileNotFoundError(f"no .msg file for {type_name} under {[str(d) for d in _share_dirs()]}")


def _split(type_name: str) -> tuple[str, str, str]:
    parts = type_name.split("/")
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise ValueError(f"bad type name {type_name!r}")


def _dependencies(pkg: str, text: str) -> list[str]:
    """Non-primitive field types of a .msg text (constants such as ``uint8 NAME=1`` are skipped)."""
    deps = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        tokens = line.split(None, 1)
        if len(tokens) < 2 or "=" in tokens[1]:
            continue
        ftype = re.sub(r"\[.*?\]$", "", tokens[0])
        ftype = re.sub(r"<=\d+$", "", ftype)
        if ftype in PRIMITIVES:
            continue
        if "/" not in ftype:
            ftype = "std_msgs/Header" if ftype == "Header" else f"{pkg}/{ftype}"
        deps.append(ftype)
    return deps


def ros2msg_definition(type_name: str) -> str:
    """Full ``ros2msg`` schema text for ``pkg/msg/Type``: own definition, then all dependencies."""
    pkg, _, name = _split(type_name)
    main = msg_file(type_name).read_text()
    seen: list[str] = []
    stack = list(_dependencies(pkg, main))
    parts = [main.rstrip("\n")]
    while stack:
        dep = stack.pop(0)
        if dep in seen:
            continue
        seen.append(dep)
        text = msg_file(dep).read_text()
        dpkg = dep.split("/")[0]
        parts.append("=" * 80 + f"\nMSG: {dep}\n" + text.rstrip("\n"))
        stack.extend(d for d in _dependencies(dpkg, text) if d not in seen)
    return "\n".join(parts) + "\n"


class PackedChunkIndexes(list):
    """The chunk indexes a ``Writer`` keeps for its summary, kept on disk as their serialized records.

    mcap's ``Writer`` holds one ``ChunkIndex`` object per chunk until ``finish`` writes the summary: with the
    suite's ~65 channels about 4.7 KB of Python objects per chunk, and with every image recorded a chunk closes
    about every 0.3 s (4 MiB uncompressed): ~55 MiB for an hour. Here each is serialized as it is appended (the
    bytes ``finish`` would write, ~0.7 KB) into an unnamed temporary file beside the recording, and ``finish``
    writes them from it: memory stays flat, the file is the same byte for byte (``tests/unit/test_mcap_sink.py``),
    and a killed recorder leaves no temporary file behind (it has no name)."""

    def __init__(self, directory: str | Path) -> None:
        super().__init__()
        self._spill = tempfile.TemporaryFile(dir=directory, prefix=".vs-record-chunk-indexes-")
        self.nbytes = 0

    def append(self, index: Any) -> None:
        rb = RecordBuilder()
        index.write(rb)
        data = rb.end()
        self._spill.write(data)
        self.nbytes += len(data)

    def __iter__(self) -> Iterator[Any]:
        yield self

    def __len__(self) -> int:
        return 1 if self.nbytes else 0

    def write(self, stream: RecordBuilder) -> None:
        """Write every index kept (``finish`` calls this where it would write each ``ChunkIndex``)."""
        self._spill.seek(0)
        stream.write(self._spill.read())

    def close(self) -> None:
        self._spill.close()


#: where mcap 1.6's ``Writer`` keeps its chunk indexes (name-mangled ``__chunk_indices``)
_WRITER_CHUNK_INDEXES = "_Writer__chunk_indices"


class McapSink:
    """Writes serialized CDR messages to one MCAP file (profile ``ros2``), chunk by chunk.

    Memory stays bounded: a chunk is compressed and written when it reaches ``chunk_size`` bytes or when
    ``flush_interval`` seconds have passed since the last chunk, and the file is flushed to the OS then,
    so a hard kill loses at most the last ``flush_interval`` seconds; what the summary needs of each chunk is
    kept on disk until the end (``PackedChunkIndexes``).

    A write the OS refuses (``OSError``: a full disk, ``ENOSPC``; an I/O error) is raised once and kept in
    ``failed``; the sink then writes nothing more and ``close`` only closes the file, which stays readable up to
    its last complete chunk (``TolerantReader``).
    """

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_size: int = 4 * 1024 * 1024,
        flush_interval: float = 1.0,
        compression: str = "zstd",
    ):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = open(self.path, "wb")
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=comp)
        if not isinstance(getattr(self._writer, _WRITER_CHUNK_INDEXES, None), list):
            raise RuntimeError(f"mcap's Writer has no list {_WRITER_CHUNK_INDEXES}: PackedChunkIndexes needs updating")
        self.chunk_indexes = PackedChunkIndexes(self.path.parent)
        setattr(self._writer, _WRITER_CHUNK_INDEXES, self.chunk_indexes)
        self._writer.start(profile="ros2", library="vs-suite vs-record")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._seq: dict[str, int] = {}
        self._flush_interval = flush_interval
        self._last_flush = time.monotonic()
        self.messages = 0
        self.bytes = 0
        self.closed = False
        self.failed: OSError | None = None

    def add_channel(self, topic: str, type_name: str, qos_yaml: str = "") -> int:
        if topic in self._channels:
            return self._channels[topic]
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=ros2msg_definition(type_name).encode()
            )
        meta = {"offered_qos_profiles": qos_yaml} if qos_yaml else {}
        cid = self._writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schemas[type_name], metadata=meta
        )
        self._channels[topic] = cid
        self._seq[topic] = 0
        return cid

    def _guarded(self, op, *args, **kwargs) -> None:
        """Run a write ``op``; on ``OSError`` keep it in ``failed`` and raise it (and nothing is written after)."""
        if self.failed is not None:
            return
        try:
            op(*args, **kwargs)
        except OSError as exc:
            self.failed = exc
            raise

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        if self.failed is not None:
            return
        cid = self._channels[topic]
        self._guarded(
            self._writer.add_message,
            channel_id=cid,
            log_time=int(log_time_ns),
            data=bytes(data),
            publish_time=int(publish_time_ns),
            sequence=self._seq[topic],
        )
        self._seq[topic] += 1
        self.messages += 1
        self.bytes += len(data)
        if time.monotonic() - self._last_flush >= self._flush_interval:
            self.flush()

    def flush(self) -> None:
        """Close the current chunk and write it out (mcap's ``Writer.flush``), then fsync the file."""
        self._guarded(self._writer.flush)
        self._guarded(os.fsync, self._stream.fileno())
        self._last_flush = time.monotonic()

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        self._guarded(self._writer.add_metadata, name, {str(k): str(v) for k, v in data.items()})

    def close(self) -> None:
        """Finish the file (summary, footer) and close it; after a failed write only close it (the OS may refuse
        the buffered rest too: that is not raised again)."""
        if self.closed:
            return
        self.closed = True
        try:
            self._guarded(self._writer.finish)
        finally:
            self.chunk_indexes.close()
            try:
                self._stream.close()
            except OSError as exc:
                if self.failed is None:
                    self.failed = exc
                    raise


#: the 8 bytes every MCAP file starts (and ends) with
MCAP_MAGIC = b"\x89MCAP0\r\n"


class NotMcapError(ValueError):
    """The file does not start with the MCAP magic: it is no MCAP file (or not one any more)."""


def check_mcap_magic(path: str | Path) -> None:
    """Raise ``NotMcapError`` naming ``path`` and what it starts with unless it starts with ``MCAP_MAGIC``."""
    with open(path, "rb") as f:
        head = f.read(len(MCAP_MAGIC))
    if head != MCAP_MAGIC:
        what = "it is empty" if not head else f"it starts with {head!r}, an MCAP file with {MCAP_MAGIC!r}"
        raise NotMcapError(f"{path} is not an MCAP file ({what})")


class TolerantReader:
    """Read an MCAP file record by record, also one whose writer was killed (no summary, no footer).

    ``messages()`` yields ``(schema, channel, message)`` in file order; afterwards ``truncated`` tells
    whether the file ended before its footer (everything up to the last complete chunk is returned) and
    ``stopped`` why reading stopped early (the reader's error), if it did. A file that does not start with
    the MCAP magic raises ``NotMcapError`` before any record is read.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.truncated = False
        self.stopped: str | None = None
        self.metadata: dict[str, dict[str, str]] = {}
        self.topics: dict[str, str] = {}  #: every channel read: topic -> schema name (also channels without messages)

    def messages(self) -> Iterator[tuple[Any, Any, Any]]:
        from mcap.exceptions import McapError
        from mcap.records import Channel, Footer, Message, Metadata, Schema
        from mcap.stream_reader import StreamReader

        check_mcap_magic(self.path)
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        footer = False
        with open(self.path, "rb") as f:
            try:
                for rec in StreamReader(f, skip_magic=False).records:
                    if isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        channels[rec.id] = rec
                        sch = schemas.get(rec.schema_id)
                        self.topics.setdefault(rec.topic, sch.name if sch is not None else "?")
                    elif isinstance(rec, Message):
                        ch = channels.get(rec.channel_id)
                        if ch is not None:
                            yield schemas.get(ch.schema_id), ch, rec
                    elif isinstance(rec, Metadata):
                        self.metadata[rec.name] = dict(rec.metadata)
                    elif isinstance(rec, Footer):
                        footer = True
            except (McapError, EOFError, ValueError, struct.error) as exc:  # a record cut short: the file ends
                self.stopped = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        self.truncated = not footer
