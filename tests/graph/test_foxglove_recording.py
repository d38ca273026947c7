"""A vs-run recording is Foxglove-ready: TF (tf2_msgs/TFMessage on /tf and /tf_static) composes from world through
every PA-10 link to the camera and the estimate, the URDFs are on the latched description topics; vs-bag
describes and replays it.

One short E1 (3 s of sim time, lockstep) is recorded by vs-run; every test reads that file with an independent
reader (rosbags' AnyReader with its own Jazzy type store).
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.contract import (
    FRAME_CAMERA,
    FRAME_CAMERA_LEFT,
    FRAME_CAMERA_RIGHT,
    FRAME_MARKER_ESTIMATE,
    FRAME_MARKER_TRUE,
    FRAME_WORLD,
    TOPICS,
)
from vs_interfaces.kinematics import urdf_path
from vs_testing.harness import read_mcap_messages

pytestmark = [pytest.mark.graph, pytest.mark.slow]

BIN = Path(sys.executable).parent


def _se3_t(ts) -> pin.SE3:
    t, q = ts.transform.translation, ts.transform.rotation
    return pin.XYZQUATToSE3(np.array([t.x, t.y, t.z, q.x, q.y, q.z, q.w]))


def _se3_p(p) -> pin.SE3:
    q = p.orientation
    return pin.XYZQUATToSE3(np.array([p.position.x, p.position.y, p.position.z, q.x, q.y, q.z, q.w]))


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


@pytest.fixture(scope="module")
def e1_recording(e1_short_run):
    """The recording of the session's short E1 run (tests/graph/conftest.py)."""
    out, r = e1_short_run
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return out / "run.mcap"


@pytest.fixture(scope="module")
def msgs(e1_recording):
    return read_mcap_messages(e1_recording)


def test_tf_chain_world_to_marker_estimate_composes_to_the_estimate(msgs):
    static = {}
    for m in msgs[TOPICS.tf_static]:
        for t in m.transforms:
            static[t.child_frame_id] = (t.header.frame_id, _se3_t(t))
    assert static["base_link"][0] == FRAME_WORLD
    for f in (FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT):
        assert static[f][0] == FRAME_CAMERA
    # /tf by stamp: child -> (parent, T)
    dynamic: dict[int, dict] = {}
    for m in msgs[TOPICS.tf]:
        for t in m.transforms:
            dynamic.setdefault(_ns(t.header.stamp), {})[t.child_frame_id] = (t.header.frame_id, _se3_t(t))
    gt_w_T_c = {_ns(m.header.stamp): _se3_p(m.pose) for m in msgs[TOPICS.gt_w_T_c]}
    gt_w_T_m = {_ns(m.header.stamp): _se3_p(m.pose) for m in msgs[TOPICS.gt_w_T_m]}

    def lookup(stamp, child, parent=FRAME_WORLD):
        T, frame, chain = pin.SE3.Identity(), child, [child]
        while frame != parent:
            parent_frame, T_pc = dynamic.get(stamp, {}).get(frame) or static[frame]
            T, frame = T_pc * T, parent_frame
            chain.append(frame)
        return T, chain

    checked = 0
    for est in msgs[TOPICS.pose_estimate]:
        s = _ns(est.header.stamp)
        if s not in gt_w_T_c:
            continue
        w_T_me, chain = lookup(s, FRAME_MARKER_ESTIMATE)
        assert chain[:2] == [FRAME_MARKER_ESTIMATE, FRAME_CAMERA] and chain[-2:] == ["base_link", FRAME_WORLD]
        assert {"link1", "link7", "flange"} <= set(chain)
        expected = gt_w_T_c[s] * _se3_p(est.pose)  # ʷT_C (true) · ᶜT̂_M
        assert np.linalg.norm(w_T_me.translation - expected.translation) < 1e-3
        assert np.linalg.norm(pin.log3(w_T_me.rotation.T @ expected.rotation)) < 1e-3
        w_T_mt, _ = lookup(s, FRAME_MARKER_TRUE)
        assert np.linalg.norm(w_T_mt.translation - gt_w_T_m[s].translation) < 1e-6
        checked += 1
    assert checked >= 60  # ~90 frames in 3 s


def test_robot_description_is_the_urdf_the_simulator_loads(msgs):
    desc = msgs[TOPICS.robot_description]
    assert len(desc) == 1
    assert desc[0].data == Path(urdf_path()).read_text()
    assert '<robot name="pa10">' in desc[0].data


def test_latched_topics_are_offered_transient_local_and_recorded_once(e1_recording):
    from vs_bringup.bag_core import read_info

    info = read_info(e1_recording)
    for t in (TOPICS.tf_static, TOPICS.robot_description):
        assert info.topics[t].latched and info.topics[t].count == 1, t
    assert info.topics[TOPICS.tf].type_name == "tf2_msgs/msg/TFMessage" and not info.topics[TOPICS.tf].latched
    for t in (TOPICS.left_info, TOPICS.right_info):
        assert info.topics[t].count > 0


def test_vs_bag_info_lists_topics_counts_and_duration(e1_recording, msgs):
    r = subprocess.run([str(BIN / "vs-bag"), "info", str(e1_recording)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "Storage id:        mcap" in r.stdout and "Duration:" in r.stdout
    line = next(ln for ln in r.stdout.splitlines() if f"Topic: {TOPICS.pose_estimate} " in ln)
    assert f"Count: {len(msgs[TOPICS.pose_estimate])} " in line and "vs_interfaces/msg/PoseEstimate" in line
    r = subprocess.run([str(BIN / "vs-bag"), "info", "/nonexistent.mcap"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "no such MCAP file" in r.stderr


def test_vs_bag_play_into_a_fresh_recorder_reproduces_every_message(e1_recording, ros_graph, tmp_path):
    """Play the recording into a fresh graph with a recorder listening: every message of every topic comes out
    again, the same count and the same bytes, in the order played per topic: log-time order (as ros2 bag play).
    A topic with several publishers (/tf: the sim's and the recogniser's) is not in log-time order in the file
    of the original recording under load (the recorder writes in the order it takes the samples; a CI run
    failed on /tf at index 165 comparing file orders), so the original is read in the player's order."""
    from vs_bringup.bag_core import play_schedule
    from vs_interfaces.mcap_core import TolerantReader

    def by_topic(path):
        out = {}
        for _s, ch, m in TolerantReader(path).messages():
            out.setdefault(ch.topic, []).append(bytes(m.data))
        return out

    original = {}
    for item in play_schedule(e1_recording)[1]:  # log-time order, file order within one log time
        original.setdefault(item.topic, []).append(item.data)
    # /diagnostics is left out: the receiving graph's own recorder publishes it too (live health, not the run's)
    original.pop(TOPICS.diagnostics, None)
    replay = tmp_path / "replay.mcap"
    topics = sorted(original)
    recorder = ros_graph.start_node("vs-record", {"output": str(replay), "topics": topics})
    r = subprocess.run(
        [
            str(BIN / "vs-bag"),
            "play",
            str(e1_recording),
            "--topics",
            *topics,
            "--wait-for-subscribers",
            "60",
            "--linger",
            "3",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=ros_graph.env,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "no subscriber" not in r.stderr
    assert recorder.stop() == 0
    replayed = by_topic(replay)
    assert sorted(replayed) == topics
    for t in topics:
        assert len(replayed[t]) == len(original[t]), t
        assert replayed[t] == original[t], t


def _strip_ground_truth(src: Path, dst: Path) -> None:
    """Copy a recording without its /ground_truth/* topics (what a real arm's `ros2 bag record` would hold)."""
    from mcap.writer import Writer

    from vs_interfaces.mcap_core import TolerantReader

    reader = TolerantReader(src)
    with open(dst, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="test")
        schemas, channels = {}, {}
        for schema, ch, m in reader.messages():
            if ch.topic.startswith("/ground_truth/") or ch.topic in (TOPICS.tf, TOPICS.tf_static):
                continue  # /tf carries marker_true: strip it too (a real arm has no true marker)
            if schema.id not in schemas:
                schemas[schema.id] = w.register_schema(schema.name, schema.encoding, schema.data)
            if ch.id not in channels:
                channels[ch.id] = w.register_channel(
                    ch.topic, ch.message_encoding, schemas[schema.id], dict(ch.metadata)
                )
            w.add_message(channels[ch.id], m.log_time, m.data, m.publish_time, m.sequence)
        for name, data in reader.metadata.items():
            w.add_metadata(name, data)
        w.finish()


def test_vs_analyze_without_ground_truth_computes_what_the_recording_allows(e1_recording, tmp_path):
    import json

    stripped = tmp_path / "real_arm.mcap"
    _strip_ground_truth(e1_recording, stripped)
    info_topics = set(read_mcap_messages(stripped))
    assert not any(t.startswith("/ground_truth/") for t in info_topics)
    r = subprocess.run(
        [str(BIN / "vs-analyze"), str(stripped), "--out", str(tmp_path / "a")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "unavailable" in r.stdout and "servo's own pose error" in r.stdout
    summary = (tmp_path / "a" / "real_arm_summary.md").read_text()
    assert "## Recording" in summary and "messages the recorder lost" in summary  # drop counts, no ground truth
    fig = json.loads((tmp_path / "a" / "real_arm_figures.json").read_text())
    assert fig["ground_truth"] is False
    for key in ("hand_error", "settling", "recognition", "target_twist"):
        assert "unavailable" in fig[key], key
    # Eq. (14) over the recorded estimates, computed here: how early the GA acquires (its seed) does not matter
    recorded = [m.fitness for m in read_mcap_messages(stripped)[TOPICS.pose_estimate]]
    assert fig["generations"] == len(recorded) >= 60
    assert fig["fitness_mean"] == pytest.approx(np.mean(recorded), abs=1e-5) and max(recorded) > 0.8
    se = fig["servo_error"]
    assert se["cycles"] >= 60 and set(se["final"]) == {"x", "y", "z", "eps1", "eps2", "eps3"}
    assert 0.0 <= fig["estimates"]["invalid_fraction"] <= 1.0 and fig["estimates"]["dropped_frames"] >= 0
    assert fig["timing"]["image_to_pose_ms"]["median"] > 0
    assert fig["timing"]["image_to_command_missing_frames"] <= 1
    # the same figures as the full recording gives, where both have them
    full = subprocess.run(
        [str(BIN / "vs-analyze"), str(e1_recording), "--out", str(tmp_path / "b"), "--no-plots"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert full.returncode == 0, full.stderr
    ref = json.loads((tmp_path / "b" / "run_figures.json").read_text())
    assert ref["ground_truth"] is True
    assert fig["fitness_mean"] == ref["fitness_mean"] and fig["servo_error"] == ref["servo_error"]
    assert fig["estimates"] == ref["estimates"]


def test_notebook_entry_point_gives_columns_per_topic(e1_recording):
    from vs_analysis import load_recording

    h = load_recording(e1_recording)
    assert TOPICS.servo_status in h.topics() and TOPICS.tf in h.topics()
    cols = h.table(TOPICS.servo_status)
    n = len(h.stream(TOPICS.servo_status))
    assert len(cols["stamp_ns"]) == n and len(cols["position_error.x"]) == n
    assert cols["q_dot_d[0]"].dtype.kind == "f" and cols["joint_names[0]"][0] == "S1"
    est = h.table(TOPICS.pose_estimate)
    assert np.all((est["fitness"] >= 0) & (est["fitness"] <= 1)) and "pose.orientation.w" in est


def test_markers_model_population_prediction_and_frustums(msgs):
    arrays = msgs[TOPICS.recognition_markers]
    est = {_ns(m.header.stamp): m for m in msgs[TOPICS.pose_estimate]}
    assert len(arrays) >= len(est) - 1
    with_prediction = 0
    for a in arrays:
        by_ns = {m.ns: m for m in a.markers}
        model, pop, elite = by_ns["model"], by_ns["population"], by_ns["elite"]
        e = est[_ns(model.header.stamp)]
        assert model.header.frame_id == FRAME_CAMERA and len(model.points) == 3 and len(model.colors) == 3
        # the model's balls at the estimate: red on +x_M, 150 mm from the centre
        c_T_m = _se3_p(e.pose)
        red = c_T_m.act(np.array([0.150, 0.0, 0.0]))
        assert np.allclose([model.points[0].x, model.points[0].y, model.points[0].z], red, atol=1e-6)
        assert len(pop.points) == len(pop.colors) >= 20
        assert np.allclose([elite.points[0].x, elite.points[0].y, elite.points[0].z], c_T_m.translation, atol=1e-6)
        with_prediction += by_ns["mff_prediction"].action == 0  # ADD (MFF on from the second frame)
    assert with_prediction >= len(arrays) - 2
    fr = msgs[TOPICS.camera_frustums]
    assert len(fr) == 1 and {m.header.frame_id for m in fr[0].markers} == {FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT}
