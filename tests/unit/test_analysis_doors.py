"""vs-analyze's doors: each file it cannot analyse gets one line saying why (exit 1); a truncated or a split
recording is analysed and a warning says what it lacks."""

import pytest
from mcap_setup import FRAME_NS, N, write_synthetic

from vs_analysis import ForeignRecordingError, load_recording
from vs_analysis.cli import main
from vs_analysis.history import recording_parts
from vs_interfaces.contract import TOPICS
from vs_interfaces.mcap_core import McapSink, NotMcapError


def analyze(capsys, path, tmp_path):
    code = main([str(path), "--out", str(tmp_path / "out"), "--no-plots"])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("content", [b"", b"time,x\n0.0,1.0\n", b"\x89PNG\r\n\x1a\n" + bytes(100)])
def test_a_file_that_is_no_mcap_is_named_so(tmp_path, capsys, content):
    path = tmp_path / "run.mcap"
    path.write_bytes(content)
    with pytest.raises(NotMcapError, match="is not an MCAP file"):
        load_recording(path)
    code, out, err = analyze(capsys, path, tmp_path)
    assert code == 1 and out == ""
    assert err.startswith(f"vs-analyze: {path} is not an MCAP file (") and "not in the recording" not in err, err
    assert ("it is empty" in err) == (content == b"")


def test_a_truncated_recording_is_analysed_up_to_its_last_good_chunk_and_says_so(tmp_path, capsys):
    path = write_synthetic(tmp_path / "run.mcap")  # one chunk per frame (flush_interval 0)
    full = path.stat().st_size
    with open(path, "r+b") as f:
        f.truncate(int(full * 0.6))  # cut inside a chunk, as a killed recorder leaves it
    rec = load_recording(path)
    stamps = rec.stream(TOPICS.pose_estimate).stamps
    n = len(stamps)
    assert rec.truncated and 0 < n < N, n
    assert [round(s / FRAME_NS) for s in stamps] == list(range(n)), "every frame up to the cut, none after"
    code, out, err = analyze(capsys, path, tmp_path)
    assert code == 0, err
    assert f"over {n} generations" in out, out
    warning = next(line for line in out.splitlines() if "without a footer" in line)
    assert warning.startswith(f"warning: {path}") and "analysed up to its last complete chunk" in warning, warning


def test_a_recording_of_another_robot_says_what_it_has_and_what_is_needed(tmp_path, capsys):
    path = tmp_path / "other.mcap"
    sink = McapSink(path)
    sink.add_channel("/chatter", "std_msgs/msg/String")
    sink.add_channel("/other_robot/joint_states", "sensor_msgs/msg/JointState")
    sink.write("/chatter", b"\x00\x01\x00\x00\x03\x00\x00\x00hi\x00", 1, 1)
    sink.close()
    with pytest.raises(ForeignRecordingError):
        from vs_analysis import compute_figures

        compute_figures(load_recording(path))
    code, out, err = analyze(capsys, path, tmp_path)
    assert code == 1 and out == ""
    assert "no topic of this suite is in the recording" in err, err
    assert "it has /chatter (std_msgs/msg/String), /other_robot/joint_states (sensor_msgs/msg/JointState)" in err
    assert f"the analysis needs {TOPICS.pose_estimate} (vs_interfaces/msg/PoseEstimate)" in err, err


def test_a_suite_recording_without_the_estimates_names_the_topic_and_what_it_has(tmp_path, capsys):
    path = write_synthetic(tmp_path / "run.mcap", n=10, skip_topic=TOPICS.pose_estimate)
    code, _out, err = analyze(capsys, path, tmp_path)
    assert code == 1
    assert f"topic {TOPICS.pose_estimate} is not in the recording" in err and f"it has {TOPICS.clock} (" in err, err


def test_a_split_recording_is_read_whole_in_order_and_shows_the_gap(tmp_path, capsys):
    """A respawned recorder's parts: run.mcap (killed: no footer) up to frame 99, run.1.mcap from frame 130."""
    first = write_synthetic(tmp_path / "run.mcap", n=100, close=False)
    second = write_synthetic(tmp_path / "run.1.mcap", n=N, first=130, reverse=True)  # its own schema ids
    assert recording_parts(first) == [first, second]
    rec = load_recording(first)
    assert rec.parts == [first, second] and rec.truncated
    stamps = rec.stream(TOPICS.pose_estimate).stamps
    frames = [round(s / FRAME_NS) for s in stamps]
    assert frames == list(range(100)) + list(range(130, N)), "parts in order, the outage visible as missing stamps"
    code, out, err = analyze(capsys, first, tmp_path)
    assert code == 0, err
    assert f"over {100 + N - 130} generations" in out
    assert "warning: the recording is split in 2 parts (the recorder was respawned): run.mcap, run.1.mcap" in out
    assert "without a footer" in out  # the killed recorder's part


def test_a_split_recordings_losses_are_the_gaps_within_parts_and_the_first_parts_start():
    """A later part's ``before_first`` is what the earlier parts and the outage hold: not counted again."""
    import json

    from vs_analysis.history import _merge_lost

    def lost(**topics):
        total = sum(v["before_first"] + v["gaps"] for v in topics.values())
        return {"lost": {**{t: json.dumps(v) for t, v in topics.items()}, "total": str(total), "not_counted": "[]"}}

    a = lost(est={"before_first": 2, "gaps": 1})
    b = lost(est={"before_first": 300, "gaps": 4}, cmd={"before_first": 290, "gaps": 0})
    merged = _merge_lost([a, b])
    assert merged is not None and json.loads(merged["est"]) == {"before_first": 2, "gaps": 5}
    assert "cmd" not in merged and merged["total"] == "7"
    assert _merge_lost([{}, b]) is None  # a killed recorder's part: unknown
