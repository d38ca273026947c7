"""vs-replay's pure core (vs_bringup/replay_core.py) on small synthetic MCAP files: the lockstep schedule (frames in
order, a re-published frame played once, the topics of each frame in their order), its errors, the recogniser's
parameters from the run metadata with --set overrides, and the side-by-side rows."""

import functools
import json

import numpy as np
import pytest
import yaml
from rclpy.serialization import serialize_message
from sensor_msgs.msg import CameraInfo

from vs_bringup import replay_core as rc
from vs_bringup import scenario as sc
from vs_interfaces import cdr
from vs_interfaces.contract import JOINT_NAMES, TOPIC_TYPES, TOPICS
from vs_interfaces.mcap_core import McapSink

FRAME_NS = 33_333_333
EVAL = (TOPICS.gt_w_T_c, TOPICS.gt_w_T_m, TOPICS.gt_c_T_m, TOPICS.servo_active_goal)
NOT_PLAYED = (TOPICS.pose_estimate, TOPICS.joint_command)


@functools.cache  # the same bytes for the recording and the comparison: rclpy leaves CDR padding uninitialised
def _info(ns: int, frame_id: str) -> bytes:
    m = CameraInfo()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    m.header.frame_id = frame_id
    m.width, m.height = 8, 6
    return serialize_message(m)


def _frame_messages(k: int, copy: int = 0, images: bool = True, joints: bool = True) -> list[tuple[str, bytes]]:
    """What a lockstep sim and its loop publish for frame ``k`` (``copy`` > 0: the frame published again, with
    different pixels and poses so that a test sees which copy was played)."""
    ns = k * FRAME_NS
    sec, nsec = divmod(ns, 1_000_000_000)
    pixels = np.full((6, 8, 3), (k * 3 + copy) % 256, np.uint8)
    out = [(TOPICS.clock, cdr.clock(sec, nsec))]
    out += [(t, cdr.pose_stamped(sec, nsec, "world", (k, copy, 0.0), (0, 0, 0, 1.0))) for t in EVAL]
    if joints:
        out.append((TOPICS.frame_joint_states, cdr.joint_state(sec, nsec, JOINT_NAMES, [0.1 * k] * 7, [copy] * 7)))
    out += [(TOPICS.left_info, _info(ns, "camera_left_optical"))]
    out += [(TOPICS.right_info, _info(ns, "camera_right_optical"))]
    if images:
        out += [
            (TOPICS.left_image, cdr.image(sec, nsec, "camera_left_optical", pixels)),
            (TOPICS.right_image, cdr.image(sec, nsec, "camera_right_optical", pixels)),
        ]
    out += [(t, cdr.joint_state(sec, nsec, JOINT_NAMES, velocity=[0.0] * 7)) for t in (TOPICS.joint_command,)]
    out.append((TOPICS.pose_estimate, cdr.clock(sec, nsec)))  # what the recogniser published: not played
    return out


def run_metadata(sets: list[str] | None = None) -> dict[str, str]:
    """The ``run`` metadata vs-run writes (``Run.metadata``'s scenario and parameters) for a short E1."""
    s = sc.load("e1_step", sets=sets)
    return {
        "scenario": s["name"],
        "scenario_resolved": yaml.safe_dump({k: v for k, v in s.items() if not k.startswith("_")}),
        "mff": str(s["mff"]),
        "seed": str(s["seed"]),
        "parameters": json.dumps({n: sc.node_params(s, n) for n in s["nodes"]}, sort_keys=True),
    }


def write_recording(
    path, n=5, repeat_first=2, images="all", joints_missing=(), infos=True, metadata=True, clock_mode="lockstep"
):
    sink = McapSink(path, flush_interval=0.0)
    for t in TOPIC_TYPES:
        if infos or t not in (TOPICS.left_info, TOPICS.right_info):
            sink.add_channel(t, TOPIC_TYPES[t])
    log = 0
    for k in range(n):
        for copy in range(1 + (repeat_first if k == 0 else 0)):
            with_images = images == "all" or (images == "every_2" and k % 2 == 0)
            for topic, data in _frame_messages(k, copy, images=with_images, joints=k not in joints_missing):
                if not infos and topic in (TOPICS.left_info, TOPICS.right_info):
                    continue
                log += 1000
                sink.write(topic, data, log, log)
    if metadata:
        sink.add_metadata("run", {**run_metadata(), "clock_mode": clock_mode})
    sink.close()
    return path


def test_frames_in_stamp_order_and_a_repeated_frame_played_once(tmp_path):
    s = rc.plan(write_recording(tmp_path / "run.mcap", n=5, repeat_first=2))
    assert [f.stamp_ns for f in s.frames] == [k * FRAME_NS for k in range(5)]
    played = list(rc.frames(s))
    assert [f.stamp_ns for f in played] == [k * FRAME_NS for k in range(5)]
    assert s.repeats[TOPICS.left_image] == 2 and s.repeats[TOPICS.gt_c_T_m] == 2
    # frame 0 is played with its first copy: pixels and poses of copy 0
    first = dict(played[0].messages)
    assert first[TOPICS.left_image] == dict(_frame_messages(0, 0))[TOPICS.left_image]
    assert first[TOPICS.left_image] != dict(_frame_messages(0, 1))[TOPICS.left_image]
    assert first[TOPICS.gt_w_T_c] == dict(_frame_messages(0, 0))[TOPICS.gt_w_T_c]
    for f in played:  # every message stamped at its frame (/clock: its time, a header stamp is read the same way)
        assert f.messages[0][0] == TOPICS.clock
        assert [rc._stamp_ns(data) for _t, data in f.messages] == [f.stamp_ns] * len(f.messages)


def test_the_topics_of_a_frame_and_their_order(tmp_path):
    s = rc.plan(write_recording(tmp_path / "run.mcap", n=3))
    for f in rc.frames(s):
        topics = [t for t, _ in f.messages]
        # /clock, the evaluation topics, then the recogniser's inputs with the image pair last; nothing it publishes
        assert topics == [TOPICS.clock, *EVAL, TOPICS.frame_joint_states, TOPICS.left_info, TOPICS.right_info,
                          TOPICS.left_image, TOPICS.right_image]  # fmt: skip
        assert not set(topics) & set(NOT_PLAYED)
    assert set(s.types) == {TOPICS.clock, *EVAL, TOPICS.frame_joint_states, TOPICS.left_info, TOPICS.right_info,
                            TOPICS.left_image, TOPICS.right_image}  # fmt: skip
    assert s.types[TOPICS.left_image] == "sensor_msgs/msg/Image"
    assert not s.warnings and not s.missing


def test_played_bytes_are_the_recorded_ones(tmp_path):
    s = rc.plan(write_recording(tmp_path / "run.mcap", n=4, repeat_first=0))
    for k, f in enumerate(rc.frames(s)):
        recorded = dict(_frame_messages(k))
        for topic, data in f.messages:
            assert data == recorded[topic], (k, topic)


def test_a_frame_without_its_joint_state_is_played_and_said(tmp_path):
    s = rc.plan(write_recording(tmp_path / "run.mcap", n=4, joints_missing=(2,)))
    assert len(s.frames) == 4
    assert TOPICS.frame_joint_states not in s.frames[2].topics()
    assert TOPICS.frame_joint_states in s.frames[1].topics()
    assert s.missing == {TOPICS.frame_joint_states: 1}
    assert any("skips MFF" in w for w in s.warnings)


def test_frames_without_an_image_pair_are_not_played_and_said(tmp_path):
    s = rc.plan(write_recording(tmp_path / "run.mcap", n=6, images="every_2"))
    assert [f.stamp_ns // FRAME_NS for f in s.frames] == [0, 2, 4]
    assert any("3 of 6 recorded frames" in w and "cannot match" in w for w in s.warnings)


def test_a_realtime_recording_is_replayed_saying_its_estimates_cannot_match(tmp_path):
    assert not rc.plan(write_recording(tmp_path / "lockstep.mcap", n=2)).warnings
    s = rc.plan(write_recording(tmp_path / "realtime.mcap", n=2, clock_mode="realtime"))
    assert len(s.frames) == 2 and any("clock_mode realtime" in w for w in s.warnings)


def test_a_recording_without_images_is_refused_saying_how_to_record_them(tmp_path):
    with pytest.raises(rc.ReplayError, match="recorded without images") as exc:
        rc.plan(write_recording(tmp_path / "run.mcap", images="off"))
    assert "record.images" in str(exc.value) and TOPICS.left_image in str(exc.value)


def test_a_recording_without_camera_infos_is_refused(tmp_path):
    with pytest.raises(rc.ReplayError, match=f"holds no {TOPICS.left_info}.*camera infos"):
        rc.plan(write_recording(tmp_path / "run.mcap", infos=False))


def test_a_file_that_is_not_mcap_is_refused(tmp_path):
    bad = tmp_path / "run.mcap"
    bad.write_text("name: e1\n")
    with pytest.raises(rc.ReplayError, match="is not an MCAP file"):
        rc.plan(bad)
    with pytest.raises(rc.ReplayError, match="no such file"):
        rc.plan(tmp_path / "missing.mcap")


def test_the_recogniser_starts_with_the_recorded_parameters(tmp_path):
    s = rc.plan(write_recording(tmp_path / "run.mcap", n=2))
    recorded = json.loads(run_metadata()["parameters"])["recognition"]
    p = rc.recogniser_params(s.run_info, [], "run.mcap")
    assert p.node == "recognition" and p.params == recorded and p.overrides == {}
    assert p.params["seed"] == 1 and p.params["mff"] == "hand" and len(p.params["start_c_psi_m"]) == 6


def test_set_overrides_the_recorded_parameters_as_vs_run_does(tmp_path):
    info = rc.plan(write_recording(tmp_path / "run.mcap", n=2)).run_info
    recorded = json.loads(run_metadata()["parameters"])["recognition"]
    p = rc.recogniser_params(info, ["nodes.recognition.params.population=50"], "run.mcap")
    assert p.overrides == {"population": 50} and p.params == {**recorded, "population": 50}
    assert rc.recogniser_params(info, ["seed=7"], "run.mcap").overrides == {"seed": 7}
    assert rc.recogniser_params(info, ["mff=off"], "run.mcap").params["mff"] == "off"
    # the same --set vs-run takes gives the parameters vs-run would start the recogniser with
    again = json.loads(run_metadata(["nodes.recognition.params.population=50"])["parameters"])["recognition"]
    assert p.params == again


def test_a_set_that_is_not_the_recognisers_or_is_invalid_is_refused(tmp_path):
    info = rc.plan(write_recording(tmp_path / "run.mcap", n=2)).run_info
    with pytest.raises(rc.ReplayError, match="runs only the recogniser"):
        rc.recogniser_params(info, ["nodes.servo.params.k_pp=2.0"], "run.mcap")
    with pytest.raises(rc.ReplayError, match="runs only the recogniser"):
        rc.recogniser_params(info, ["duration=5"], "run.mcap")
    with pytest.raises(rc.ReplayError, match="has no parameter 'populaton'"):
        rc.recogniser_params(info, ["nodes.recognition.params.populaton=50"], "run.mcap")
    with pytest.raises(rc.ReplayError, match="population"):
        rc.recogniser_params(info, ["nodes.recognition.params.population=-3"], "run.mcap")


def test_a_recording_without_run_metadata_is_refused(tmp_path):
    info = rc.plan(write_recording(tmp_path / "run.mcap", n=2, metadata=False)).run_info
    with pytest.raises(rc.ReplayError, match="no run metadata"):
        rc.recogniser_params(info, [], "run.mcap")


def test_the_replay_metadata_says_what_ran(tmp_path):
    s = rc.plan(write_recording(tmp_path / "run.mcap", n=2))
    p = rc.recogniser_params(s.run_info, ["seed=4"], "run.mcap")
    meta = rc.replay_metadata(s.metadata["run"], p, s.path, ["seed=4"])
    assert meta["seed"] == "4" and json.loads(meta["replay_sets"]) == ["seed=4"]
    assert json.loads(meta["parameters"])["recognition"]["seed"] == 4
    assert json.loads(meta["parameters"])["servo"] == json.loads(run_metadata()["parameters"])["servo"]


def test_side_by_side_rows():
    a = {"fitness_mean": 0.5, "estimates": {"frames": 9, "invalid_fraction": 0.1},
         "recognition": {"position_error_mm": {"median": 1.0, "p95": 2.0}}}  # fmt: skip
    b = {"fitness_mean": 0.7, "estimates": {"frames": 9, "invalid_fraction": 0.0}, "recognition": {"note": "none"}}
    rows = {r["key"]: r for r in rc.side_by_side(a, b)}
    assert rows["fitness_mean"]["original"] == 0.5 and rows["fitness_mean"]["replay"] == 0.7
    assert rows["recognition.position_error_mm.p95"] == {
        "figure": "position error p95 [mm]",
        "key": "recognition.position_error_mm.p95",
        "original": 2.0,
        "replay": None,
    }
    table = rc.format_table(rc.side_by_side(a, b))
    assert "0.5000" in table and "0.7000" in table and table.splitlines()[0].split() == ["original", "replay"]


def test_the_command_refuses_what_it_cannot_replay_before_anything_starts(tmp_path, capsys):
    from vs_bringup import replay

    bad = tmp_path / "notes.txt"
    bad.write_text("not a recording\n")
    assert replay.main([str(bad), "--out", str(tmp_path / "o1")]) == 2
    assert "is not an MCAP file" in capsys.readouterr().err
    no_images = write_recording(tmp_path / "no_images.mcap", images="off")
    assert replay.main([str(no_images), "--out", str(tmp_path / "o2")]) == 2
    assert "recorded without images" in capsys.readouterr().err
    ok = write_recording(tmp_path / "run.mcap", n=2)
    assert replay.main([str(ok), "--out", str(tmp_path / "o3"), "--set", "nodes.servo.params.k_pp=2"]) == 2
    assert "runs only the recogniser" in capsys.readouterr().err
    assert not any((tmp_path / d).exists() for d in ("o1", "o2", "o3"))  # nothing started, nothing written
