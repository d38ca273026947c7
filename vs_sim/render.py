"""Stereo rendering of the 3-D marker with PyBullet's TinyRenderer (no rclpy).

Used by the simulator node and, on its own, by anyone who needs test images (vs_recognition's accuracy
benchmarks): ``MarkerScene(...).render(c_T_m) -> (left, right)`` renders the marker at ᶜT_M relative to
the stereo head, with no arm and no ROS.

Camera model: exactly ``vs_interfaces.camera`` (``Pinhole.from_hfov`` intrinsics, ``StereoRig`` optical
frames at ∓ baseline/2 along x_C, optical convention z forward / x right / y down). The OpenGL projection
matrix is built from fx, fy, cx, cy with pixel *centres* at integer pixel coordinates (pixel (0, 0) spans
[-0.5, 0.5]²) and TinyRenderer's own sampling convention (see ``gl_projection``), so a point projects where
``Pinhole.project`` says (tested on ball centres: mean error < 0.1 px, each < 0.5 px).

Scene (``add_environment``): a mid-grey 10 m x 10 m floor at z = 0 around Σ_W's origin; optionally the
light-grey walls of a 10 m x 10 m x 4 m room (``room=True``; off by default because TinyRenderer is
fill-rate bound: at 320x240 the walls double the render time, 14 -> 32 ms per stereo pair; without them
the background is TinyRenderer's white). Even lighting from a "headlight" at each camera (ambient 0.6 +
diffuse 0.4, no specular, no shadows), so the centre of each ball shows exactly its nominal
``contract.MARKER_COLOURS`` colour whatever the hand pose.

The marker (``add_marker``): three balls of ``MARKER_BALL_RADIUS`` at ``MARKER_BALLS`` in Σ_M with
``MARKER_COLOURS``, joined to the centre by thin grey rods (optional), a visual-only body (no collision).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin
import pybullet as p

from vs_interfaces.camera import Pinhole, StereoRig
from vs_interfaces.contract import (CAMERA_HEIGHT, CAMERA_HFOV_DEG, CAMERA_WIDTH, MARKER_BALL_RADIUS,
                                    MARKER_BALLS, MARKER_COLOURS, STEREO_BASELINE, W_T_E0)
from vs_interfaces.se3 import as_se3

#: Optical frame (z forward, y down) -> OpenGL camera frame (z backward, y up).
_GL_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0, 1.0])

ROD_RADIUS = 0.004
ROD_COLOUR = (0.55, 0.55, 0.55, 1.0)
FLOOR_COLOUR = (0.45, 0.45, 0.45, 1.0)
WALL_COLOUR = (0.78, 0.78, 0.74, 1.0)
#: Icosphere level of the balls (see ``add_sphere_visual``): 1280 triangles, silhouette within ±0.05 % of
#: the true sphere's area from any view direction.
SPHERE_SUBDIVISIONS = 3


def gl_projection(camera: Pinhole, near: float, far: float) -> np.ndarray:
    """4x4 OpenGL projection matrix with exactly ``camera``'s intrinsics (row-major numpy).

    TinyRenderer samples pixel column u at window x = u and image row v (0 = top) at window y = H - 1 - v
    (measured: with the textbook u + 0.5 / H - v - 0.5 the balls came out +0.5 px right and 0.5 px up)."""
    if not 0.0 < near < far:
        raise ValueError(f"clip planes must satisfy 0 < near < far, got near={near}, far={far}")
    W, H = camera.width, camera.height
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * camera.fx / W
    P[0, 2] = 1.0 - 2.0 * camera.cx / W
    P[1, 1] = 2.0 * camera.fy / H
    P[1, 2] = 2.0 * (camera.cy + 1.0) / H - 1.0
    P[2, 2] = -(far + near) / (far - near)
    P[2, 3] = -2.0 * far * near / (far - near)
    P[3, 2] = -1.0
    return P


def gl_view(w_T_opt) -> np.ndarray:
    """4x4 OpenGL view matrix (world -> GL camera) of an optical frame ʷT_opt (row-major numpy)."""
    return _GL_FROM_OPTICAL @ as_se3(w_T_opt).inverse().homogeneous


def _column_major(M: np.ndarray) -> list[float]:
    return [float(v) for v in M.T.ravel()]


@dataclass(frozen=True)
class Lighting:
    ambient: float = 0.6
    diffuse: float = 0.4
    specular: float = 0.0


class StereoCamera:
    """Renders the left/right rgb8 images of a ``StereoRig`` whose Σ_C is at ʷT_C, in a PyBullet client."""

    def __init__(self, rig: StereoRig, *, near: float = 0.02, far: float = 30.0, lighting: Lighting = Lighting()):
        self.rig = rig
        self.camera = rig.camera
        self.lighting = lighting
        self._proj = _column_major(gl_projection(rig.camera, near, far))
        self._c_T_left = pin.SE3(np.eye(3), rig.c_p_left)
        self._c_T_right = pin.SE3(np.eye(3), rig.c_p_right)

    def optical_poses(self, w_T_c) -> tuple[pin.SE3, pin.SE3]:
        """(ʷT_left, ʷT_right) of the two optical frames."""
        w_T_c = as_se3(w_T_c)
        return w_T_c * self._c_T_left, w_T_c * self._c_T_right

    def render_view(self, client: int, w_T_opt) -> np.ndarray:
        """One (H, W, 3) uint8 rgb image seen from optical frame ʷT_opt."""
        w_T_opt = as_se3(w_T_opt)
        cam = self.camera
        light = w_T_opt.rotation @ np.array([0.0, 0.0, -1.0])  # headlight: from the camera towards the scene
        out = p.getCameraImage(
            cam.width,
            cam.height,
            viewMatrix=_column_major(gl_view(w_T_opt)),
            projectionMatrix=self._proj,
            lightDirection=[float(v) for v in light],
            lightColor=[1.0, 1.0, 1.0],
            lightDistance=10.0,
            shadow=0,
            lightAmbientCoeff=self.lighting.ambient,
            lightDiffuseCoeff=self.lighting.diffuse,
            lightSpecularCoeff=self.lighting.specular,
            renderer=p.ER_TINY_RENDERER,
            flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=client,
        )
        rgba = np.asarray(out[2], dtype=np.uint8).reshape(cam.height, cam.width, 4)
        return np.ascontiguousarray(rgba[:, :, :3])

    def render(self, client: int, w_T_c) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) rgb8 images of the stereo head at ʷT_C."""
        w_T_l, w_T_r = self.optical_poses(w_T_c)
        return self.render_view(client, w_T_l), self.render_view(client, w_T_r)


# --- scene content ---------------------------------------------------------------------------------------
def _rgba(rgb255) -> list[float]:
    return [c / 255.0 for c in rgb255] + [1.0]


def _z_to(direction: np.ndarray) -> list[float]:
    """Quaternion (x, y, z, w) rotating +z onto ``direction``."""
    q = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), direction / np.linalg.norm(direction))
    return [float(v) for v in q.coeffs()]


_ICOSAHEDRON_FACES = ((0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
                      (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
                      (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1))


@lru_cache(maxsize=8)
def unit_icosphere(subdivisions: int = SPHERE_SUBDIVISIONS) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) on the unit sphere, triangles (m, 3) counter-clockwise seen from outside): the
    icosahedron with each triangle split into 4, ``subdivisions`` times (level 3: 642 vertices, 1280 faces)."""
    if not 0 <= subdivisions <= 6:
        raise ValueError(f"sphere subdivisions must be in 0..6, got {subdivisions}")
    t = (1.0 + 5.0 ** 0.5) / 2.0
    verts = [np.array(v, dtype=float) for v in ((-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
                                                (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1))]
    verts = [v / np.linalg.norm(v) for v in verts]
    faces = list(_ICOSAHEDRON_FACES)
    for _ in range(subdivisions):
        midpoint: dict[tuple[int, int], int] = {}

        def mid(a: int, b: int) -> int:
            key = (min(a, b), max(a, b))
            if key not in midpoint:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                midpoint[key] = len(verts) - 1
            return midpoint[key]

        new_faces = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new_faces += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new_faces
    return np.array(verts), np.array(faces, dtype=np.int32)


def silhouette_scale(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Factor that gives a polyhedron inscribed in the unit sphere the unit sphere's mean silhouette area.

    Cauchy's projection formula: a convex body's silhouette area, averaged over all view directions, is a
    quarter of its surface area S; the sphere's is π. Scaling by sqrt(4π / S) makes them equal (the
    remaining variation with the view direction is ±0.05 % in area at level 3)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    return float(np.sqrt(4.0 * np.pi / area))


def add_sphere_visual(client: int, radius: float, rgba, *, subdivisions: int | None = SPHERE_SUBDIVISIONS) -> int:
    """A visual shape that looks like a true sphere of ``radius`` in TinyRenderer's images.

    PyBullet draws ``GEOM_SPHERE`` as a 42-vertex polyhedron inscribed in the sphere: its silhouette is
    7 % too small in area (3.7 % in radius, measured), which biased the recogniser's depth by +4 mm at 1.3 m.
    This is an icosphere, scaled by ``silhouette_scale`` so its silhouette has the true sphere's area,
    with smooth (radial) normals so the shading is the sphere's too. ``subdivisions=None``: PyBullet's own
    GEOM_SPHERE (only to measure what it did)."""
    if subdivisions is None:
        return p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba), physicsClientId=client)
    verts, faces = unit_icosphere(subdivisions)
    k = silhouette_scale(verts, faces)
    return p.createVisualShape(p.GEOM_MESH, vertices=(verts * (radius * k)).tolist(), indices=faces.ravel().tolist(),
                               normals=verts.tolist(), rgbaColor=list(rgba), physicsClientId=client)


def add_marker(client: int, *, rods: bool = True, sphere_subdivisions: int | None = SPHERE_SUBDIVISIONS) -> int:
    """The 3-D marker as a visual-only multibody whose base frame is Σ_M; returns the body id. The balls are
    true spheres (``add_sphere_visual``)."""
    vis, pos, orn = [], [], []
    for name, centre in MARKER_BALLS.items():
        vis.append(add_sphere_visual(client, MARKER_BALL_RADIUS, _rgba(MARKER_COLOURS[name]),
                                     subdivisions=sphere_subdivisions))
        pos.append([float(v) for v in centre])
        orn.append([0.0, 0.0, 0.0, 1.0])
        if rods:
            length = float(np.linalg.norm(centre)) - MARKER_BALL_RADIUS
            vis.append(p.createVisualShape(p.GEOM_CYLINDER, radius=ROD_RADIUS, length=length, rgbaColor=list(ROD_COLOUR),
                                           physicsClientId=client))
            pos.append([float(v) for v in centre / np.linalg.norm(centre) * (length / 2.0)])
            orn.append(_z_to(centre))
    hub = -1
    if rods:
        hub = p.createVisualShape(p.GEOM_SPHERE, radius=1.5 * ROD_RADIUS, rgbaColor=list(ROD_COLOUR), physicsClientId=client)
    n = len(vis)
    return p.createMultiBody(
        baseMass=0.0,
        baseCollisionShapeIndex=-1,
        baseVisualShapeIndex=hub,
        linkMasses=[0.0] * n,
        linkCollisionShapeIndices=[-1] * n,
        linkVisualShapeIndices=vis,
        linkPositions=pos,
        linkOrientations=orn,
        linkInertialFramePositions=[[0.0, 0.0, 0.0]] * n,
        linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * n,
        linkParentIndices=[0] * n,
        linkJointTypes=[p.JOINT_FIXED] * n,
        linkJointAxis=[[0.0, 0.0, 1.0]] * n,
        physicsClientId=client,
    )


def set_body_pose(client: int, body: int, w_T_b) -> None:
    xyzq = pin.SE3ToXYZQUAT(as_se3(w_T_b))
    p.resetBasePositionAndOrientation(body, [float(v) for v in xyzq[:3]], [float(v) for v in xyzq[3:]],
                                      physicsClientId=client)


def add_environment(client: int, *, room: bool = False) -> int:
    """Floor (with collision, top face at z = 0) and, optionally, the walls of a room; returns the floor id."""
    half = [5.0, 5.0, 0.05]
    floor = p.createMultiBody(
        0.0,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client),
        p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(FLOOR_COLOUR), physicsClientId=client),
        basePosition=[0.0, 0.0, -0.05],
        physicsClientId=client,
    )
    if room:
        for centre, ext in (([5.05, 0, 2], [0.05, 5.1, 2]), ([-5.05, 0, 2], [0.05, 5.1, 2]),
                            ([0, 5.05, 2], [5.1, 0.05, 2]), ([0, -5.05, 2], [5.1, 0.05, 2]),
                            ([0, 0, 4.05], [5.1, 5.1, 0.05])):
            p.createMultiBody(0.0, -1, p.createVisualShape(p.GEOM_BOX, halfExtents=ext, rgbaColor=list(WALL_COLOUR),
                                                           physicsClientId=client),
                              basePosition=centre, physicsClientId=client)
    return floor


# --- optional camera realism (off by default) ------------------------------------------------------------
@dataclass(frozen=True)
class ImageEffects:
    """Post-render image effects, all off by default. Deterministic given ``seed`` and the frame index.

    ``noise_std``: zero-mean Gaussian pixel noise [grey levels, 0..255 scale], independent per pixel,
    channel and camera. ``brightness_amplitude``: exposure change, every pixel scaled by
    1 + a·sin(2π t / ``brightness_period``) (same for both cameras). Camera vibration is not faked: it comes
    from the arm's own dynamics (the cameras ride on the simulated link).
    """

    noise_std: float = 0.0
    brightness_amplitude: float = 0.0
    brightness_period: float = 10.0
    seed: int = 0

    def __post_init__(self):
        if not (np.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ValueError(f"image noise_std must be >= 0, got {self.noise_std}")
        if not (np.isfinite(self.brightness_amplitude) and 0 <= self.brightness_amplitude < 1):
            raise ValueError(f"brightness_amplitude must be in [0, 1), got {self.brightness_amplitude}")
        if not (np.isfinite(self.brightness_period) and self.brightness_period > 0):
            raise ValueError(f"brightness_period must be > 0 s, got {self.brightness_period}")

    @property
    def active(self) -> bool:
        return self.noise_std > 0 or self.brightness_amplitude > 0

    def apply(self, images: tuple[np.ndarray, ...], t: float, frame_index: int) -> tuple[np.ndarray, ...]:
        if not self.active:
            return images
        gain = 1.0 + self.brightness_amplitude * np.sin(2.0 * np.pi * t / self.brightness_period)
        rng = np.random.default_rng([self.seed, frame_index])
        out = []
        for img in images:
            f = img.astype(np.float32) * np.float32(gain)
            if self.noise_std > 0:
                f += rng.normal(0.0, self.noise_std, size=img.shape).astype(np.float32)
            out.append(np.clip(np.rint(f), 0, 255).astype(np.uint8))
        return tuple(out)


# --- the convenience scene ---------------------------------------------------------------------------------
class MarkerScene:
    """A PyBullet DIRECT world with the floor (optionally a room) and the marker, and a stereo head; no arm,
    no ROS.

    ``render(c_T_m)`` places the head at ``w_T_c`` (default ʷT_E0, Eq. 15) and the marker at ʷT_C ᶜT_M;
    ``render_world(w_T_c, w_T_m)`` places both freely. Close with ``close()`` or use as a context manager.
    """

    def __init__(self, width: int = CAMERA_WIDTH, height: int = CAMERA_HEIGHT, baseline: float = STEREO_BASELINE,
                 hfov_deg: float = CAMERA_HFOV_DEG, *, w_T_c=None, rods: bool = True, room: bool = False,
                 lighting: Lighting = Lighting(), effects: ImageEffects = ImageEffects(),
                 sphere_subdivisions: int | None = SPHERE_SUBDIVISIONS):
        self.rig = StereoRig(Pinhole.from_hfov(width, height, hfov_deg), baseline)
        self.stereo = StereoCamera(self.rig, lighting=lighting)
        self.effects = effects
        self.w_T_c = as_se3(W_T_E0 if w_T_c is None else w_T_c)
        self.client = p.connect(p.DIRECT)
        add_environment(self.client, room=room)
        self.marker = add_marker(self.client, rods=rods, sphere_subdivisions=sphere_subdivisions)
        self._frame = 0

    @property
    def camera(self) -> Pinhole:
        return self.rig.camera

    def render_world(self, w_T_c, w_T_m, *, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        set_body_pose(self.client, self.marker, w_T_m)
        images = self.stereo.render(self.client, w_T_c)
        self._frame += 1
        return self.effects.apply(images, t, self._frame)

    def render(self, c_T_m, *, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) rgb8 images of the marker at ᶜT_M (pin.SE3 or 4x4)."""
        return self.render_world(self.w_T_c, self.w_T_c * as_se3(c_T_m), t=t)

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
