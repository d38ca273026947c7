"""The simulator core (no rclpy): physics clock, command safety, servo amplifier, frames.

``Simulator`` knows no topics. The node hands it joint-velocity commands (``submit_command``) and asks it
to advance (``advance_to_next_frame``) and to render (``render_frame``); it hands back statuses, joint
samples and frames. Time is an integer step counter at ``physics_rate`` (default 1200 Hz: 40 steps per
30 fps frame, 10 per 120 Hz joint-state sample, because 1 kHz does not divide into 30 fps frames); every
stamp is ``time_ns(step)``, so frame k is at exactly ``time_ns(k * steps_per_frame)``.

Command path, per physics step (``_physics_step``):

1. the pending command whose application step has come becomes active. Lockstep: a command answering the
   frame at t_k is applied at t_k + ``command_latency`` (default 30 ms, the paper's image-to-pose time);
   realtime: at the step it arrives.
2. Safety: an active command older than ``command_timeout`` (default 100 ms of sim time, measured from its
   stamp) is replaced by q̇_d = 0 (counted once per stale episode); non-finite commands were already
   replaced by q̇_d = 0 and wrong-length ones rejected (``parse_command``); q̇_d is clamped to the joint
   velocity limits, and near a position limit it is braked: q̇_d ≤ ``limit_gain`` · (upper − margin − q)
   (and symmetric), so the joint glides to a stop ``limit_margin`` inside its URDF limit.
3. The servo amplifier (Eq. 13) turns q̇_d and the measured q̇ into the motor torque; the motor model adds
   the rotor inertia; PyBullet steps.

The two clock modes' decisions (lockstep waits, start gate, duration stop, realtime pacing) are in
``vs_sim.lockstep``.
"""

from __future__ import annotations

import bisect
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from enum import IntEnum

import numpy as np
import pinocchio as pin

from vs_interfaces.camera import Pinhole, StereoRig
from vs_interfaces.contract import JOINT_NAMES, N_JOINTS
from vs_interfaces.kinematics import ARMATURE, ArmKinematics, urdf_arm
from vs_interfaces.params import from_spec, spec_config
from vs_interfaces.se3 import psi_to_se3

from .amplifier import ServoAmplifier, scaled_gains
from .camera import StereoCamera
from .effects import ImageEffects, MotionBlur, exposure_poses
from .params import SPECS
from .resume import SimState
from .rig import FIELD_PERIOD_S, MountVibration, RigConfig, interlace, latency_jitter_steps, quantise
from .scene import PAINTED_FLOOR, link_bounds, marker_bounds, set_body_pose
from .world import SimWorld

NS = 1_000_000_000


# --- commands ------------------------------------------------------------------------------------------------
class CommandStatus(IntEnum):
    ACCEPTED = 0
    CLAMPED = 1
    NON_FINITE = 2
    STALE = 3
    WRONG_LENGTH = 4
    BAD_NAMES = 5
    MISSED = 6
    ABSURD = 7


COMMAND_MESSAGES = {
    CommandStatus.ACCEPTED: "command accepted",
    CommandStatus.CLAMPED: "command accepted, clamped to the joint velocity limits",
    CommandStatus.NON_FINITE: "command contains NaN/inf: replaced by q̇_d = 0",
    CommandStatus.STALE: "command older than command_timeout (or stamped beyond it in the future): replaced by q̇_d = 0",
    CommandStatus.WRONG_LENGTH: "command rejected: wrong number of joint velocities",
    CommandStatus.BAD_NAMES: "command rejected: joint names do not match the arm",
    CommandStatus.MISSED: "no command answered the frame within lockstep_timeout: q̇_d = 0 applied",
    CommandStatus.ABSURD: "command far beyond the joint velocity limits (garbage, not clamped): replaced by q̇_d = 0",
}
#: A command above this many times a joint's velocity limit is garbage (ABSURD), not something to clamp.
ABSURD_FACTOR = 10.0
#: Statuses whose command is not acted upon at all (the previous command stays, and goes stale by itself).
REJECTED = frozenset({CommandStatus.WRONG_LENGTH, CommandStatus.BAD_NAMES})
#: Statuses whose command is replaced by q̇_d = 0.
ZEROED = frozenset({CommandStatus.NON_FINITE, CommandStatus.STALE, CommandStatus.MISSED, CommandStatus.ABSURD})


def parse_command(
    names: Sequence[str], velocity: Sequence[float], joint_names: Sequence[str] = JOINT_NAMES
) -> tuple[CommandStatus, np.ndarray | None, str]:
    """A command's joint names and velocities -> (status, q̇_d in ``joint_names`` order or None, detail).

    ``names`` may be empty (then ``velocity`` is in ``joint_names`` order) or list every joint exactly once,
    in any order. Non-finite values give ``NON_FINITE`` with q̇_d = 0."""
    names = list(names)
    v = np.asarray(list(velocity), dtype=float).reshape(-1)
    n = len(joint_names)
    if names:
        if len(names) != v.size:
            return CommandStatus.WRONG_LENGTH, None, f"{v.size} velocities for {len(names)} joint names"
        if len(set(names)) != len(names):
            return CommandStatus.BAD_NAMES, None, f"duplicate joint names {names}"
        if set(names) != set(joint_names):
            return CommandStatus.BAD_NAMES, None, f"joint names {names}, expected {list(joint_names)}"
        v = v[[names.index(j) for j in joint_names]]
    elif v.size != n:
        return CommandStatus.WRONG_LENGTH, None, f"{v.size} velocities, expected {n} (or name the joints)"
    if not np.all(np.isfinite(v)):
        return CommandStatus.NON_FINITE, np.zeros(n), f"non-finite velocity {v.tolist()}"
    return CommandStatus.ACCEPTED, v, ""


@dataclass(frozen=True)
class _Command:
    apply_step: int
    stamp_step: int
    q_dot_d: np.ndarray


def marker_pose_from_start(c_psi_m, q_start=None, kinematics: ArmKinematics | None = None) -> pin.SE3:
    """ʷT_M that makes the marker appear at ᶜψ_M from the start hand pose: ʷT_C(q_start) · T(ᶜψ_M).

    (The arm starts still at q_start, held against gravity, so frame 0 sees exactly this ᶜψ_M.)"""
    kin = kinematics or ArmKinematics()
    q = kin.q_e0 if q_start is None else kin.check_q(q_start)
    return kin.w_T_c(q) * psi_to_se3(c_psi_m, name="c_psi_m_at_start")  # Eq. (5): ʷT_M = ʷT_C ᶜT_M


# --- configuration ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
@spec_config(SPECS)
class SimConfig:
    """The simulator's configuration: defaults and ranges are those of ``params.SPECS`` (the single source;
    each ``from_spec()`` field is checked against its spec on construction); ``validate()`` adds the checks
    that involve several fields or the URDF."""

    clock_mode: str = from_spec()
    physics_rate: int = from_spec()
    camera_fps: float = from_spec()
    joint_state_rate: float = from_spec()
    width: int = from_spec("image_width")
    height: int = from_spec("image_height")
    hfov_deg: float = from_spec()
    baseline: float = from_spec()
    command_latency: float = from_spec()
    command_timeout: float = from_spec()
    velocity_limits: tuple[float, ...] | None = from_spec()  # None: the URDF's
    kp_scale: float = from_spec()
    ki_scale: float = from_spec()
    q_start: tuple[float, ...] = from_spec()  # default Q_E0 (ʷT_E0, Eq. 15)
    gravity: bool = from_spec()
    limit_margin: float = from_spec()
    limit_gain: float = from_spec()
    rods: bool = from_spec("render_rods")
    room: bool = from_spec("render_room")
    floor: str = from_spec("render_floor")
    robot_visual: bool = False  # draw the mobile robot under a marker it carries (marker_source:=topic)
    effects: ImageEffects = field(default_factory=ImageEffects)
    blur: MotionBlur = field(default_factory=MotionBlur)
    rig: RigConfig = field(default_factory=RigConfig)  # what the real rig adds (vs_sim.rig); off by default
    distortion: tuple[float, ...] = from_spec("distortion_coeffs")  # plumb_bob D of both cameras (CameraInfo)
    hide_interval: tuple[float, ...] = from_spec()  # [t0, t1) sim seconds during which hide_target is not drawn
    hide_target: str = from_spec()  # marker | red | green | blue

    def steps(self, rate: float, what: str) -> int:
        ratio = self.physics_rate / rate
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(
                f"{what} {rate} Hz must divide physics_rate {self.physics_rate} Hz "
                f"(e.g. 1200 Hz physics: 30 fps, 100/120/150/200/240/300/400/600 Hz)"
            )
        return int(round(ratio))

    def validate(self) -> SimConfig:
        """The checks that involve several fields or the URDF (each field's own range: ``params.SPECS``, checked
        on construction). Each message starts with the first parameter's name."""
        self.steps(self.camera_fps, "camera_fps")
        self.steps(self.joint_state_rate, "joint_state_rate")
        if self.blur.exposure >= 1.0 / self.camera_fps:
            raise ValueError(
                f"exposure_time {self.blur.exposure} s must be shorter than a frame "
                f"(1/camera_fps = {1.0 / self.camera_fps:.4g} s)"
            )
        if self.clock_mode == "lockstep" and self.command_latency + self.rig.latency_jitter >= self.command_timeout:
            raise ValueError(
                f"command_latency ({self.command_latency} s) + rig_latency_jitter ({self.rig.latency_jitter} s) "
                f"must be below command_timeout ({self.command_timeout} s), or lockstep commands would arrive stale"
            )
        # an NTSC camcorder's two fields are exposed back to back: one field's exposure fills the frame exactly
        if self.rig.interlace and self.blur.exposure + FIELD_PERIOD_S > 1.0 / self.camera_fps + 1e-9:
            raise ValueError(
                f"rig_interlace: exposure_time {self.blur.exposure} s + one field {FIELD_PERIOD_S:.4g} s must not "
                f"be longer than a frame (1/camera_fps = {1.0 / self.camera_fps:.4g} s)"
            )
        if not urdf_arm().within_limits(np.asarray(self.q_start), margin=self.limit_margin):
            raise ValueError(
                f"q_start {list(self.q_start)} is outside the joint limits (each joint "
                f"must be within the joint limits minus limit_margin {self.limit_margin} rad)"
            )
        return self


# --- outputs ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class JointSample:
    stamp_ns: int
    q: np.ndarray
    q_dot: np.ndarray
    tau: np.ndarray  # motor torque of the amplifier (Eq. 13) during the last step


@dataclass(frozen=True)
class Frame:
    index: int
    stamp_ns: int
    joints: JointSample
    left: np.ndarray
    right: np.ndarray
    w_T_c: pin.SE3
    w_T_m: pin.SE3 | None  # None while the marker is hidden (no pose known yet)
    c_T_m: pin.SE3 | None


# --- the simulator ---------------------------------------------------------------------------------------
class Simulator:
    def __init__(self, config: SimConfig = SimConfig()):
        self.config = config.validate()
        c = config
        self.rate = int(c.physics_rate)
        self.steps_per_frame = c.steps(c.camera_fps, "camera_fps")
        self.steps_per_sample = c.steps(c.joint_state_rate, "joint_state_rate")
        self.latency_steps = int(round(c.command_latency * self.rate))
        self.timeout_steps = int(round(c.command_timeout * self.rate))
        self.world = SimWorld(
            self.rate, gravity=c.gravity, rods=c.rods, room=c.room, robot_visual=c.robot_visual, floor=c.floor
        )
        kin = self.world.kinematics
        self.lower, self.upper = kin.lower, kin.upper
        self.velocity_limits = np.asarray(
            kin.velocity_limits if c.velocity_limits is None else c.velocity_limits, float
        )
        self.effort_limits = kin.effort_limits.copy()
        self.q_start = np.asarray(c.q_start, dtype=float)  # within the joint limits: checked by validate()
        kp, ki = scaled_gains(ARMATURE, c.kp_scale, c.ki_scale)
        self.amplifier = ServoAmplifier(kp, ki, self.effort_limits, 1.0 / self.rate)
        # the calibrated rig (CameraInfo, what the recogniser knows) and the true one the renderer draws with
        self.rig = StereoRig(Pinhole.from_hfov(c.width, c.height, c.hfov_deg, c.distortion), c.baseline)
        cam, e = self.rig.camera, c.rig.focal_error
        self.true_rig = StereoRig(replace(cam, fx=cam.fx * (1 + e), fy=cam.fy * (1 + e)), c.baseline) if e else self.rig
        self.stereo = StereoCamera(
            self.true_rig,
            floor=PAINTED_FLOOR if c.floor == "painted" else None,
            right_error=c.rig.right_error if any(c.rig.stereo_error) else None,
        )
        self.mount = MountVibration(c.rig.mount_frequency, c.rig.mount_damping, c.rig.mount_lever, 1.0 / self.rate)
        self._c_T_head = c.rig.c_T_head
        if c.floor == "painted" and not c.room and not c.robot_visual:
            # TinyRenderer draws only the rectangle of the marker and of the arm's links that move relative to
            # the cameras (base .. link6; the links after joint 7 are rigid with the cameras and, as the test
            # test_sim_render::test_cropped_render_is_the_full_render shows, never in their view)
            arm = self.world.arm
            moving = [-1, *range(max(arm.joints))]
            self.stereo.bounds = lambda: (
                marker_bounds(arm.client, self.world.marker) + link_bounds(arm.client, arm.body, moving)
            )
        self.exposure_steps = int(round(c.blur.exposure * self.rate))
        self.field_steps = int(round(FIELD_PERIOD_S * self.rate)) if c.rig.interlace else 0
        self.record_steps = self.exposure_steps + self.field_steps  # head poses kept before each frame
        self.last_subframes = 1  # sub-frames of the last frame's exposure (motion blur)
        self.stats: Counter[str] = Counter()
        self.events: list[tuple[str, str]] = []  # (kind, detail) for the node to log
        self.reset()

    # -- time --------------------------------------------------------------------------------------------
    def time_ns(self, step: int | None = None) -> int:
        n = self._step if step is None else int(step)
        return (n * NS + self.rate // 2) // self.rate

    def step_of(self, stamp_ns: int) -> int:
        return int((int(stamp_ns) * self.rate + NS // 2) // NS)

    @property
    def step(self) -> int:
        return self._step

    @property
    def frame_index(self) -> int:
        """Index of the frame at the current time (valid right after a frame boundary)."""
        return self._step // self.steps_per_frame

    def frame_time_ns(self, k: int) -> int:
        return self.time_ns(k * self.steps_per_frame)

    @property
    def next_frame_step(self) -> int:
        return (self._step // self.steps_per_frame + 1) * self.steps_per_frame

    # -- state -------------------------------------------------------------------------------------------
    def reset(self, q=None) -> None:
        q = self.q_start if q is None else np.asarray(q, dtype=float)
        self._step = 0
        self.world.reset(q)
        hold = self.world.holding_torque(q)
        self.amplifier.reset(hold)  # switched on holding the arm still against gravity
        self._tau = np.clip(hold, -self.effort_limits, self.effort_limits)
        self._pending: list[_Command] = []
        self._active: _Command | None = None
        self._stale_episode = False
        self.q_dot_d = np.zeros(N_JOINTS)
        self._exposure_w_T_c: dict[int, pin.SE3] = {}
        self.mount.reset()
        self._last_marker: tuple[float, pin.SE3] | None = None  # (time, ʷT_M) at the previous frame

    def snapshot(self) -> SimState:
        """The state the next steps depend on (``vs_sim.resume``); taken at a frame boundary."""
        q, q_dot = self.world.state()

        def cmd(c: _Command) -> tuple[int, int, list[float]]:
            return (c.apply_step, c.stamp_step, c.q_dot_d.tolist())

        w_T_m = self.world.w_T_m.homogeneous.flatten().tolist()  # HIDDEN_POSE when hidden
        last = self._last_marker
        return SimState(
            step=self._step,
            q=q.tolist(),
            q_dot=q_dot.tolist(),
            tau=self._tau.tolist(),
            integral=self.amplifier.integral.tolist(),
            q_dot_d=self.q_dot_d.tolist(),
            pending=[cmd(c) for c in self._pending],
            active=None if self._active is None else cmd(self._active),
            stale_episode=self._stale_episode,
            last_marker=None if last is None else (last[0], last[1].homogeneous.flatten().tolist()),
            w_T_m=w_T_m,
            frame_stamp_ns=self.time_ns(),
            mount=self.mount.state(),
        )

    def restore(self, st: SimState) -> None:
        """Go on from ``st`` (a snapshot of a simulator with the same configuration)."""
        if not (st.step % self.steps_per_frame == 0 and len(st.q) == len(st.q_dot) == N_JOINTS):
            raise ValueError(f"a state at step {st.step} with {len(st.q)} joints: not a frame of this simulator")
        self.reset(st.q)
        self._step = int(st.step)
        self.world.reset(np.asarray(st.q, float), np.asarray(st.q_dot, float))
        self._tau = np.asarray(st.tau, float)
        self.amplifier.integral = np.asarray(st.integral, float)
        self.q_dot_d = np.asarray(st.q_dot_d, float)
        self._pending = [_Command(a, s, np.asarray(v, float)) for a, s, v in st.pending]
        self._active = None if st.active is None else _Command(st.active[0], st.active[1], np.asarray(st.active[2]))
        self._stale_episode = bool(st.stale_episode)
        if st.last_marker is not None:
            self._last_marker = (st.last_marker[0], pin.SE3(np.asarray(st.last_marker[1], float).reshape(4, 4)))
        if st.w_T_m is not None:
            self.set_marker_pose(pin.SE3(np.asarray(st.w_T_m, float).reshape(4, 4)))
        self.mount.restore(st.mount)

    def joint_sample(self) -> JointSample:
        """The joint sensors now: q as the encoders count it (``rig_encoder_resolution``), q̇, the motor torque."""
        q, q_dot = self.world.state()
        return JointSample(self.time_ns(), quantise(q, self.config.rig.encoder_resolution), q_dot, self._tau.copy())

    # -- commands ----------------------------------------------------------------------------------------
    def submit_command(
        self, stamp_ns: int, names: Sequence[str], velocity: Sequence[float]
    ) -> tuple[CommandStatus, str]:
        """A joint-velocity command (q̇_d, header stamp = the frame it answers) -> (status, detail)."""
        status, q_dot_d, detail = parse_command(names, velocity)
        if status in REJECTED:
            self.stats[status.name.lower()] += 1
            return status, detail
        stamp_step = self.step_of(stamp_ns)
        # an absurd magnitude is absurd whatever its stamp (checked first: a late absurd command is not "stale")
        if status is CommandStatus.ACCEPTED and np.any(np.abs(q_dot_d) > ABSURD_FACTOR * self.velocity_limits):
            status = CommandStatus.ABSURD
            detail = f"q̇_d {np.round(q_dot_d, 4).tolist()} > {ABSURD_FACTOR:g} x the limits"
        if status is CommandStatus.ACCEPTED and self._step - stamp_step > self.timeout_steps:
            status = CommandStatus.STALE
            detail = (
                f"stamp {stamp_ns * 1e-9:.4f} s is {(self._step - stamp_step) / self.rate * 1e3:.0f} ms old "
                f"at {self.time_ns() * 1e-9:.4f} s (command_timeout {self.config.command_timeout * 1e3:.0f} ms)"
            )
        elif status is CommandStatus.ACCEPTED and stamp_step - self._step > self.timeout_steps:
            # a stamp in the future would never go stale: the arm would follow it for ever
            status = CommandStatus.STALE
            detail = (
                f"stamp {stamp_ns * 1e-9:.4f} s is {(stamp_step - self._step) / self.rate:.3f} s in the future "
                f"at {self.time_ns() * 1e-9:.4f} s (more than command_timeout "
                f"{self.config.command_timeout * 1e3:.0f} ms)"
            )
        if status in ZEROED:
            # a fresh q̇_d = 0, as of now: the arm stops and holds until a valid command arrives
            self._enqueue(_Command(self._step, self._step, np.zeros(N_JOINTS)))
        else:
            limited = np.clip(q_dot_d, -self.velocity_limits, self.velocity_limits)
            if not np.array_equal(limited, q_dot_d):
                status = CommandStatus.CLAMPED
                detail = f"q̇_d {np.round(q_dot_d, 4).tolist()} clamped to ±{np.round(self.velocity_limits, 3).tolist()}"
            apply = self._step
            if self.config.clock_mode == "lockstep":
                rg = self.config.rig
                jitter = latency_jitter_steps(rg.seed, stamp_step, rg.latency_jitter, self.rate)
                apply = stamp_step + self.latency_steps + jitter
            self._enqueue(_Command(max(apply, self._step), stamp_step, limited))
        self.stats[status.name.lower()] += 1
        return status, detail

    def missed_command(self, stamp_ns: int) -> None:
        """Lockstep: nothing answered the frame at ``stamp_ns`` in time -> q̇_d = 0 from t_k + latency."""
        stamp_step = self.step_of(stamp_ns)
        self._enqueue(_Command(max(stamp_step + self.latency_steps, self._step), stamp_step, np.zeros(N_JOINTS)))
        self.stats[CommandStatus.MISSED.name.lower()] += 1

    def _enqueue(self, cmd: _Command) -> None:
        keys = [c.apply_step for c in self._pending]
        self._pending.insert(bisect.bisect_right(keys, cmd.apply_step), cmd)

    # -- physics -----------------------------------------------------------------------------------------
    def _physics_step(self) -> None:
        n = self._step
        while self._pending and self._pending[0].apply_step <= n:
            self._active = self._pending.pop(0)
            self._stale_episode = False
        q_dot_d = np.zeros(N_JOINTS)
        if self._active is not None:
            if n - self._active.stamp_step > self.timeout_steps:
                if not self._stale_episode and np.any(self._active.q_dot_d):
                    self._stale_episode = True
                    self.stats["stale_stop"] += 1
                    self.events.append(
                        (
                            "stale_command",
                            f"no fresh command for {self.config.command_timeout * 1e3:.0f} ms "
                            f"at {self.time_ns(n) * 1e-9:.3f} s: q̇_d = 0",
                        )
                    )
            else:
                q_dot_d = self._active.q_dot_d
        q, q_dot = self.world.state()
        # position-limit braking: glide to a stop limit_margin inside the URDF limits
        c = self.config
        hi = c.limit_gain * (self.upper - c.limit_margin - q)
        lo = c.limit_gain * (self.lower + c.limit_margin - q)
        braked = np.clip(q_dot_d, np.minimum(lo, 0.0), np.maximum(hi, 0.0))
        if not np.array_equal(braked, q_dot_d):
            self.stats["limit_braking_steps"] += 1
        self.q_dot_d = braked
        self._tau = self.amplifier.torque(braked, q_dot)  # Eq. (13)
        self.world.step(q, q_dot, self._tau)
        self._step = n + 1
        if self.mount.active:
            self.mount.step(self.world.w_T_c())
        if self.record_steps and self.next_frame_step - self._step < self.record_steps + 1:
            self._exposure_w_T_c[self._step] = self.head_pose()  # the shutter of the coming frame is open

    def advance(self, n_steps: int, on_sample: Callable[[JointSample], None] | None = None) -> None:
        """Step physics ``n_steps`` times; ``on_sample`` gets each joint-state sample (every
        ``steps_per_sample`` steps) as it passes."""
        for _ in range(int(n_steps)):
            self._physics_step()
            if on_sample is not None and self._step % self.steps_per_sample == 0:
                on_sample(self.joint_sample())

    def advance_to_next_frame(self, on_sample: Callable[[JointSample], None] | None = None) -> None:
        self.advance(self.next_frame_step - self._step, on_sample)

    @property
    def overlap_steps(self) -> int:
        """Lockstep: the physics steps after a frame that the command answering it cannot change (it applies at
        t_k + command_latency), at most a frame less one step; the node steps them while the command is being
        computed (``advance_before_command``)."""
        return min(self.latency_steps, self.steps_per_frame - 1)

    def advance_before_command(self, on_sample: Callable[[JointSample], None] | None = None) -> None:
        """Right after frame k (at t_k): step to t_k + ``overlap_steps``, which frame k's command cannot change.
        Then ``advance_to_next_frame`` once it is submitted: the same states, samples and frames as stepping
        the whole frame after the command."""
        if not self.at_frame:
            raise RuntimeError(f"advance_before_command at step {self._step}: not at a frame boundary")
        self.advance(self.overlap_steps, on_sample)

    @property
    def at_frame(self) -> bool:
        return self._step % self.steps_per_frame == 0

    # -- the marker and the cameras ----------------------------------------------------------------------
    def head_pose(self) -> pin.SE3:
        """ʷT_C': where the cameras truly are, the hand frame ʷT_C moved by the hand-eye offset and the mount's
        deflection (vs_sim.rig); ʷT_C itself on the ideal rig."""
        w_T_c = self.world.w_T_c()
        if not self.config.rig.moves_the_head:
            return w_T_c
        return w_T_c * self._c_T_head * self.mount.c_T_head()

    def set_marker_pose(self, w_T_m) -> None:
        self.world.set_marker(w_T_m)

    def hide_marker(self) -> None:
        self.world.hide_marker()

    def hidden_at(self, t: float) -> str | None:
        """What ``hide_interval`` hides at sim time t (None: everything is drawn)."""
        iv = self.config.hide_interval
        return self.config.hide_target if iv and iv[0] <= t < iv[1] else None

    def _pose_at(self, t: float) -> tuple[pin.SE3, pin.SE3 | None]:
        """(ʷT_C, ʷT_M) at sim time t within the current frame's exposure: the head from the physics steps
        recorded while the shutter was open (interpolated between steps), the marker interpolated between
        its pose at the previous frame and now (None while it is parked out of the world)."""
        s = t * self.rate
        lo, hi = int(np.floor(s)), int(np.ceil(s))
        rec = self._exposure_w_T_c
        rec.setdefault(self._step, self.head_pose())
        if lo in rec and hi in rec:
            w_T_c = pin.SE3.Interpolate(rec[lo], rec[hi], s - lo) if hi != lo else rec[lo]
        else:  # before the first recorded step (e.g. frame 0: nothing moved before it)
            w_T_c = rec[min(rec)] if s < min(rec) else rec[max(rec)]
        if self.world.marker_hidden:
            return w_T_c, None
        now = self.time_ns() * 1e-9
        w_T_m = self.world.w_T_m
        if self._last_marker is not None and self._last_marker[0] < now:
            t0, w_T_m0 = self._last_marker
            w_T_m = pin.SE3.Interpolate(w_T_m0, w_T_m, float(np.clip((t - t0) / (now - t0), 0.0, 1.0)))
        return w_T_c, w_T_m

    def _render(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Both images exposed up to sim time t (now, or a field earlier), before the sensor's effects."""
        client = self.world.client
        now = abs(t - self.time_ns() * 1e-9) < 0.5 / self.rate
        if self.config.blur.active:
            poses, kernel = exposure_poses(self.config.blur, self.true_rig, self._pose_at, t)

            def place(i: int) -> None:
                if poses[i][1] is not None:
                    set_body_pose(client, self.world.marker, poses[i][1])

            images = self.stereo.render_exposure(client, [c for c, _ in poses], place, kernel)
            set_body_pose(client, self.world.marker, self.world.w_T_m)
            self.last_subframes = len(poses)
            return images
        if now:
            return self.stereo.render(client, self.head_pose())
        w_T_c, w_T_m = self._pose_at(t)
        if w_T_m is not None:
            set_body_pose(client, self.world.marker, w_T_m)
        images = self.stereo.render(client, w_T_c)
        set_body_pose(client, self.world.marker, self.world.w_T_m)
        return images

    def render_frame(self) -> Frame:
        """The frame at the current time: joint sample, both images (exposed over ``blur.exposure`` before
        now, through the lens, the sensor's effects; with ``rig_interlace`` the odd rows a field earlier),
        true poses (of the hand frame Σ_C: the rig's offsets are the images' only)."""
        sample = self.joint_sample()
        w_T_c = self.world.w_T_c()
        t = sample.stamp_ns * 1e-9
        self.world.set_marker_visibility(self.hidden_at(t))
        left, right = self._render(t)
        if self.field_steps:
            odd_l, odd_r = self._render(t - self.field_steps / self.rate)  # the earlier field (NTSC)
            left, right = interlace(left, odd_l), interlace(right, odd_r)
        # the head now: the first pose of the next frame's exposure when it reaches back a whole frame
        self._exposure_w_T_c = {self._step: self.head_pose()} if self.record_steps >= self.steps_per_frame else {}
        k = self._step // self.steps_per_frame
        left, right = self.config.effects.apply((left, right), t, k)
        hidden = self.world.marker_hidden
        w_T_m = None if hidden else pin.SE3(self.world.w_T_m)
        c_T_m = None if hidden else w_T_c.actInv(self.world.w_T_m)  # Eq. (5): ᶜT_M = ʷT_C⁻¹ ʷT_M
        self._last_marker = None if hidden else (t, pin.SE3(self.world.w_T_m))
        return Frame(k, sample.stamp_ns, sample, left, right, w_T_c, w_T_m, c_T_m)

    def close(self) -> None:
        self.world.close()
