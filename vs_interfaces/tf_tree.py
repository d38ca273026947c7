"""The suite's TF tree, computed as robot_state_publisher computes it, on Pinocchio (no rclpy).

``UrdfTree`` reads a URDF's joints (parent link, child link, type) and, through Pinocchio's forward
kinematics of the same file, gives the transform of every joint's child link in its parent link:
fixed joints once (``static_transforms``, for /tf_static), moving joints from joint positions
(``transforms``, for /tf). Names are the URDF link names, so a URDF display (Foxglove, RViz) draws the robot
from TF with the robot_description.

The suite's frames (README frame table; REP-103: x forward, y left, z up for ``world``/``odom``/
``mobile_base``; optical frames z forward, x right, y down):

    world ── base_link ── link1 … link7 ── flange ── camera ─┬─ camera_left_optical
      │   (static, id.)   (/tf, joint states)        (static) ├─ camera_right_optical   (static, ∓ baseline/2)
      │                                                       └─ marker_estimate        (/tf, vs-recognition)
      ├── marker_true  (/tf, vs-sim: the true marker, for evaluation only)
      └── odom ── mobile_base ── wheel_left, wheel_right (/tf), caster, marker_mount (static)  (vs-mobile-target)
          (static ʷT_R(0))  (/tf, wheel odometry, REP-105)

``Transform.T`` is ᵖᵃʳᵉⁿᵗT_child (read right to left: the child frame in the parent frame).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .contract import (
    FRAME_CAMERA,
    FRAME_CAMERA_LEFT,
    FRAME_CAMERA_RIGHT,
    FRAME_MARKER_ESTIMATE,
    FRAME_MARKER_TRUE,
    FRAME_MOBILE_BASE,
    FRAME_ODOM,
    FRAME_WORLD,
)

ARM_ROOT_LINK = "base_link"  # the PA-10 URDF's root link; placed at the origin of world (vs_sim loads it there)
MOVING_TYPES = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class Transform:
    parent: str
    child: str
    T: pin.SE3  # ᵖᵃʳᵉⁿᵗT_child


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str
    parent: str
    child: str


def read_urdf_joints(urdf_text: str) -> tuple[str, list[UrdfJoint]]:
    """(root link, joints in file order) of a URDF; ``ValueError`` for a URDF that is not a tree."""
    root = ET.fromstring(urdf_text)
    links = [e.get("name") for e in root.findall("link")]
    joints = [
        UrdfJoint(e.get("name"), e.get("type"), e.find("parent").get("link"), e.find("child").get("link"))
        for e in root.findall("joint")
    ]
    children = {j.child for j in joints}
    roots = [n for n in links if n not in children]
    if len(roots) != 1:
        raise ValueError(f"URDF has {len(roots)} root links ({roots}); expected one")
    return roots[0], joints


class UrdfTree:
    """Link-to-link transforms of one URDF from joint positions (robot_state_publisher's job)."""

    def __init__(self, urdf_path: str):
        with open(urdf_path, encoding="utf-8") as f:
            self.urdf_text = f.read()
        self.root_link, joints = read_urdf_joints(self.urdf_text)
        self.model = pin.buildModelFromUrdf(urdf_path)
        self.data = self.model.createData()
        self.fixed = [j for j in joints if j.kind not in MOVING_TYPES]
        self.moving = [j for j in joints if j.kind in MOVING_TYPES]
        self._body = {}
        for j in joints:
            for link in (j.parent, j.child):
                if not self.model.existFrame(link, pin.BODY):
                    raise ValueError(f"Pinocchio model of {urdf_path} has no link {link!r}")
                self._body[link] = self.model.getFrameId(link, pin.BODY)
        self._q_slot = {}  # joint name -> (index in q, nq): continuous joints are (cos, sin) in Pinocchio
        for j in self.moving:
            jid = self.model.getJointId(j.name)
            if jid >= self.model.njoints:
                raise ValueError(f"Pinocchio model of {urdf_path} has no joint {j.name!r}")
            self._q_slot[j.name] = (self.model.joints[jid].idx_q, self.model.joints[jid].nq)
        self.joint_names = tuple(j.name for j in self.moving)
        self._static = self._compute(pin.neutral(self.model), self.fixed)

    def _q(self, positions: Mapping[str, float]) -> np.ndarray:
        q = pin.neutral(self.model)
        for name, (i, nq) in self._q_slot.items():
            if name not in positions:
                raise ValueError(f"no position for joint {name!r}")
            a = float(positions[name])
            if not np.isfinite(a):
                raise ValueError(f"position of joint {name!r} is not finite ({a})")
            if nq == 2:
                q[i], q[i + 1] = np.cos(a), np.sin(a)
            else:
                q[i] = a
        return q

    def _compute(self, q: np.ndarray, joints: list[UrdfJoint]) -> list[Transform]:
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf
        return [
            Transform(j.parent, j.child, pin.SE3(oMf[self._body[j.parent]].actInv(oMf[self._body[j.child]])))
            for j in joints
        ]

    def static_transforms(self) -> list[Transform]:
        """Every fixed joint's child link in its parent link."""
        return list(self._static)

    def transforms(self, positions: Mapping[str, float]) -> list[Transform]:
        """Every moving joint's child link in its parent link, for joint positions by name."""
        return self._compute(self._q(positions), self.moving)

    def link_in_root(self, positions: Mapping[str, float], link: str) -> pin.SE3:
        """A link in the root link (for tests and checks: the composition of the chain)."""
        pin.framesForwardKinematics(self.model, self.data, self._q(positions))
        return pin.SE3(self.data.oMf[self._body[link] if link in self._body else self.model.getFrameId(link)])


def arm_static_transforms(tree: UrdfTree, baseline: float) -> list[Transform]:
    """/tf_static of the arm: world -> base_link (identity), the URDF's fixed joints, and the two optical frames
    at ∓ baseline/2 along x_C (vs_sim's ``baseline`` parameter may move them from the URDF's 0.15 m)."""
    out = [Transform(FRAME_WORLD, tree.root_link, pin.SE3.Identity())]
    for t in tree.static_transforms():
        if t.parent == FRAME_CAMERA and t.child in (FRAME_CAMERA_LEFT, FRAME_CAMERA_RIGHT):
            x = -baseline / 2 if t.child == FRAME_CAMERA_LEFT else baseline / 2
            t = Transform(t.parent, t.child, pin.SE3(np.eye(3), np.array([x, 0.0, 0.0])))
        out.append(t)
    return out


def marker_true_transform(w_T_m) -> Transform:
    """world -> marker_true: the true marker (vs-sim; for evaluation only, like /ground_truth/w_T_m)."""
    return Transform(FRAME_WORLD, FRAME_MARKER_TRUE, pin.SE3(w_T_m))


def marker_estimate_transform(c_T_m) -> Transform:
    """camera -> marker_estimate: ᶜT̂_M, the recogniser's estimate."""
    return Transform(FRAME_CAMERA, FRAME_MARKER_ESTIMATE, pin.SE3(c_T_m))


def mobile_static_transforms(tree: UrdfTree, w_T_r0) -> list[Transform]:
    """/tf_static of the mobile robot: world -> odom (ʷT_R(0), where the odometry starts) and the URDF's fixed
    joints (REP-105: odom is the world-fixed frame in which the odometry is continuous)."""
    if tree.root_link != FRAME_MOBILE_BASE:
        raise ValueError(f"the mobile robot's URDF root link is {tree.root_link!r}, expected {FRAME_MOBILE_BASE!r}")
    return [Transform(FRAME_WORLD, FRAME_ODOM, pin.SE3(w_T_r0))] + tree.static_transforms()


def odom_transform(odom_T_r) -> Transform:
    """odom -> mobile_base from the wheel odometry (what a base driver publishes)."""
    return Transform(FRAME_ODOM, FRAME_MOBILE_BASE, pin.SE3(odom_T_r))


def compose(transforms: list[Transform], parent: str, child: str) -> pin.SE3:
    """ᵖᵃʳᵉⁿᵗT_child through a list of transforms that forms a tree (walks up from ``child``)."""
    by_child = {t.child: t for t in transforms}
    T = pin.SE3.Identity()
    frame = child
    seen = set()
    while frame != parent:
        if frame not in by_child or frame in seen:
            raise ValueError(f"no chain {parent} -> ... -> {child} (stuck at {frame!r})")
        seen.add(frame)
        t = by_child[frame]
        T = t.T * T
        frame = t.parent
    return T


def frustum_lines(width: int, height: int, fx: float, fy: float, cx: float, cy: float, depth: float) -> np.ndarray:
    """Line segments (2K, 3) of a pinhole camera's viewing pyramid to ``depth`` in its optical frame (z forward)."""
    corners = np.array(
        [
            [(u - cx) / fx * depth, (v - cy) / fy * depth, depth]
            for u, v in ((0, 0), (width, 0), (width, height), (0, height))
        ]
    )
    seg = []
    for i in range(4):
        seg += [np.zeros(3), corners[i], corners[i], corners[(i + 1) % 4]]
    return np.array(seg)
