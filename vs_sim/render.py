"""Stereo rendering of the 3-D marker with PyBullet's TinyRenderer (no rclpy).

Used by the simulator node and, on its own, by anyone who needs test images (vs_recognition's accuracy
benchmarks): ``MarkerScene(...).render(c_T_m) -> (left, right)`` renders the marker at ᶜT_M relative to
the stereo head, with no arm and no ROS.

Camera model: exactly ``vs_interfaces.camera`` (``Pinhole.from_hfov`` intrinsics, ``StereoRig`` optical
frames at ∓ baseline/2 along x_C, optical convention z forward / x right / y down). The OpenGL projection
matrix is built from fx, fy, cx, cy with pixel *centres* at integer pixel coordinates (pixel (0, 0) spans
[-0.5, 0.5]²) and TinyRenderer's own sampling convention (see ``gl_projection``), so a point projects where
``Pinhole.project`` says (tested on ball centres: mean error < 0.1 px, each < 0.5 px).

Scene (``add_environment``): a mid-grey 10 m x 10 m floor at z = 0 around Σ_W's origin (by default not
geometry in the render: ``PaintedFloor`` paints its pixels into each image, the same image at ~half the render
cost; ``floor="tiled"`` / ``"box"`` draw it as geometry); optionally the
light-grey walls of a 10 m x 10 m x 4 m room (``room=True``; off by default because TinyRenderer is
fill-rate bound: at 320x240 the walls double the render time, 14 -> 32 ms per stereo pair; without them
the background is TinyRenderer's white). Even lighting from a "headlight" at each camera (ambient 0.6 +
diffuse 0.4, no specular, no shadows), so the centre of each ball shows exactly its nominal
``contract.MARKER_COLOURS`` colour whatever the hand pose.

The marker (``add_marker``): three balls of ``MARKER_BALL_RADIUS`` at ``MARKER_BALLS`` in Σ_M with
``MARKER_COLOURS``, joined to the centre by thin grey rods (optional), a visual-only body (no collision).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
import pinocchio as pin
import pybullet as p

from vs_interfaces.camera import NO_DISTORTION, Pinhole, StereoRig
from vs_interfaces.contract import (
    CAMERA_HEIGHT,
    CAMERA_HFOV_DEG,
    CAMERA_WIDTH,
    MARKER_BALL_RADIUS,
    MARKER_BALLS,
    MARKER_COLOURS,
    MARKER_ROD_RADIUS,
    STEREO_BASELINE,
    W_T_E0,
)
from vs_interfaces.params import from_spec, spec_config
from vs_interfaces.se3 import as_se3

from .params import FLOOR_MODES, SPECS

#: Optical frame (z forward, y down) -> OpenGL camera frame (z backward, y up).
_GL_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0, 1.0])

ROD_RADIUS = MARKER_ROD_RADIUS
ROD_COLOUR = (0.55, 0.55, 0.55, 1.0)
FLOOR_COLOUR = (0.45, 0.45, 0.45, 1.0)
WALL_COLOUR = (0.78, 0.78, 0.74, 1.0)
#: Geodesic frequency of the balls (``add_sphere_visual``, ``unit_geodesic_sphere``): 720 triangles; from any view
#: direction the silhouette's area within ±0.13 % of the true sphere's and its edge within ±0.05 px of the true
#: circle at the 12 px radius of a ball 1 m away (tests/unit/test_sim_render.py checks both).
SPHERE_FREQUENCY = 6
#: The marker's rods (``add_rod_visual``): prisms of ROD_SIDES sides, cut into pieces of at most ROD_PIECE_LENGTH
#: along their axis (TinyRenderer scans each triangle's screen bounding box: short pieces keep it small).
ROD_SIDES = 8
ROD_PIECE_LENGTH = 0.02
#: The floor's top face as FLOOR_TILES x FLOOR_TILES quads (``floor_visual``): the same image, rendered faster.
FLOOR_TILES = 20
#: Half extents of the floor box (its top face at z = 0 in Σ_W).
FLOOR_HALF = (5.0, 5.0, 0.05)
#: Backgrounds (white and the painted floor) a ``StereoCamera`` keeps: the two cameras' last two each.
BACKGROUNDS_KEPT = 4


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


@dataclass(frozen=True)
class PaintedFloor:
    """The floor's top face (z = 0, |x| <= half_x, |y| <= half_y in Σ_W) painted into a render made without it.

    TinyRenderer is fill-rate bound and the floor covers most of each image (about half the render's cost).
    Under our lighting (a directional headlight, no shadows, no specular) its shading is one colour per view:
    ``int(int(255 c) (ambient + diffuse max(0, n·l)))`` with n = z_W and l = -z_opt, TinyRenderer's integer
    rounding. ``mask`` casts each pixel's ray (pixel centres at integer coordinates, as ``gl_projection``),
    intersects it with the plane and, where the hit lies on the face, in front of what the depth buffer holds
    and between the clip planes, writes that colour: TinyRenderer's z-test, done analytically
    (tests/unit/test_sim_render.py::test_floor_modes_render_the_box_floor_s_image)."""

    half_x: float = FLOOR_HALF[0]
    half_y: float = FLOOR_HALF[1]
    colour: tuple[float, ...] = FLOOR_COLOUR

    def shade(self, w_T_opt, lighting: Lighting) -> np.ndarray:
        """The floor's rgb8 colour seen (and lit) from optical frame ʷT_opt."""
        if lighting.specular != 0.0:
            raise ValueError("a painted floor needs lighting.specular == 0 (specular shading is not one colour)")
        n_dot_l = max(0.0, -float(as_se3(w_T_opt).rotation[2, 2]))  # n = z_W, l = -z_opt (the headlight)
        base = np.floor(255.0 * np.asarray(self.colour[:3]))
        return np.minimum(np.floor(base * (lighting.ambient + lighting.diffuse * n_dot_l)), 255).astype(np.uint8)

    def row_spans(self, w_T_opt, camera: Pinhole, near: float, far: float) -> tuple[np.ndarray, np.ndarray]:
        """Per image row v, the columns [a_v, b_v) (ints in [0, W]; empty: a_v >= b_v) whose rays hit the floor's
        face between the clip planes, whatever is drawn: the pixel centres u with cx + fx lo_v <= u <= cx + fx hi_v.

        Along one image row the ray is linear in xn = (u - cx) / fx, and each condition (the ray goes down,
        near < t < far, |x|, |y| within the face) is linear in xn once multiplied by the ray's (negative) z, so
        the floor's pixels of a row are one interval of u."""
        T = as_se3(w_T_opt)
        R, c = T.rotation, T.translation
        H, W = camera.height, camera.width
        if c[2] <= 0.0:  # below (or in) the floor: its top face is not seen (``floor_visual`` has no bottom)
            return np.zeros(H, dtype=np.intp), np.zeros(H, dtype=np.intp)
        yn = (np.arange(H) - camera.cy) / camera.fy
        a = R[:, 0]  # the ray of pixel (u, v): d = a xn + b with b = R[:, 1] yn + R[:, 2]; the hit is c + t d
        b = R[:, 1][:, None] * yn[None, :] + R[:, 2][:, None]  # (3, H): one b per row
        # each condition as k1 xn + k0 >= 0 (k1 the same for all rows, k0 per row): the ray goes down (dz < 0),
        # t > near (near dz + c_z > 0), t < far (far dz + c_z < 0), then x_i <= h ((c_i - h) dz - c_z d_i >= 0) and
        # x_i >= -h (the same negated) for x and y
        k1 = [-a[2], near * a[2], -far * a[2]]
        k0 = [-b[2], near * b[2] + c[2], -(far * b[2] + c[2])]
        for i, h in ((0, self.half_x), (1, self.half_y)):
            for sgn in (1.0, -1.0):
                k = c[i] - sgn * h
                k1.append(sgn * (k * a[2] - c[2] * a[i]))
                k0.append(sgn * (k * b[2] - c[2] * b[i]))
        k1a, k0a = np.array(k1), np.array(k0)  # (7,), (7, H)
        up, down = k1a > 0.0, k1a < 0.0
        lo = np.max(-k0a[up] / k1a[up, None], axis=0, initial=-np.inf)
        hi = np.min(-k0a[down] / k1a[down, None], axis=0, initial=np.inf)
        flat = ~(up | down)  # never (or always) true along the whole row
        if flat.any():
            hi = np.where((k0a[flat] < 0.0).any(axis=0), -np.inf, hi)
        # integer u >= x  <=>  u >= ceil(x);  u <= y  <=>  u < floor(y) + 1
        with np.errstate(invalid="ignore"):
            first = np.clip(np.ceil(camera.cx + camera.fx * lo), 0, W)
            end = np.clip(np.floor(camera.cx + camera.fx * hi) + 1.0, 0, W)
        bad = ~(np.isfinite(first) & np.isfinite(end))  # a NaN bound: no floor on that row
        first[bad], end[bad] = W, 0
        return first.astype(np.intp), end.astype(np.intp)

    def mask(self, w_T_opt, camera: Pinhole, depth: np.ndarray, near: float, far: float) -> np.ndarray:
        """(H, W) bool: the pixels of ``camera`` at ʷT_opt where the floor is the nearest surface (``depth``:
        TinyRenderer's depth buffer of the render without the floor, 1 = nothing drawn): the ``row_spans``, where
        nothing is drawn or the floor is in front of what is (``floor_in_front``)."""
        first, end = self.row_spans(w_T_opt, camera, near, far)
        u = np.arange(camera.width)[None, :]
        inside = (u >= first[:, None]) & (u < end[:, None])
        return self.floor_in_front(w_T_opt, camera, inside, depth, (0, 0), near, far)

    def floor_in_front(
        self,
        w_T_opt,
        camera: Pinhole,
        inside: np.ndarray,
        depth: np.ndarray,
        origin: tuple[int, int],
        near: float,
        far: float,
    ) -> np.ndarray:
        """Of the pixels ``inside`` the row spans (a block of the image whose top-left pixel is ``origin`` = (u0,
        v0), ``depth`` its depth buffer), those where the floor is the nearest surface: nothing drawn, or the
        floor's window depth below the buffer's (TinyRenderer's z-test, done analytically)."""
        drawn = depth < 1.0
        mask = inside & ~drawn
        v, u_ = np.nonzero(inside & drawn)  # something drawn where the floor is: TinyRenderer's z-test
        if v.size:
            T = as_se3(w_T_opt)
            R, c = T.rotation, T.translation
            xn = (u_ + origin[0] - camera.cx) / camera.fx
            yn = (v + origin[1] - camera.cy) / camera.fy
            t = -c[2] / (R[2, 0] * xn + (R[2, 1] * yn + R[2, 2]))  # the ray's z: a_z xn + b_z, as in row_spans
            mask[v, u_] = _window_depth(t, near, far) < depth[v, u_]
        return mask

    def paint_spans(self, rgb: np.ndarray, first: np.ndarray, end: np.ndarray, colour: np.ndarray) -> None:
        """Write ``colour`` into ``rgb`` (H, W, 3) on each row's span [first_v, end_v): whole rows as blocks, the
        rest row by row."""
        W = rgb.shape[1]
        full = (first <= 0) & (end >= W)
        edges = np.flatnonzero(np.diff(np.concatenate(([0], full.view(np.int8), [0]))))
        for v0, v1 in zip(edges[::2], edges[1::2]):
            rgb[v0:v1] = colour
        for v in np.flatnonzero(~full & (first < end)):
            rgb[v, first[v] : end[v]] = colour


def _window_depth(t, near: float, far: float):
    """The OpenGL window depth (0 near .. 1 far) of optical depth t, as TinyRenderer's buffer holds it."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return 0.5 * ((far + near) / (far - near) - 2.0 * far * near / ((far - near) * t) + 1.0)


class StereoCamera:
    """Renders the left/right rgb8 images of a ``StereoRig`` whose Σ_C is at ʷT_C, in a PyBullet client.

    Lens distortion (``rig.camera.D``, plumb_bob): TinyRenderer draws an ideal pinhole image with a margin
    wide enough for every distorted pixel's source (``render_camera``), then one ``cv2.remap`` (bilinear,
    the map from ``Pinhole.undistort_pixels``, computed once) bends it into the distorted image, so a point
    lands exactly where ``Pinhole.project`` (= cv2.projectPoints with D) puts it.

    ``floor``: a ``PaintedFloor`` to paint into each ideal render (the client then holds no floor visual:
    ``add_environment(floor="painted")``), or None when the floor, if any, is geometry in the client.
    ``bounds`` (set after construction, e.g. ``marker_bounds``): see ``render_ideal``.
    """

    def __init__(
        self,
        rig: StereoRig,
        *,
        near: float = 0.02,
        far: float = 30.0,
        lighting: Lighting = Lighting(),
        floor: PaintedFloor | None = None,
    ):
        self.rig = rig
        self.camera = cam = rig.camera
        self.lighting = lighting
        self.near, self.far = near, far
        self.floor = floor
        #: () -> [(points (k, 3) in Σ_W, radius), ...]: hulls (grown by the radius) that hold every body the
        #: cameras can see (the painted floor aside), or None: then each image is drawn whole (``render_ideal``)
        self.bounds: Callable[[], Sequence[tuple[np.ndarray, float]]] | None = None
        if floor is not None:
            floor.shade(pin.SE3.Identity(), lighting)  # refuses a lighting it cannot paint, here and not mid-run
        self._maps = None
        self.margin = 0
        if cam.distorted:
            u, v = np.meshgrid(np.arange(cam.width, dtype=float), np.arange(cam.height, dtype=float))
            ideal = cam.undistort_pixels(np.column_stack([u.ravel(), v.ravel()]))
            over = max(0.0, -ideal.min(), ideal[:, 0].max() - (cam.width - 1), ideal[:, 1].max() - (cam.height - 1))
            m = self.margin = int(np.ceil(over)) + 2
            self._maps = (
                (ideal[:, 0] + m).reshape(cam.height, cam.width).astype(np.float32),
                (ideal[:, 1] + m).reshape(cam.height, cam.width).astype(np.float32),
            )
        m = self.margin
        self.render_camera = Pinhole(cam.width + 2 * m, cam.height + 2 * m, cam.fx, cam.fy, cam.cx + m, cam.cy + m)
        self._proj = _column_major(gl_projection(self.render_camera, near, far))
        self._backgrounds: dict[tuple[bytes, bytes, bytes], np.ndarray] = {}  # ``_background``'s few last
        self._c_T_left = pin.SE3(np.eye(3), rig.c_p_left)
        self._c_T_right = pin.SE3(np.eye(3), rig.c_p_right)

    def optical_poses(self, w_T_c) -> tuple[pin.SE3, pin.SE3]:
        """(ʷT_left, ʷT_right) of the two optical frames."""
        w_T_c = as_se3(w_T_c)
        return w_T_c * self._c_T_left, w_T_c * self._c_T_right

    def render_ideal(self, client: int, w_T_opt, hulls=None) -> np.ndarray:
        """The undistorted (H + 2 margin, W + 2 margin, 3) uint8 image seen from optical frame ʷT_opt.

        With a painted floor and ``bounds`` (hulls that hold every body drawn), TinyRenderer draws only the
        image rectangle those spheres can cover (the same rays: the principal point shifted by the corner),
        the rest is the background (white) and the painted floor: the same image, at the cost of the
        rectangle (tests/unit/test_sim_render.py::test_cropped_render_is_the_full_render). ``hulls``: what
        ``bounds()`` gives now, when the caller has it already (both cameras of one frame)."""
        w_T_opt = as_se3(w_T_opt)
        cam = self.render_camera
        floor = self.floor
        rect, above = None, False
        if floor is not None and self.bounds is not None:
            rect, above = self._view(w_T_opt, self.bounds() if hulls is None else hulls)
        if rect is None:  # everything drawn: the floor painted where the depth test says
            rgb, depth = self._draw(client, w_T_opt, cam, self._proj)
            if floor is not None:
                rgb[floor.mask(w_T_opt, cam, depth, self.near, self.far)] = floor.shade(w_T_opt, self.lighting)
            return rgb
        assert floor is not None
        # outside the rectangle nothing is drawn: TinyRenderer's white background with the floor on its row spans
        first, end = floor.row_spans(w_T_opt, cam, self.near, self.far)
        shade = floor.shade(w_T_opt, self.lighting)
        rgb = self._background(first, end, shade).copy()
        if rect:  # inside it, what TinyRenderer drew, and the floor where it is nearer or nothing is drawn
            u0, v0, u1, v1 = rect
            sub = Pinhole(u1 - u0, v1 - v0, cam.fx, cam.fy, cam.cx - u0, cam.cy - v0)
            proj = _column_major(gl_projection(sub, self.near, self.far))
            rgba, depth = self._draw_rgba(client, w_T_opt, sub, proj)
            region = rgb[v0:v1, u0:u1]
            region[...] = cv2.cvtColor(rgba, cv2.COLOR_RGBA2RGB)  # (OpenCV's channel copy: numpy's is 20x slower)
            rows = np.flatnonzero(first[v0:v1] < end[v0:v1])  # the floor's rows are one run
            if rows.size:
                r0, r1 = int(rows[0]), int(rows[-1]) + 1
                u = np.arange(u0, u1)[None, :]
                inside = (u >= first[v0 + r0 : v0 + r1, None]) & (u < end[v0 + r0 : v0 + r1, None])
                if above and w_T_opt.translation[2] > 0.0:  # the floor hides nothing drawn: it shows where none is
                    nearer = inside & (depth[r0:r1] >= 1.0)
                else:
                    nearer = floor.floor_in_front(
                        w_T_opt, cam, inside, depth[r0:r1], (u0, v0 + r0), self.near, self.far
                    )
                band = region[r0:r1]
                cv2.copyTo(np.broadcast_to(shade, band.shape), nearer.view(np.uint8), band)  # band[nearer] = shade
        return rgb

    def _background(self, first: np.ndarray, end: np.ndarray, shade: np.ndarray) -> np.ndarray:
        """The image with nothing drawn: TinyRenderer's white with the floor's ``shade`` on the row spans [first,
        end). The last few are kept (a still or slowly moving head sees the same spans frame after frame; the two
        cameras see different ones): read-only, the caller copies it."""
        key = (first.tobytes(), end.tobytes(), shade.tobytes())
        img = self._backgrounds.get(key)
        if img is None:
            cam = self.render_camera
            img = np.empty((cam.height, cam.width, 3), dtype=np.uint8)
            img.fill(255)
            assert self.floor is not None
            self.floor.paint_spans(img, first, end, shade)
            img.flags.writeable = False
            if len(self._backgrounds) >= BACKGROUNDS_KEPT:
                self._backgrounds.pop(next(iter(self._backgrounds)))
            self._backgrounds[key] = img
        return img

    def _draw(self, client: int, w_T_opt: pin.SE3, cam: Pinhole, proj: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """TinyRenderer's (rgb (H, W, 3) uint8, depth (H, W) float32) of ``cam`` at ʷT_opt."""
        rgba, depth = self._draw_rgba(client, w_T_opt, cam, proj)
        return np.ascontiguousarray(rgba[:, :, :3]), depth

    def _draw_rgba(
        self, client: int, w_T_opt: pin.SE3, cam: Pinhole, proj: list[float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """TinyRenderer's (rgba (H, W, 4) uint8, depth (H, W) float32) of ``cam`` at ʷT_opt, as it returns them."""
        light = w_T_opt.rotation @ np.array([0.0, 0.0, -1.0])  # headlight: from the camera towards the scene
        out = p.getCameraImage(
            cam.width,
            cam.height,
            viewMatrix=_column_major(gl_view(w_T_opt)),
            projectionMatrix=proj,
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
        return rgba, np.asarray(out[3], dtype=np.float32).reshape(cam.height, cam.width)

    def _rect(self, w_T_opt: pin.SE3, items) -> tuple[int, ...] | None:
        """The pixel rectangle (u0, v0, u1, v1), end exclusive, that the items (points (k, 3) in Σ_W, radius: their
        hull grown by the radius) can cover, 2 px wider; () when none is in view; None (draw it all) when one
        straddles the near plane or the rectangle is the whole image. An item wholly behind the near plane is
        not drawn by TinyRenderer (clipped) and is skipped."""
        return self._view(w_T_opt, items)[0]

    def _view(self, w_T_opt: pin.SE3, items) -> tuple[tuple[int, ...] | None, bool]:
        """(``_rect``, whether every item in view lies wholly above the floor's plane z_W = 0 -- then, seen from a
        camera above it, the floor hides none of them: the segment from the camera to any of their points stays
        above the plane)."""
        cam = self.render_camera
        if not items:
            return (), True
        pts = np.concatenate([np.asarray(w, dtype=float).reshape(-1, 3) for w, _r in items])
        sizes = np.array([np.size(w) // 3 for w, _r in items])
        starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        r = np.repeat(np.array([float(rr) for _w, rr in items]), sizes)
        x, y, z = ((pts - w_T_opt.translation) @ w_T_opt.rotation).T  # in the optical frame
        behind = np.maximum.reduceat(z + r, starts) <= self.near  # an item wholly behind: skipped
        straddles = (np.minimum.reduceat(z - r, starts) <= self.near) & ~behind
        keep = np.repeat(~behind, sizes)
        above = bool(np.all(pts[keep, 2] - r[keep] > 0.0))
        if straddles.any():
            return None, above
        if not keep.any():
            return (), above
        x, y, z, r = x[keep], y[keep], z[keep], r[keep]
        # each point's box [x +- r] x [y +- r] x [z +- r]: x/z and y/z are extreme at its corners
        zz = np.concatenate((z - r, z + r))
        xs, ys, rr = np.concatenate((x, x)), np.concatenate((y, y)), np.concatenate((r, r))
        us = np.concatenate(((xs - rr) / zz, (xs + rr) / zz))
        vs = np.concatenate(((ys - rr) / zz, (ys + rr) / zz))
        u0 = max(0, int(np.floor(cam.cx + cam.fx * us.min())) - 2)
        u1 = min(cam.width, int(np.ceil(cam.cx + cam.fx * us.max())) + 3)
        v0 = max(0, int(np.floor(cam.cy + cam.fy * vs.min())) - 2)
        v1 = min(cam.height, int(np.ceil(cam.cy + cam.fy * vs.max())) + 3)
        if u0 >= u1 or v0 >= v1:
            return (), above
        if (u0, v0, u1, v1) == (0, 0, cam.width, cam.height):
            return None, above
        return (u0, v0, u1, v1), above

    def distort(self, img: np.ndarray) -> np.ndarray:
        """Ideal render (with margin) -> the image through the lens (identity without distortion)."""
        if self._maps is None:
            return img
        return cv2.remap(img, self._maps[0], self._maps[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)

    def render_view(self, client: int, w_T_opt) -> np.ndarray:
        """One (H, W, 3) uint8 rgb image seen from optical frame ʷT_opt."""
        return self.distort(self.render_ideal(client, w_T_opt))

    def render(self, client: int, w_T_c) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) rgb8 images of the stereo head at ʷT_C."""
        w_T_l, w_T_r = self.optical_poses(w_T_c)
        hulls = self.bounds() if self.bounds is not None else None  # the scene is the same for both cameras
        return (
            self.distort(self.render_ideal(client, w_T_l, hulls)),
            self.distort(self.render_ideal(client, w_T_r, hulls)),
        )

    def render_exposure(
        self,
        client: int,
        w_T_cs: Sequence,
        before_each: Callable[[int], None] | None = None,
        kernel: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Motion blur: the mean of the renders at the sub-exposure head poses ``w_T_cs`` (``before_each(i)``
        places the scene for sub-frame i), each smeared over its own part of the exposure by ``kernel``, as
        float32 (H, W, 3) images through the lens."""
        acc = None
        for i, w_T_c in enumerate(w_T_cs):
            if before_each is not None:
                before_each(i)
            w_T_l, w_T_r = self.optical_poses(w_T_c)
            pair = (
                self.render_ideal(client, w_T_l).astype(np.float32),
                self.render_ideal(client, w_T_r).astype(np.float32),
            )
            acc = pair if acc is None else (acc[0] + pair[0], acc[1] + pair[1])
        if acc is None:
            raise ValueError("render_exposure needs at least one head pose")
        n = np.float32(len(w_T_cs))
        out = [a / n for a in acc]
        if kernel is not None:
            out = [cv2.filter2D(a, -1, kernel, borderType=cv2.BORDER_REPLICATE) for a in out]
        return self.distort(out[0]), self.distort(out[1])


@dataclass(frozen=True)
@spec_config(SPECS)
class MotionBlur:
    """Motion blur from the simulated motion itself: the shutter is open for ``exposure`` seconds before
    each frame's stamp, and the image is the mean of K renders at the midpoints of K equal parts of that
    interval, with the head and the marker where the simulation had them then, each render smeared by a box
    of 1/K of the balls' mean image displacement over the exposure (``line_kernel``): for an image motion
    that is a translation over each part this is exactly the box integral over the whole exposure, with K
    renders instead of one per pixel of smear. K grows with the motion: the balls' image path over the
    exposure divided by ``step_px``, at most ``max_subframes``; K = 1 (one render and a small filter) for a
    smear below ``step_px``, and no filter when nothing moves. ``exposure = 0`` is an instantaneous shutter.
    """

    exposure: float = from_spec("exposure_time")
    step_px: float = from_spec("blur_step_px")
    max_subframes: int = from_spec("blur_max_subframes")

    def __post_init__(self):
        if not (np.isfinite(self.exposure) and self.exposure >= 0):
            raise ValueError(f"exposure_time must be >= 0 s, got {self.exposure}")
        if not (np.isfinite(self.step_px) and self.step_px > 0):
            raise ValueError(f"blur_step_px must be > 0, got {self.step_px}")
        if int(self.max_subframes) != self.max_subframes or self.max_subframes < 1:
            raise ValueError(f"blur_max_subframes must be a whole number >= 1, got {self.max_subframes}")

    @property
    def active(self) -> bool:
        return self.exposure > 0

    def subframes(self, displacement_px: float) -> int:
        return int(np.clip(np.ceil(displacement_px / self.step_px), 1, self.max_subframes))

    def times(self, t_end: float, k: int) -> np.ndarray:
        """The K sub-frame times: midpoints of K equal parts of [t_end - exposure, t_end]."""
        return t_end - self.exposure + self.exposure * (np.arange(k) + 0.5) / k


# --- scene content ---------------------------------------------------------------------------------------
def _rgba(rgb255) -> list[float]:
    return [c / 255.0 for c in rgb255] + [1.0]


def _z_to(direction: np.ndarray) -> list[float]:
    """Quaternion (x, y, z, w) rotating +z onto ``direction``."""
    q = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), direction / np.linalg.norm(direction))
    return [float(v) for v in q.coeffs()]


_ICOSAHEDRON_FACES = (
    (0, 11, 5),
    (0, 5, 1),
    (0, 1, 7),
    (0, 7, 10),
    (0, 10, 11),
    (1, 5, 9),
    (5, 11, 4),
    (11, 10, 2),
    (10, 7, 6),
    (7, 1, 8),
    (3, 9, 4),
    (3, 4, 2),
    (3, 2, 6),
    (3, 6, 8),
    (3, 8, 9),
    (4, 9, 5),
    (2, 4, 11),
    (6, 2, 10),
    (8, 6, 7),
    (9, 8, 1),
)


@lru_cache(maxsize=8)
def unit_geodesic_sphere(frequency: int = SPHERE_FREQUENCY) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3) on the unit sphere, triangles (m, 3) counter-clockwise seen from outside): the icosahedron
    with each face cut into ``frequency``² triangles on its barycentric grid, the grid points pushed out onto the
    sphere (a class-I geodesic sphere: 20 f² faces, 10 f² + 2 vertices, each shared by the faces that meet there)."""
    if not 1 <= frequency <= 64:
        raise ValueError(f"sphere frequency must be in 1..64, got {frequency}")
    t = (1.0 + 5.0**0.5) / 2.0
    corners = np.array(
        [
            (-1, t, 0),
            (1, t, 0),
            (-1, -t, 0),
            (1, -t, 0),
            (0, -1, t),
            (0, 1, t),
            (0, -1, -t),
            (0, 1, -t),
            (t, 0, -1),
            (t, 0, 1),
            (-t, 0, -1),
            (-t, 0, 1),
        ],
        dtype=float,
    )
    corners /= np.linalg.norm(corners, axis=1, keepdims=True)
    n = int(frequency)
    index: dict[tuple[tuple[int, int], ...], int] = {}
    verts: list[np.ndarray] = []

    def vertex(weights: dict[int, int]) -> int:
        # a grid point is the same point of every face that holds it: keyed by its integer corner weights
        key = tuple(sorted((c, w) for c, w in weights.items() if w))
        if key not in index:
            q = sum(corners[c] * w for c, w in key)
            index[key] = len(verts)
            verts.append(q / np.linalg.norm(q))
        return index[key]

    faces = []
    for a, b, c in _ICOSAHEDRON_FACES:
        grid = {(i, j): vertex({a: n - i - j, b: i, c: j}) for i in range(n + 1) for j in range(n + 1 - i)}
        for i in range(n):
            for j in range(n - i):
                faces.append((grid[i, j], grid[i + 1, j], grid[i, j + 1]))
                if i + j < n - 1:
                    faces.append((grid[i + 1, j], grid[i + 1, j + 1], grid[i, j + 1]))
    return np.array(verts), np.array(faces, dtype=np.int32)


def silhouette_scale(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Factor that gives a polyhedron inscribed in the unit sphere the unit sphere's mean silhouette area.

    Cauchy's projection formula: a convex body's silhouette area, averaged over all view directions, is a
    quarter of its surface area S; the sphere's is π. Scaling by sqrt(4π / S) makes them equal (the
    remaining variation with the view direction is ±0.05 % in area at level 3)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    return float(np.sqrt(4.0 * np.pi / area))


def add_sphere_visual(client: int, radius: float, rgba, *, frequency: int | None = SPHERE_FREQUENCY) -> int:
    """A visual shape that looks like a true sphere of ``radius`` in TinyRenderer's images.

    PyBullet draws ``GEOM_SPHERE`` as a 42-vertex polyhedron inscribed in the sphere: its silhouette is
    7 % too small in area (3.7 % in radius, measured), which biased the recogniser's depth by +4 mm at 1.3 m.
    This is an icosphere, scaled by ``silhouette_scale`` so its silhouette has the true sphere's area,
    with smooth (radial) normals so the shading is the sphere's too. ``frequency=None``: PyBullet's own
    GEOM_SPHERE (only to measure what it did)."""
    if frequency is None:
        return p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba), physicsClientId=client)
    verts, faces = unit_geodesic_sphere(frequency)
    k = silhouette_scale(verts, faces)
    return p.createVisualShape(
        p.GEOM_MESH,
        vertices=(verts * (radius * k)).tolist(),
        indices=faces.ravel().tolist(),
        normals=verts.tolist(),
        rgbaColor=list(rgba),
        physicsClientId=client,
    )


def add_rod_visual(
    client: int, radius: float, length: float, rgba, *, sides: int = ROD_SIDES, piece: float = ROD_PIECE_LENGTH
) -> int:
    """A visual shape that looks like a cylinder of ``radius`` along z (centred, ``length`` long) in TinyRenderer's
    images: a prism of ``sides`` sides whose mean width seen across its axis is the cylinder's 2 r (the polygon's
    circumradius r π / (sides sin(π / sides))), smooth (radial) normals on its sides, flat end caps, cut into
    pieces of at most ``piece`` along z. PyBullet's own GEOM_CYLINDER draws the 8 mm rods about 25 % too wide
    in TinyRenderer (measured: 5 px against 4 px across at 1 m), and as a few long slivers whose screen bounding
    boxes TinyRenderer scans pixel by pixel."""
    if sides < 3 or length <= 0.0 or radius <= 0.0:
        raise ValueError(f"a rod needs >= 3 sides, length > 0 and radius > 0, got {sides}, {length}, {radius}")
    circum = radius * np.pi / (sides * np.sin(np.pi / sides))
    th = 2.0 * np.pi * np.arange(sides) / sides
    ring = np.stack([np.cos(th), np.sin(th)], axis=-1)
    zs = np.linspace(-length / 2.0, length / 2.0, max(1, int(np.ceil(length / piece))) + 1)
    verts = [[circum * c, circum * s_, z] for z in zs for c, s_ in ring]
    normals = [[c, s_, 0.0] for _z in zs for c, s_ in ring]
    idx: list[int] = []
    for j in range(len(zs) - 1):  # the sides, counter-clockwise seen from outside
        for i in range(sides):
            a, b = j * sides + i, j * sides + (i + 1) % sides
            idx += [a, b, b + sides, a, b + sides, a + sides]
    for z, sgn in ((zs[0], -1.0), (zs[-1], 1.0)):  # the caps, facing out along -z and +z
        centre = len(verts)
        verts.append([0.0, 0.0, z])
        verts += [[circum * c, circum * s_, z] for c, s_ in ring]
        normals += [[0.0, 0.0, sgn]] * (sides + 1)
        for i in range(sides):
            a, b = centre + 1 + i, centre + 1 + (i + 1) % sides
            idx += [centre, a, b] if sgn > 0 else [centre, b, a]
    return p.createVisualShape(
        p.GEOM_MESH, vertices=verts, indices=idx, normals=normals, rgbaColor=list(rgba), physicsClientId=client
    )


def add_marker(
    client: int, *, rods: bool | Collection[str] = True, sphere_frequency: int | None = SPHERE_FREQUENCY
) -> int:
    """The 3-D marker as a visual-only multibody whose base frame is Σ_M; returns the body id. The balls are
    true spheres (``add_sphere_visual``). ``rods``: all the rods and the hub (True), none (False), or only the
    rods of the named balls, without the hub (an experiment's marker: ``benchmarks/bench_bias.py --isolate``)."""
    drawn = set(MARKER_BALLS) if rods is True else set(rods or ())
    vis, pos, orn = [], [], []
    for name, centre in MARKER_BALLS.items():
        vis.append(
            add_sphere_visual(client, MARKER_BALL_RADIUS, _rgba(MARKER_COLOURS[name]), frequency=sphere_frequency)
        )
        pos.append([float(v) for v in centre])
        orn.append([0.0, 0.0, 0.0, 1.0])
        if name in drawn:
            length = float(np.linalg.norm(centre)) - MARKER_BALL_RADIUS
            vis.append(add_rod_visual(client, ROD_RADIUS, length, ROD_COLOUR))
            pos.append([float(v) for v in centre / np.linalg.norm(centre) * (length / 2.0)])
            orn.append(_z_to(centre))
    hub = -1
    if rods is True:
        hub = p.createVisualShape(
            p.GEOM_SPHERE, radius=1.5 * ROD_RADIUS, rgbaColor=list(ROD_COLOUR), physicsClientId=client
        )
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


def marker_bounds(client: int, body: int) -> list[tuple[np.ndarray, float]]:
    """``StereoCamera.bounds`` items of the marker body as PyBullet has it placed now: its three balls, and
    its centre with the rods' radius (the rods run from the centre to the balls: inside their hull)."""
    pos, quat = p.getBasePositionAndOrientation(body, physicsClientId=client)
    w_T_m = pin.XYZQUATToSE3(np.r_[pos, quat])
    out = [(w_T_m.act(np.asarray(c, dtype=float)), MARKER_BALL_RADIUS) for c in MARKER_BALLS.values()]
    return out + [(w_T_m.translation.copy(), ROD_RADIUS)]


def link_bounds(client: int, body: int, links: Sequence[int]) -> list[tuple[np.ndarray, float]]:
    """``StereoCamera.bounds`` items of a body's links: the 8 corners of each link's AABB (PyBullet's, of
    its collision shapes: the PA-10's visuals are the same cylinders)."""
    out = []
    for link in links:
        lo, hi = p.getAABB(body, link, physicsClientId=client)
        out.append((np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]), 0.0))
    return out


def set_body_pose(client: int, body: int, w_T_b) -> None:
    xyzq = pin.SE3ToXYZQUAT(as_se3(w_T_b))
    p.resetBasePositionAndOrientation(
        body, [float(v) for v in xyzq[:3]], [float(v) for v in xyzq[3:]], physicsClientId=client
    )


def floor_visual(client: int, half: Sequence[float], tiles: int = FLOOR_TILES) -> int:
    """The floor's visual: its top face (z = half[2] in the body frame) as a tiles x tiles grid of quads.

    TinyRenderer scans each triangle's screen bounding box, so the box's 12 big triangles (their bounding boxes
    cover most of the image) cost more than the same pixels drawn as smaller quads; the bottom and the sides
    of the box are never seen from above it. The images are the same pixel for pixel
    (tests/unit/test_sim_render.py::test_tiled_floor_renders_the_box_floor_s_image;
    benchmarks/bench_render_options.py measures the ratio). ``tiles=0``: PyBullet's GEOM_BOX (for that A/B)."""
    if tiles == 0:
        return p.createVisualShape(
            p.GEOM_BOX, halfExtents=list(half), rgbaColor=list(FLOOR_COLOUR), physicsClientId=client
        )
    if tiles < 0:
        raise ValueError(f"floor tiles must be >= 0, got {tiles}")
    xs = np.linspace(-half[0], half[0], tiles + 1)
    ys = np.linspace(-half[1], half[1], tiles + 1)
    verts = [[float(x), float(y), float(half[2])] for y in ys for x in xs]
    idx: list[int] = []
    for j in range(tiles):
        for i in range(tiles):
            a = j * (tiles + 1) + i  # counter-clockwise seen from above (+z)
            idx += [a, a + 1, a + tiles + 2, a, a + tiles + 2, a + tiles + 1]
    return p.createVisualShape(
        p.GEOM_MESH,
        vertices=verts,
        indices=idx,
        normals=[[0.0, 0.0, 1.0]] * len(verts),
        rgbaColor=list(FLOOR_COLOUR),
        physicsClientId=client,
    )


def add_environment(client: int, *, room: bool = False, floor_tiles: int = FLOOR_TILES, floor: str = "tiled") -> int:
    """Floor (with collision, top face at z = 0) and, optionally, the walls of a room; returns the floor id.

    ``floor`` (``FLOOR_MODES``): tiled = ``floor_visual(floor_tiles)``, box = its GEOM_BOX, painted = an invisible
    visual (the ``StereoCamera`` must then paint it: ``StereoCamera(rig, floor=PaintedFloor())``)."""
    if floor not in FLOOR_MODES:
        raise ValueError(f"floor must be one of {FLOOR_MODES}, got {floor!r}")
    half = list(FLOOR_HALF)
    if floor == "painted":  # alpha 0: TinyRenderer skips it (with no visual at all it would draw the collision box)
        visual = p.createVisualShape(
            p.GEOM_BOX, halfExtents=half, rgbaColor=[*FLOOR_COLOUR[:3], 0.0], physicsClientId=client
        )
    else:
        visual = floor_visual(client, half, 0 if floor == "box" else floor_tiles)
    body = p.createMultiBody(
        0.0,
        p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client),
        visual,
        basePosition=[0.0, 0.0, -0.05],
        physicsClientId=client,
    )
    if room:
        for centre, ext in (
            ([5.05, 0, 2], [0.05, 5.1, 2]),
            ([-5.05, 0, 2], [0.05, 5.1, 2]),
            ([0, 5.05, 2], [5.1, 0.05, 2]),
            ([0, -5.05, 2], [5.1, 0.05, 2]),
            ([0, 0, 4.05], [5.1, 5.1, 0.05]),
        ):
            p.createMultiBody(
                0.0,
                -1,
                p.createVisualShape(p.GEOM_BOX, halfExtents=ext, rgbaColor=list(WALL_COLOUR), physicsClientId=client),
                basePosition=centre,
                physicsClientId=client,
            )
    return body


# --- optional camera realism (off by default) ------------------------------------------------------------
@dataclass(frozen=True)
@spec_config(SPECS)
class ImageEffects:
    """The sensor, after the lens and the exposure: all off by default. Deterministic given ``seed`` and the
    frame index. Per camera c and pixel value I (the render, 0..255, as the light collected)::

        S = I · g(t) · gain_c           exposure change g(t) = 1 + a·sin(2π t / brightness_period), both cameras
        out = round(S + sqrt(shot_noise · S) · n1 + noise_std · n2), clipped to 0..255     n1, n2 ~ N(0, 1)

    ``noise_std``: read noise [grey levels], independent per pixel, channel and camera. ``shot_noise``: photon
    (shot) noise, its variance proportional to the signal [grey levels² per grey level, i.e. the gain in
    grey levels per photo-electron]. ``camera_gains``: per-camera RGB gains (left, right), the colour/gain
    difference between two units of the same camcorder. Camera vibration is not faked: it comes from the arm's
    own dynamics (the cameras ride on the simulated link).
    """

    noise_std: float = from_spec("image_noise_std")
    shot_noise: float = from_spec()
    brightness_amplitude: float = from_spec()
    brightness_period: float = from_spec()
    camera_gains: tuple[tuple[float, float, float], ...] = ((1.0, 1.0, 1.0), (1.0, 1.0, 1.0))
    seed: int = from_spec("realism_seed")

    def __post_init__(self):
        if not (np.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ValueError(f"image noise_std must be >= 0, got {self.noise_std}")
        if not (np.isfinite(self.shot_noise) and self.shot_noise >= 0):
            raise ValueError(f"shot_noise must be >= 0, got {self.shot_noise}")
        if not (np.isfinite(self.brightness_amplitude) and 0 <= self.brightness_amplitude < 1):
            raise ValueError(f"brightness_amplitude must be in [0, 1), got {self.brightness_amplitude}")
        if not (np.isfinite(self.brightness_period) and self.brightness_period > 0):
            raise ValueError(f"brightness_period must be > 0 s, got {self.brightness_period}")
        gains = tuple(tuple(float(x) for x in g) for g in self.camera_gains)
        if len(gains) != 2 or any(len(g) != 3 or not all(np.isfinite(g)) or min(g) <= 0 for g in gains):
            raise ValueError(f"camera_gains must be two RGB triples > 0, got {self.camera_gains}")
        object.__setattr__(self, "camera_gains", gains)

    @property
    def active(self) -> bool:
        return (
            self.noise_std > 0
            or self.shot_noise > 0
            or self.brightness_amplitude > 0
            or any(x != 1.0 for g in self.camera_gains for x in g)
        )

    def apply(self, images: tuple[np.ndarray, ...], t: float, frame_index: int) -> tuple[np.ndarray, ...]:
        """Images (uint8, or float32 from ``render_exposure``) -> uint8 images as the cameras deliver them."""
        if not self.active:
            return tuple(
                img if img.dtype == np.uint8 else np.clip(np.rint(img), 0, 255).astype(np.uint8) for img in images
            )
        g = 1.0 + self.brightness_amplitude * np.sin(2.0 * np.pi * t / self.brightness_period)
        rng = np.random.default_rng([self.seed, frame_index])
        out = []
        for c, img in enumerate(images):
            gain = np.float32(g) * np.asarray(self.camera_gains[min(c, 1)], dtype=np.float32)
            f = img.astype(np.float32) * gain
            if self.shot_noise > 0 or self.noise_std > 0:
                # shot + read noise in one draw: independent Gaussians add their variances
                var = np.float32(self.shot_noise) * np.maximum(f, 0.0) + np.float32(self.noise_std**2)
                f += np.sqrt(var) * rng.standard_normal(img.shape, dtype=np.float32)
            out.append(np.clip(np.rint(f), 0, 255).astype(np.uint8))
        return tuple(out)


def image_motion_px(rig: StereoRig, poses: Sequence[tuple[pin.SE3, pin.SE3 | None]]) -> tuple[float, np.ndarray]:
    """(longest image path [px], mean displacement first -> last [px, (du, dv)]) of the ball centres through
    the (ʷT_C, ʷT_M) poses, in order, in the left camera's ideal image; with no marker pose, of a point fixed
    in the world 1 m in front of the last head pose."""
    w_T_c_last = as_se3(poses[-1][0])
    anchor = [w_T_c_last.act(np.array([0.0, 0.0, 1.0]))]
    cam = rig.camera.ideal()
    tracks = []
    for w_T_c, w_T_m in poses:
        w_p = anchor if w_T_m is None else [as_se3(w_T_m).act(m_p) for m_p in MARKER_BALLS.values()]
        opt = (as_se3(w_T_c) * pin.SE3(np.eye(3), rig.c_p_left)).inverse()
        pts = np.array([opt.act(x) for x in w_p])
        pts[:, 2] = np.maximum(pts[:, 2], 1e-3)
        tracks.append(cam.project(pts))
    tracks = np.array(tracks)  # (poses, points, 2)
    path = np.linalg.norm(np.diff(tracks, axis=0), axis=2).sum(axis=0)
    return float(path.max()), (tracks[-1] - tracks[0]).mean(axis=0)


def line_kernel(d: np.ndarray) -> np.ndarray | None:
    """Normalised 2-D kernel that smears a point-sampled render along d like a box of length |d| px: bilinear
    splats of points along a segment shortened to sqrt(|d|² - 2), because splatting itself adds 1/6 px² of
    variance on average and a box of length L has L²/12; None for |d| < sqrt(2) px (the copies of a render
    that far apart already make a smear of the right spread to within 1/6 px²)."""
    length2 = float(d @ d) - 2.0
    if length2 <= 0.0:
        return None
    d = np.asarray(d, dtype=float) * np.sqrt(length2 / float(d @ d))
    length = float(np.linalg.norm(d))
    half = int(np.ceil(length / 2.0)) + 1
    k = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
    n = int(np.ceil(8 * length)) + 1
    for s in (np.arange(n) + 0.5) / n - 0.5:  # midpoints of n equal parts: the box's own spread
        x, y = half + s * d[0], half + s * d[1]
        x0, y0 = int(np.floor(x)), int(np.floor(y))
        fx, fy = x - x0, y - y0
        k[y0, x0] += (1 - fx) * (1 - fy)
        k[y0, x0 + 1] += fx * (1 - fy)
        k[y0 + 1, x0] += (1 - fx) * fy
        k[y0 + 1, x0 + 1] += fx * fy
    return k / k.sum()


def exposure_poses(
    blur: MotionBlur, rig: StereoRig, pose_at: Callable[[float], tuple[pin.SE3, pin.SE3 | None]], t_end: float
) -> tuple[list[tuple[pin.SE3, pin.SE3 | None]], np.ndarray | None]:
    """The (ʷT_C, ʷT_M) of each sub-frame of the exposure that ends at ``t_end`` and the kernel that smears
    each over its own part of the exposure: K from the balls' image path over the exposure (sampled at its
    start, middle and end), poses from ``pose_at(t)``; the kernel smears by the mean image displacement / K
    (``line_kernel``)."""
    if not blur.active:
        return [pose_at(t_end)], None
    t0 = t_end - blur.exposure
    path, mean_d = image_motion_px(rig, [pose_at(t0), pose_at(0.5 * (t0 + t_end)), pose_at(t_end)])
    k = blur.subframes(path)
    return [pose_at(float(t)) for t in blur.times(t_end, k)], line_kernel(mean_d / k)


# --- the convenience scene ---------------------------------------------------------------------------------
class MarkerScene:
    """A PyBullet DIRECT world with the floor (optionally a room) and the marker, and a stereo head; no arm,
    no ROS. ``floor``: one of ``FLOOR_MODES`` (default painted, tiled when ``lighting`` has specular).

    ``render(c_T_m)`` places the head at ``w_T_c`` (default ʷT_E0, Eq. 15) and the marker at ʷT_C ᶜT_M;
    ``render_world(w_T_c, w_T_m)`` places both freely. Close with ``close()`` or use as a context manager.
    """

    def __init__(
        self,
        width: int = CAMERA_WIDTH,
        height: int = CAMERA_HEIGHT,
        baseline: float = STEREO_BASELINE,
        hfov_deg: float = CAMERA_HFOV_DEG,
        *,
        w_T_c=None,
        rods: bool | Collection[str] = True,
        room: bool = False,
        lighting: Lighting = Lighting(),
        effects: ImageEffects = ImageEffects(),
        sphere_frequency: int | None = SPHERE_FREQUENCY,
        distortion=NO_DISTORTION,
        blur: MotionBlur = MotionBlur(),
        floor: str | None = None,
    ):
        self.rig = StereoRig(Pinhole.from_hfov(width, height, hfov_deg, distortion), baseline)
        self.blur = blur
        if floor is None:  # painted unless the lighting has specular (not one colour per view)
            floor = "painted" if lighting.specular == 0.0 else "tiled"
        painted = PaintedFloor() if floor == "painted" else None
        self.stereo = StereoCamera(self.rig, lighting=lighting, floor=painted)
        self.effects = effects
        self.w_T_c = as_se3(W_T_E0 if w_T_c is None else w_T_c)
        self.client = p.connect(p.DIRECT)
        add_environment(self.client, room=room, floor=floor)
        self.marker = add_marker(self.client, rods=rods, sphere_frequency=sphere_frequency)
        if painted is not None and not room:  # draw only the marker's rectangle (``StereoCamera.render_ideal``)
            self.stereo.bounds = functools.partial(marker_bounds, self.client, self.marker)
        self._frame = 0

    @property
    def camera(self) -> Pinhole:
        return self.rig.camera

    def render_world(self, w_T_c, w_T_m, *, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        set_body_pose(self.client, self.marker, w_T_m)
        images = self.stereo.render(self.client, w_T_c)
        self._frame += 1
        return self.effects.apply(images, t, self._frame)

    def render_motion(self, pose_at: Callable[[float], tuple], t: float) -> tuple[np.ndarray, np.ndarray]:
        """(left, right) rgb8 images of the exposure that ends at ``t``, with the head and the marker moving
        as ``pose_at(t) -> (ʷT_C, ʷT_M)`` says (motion blur per ``self.blur``; as vs_sim's simulator does)."""
        poses, kernel = exposure_poses(self.blur, self.rig, pose_at, t)

        def place(i: int) -> None:
            set_body_pose(self.client, self.marker, poses[i][1])

        images = self.stereo.render_exposure(self.client, [c for c, _ in poses], place, kernel)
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
