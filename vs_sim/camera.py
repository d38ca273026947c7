"""The stereo head's cameras in a PyBullet client, drawn by TinyRenderer (no rclpy).

Camera model: exactly ``vs_interfaces.camera`` (``Pinhole.from_hfov`` intrinsics, ``StereoRig`` optical
frames at ∓ baseline/2 along x_C, optical convention z forward / x right / y down). The OpenGL projection
matrix is built from fx, fy, cx, cy with pixel *centres* at integer pixel coordinates (pixel (0, 0) spans
[-0.5, 0.5]²) and TinyRenderer's own sampling convention (see ``gl_projection``), so a point projects where
``Pinhole.project`` says (tests/unit/test_sim_render.py bounds the ball centres' error).

Lighting: a "headlight" at each camera (ambient 0.6 + diffuse 0.4, no specular, no shadows), so the centre
of each ball shows exactly its nominal ``contract.MARKER_COLOURS`` colour whatever the hand pose.
``PaintedFloor`` paints a floor rectangle into the images analytically instead of drawing it as geometry
(the same pixels). What is in the client is ``vs_sim.scene``'s; the sensor after the lens is
``vs_sim.effects``'.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np
import pinocchio as pin
import pybullet as p

from vs_interfaces.camera import NEAR_PLANE_M, Pinhole, StereoRig
from vs_interfaces.se3 import as_se3

#: Optical frame (z forward, y down) -> OpenGL camera frame (z backward, y up).
_GL_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0, 1.0])
#: Backgrounds (white and the painted floor) a ``StereoCamera`` keeps: the two cameras' last two each.
BACKGROUNDS_KEPT = 4


def gl_projection(camera: Pinhole, near: float, far: float) -> np.ndarray:
    """4x4 OpenGL projection matrix with exactly ``camera``'s intrinsics (row-major numpy).

    TinyRenderer samples pixel column u at window x = u and image row v (0 = top) at window y = H - 1 - v, not
    at the textbook u + 0.5 / H - v - 0.5 (with those, every point lands 0.5 px right of and 0.5 px above
    where ``Pinhole.project`` puts it)."""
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

    half_x: float
    half_y: float
    colour: tuple[float, ...]  # rgba in 0..1 (the alpha is not used)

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
        near: float = NEAR_PLANE_M,
        far: float = 30.0,
        lighting: Lighting = Lighting(),
        floor: PaintedFloor | None = None,
        right_error: pin.SE3 | None = None,
    ):
        self.rig = rig
        self.camera = cam = rig.camera
        self.lighting = lighting
        self.near, self.far = near, far
        self.floor = floor
        #: () -> [(points (k, 3) in Σ_W, radius), ...]: hulls (grown by the radius) that hold every body the
        #: cameras can see (the painted floor aside), or None: then each image is drawn whole (``render_ideal``)
        self.bounds: Callable[[], Sequence[tuple[np.ndarray, float]]] | None = None
        #: draw the bounded rectangle at this many samples per pixel and axis, averaged over each pixel (1: one ray
        #: per pixel centre, TinyRenderer's own sampling)
        self.supersample = 1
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
        if right_error is not None:  # the right camera truly mounted off its calibrated pose (vs_sim.rig)
            self._c_T_right = self._c_T_right * right_error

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
            rgba, depth = self._draw_supersampled(client, w_T_opt, sub) if self.supersample > 1 else (
                self._draw_rgba(client, w_T_opt, sub, _column_major(gl_projection(sub, self.near, self.far)))
            )  # fmt: skip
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

    def _draw_supersampled(self, client: int, w_T_opt: pin.SE3, sub: Pinhole) -> tuple[np.ndarray, np.ndarray]:
        """``_draw_rgba`` of ``sub`` drawn at ``supersample`` times its resolution and averaged over each pixel's
        area (a sensor integrates the light over its pixel; TinyRenderer samples one ray per pixel centre). A
        fine pixel j's centre lies at (j + 1/2) / s - 1/2 in ``sub``'s pixels, so c' = s (c + 1/2) - 1/2. Depth:
        the nearest of each pixel's samples (a pixel shows a body if any of its samples does)."""
        k = self.supersample
        fine = Pinhole(sub.width * k, sub.height * k, sub.fx * k, sub.fy * k,
                       k * (sub.cx + 0.5) - 0.5, k * (sub.cy + 0.5) - 0.5)  # fmt: skip
        rgba, depth = self._draw_rgba(client, w_T_opt, fine, _column_major(gl_projection(fine, self.near, self.far)))
        rgba = cv2.resize(rgba, (sub.width, sub.height), interpolation=cv2.INTER_AREA)
        depth = depth.reshape(sub.height, k, sub.width, k).min(axis=(1, 3))
        return rgba, depth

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
