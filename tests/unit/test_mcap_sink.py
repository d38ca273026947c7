"""vs_interfaces.mcap_core.McapSink: the chunk indexes kept on disk write the same file as mcap's own Writer."""

from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from vs_interfaces.mcap_core import McapSink, ros2msg_definition

TOPICS = [f"/t{i}" for i in range(40)]


def messages(n_chunks: int):
    """(chunk, topic, payload, time) for ``n_chunks`` chunks of one message per topic."""
    for c in range(n_chunks):
        for i, topic in enumerate(TOPICS):
            yield c, topic, bytes([c % 256, i]) * 40, 1_000_000_000 + c * 1_000_000 + i


def write_with_sink(path: Path, n_chunks: int) -> McapSink:
    sink = McapSink(path, flush_interval=1e9)  # chunks closed by flush() below only
    for topic in TOPICS:
        sink.add_channel(topic, "std_msgs/msg/Header")
    last = 0
    for c, topic, data, t in messages(n_chunks):
        if c != last:
            sink.flush()
            last = c
        sink.write(topic, data, t, t)
    sink.close()
    return sink


def write_with_mcap(path: Path, n_chunks: int) -> None:
    """The same records through mcap's Writer as it is (its ChunkIndex objects kept)."""
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=4 * 1024 * 1024, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library="vs-suite vs-record")
        sid = w.register_schema(
            name="std_msgs/msg/Header", encoding="ros2msg", data=ros2msg_definition("std_msgs/msg/Header").encode()
        )
        ids = {t: w.register_channel(topic=t, message_encoding="cdr", schema_id=sid, metadata={}) for t in TOPICS}
        seq = dict.fromkeys(TOPICS, 0)
        last = 0
        for c, topic, data, t in messages(n_chunks):
            if c != last:
                w.flush()
                last = c
            w.add_message(channel_id=ids[topic], log_time=t, data=data, publish_time=t, sequence=seq[topic])
            seq[topic] += 1
        w.finish()


def test_packed_chunk_indexes_write_the_same_file_as_mcaps_writer(tmp_path):
    ours, theirs = tmp_path / "ours.mcap", tmp_path / "theirs.mcap"
    sink = write_with_sink(ours, 30)
    write_with_mcap(theirs, 30)
    assert ours.read_bytes() == theirs.read_bytes()
    summary = make_reader(open(ours, "rb")).get_summary()
    assert len(summary.chunk_indexes) == 30
    assert all(len(ci.message_index_offsets) == len(TOPICS) for ci in summary.chunk_indexes)
    # what was kept for the summary, on disk: the serialized records, ~(70 + 10 per channel) bytes a chunk
    assert 30 * 10 * len(TOPICS) < sink.chunk_indexes.nbytes < 30 * (100 + 10 * len(TOPICS))
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".vs-record")]  # the spill file has no name


def test_a_file_without_chunks_is_the_same_too(tmp_path):
    ours, theirs = tmp_path / "ours.mcap", tmp_path / "theirs.mcap"
    write_with_sink(ours, 0)
    write_with_mcap(theirs, 0)
    assert ours.read_bytes() == theirs.read_bytes()
