"""vs_sim.rig: the real rig's imperfections reach the images and the joint states only, each as its parameter says."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.paper import E1_START_C_PSI_M
from vs_sim import resume
from vs_sim.core import SimConfig, Simulator, marker_pose_from_start
from vs_sim.effects import MotionBlur
from vs_sim.params import DEFAULTS, RIG_PAPER
from vs_sim.rig import FIELD_PERIOD_S, MountVibration, RigConfig, interlace, latency_jitter_steps, quantise
from vs_sim.settings import build


def make(**rig) -> Simulator:
    sim = Simulator(SimConfig(clock_mode="lockstep", rig=RigConfig(**rig)))
    sim.set_marker_pose(marker_pose_from_start(list(E1_START_C_PSI_M)))
    return sim


def move(sim: Simulator, frames: int, speed: float = 0.4) -> None:
    """Answer every frame with a joint-velocity command that starts and stops (the hand accelerates)."""
    for k in range(frames):
        v = speed if k < frames // 2 else 0.0
        sim.submit_command(sim.time_ns(), [], [0.0, v, 0.0, -v, 0.0, v, 0.0])
        sim.advance_to_next_frame()


# --- the pure parts -------------------------------------------------------------------------------------------
def test_every_effect_is_off_by_default():
    rig = RigConfig()
    assert not rig.moves_the_head and rig.focal_error == 0.0 and not any(rig.stereo_error)
    assert not rig.interlace and rig.latency_jitter == 0.0 and rig.encoder_resolution == 0.0
    assert build({}).config.rig == rig


def test_rig_paper_switches_on_what_is_not_given():
    cfg = build({"rig": "paper", "rig_focal_error": 0.02}).config.rig
    assert cfg.focal_error == 0.02  # set: kept
    assert cfg.mount_frequency == RIG_PAPER["rig_mount_frequency"] and cfg.interlace
    assert cfg.stereo_error == RIG_PAPER["rig_stereo_error"]
    assert DEFAULTS["rig"] == "ideal"
    # a value given equal to the default is still given: a rigid mount on the paper rig
    assert DEFAULTS["rig_mount_frequency"] == 0.0
    assert build({"rig": "paper", "rig_mount_frequency": 0.0}).config.rig.mount_frequency == 0.0
    # the node passes every declared value and names the given ones
    every = {**DEFAULTS, "rig": "paper"}
    assert build(every, given={"rig"}).config.rig.mount_frequency == RIG_PAPER["rig_mount_frequency"]
    assert build(every, given={"rig", "rig_mount_frequency"}).config.rig.mount_frequency == 0.0


def test_encoder_counts():
    q = np.array([0.123456, -1.00004, 2.5])
    out = quantise(q, 1e-4)
    assert np.all(np.abs(out - q) <= 0.5e-4 + 1e-15)
    np.testing.assert_allclose(out / 1e-4, np.round(out / 1e-4), atol=1e-9)
    assert quantise(q, 0.0) is q


def test_latency_jitter_is_deterministic_and_within_its_bound():
    got = [latency_jitter_steps(3, s, 0.010, 1200) for s in range(0, 4000, 40)]
    assert got == [latency_jitter_steps(3, s, 0.010, 1200) for s in range(0, 4000, 40)]
    assert min(got) >= 0 and max(got) <= 12 and len(set(got)) > 5
    assert got != [latency_jitter_steps(4, s, 0.010, 1200) for s in range(0, 4000, 40)]
    assert latency_jitter_steps(3, 40, 0.0, 1200) == 0


def test_interlace_takes_the_odd_rows_from_the_earlier_field():
    even, odd = np.zeros((4, 3, 3), np.uint8), np.full((4, 3, 3), 9, np.uint8)
    out = interlace(even, odd)
    assert (out[0::2] == 0).all() and (out[1::2] == 9).all()


def test_a_mount_rings_at_its_natural_frequency_and_decays_with_its_damping():
    dt, f = 1.0 / 1200, 8.0
    mount = MountVibration(f, 0.05, [0.0, 0.0, 0.05], dt)
    x, v = 0.0, 0.0
    theta = []
    for n in range(int(2.0 / dt)):
        a = 2.0 if n * dt < 0.1 else 0.0  # the hand accelerates along x_C for 0.1 s, then coasts
        v += a * dt
        x += v * dt
        mount.step(pin.SE3(np.eye(3), np.array([x, 0.0, 0.0])))
        theta.append(mount.theta.copy())
    th = np.array(theta)[int(0.2 / dt) :, 1]  # r = z: an x acceleration turns the head about y
    assert np.abs(th).max() > 1e-3  # it deflects
    crossings = np.flatnonzero(np.diff(np.sign(th)) != 0)
    period = 2 * np.mean(np.diff(crossings)) * dt
    assert abs(1 / period - f * np.sqrt(1 - 0.05**2)) < 0.2
    first, last = np.abs(th[: int(0.3 / dt)]).max(), np.abs(th[-int(0.3 / dt) :]).max()
    assert last < first * np.exp(-2 * np.pi * f * 0.05 * 1.2)  # decays at least as ζ ω_n says, less 1 s
    rigid = MountVibration(0.0, 0.05, [0.0, 0.0, 0.05], dt)
    rigid.step(pin.SE3(np.eye(3), np.ones(3)))
    assert not rigid.active and not np.any(rigid.theta)


def test_a_mount_too_stiff_for_the_physics_step_is_refused():
    with pytest.raises(ValueError, match="rig_mount_frequency"):
        MountVibration(100.0, 0.05, [0.0, 0.0, 0.05], 1.0 / 300)  # 2 pi f dt = 2.09


# --- in the simulator --------------------------------------------------------------------------------------
def test_a_right_camera_error_changes_the_right_image_only_and_not_the_camera_info():
    ideal, off = make(), make(stereo_error=(0.002, 0.0, 0.0, 0.0, 0.004, 0.0))
    try:
        a, b = ideal.render_frame(), off.render_frame()
        assert np.array_equal(a.left, b.left)
        assert not np.array_equal(a.right, b.right)
        assert off.rig == ideal.rig  # what CameraInfo is made from: the calibrated rig
        assert np.allclose(a.c_T_m.homogeneous, b.c_T_m.homogeneous)  # the ground truth: the hand frame's
    finally:
        ideal.close()
        off.close()


def test_a_focal_and_a_hand_eye_error_move_both_images_not_the_ground_truth():
    ideal = make()
    offs = [make(focal_error=0.01), make(hand_eye_offset=(0.003, 0.0, 0.0, 0.0, 0.0, 0.005))]
    try:
        a = ideal.render_frame()
        for sim in offs:
            b = sim.render_frame()
            assert not np.array_equal(a.left, b.left) and not np.array_equal(a.right, b.right)
            assert np.allclose(a.w_T_c.homogeneous, b.w_T_c.homogeneous)
            assert sim.rig == ideal.rig
    finally:
        for s in [ideal, *offs]:
            s.close()


def test_the_mount_deflects_while_the_hand_accelerates_and_the_arm_moves_the_same():
    rigid, soft = make(), make(mount_frequency=8.0, mount_damping=0.05)
    try:
        move(rigid, 16)
        move(soft, 16)
        q_rigid, q_soft = rigid.world.state()[0], soft.world.state()[0]
        np.testing.assert_allclose(q_soft, q_rigid, atol=1e-12)  # the head's motion does not load the arm
        deflection = pin.log3(soft.mount.c_T_head().rotation)
        assert 1e-5 < np.linalg.norm(deflection) < 0.2
        assert np.allclose(rigid.head_pose().homogeneous, rigid.world.w_T_c().homogeneous)
        assert not np.allclose(soft.head_pose().homogeneous, soft.world.w_T_c().homogeneous, atol=1e-6)
    finally:
        rigid.close()
        soft.close()


def test_interlaced_frames_differ_from_progressive_ones_only_while_things_move():
    prog, inter = make(), make(interlace=True)
    try:
        a, b = prog.render_frame(), inter.render_frame()  # frame 0: nothing has moved
        assert np.array_equal(a.left, b.left)
        move(prog, 6, speed=0.6)
        move(inter, 6, speed=0.6)
        a, b = prog.render_frame(), inter.render_frame()
        assert np.array_equal(a.left[0::2], b.left[0::2])  # the even field is the frame's own
        assert not np.array_equal(a.left[1::2], b.left[1::2])  # the odd one a field earlier
        assert inter.field_steps == round(FIELD_PERIOD_S * inter.rate)
    finally:
        prog.close()
        inter.close()


def test_ntsc_fields_exposed_back_to_back_render_from_the_poses_of_their_own_frame():
    """The paper rig on the realistic cameras: each field exposed for a whole field (1/60 s), so the odd field's
    exposure starts at the previous frame's stamp, and every pose it reads was recorded in this frame."""
    sim = Simulator(SimConfig(clock_mode="lockstep", rig=RigConfig(interlace=True), blur=MotionBlur(exposure=1 / 60)))
    try:
        sim.set_marker_pose(marker_pose_from_start(list(E1_START_C_PSI_M)))
        assert sim.record_steps == sim.steps_per_frame
        sim.render_frame()
        for _ in range(4):
            sim.submit_command(sim.time_ns(), [], [0.0, 0.6, 0.0, -0.6, 0.0, 0.6, 0.0])
            sim.advance_to_next_frame()
            start = sim._step - sim.record_steps  # the previous frame's stamp
            assert min(sim._exposure_w_T_c) == start
            assert sim.render_frame().left.shape == (240, 320, 3)
    finally:
        sim.close()


def test_latency_jitter_delays_the_commands_and_encoders_count():
    exact, rig = make(), make(latency_jitter=0.010, encoder_resolution=1e-3)
    try:
        move(exact, 8)
        move(rig, 8)
        q = rig.joint_sample().q
        np.testing.assert_allclose(q / 1e-3, np.round(q / 1e-3), atol=1e-9)
        assert np.abs(rig.world.state()[0] - exact.world.state()[0]).max() > 1e-5  # later commands, other path
    finally:
        exact.close()
        rig.close()


def test_a_rig_too_slow_for_the_command_timeout_is_refused():
    with pytest.raises(ValueError, match="rig_latency_jitter"):
        SimConfig(
            clock_mode="lockstep", command_latency=0.03, command_timeout=0.1, rig=RigConfig(latency_jitter=0.08)
        ).validate()
    with pytest.raises(ValueError, match="rig_interlace"):
        SimConfig(
            rig=RigConfig(interlace=True), blur=MotionBlur(exposure=0.005), camera_fps=60.0, physics_rate=1200
        ).validate()
    with pytest.raises(ValueError, match="rig_interlace"):  # a field's exposure longer than the field
        SimConfig(rig=RigConfig(interlace=True), blur=MotionBlur(exposure=0.02)).validate()


def test_a_restored_simulator_with_a_soft_mount_steps_on_as_the_original(tmp_path):
    a, b = make(mount_frequency=8.0), make(mount_frequency=8.0)
    try:
        move(a, 10)
        resume.write(tmp_path / "s.json", a.snapshot())
        b.restore(resume.read(tmp_path / "s.json"))
        move(a, 10)
        move(b, 10)
        np.testing.assert_allclose(b.mount.theta, a.mount.theta, atol=1e-12)
        np.testing.assert_allclose(b.head_pose().homogeneous, a.head_pose().homogeneous, atol=1e-9)
    finally:
        a.close()
        b.close()


def test_the_node_names_the_parameters_it_was_started_with():
    """vs-sim's node hands ``build`` the names given at start (rclpy's overrides): ``-p rig:=paper -p
    rig_mount_frequency:=0.0`` is the paper rig with a rigid mount, though 0.0 is the parameter's default."""
    import rclpy

    from vs_interfaces.ros_main import declare_parameters, given_parameter_names
    from vs_sim.params import SPECS
    from vs_sim.settings import node_defaults

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, args=["--ros-args", "-p", "rig:=paper", "-p", "rig_mount_frequency:=0.0"])
    try:
        node = rclpy.create_node("rig_params_probe", context=ctx)
        try:
            values = declare_parameters(node, SPECS, node_defaults())
            given = given_parameter_names(node)
            assert given == {"rig", "rig_mount_frequency"}
            rig = build(values, given=given).config.rig
            assert rig.mount_frequency == 0.0 and rig.interlace  # given: kept; not given: the paper rig's
            assert build(values, given={"rig"}).config.rig.mount_frequency == RIG_PAPER["rig_mount_frequency"]
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
