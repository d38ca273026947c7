"""Model-matching fitness F of a population of marker poses on a raw RGB stereo pair (no rclpy).

No binarisation, no blobs, no thresholded masks: every pixel the model looks at is scored continuously from
its raw RGB value.

The model, per ball k (red, green, blue) and camera c (left, right)
-------------------------------------------------------------------
Each ball is projected with the rig (``model.project_model``) as its silhouette: the exact perspective ellipse
of a sphere (``silhouette="ellipse"``; ``"circle"``: the small-angle disc of radius ρ = fx·r/z). A fixed pattern
of unit-disc points is mapped onto it: ``samples_inner`` points on a sunflower (Vogel) spiral spread by area
over ``inner_radii``·ρ, the rim just inside the edge that should show the ball's colour, and ``samples_outer``
points over the annulus ``outer_radii``·ρ, the strip just outside that should not, with a narrow dead band
between. The centre is left out: only points within a pixel or two of the edge say where the edge is, so all
of them sit there and F falls off linearly with the displacement of the model's edge against the image's
(``benchmarks/bench_bias.py --isolate`` measures the optimum's offset from the truth for other patterns; the
README tabulates it).

The model knows its own marker (``self_occlusion``): with ``"balls"``, a ball's inner points that a nearer
ball hides in one image read the nearer ball's score, which is what the model predicts there
(``Fitness.channels``), so a ball half behind another is not taken for a ball that does not fit. With
``"balls_rods"`` the inner points that a rod (``contract.MARKER_ROD_RADIUS``, its own ball's or another's) covers
also read nothing (channel ``ROD`` of the score map, always 0), and that ball's inner mean is taken over the
points the model predicts visible, so F neither gains nor loses by where the real rod lies
(``_renormalise_covered``). A point is covered when its ray meets a rod's cylinder before the ball's sphere
(``rod_before_ball``), tested exactly on the points a 2-D test near the rod's image leaves (one compiled loop:
``kernels``). The hub sphere at the centre is not modelled: it lies far from every ball.

Colour agreement of one pixel with ball k (from raw RGB)
--------------------------------------------------------
With I = R + G + B, the chromaticity χ = (R, G, B) / I (invariant to shading by a white light, which scales all
channels alike) and χ_k the chromaticity of the ball's nominal colour (``contract.MARKER_COLOURS``)::

    s_k = min(1, I / dark_level) · max(0, 1 - |χ - χ_k|² / τ²)          τ = chroma_tolerance

The first factor fades out dark pixels, whose chromaticity is noise; the second is 1 on the ball's hue and 0 for
white or grey (|χ_grey - χ_k| ≈ 0.5 for all three colours) and for another ball's colour (≈ 0.9). ``score`` is
this formula, tabulated once per ``Fitness`` for every colour quantised to ``LUT_BITS`` bits per channel, so
scoring a pixel is one table look-up.

The fitness (Eq. (14) averages its best value over time)
--------------------------------------------------------
::

    F = clip( 1/6 · Σ_{c ∈ {L,R}} Σ_{k ∈ {r,g,b}} [ mean_inner s_k  -  w_out · mean_outer s_k ],  0, 1 )

A correct pose scores below 1 (the points next to the edge read edge pixels in part; shading costs a little), a
pose that misses scores 0, and a pose that hits one ball in one image scores about 1/6, which gives the GA
partial credit to climb on. The strip makes size, and hence depth, observable in one image: a model too far
away (too small) keeps its inner points on the ball but puts its strip on the ball too. Depth is mainly fixed
by the disparity between the two images (one pixel of it is ``StereoRig.depth_per_pixel_disparity`` of depth).

Sub-pixel resolution: score first, then interpolate
---------------------------------------------------
Each frame, the pixels inside the bounding box of all sample points are scored; the samples then read these
score maps with ``cv2.remap`` (``interpolation="bilinear"``: OpenCV 5's bilinear interpolation, weighted by the
point's float32 offsets within its pixel; zero outside the image, so a point off the image scores 0). F is then
a continuous function of the pose: a sample between a ball pixel and a background pixel reads the
coverage-weighted score.
The order is what keeps the edges unbiased: the chromaticity of a ball/background mixture is far from the
ball's already at half coverage, so scoring interpolated colours would shrink every ball and put depth too far.
With ``interpolation="nearest"`` F is piecewise constant and changes only when a sample crosses a pixel boundary.

The coarse guide (selection only)
---------------------------------
Far from the target F is 0 everywhere and gives the GA nothing to climb. ``guide`` reads, at each ball's
projected centre, a blurred map of that ball's score (every ``guide_downsample``-th pixel, Gaussian blur of
``guide_sigmas`` px, divided by its maximum; both in pixels of a 320-pixel-wide image, scaled with the actual
width): G in [0, 1] says which way the balls are. The GA ranks by F + ``guide_weight``·G; near the optimum G is
flat (the top of the blurred blob) and F decides. The reported fitness is F alone.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vs_interfaces.camera import StereoRig
from vs_interfaces.params import from_spec, spec_config

from . import kernels
from .model import BALL_RGB, Projection, project_model
from .params import DEFAULTS, SPECS

LUT_BITS = 5  #: colour quantisation of the score table, bits per channel
INTERPOLATIONS = {"bilinear": cv2.INTER_LINEAR, "nearest": cv2.INTER_NEAREST}
ROD = 3  #: the channel a point covered by one of the marker's rods reads (the score map's fourth, always 0)
READ_BLOCK = 256  #: individuals read per block in ``Fitness.ball_terms_on`` (bounds a large population's temporaries)


@dataclass(frozen=True)
@spec_config(SPECS)
class FitnessConfig:
    """Parameters of the model, the colour score and the guide (see the module docstring)."""

    samples_inner: int = from_spec()  #: points on the ball's disc
    samples_outer: int = from_spec()  #: points in the surrounding strip
    inner_radii: tuple[float, float] = from_spec()  #: the inner region, in apparent radii
    outer_radii: tuple[float, float] = from_spec()  #: the strip, in apparent radii
    chroma_tolerance: float = from_spec()  #: τ: chromaticity distance at which the score reaches 0
    dark_level: float = from_spec()  #: I = R+G+B below which the score fades out linearly (0..765)
    outer_weight: float = from_spec()  #: w_out: penalty weight of the strip
    interpolation: str = from_spec()  #: "bilinear" or "nearest"
    self_occlusion: str = from_spec()  #: "balls": a nearer ball hides a ball's samples; "balls_rods"; "none"
    guide_sigmas: tuple[float, ...] = (DEFAULTS["guide_sigma"],)  #: blur scale(s) of the guide [px at 320 px]
    guide_weight: float = from_spec()  #: λ: weight of the guide in the GA's selection score
    guide_downsample: int = from_spec()  #: reduction of the guide maps [at 320 px image width]
    silhouette: str = from_spec()  #: each ball's outline: the exact perspective "ellipse", or the r/z "circle"

    def validate(self) -> FitnessConfig:
        # each from_spec() field's range and order: params.SPECS, checked on construction
        if not (len(self.guide_sigmas) >= 1 and all(0.5 <= g <= 200.0 for g in self.guide_sigmas)):
            raise ValueError(f"guide_sigmas must be one or more blur scales in [0.5, 200] px, got {self.guide_sigmas}")
        return self


@dataclass(frozen=True)
class Hidden:
    """What the marker hides of itself in both images (``Fitness.hidden``), sparse.

    ``covered`` (2 cameras, 3 balls, N, n_inner) bool: the inner points a rod covers (None: none); ``count``
    (2, N, 3): per (camera, individual, ball) the inner points that read channel ``ROD`` in the end; ``rows``
    (camera, individual, ball) index arrays of the rows where a nearer ball hides some of ball k's inner
    points, and ``row_channels`` (R, S) int8 those rows' channels (``Fitness.channels``'s rows)."""

    covered: np.ndarray | None
    count: np.ndarray
    rows: tuple[np.ndarray, np.ndarray, np.ndarray]
    row_channels: np.ndarray


def _annulus(n: int, a: float, b: float) -> np.ndarray:
    """n points spread evenly by area over the annulus a <= r <= b (a Vogel / sunflower spiral)."""
    j = np.arange(n) + 0.5
    r = np.sqrt(a * a + (b * b - a * a) * j / max(n, 1))
    th = np.pi * (3.0 - np.sqrt(5.0)) * np.arange(n)  # the golden angle
    return np.stack([r * np.cos(th), r * np.sin(th)], axis=-1)


def sample_pattern(cfg: FitnessConfig) -> tuple[np.ndarray, int]:
    """The fixed unit-radius pattern (S, 2): the inner points first, then the strip's points."""
    inner = _annulus(cfg.samples_inner, *cfg.inner_radii)
    outer = _annulus(cfg.samples_outer, *cfg.outer_radii)
    return np.concatenate([inner, outer]), cfg.samples_inner


_CV_MAX_DIM = 32766  # cv2.remap wants both map dimensions < SHRT_MAX


def remap_points(src: np.ndarray, map_u: np.ndarray, map_v: np.ndarray, interpolation: int) -> np.ndarray:
    """``cv2.remap`` of ``src`` at float32 points of any shape (..., S) -> (..., S[, channels]), zero outside.

    OpenCV limits both map dimensions to < 32767; a large population's (N·3, S) map is laid out as a
    padded (rows, 4096) block instead."""
    rows = int(np.prod(map_u.shape[:-1]))
    cols = map_u.shape[-1]
    border = dict(borderMode=cv2.BORDER_CONSTANT, borderValue=0)
    if rows <= _CV_MAX_DIM and cols <= _CV_MAX_DIM:
        out = cv2.remap(src, map_u.reshape(rows, cols), map_v.reshape(rows, cols), interpolation, **border)
        return out.reshape(map_u.shape + src.shape[2:])
    n = rows * cols
    width = 4096
    height = -(-n // width)
    pad = height * width - n
    u = np.concatenate([map_u.reshape(-1), np.full(pad, -1e4, np.float32)]).reshape(height, width)
    v = np.concatenate([map_v.reshape(-1), np.full(pad, -1e4, np.float32)]).reshape(height, width)
    out = cv2.remap(src, u, v, interpolation, **border)
    return out.reshape((height * width,) + src.shape[2:])[:n].reshape(map_u.shape + src.shape[2:])


def chromaticity(rgb) -> np.ndarray:
    """(..., 3) RGB -> chromaticity (..., 3) summing to 1 (black maps to 1/3 each)."""
    c = np.asarray(rgb, dtype=float)
    s = c.sum(axis=-1, keepdims=True)
    return np.where(s > 0, c / np.maximum(s, 1e-9), 1.0 / 3.0)


class Fitness:
    """F(ψ) for a population on one stereo pair; see the module docstring for the formula."""

    def __init__(self, rig: StereoRig, config: FitnessConfig = FitnessConfig()):
        self.rig = rig
        self.config = config.validate()
        pattern, self.n_inner = sample_pattern(self.config)
        self._pattern_u = pattern[:, 0].astype(np.float32)
        self._pattern_v = pattern[:, 1].astype(np.float32)
        self._pattern_h = np.stack([np.ones(len(pattern)), pattern[:, 0], pattern[:, 1]]).astype(np.float32)  # (3, S)
        self.n_samples = pattern.shape[0]
        self._reach = (float(np.abs(self._pattern_u).max()), float(np.abs(self._pattern_v).max()))
        angle = np.arctan2(pattern[: self.n_inner, 1], pattern[: self.n_inner, 0])  # in [-π, π]
        by_angle = np.argsort(angle)
        self._inner_by_angle = (by_angle, angle[by_angle])  # the inner points sorted by angle (rod windows)
        self._chroma = chromaticity(BALL_RGB)  # (3 balls, 3)
        self._interp = INTERPOLATIONS[self.config.interpolation]
        w = np.zeros(self.n_samples, dtype=np.float32)
        w[: self.n_inner] = 1.0 / self.n_inner
        if self.n_samples > self.n_inner:
            w[self.n_inner :] = -self.config.outer_weight / (self.n_samples - self.n_inner)
        self.weights = w  # mean_inner - w_out mean_outer as one dot product (on scores in [0, 1])
        self._weights_u8 = (w / 255.0).astype(np.float32)  # the same on byte scores
        self._lut = self._build_lut()
        # the guide's pixel sizes are given for a 320-pixel-wide image and scale with the image
        scale = rig.camera.width / 320.0
        self.guide_downsample = max(1, int(round(self.config.guide_downsample * scale)))
        self.guide_sigmas = tuple(sg * scale for sg in self.config.guide_sigmas)

    # --- the colour score ----------------------------------------------------------------------------------
    def score(self, rgb) -> np.ndarray:
        """The formula: s (..., 3 balls) in [0, 1] of RGB colours (..., 3) against each ball's colour."""
        c = np.asarray(rgb, dtype=float)
        intensity = c.sum(axis=-1, keepdims=True)
        chroma = c / np.maximum(intensity, 1.0)
        d2 = ((chroma[..., None, :] - self._chroma) ** 2).sum(axis=-1)
        hue = np.maximum(1.0 - d2 / self.config.chroma_tolerance**2, 0.0)
        return hue * np.minimum(intensity / self.config.dark_level, 1.0)

    def _build_lut(self) -> np.ndarray:
        levels = 1 << LUT_BITS
        q = (np.arange(levels) + 0.5) * (256.0 / levels)  # bin centres
        r, g, b = np.meshgrid(q, q, q, indexing="ij")
        s = self.score(np.stack([r, g, b], axis=-1).reshape(-1, 3))  # (levels³, 3)
        table = np.zeros((levels**3, 4), dtype=np.uint8)
        table[:, :3] = np.round(s * 255.0)
        return table.view(np.uint32).ravel()  # one 4-byte word per colour: s_r, s_g, s_b, 0

    def score_maps(self, image: np.ndarray) -> np.ndarray:
        """(h, w, 4) uint8: s_r, s_g, s_b (1/255 units) of every pixel of an RGB image or crop (one table
        look-up per pixel: ``kernels.score_lut``)."""
        table = kernels.score_lut(image, self._lut, LUT_BITS)
        return table.view(np.uint8).reshape(image.shape[0], image.shape[1], 4)

    # --- sampling --------------------------------------------------------------------------------------------
    def project(self, psi: np.ndarray) -> Projection:
        rods = self.config.self_occlusion == "balls_rods"
        return project_model(psi, self.rig, silhouette=self.config.silhouette, rods=rods)

    def sample_points(
        self, proj: Projection, scale: tuple[float, float] = (1.0, 1.0), offset: tuple[float, float] = (0.0, 0.0)
    ) -> tuple[np.ndarray, np.ndarray]:
        """Sample points (2 cameras, N, 3 balls, S), float32: the unit pattern mapped onto each ball's
        silhouette in normalised image coordinates, (xn, yn) + M p, then scaled and offset per axis (K's
        fx, cx and fy, cy give pixels). One matrix product per axis: [1, pu, pv] times each silhouette's
        [x0, m0, m1]."""
        cu, cv = self._coefs(proj, scale, offset)
        return cu @ self._pattern_h, cv @ self._pattern_h  # (2, N, 3, S) each

    @staticmethod
    def _coefs(
        proj: Projection, scale: tuple[float, float], offset: tuple[float, float]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Per axis (2 cameras, N, 3 balls, 3) float32: each silhouette's [x0, m0, m1], scaled and offset."""
        out = []
        for centre, m_a, m_b, k, c in (
            (proj.xn, proj.m00, proj.m01, scale[0], offset[0]),
            (proj.yn, proj.m01, proj.m11, scale[1], offset[1]),
        ):
            out.append(np.stack([centre * k + c, m_a * k, m_b * k], axis=-1).astype(np.float32))
        return out[0], out[1]

    def sample_maps(self, proj: Projection) -> tuple[np.ndarray, np.ndarray]:
        """Sample coordinates (2 cameras, N, 3 balls, S) as float32 pixel maps for ``cv2.remap``: the unit
        pattern mapped onto each ball's silhouette in normalised coordinates, (xn, yn) + M p, then the camera
        (through the lens when it has distortion, then K)."""
        cam = self.rig.camera
        if cam.distorted:  # the lens (plumb_bob D of the CameraInfo): the shared projection of vs_interfaces
            u, v = cam.normalised_to_pixel(*self.sample_points(proj))
            return u.astype(np.float32), v.astype(np.float32)
        return self.sample_points(proj, (cam.fx, cam.fy), (cam.cx, cam.cy))

    def channels(self, proj: Projection) -> np.ndarray | None:
        """Which ball's colour each sample should show where the marker hides part of itself
        (``self_occlusion="balls"``): (2 cameras, N, 3 balls, S) int8 ball index, or None when no individual
        has two overlapping silhouettes in either image (then every sample of ball k reads s_k).

        An inner sample of ball k that falls inside the silhouette of a ball j nearer to that camera sees j,
        not k, so it reads s_j (the model predicts j's colour there). The strip's samples keep s_k (inside
        another ball they read about 0, as they should). Only the pairs whose silhouettes can overlap
        (centre distance below the sum of their bounding radii) are tested, so a marker whose balls are
        apart costs one comparison per pair. ``ball_terms_on`` reads the same from ``hidden`` (only the rows
        it changes)."""
        hidden = self.hidden(proj)
        if hidden is None:
            return None
        ch = np.broadcast_to(np.arange(3, dtype=np.int8)[:, None], proj.xn.shape + (self.n_samples,)).copy()
        if hidden.covered is not None:  # (2, ball, N, inner) -> (2, N, ball, inner)
            ch[..., : self.n_inner][hidden.covered.transpose(0, 2, 1, 3)] = np.int8(ROD)
        c, n, k = hidden.rows
        ch[c, n, k] = hidden.row_channels
        return ch

    def hidden(self, proj: Projection) -> Hidden | None:
        """What the marker hides of itself (``channels``), sparse: the inner points rods cover (``rod_cover``)
        and the (camera, individual, ball) rows where a nearer ball hides some of ball k's inner points, with
        those rows' channels; None when nothing is hidden (or ``self_occlusion="none"``)."""
        if self.config.self_occlusion == "none":
            return None
        ni = self.n_inner
        rad = self._silhouette_bound(proj)
        cover = self.rod_cover(proj, rad) if proj.rods is not None else None
        covered = np.zeros((0, 0, 0, 0), dtype=bool) if cover is None else cover[0]
        count = np.zeros(proj.xn.shape, dtype=np.int64) if cover is None else cover[1].copy()
        rc, rn, rk, ch = kernels.ball_occlusion(  # the pairs whose silhouettes overlap, one compiled loop
            *(np.ascontiguousarray(a) for a in (proj.xn, proj.yn, proj.m00, proj.m01, proj.m11, proj.dist, rad)),
            float(self.config.inner_radii[1]),
            self._pattern_u[:ni].copy(),
            self._pattern_v[:ni].copy(),
            self.n_samples,
            covered,
            count,
        )
        if rc.size == 0 and cover is None:
            return None
        return Hidden(None if cover is None else cover[0], count, (rc, rn, rk), ch)

    def rod_cover(self, proj: Projection, rad: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | None:
        """Inner samples of ball k that a rod covers read channel 3 of the score map, which is 0: the model
        predicts grey there, so F neither gains nor loses by where the real rod lies under the model's rod.
        Any rod j may cover ball k: its own rod where it leaves the ball on the side the camera sees (also
        when it leaves at the limb: the rod is thick, ``RodImages.visible``), another ball's rod where it
        runs in front of it.

        Returns (covered (2 cameras, 3 balls, N, n_inner) bool, count (2, N, 3) of the covered points per row),
        or None when a rod covers no point. ``rad``: ``_silhouette_bound(proj)``.

        Cheap tests first, in 2-D: the rows (camera, individual, ball k, rod j) whose rod segment comes within
        reach of k's inner region; in a row of its own rod, the inner points within an angular window about
        the rod's direction in the pattern's frame; in a row of another ball's rod (rare; only where part of
        the rod is nearer than k's tangent points), every inner point; of these, the points within the rod
        image's half-width of its line. Then, for those points only, the exact test in 3-D
        (``model.rod_before_ball``): the point's ray meets rod j's cylinder (between where it enters ball j and
        the hub) before it meets ball k's sphere.

        The window: in the pattern's frame (p = M⁻¹ (q - centre), the silhouette is the unit disc) the rod's
        image is a band from E's image towards H's, of half-width at most hw / λ_min(M), whose line passes the
        origin at a distance δ (about 0: the rod's axis runs through the ball's centre). An inner point at
        radius ρ >= ``inner_radii[0]`` and angle φ can lie in the band only if |sin(φ - θ)| <= (δ + hw_p) / ρ,
        θ the band's direction: the pattern's points sorted by angle give that window by two binary searches.
        A window wider than ±90° (a rod pointing at the camera, a small inner radius) takes every inner point.

        One compiled loop over the rows and their candidate points (``kernels.rod_cover``)."""
        rods = proj.rods
        assert rods is not None
        rad = self._silhouette_bound(proj) if rad is None else rad
        ni = self.n_inner
        order, angles = self._inner_by_angle
        arrays = (proj.xn, proj.yn, proj.m00, proj.m01, proj.m11, proj.dist, rad, rods.ex, rods.ey, rods.hx, rods.hy)
        arrays += (rods.half_width, rods.visible, rods.nearest, rods.centre, rods.axis, rods.length)
        covered, count = kernels.rod_cover(
            *(np.ascontiguousarray(a) for a in arrays),
            float(rods.radius),
            float(rods.rod_radius),
            float(self.config.inner_radii[0]),
            float(self.config.inner_radii[1]),
            self._pattern_u[:ni].copy(),
            self._pattern_v[:ni].copy(),
            order,
            angles,
        )
        if not count.any():
            return None
        return covered, count

    @staticmethod
    def _silhouette_bound(proj: Projection) -> np.ndarray:
        """(2, N, 3) a radius that bounds each silhouette: the largest row sum of M bounds its largest semi-axis."""
        return np.maximum(np.abs(proj.m00) + np.abs(proj.m01), np.abs(proj.m01) + np.abs(proj.m11))

    def read(
        self, scores: np.ndarray, map_u: np.ndarray, map_v: np.ndarray, channels: np.ndarray | None = None
    ) -> np.ndarray:
        """(3 balls, N, S) uint8: each sample of ball k reads s_k at its point (0 off the image), or the
        score of the ball ``channels`` (N, 3, S) names for it."""
        k = map_u.shape[1]
        out = remap_points(scores, map_u, map_v, self._interp)  # (N, 3 balls, S, 4)
        balls = np.arange(k)
        own = out[:, balls, :, balls]  # ball k reads its own score channel
        if channels is not None:  # only the few (individual, ball) rows the marker hides in part read others
            n, b = np.nonzero((channels != balls[:, None].astype(channels.dtype)).any(axis=-1))
            if n.size:
                ch = channels[n, b]  # (R, S)
                ball = (ch != b[:, None]) & (ch != ROD)  # points another ball hides: gather its score
                g = ball.any(axis=-1)
                if g.any():
                    idx = ch[g][..., None].astype(np.intp)
                    own[b[g], n[g]] = np.take_along_axis(out[n[g], b[g]], idx, axis=-1)[..., 0]
                rod = ~g  # rows only rods hide: their covered points read 0 (channel 3)
                if rod.any():
                    own[b[rod], n[rod]] = np.where(ch[rod] == ROD, np.uint8(0), own[b[rod], n[rod]])
        return own

    def box_scores(self, image: np.ndarray, map_u: np.ndarray, map_v: np.ndarray) -> tuple[np.ndarray | None, int, int]:
        """(score maps, u0, v0) of the pixels of ``image`` inside the bounding box of the sample points
        (with the margin bilinear reading needs), or (None, 0, 0) when every point is off the image. Only
        these pixels can be read, so only these are scored: a converged population spans about a third of
        the image."""
        return self._box_scores(image, (map_u.min(), map_u.max()), (map_v.min(), map_v.max()))

    def _box_scores(self, image: np.ndarray, u_range, v_range) -> tuple[np.ndarray | None, int, int]:
        height, width = image.shape[:2]
        u0, u1 = max(0, int(np.floor(u_range[0])) - 1), min(width, int(np.ceil(u_range[1])) + 2)
        v0, v1 = max(0, int(np.floor(v_range[0])) - 1), min(height, int(np.ceil(v_range[1])) + 2)
        if u1 <= u0 or v1 <= v0:
            return None, 0, 0
        return self.score_maps(image[v0:v1, u0:u1]), u0, v0

    def ball_terms_on(self, proj: Projection, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """(2 cameras, N, 3 balls): mean_inner s_k - w_out mean_outer s_k for each camera and ball.

        In blocks of ``READ_BLOCK`` individuals (a population of the default size is one block), so that a
        large population's temporaries (its sample maps and reads) stay bounded. Without lens distortion the
        block's pixel maps are computed in the block (the box to score is bounded from each silhouette's
        extent); with it, they are sliced from ``sample_maps``. Either way each sample's pixel coordinates are
        the same floats as ``sample_maps``'. Ball k's samples read plane k of the score maps
        (``_read_planes``)."""
        hidden = self.hidden(proj)
        cam = self.rig.camera
        if cam.distorted:
            map_u, map_v = self.sample_maps(proj)
            ranges = [((u.min(), u.max()), (v.min(), v.max())) for u, v in zip(map_u, map_v)]

            def block_maps(c: int, b: slice) -> tuple[np.ndarray, np.ndarray]:
                return map_u[c, b], map_v[c, b]
        else:
            cu, cv = self._coefs(proj, (cam.fx, cam.fy), (cam.cx, cam.cy))
            ranges = [(self._extent(cu[c], 0), self._extent(cv[c], 1)) for c in range(2)]

            def block_maps(c: int, b: slice) -> tuple[np.ndarray, np.ndarray]:
                # one (rows, 3) x (3, S) product per axis: the same floats as the (n, 3, 3) x (3, S) stack's
                shape = cu[c, b].shape[:2] + (self.n_samples,)
                u = cu[c, b].reshape(-1, 3) @ self._pattern_h
                return u.reshape(shape), (cv[c, b].reshape(-1, 3) @ self._pattern_h).reshape(shape)

        terms = np.zeros(proj.xn.shape, dtype=np.float32)
        for c, image in enumerate((left, right)):  # two cameras, not individuals or pixels
            maps, u0, v0 = self._box_scores(image, *ranges[c])
            if maps is None:  # every sample is off the image and reads 0
                continue
            planes = cv2.split(maps)  # ball k's samples read plane k: one channel per remap, no gather
            du, dv = np.float32(u0), np.float32(v0)
            for n0 in range(0, terms.shape[1], READ_BLOCK):
                b = slice(n0, n0 + READ_BLOCK)
                u, v = block_maps(c, b)
                read = self._read_planes(maps, planes, u - du, v - dv)
                if hidden is not None:
                    self._read_hidden(read, maps, u - du, v - dv, hidden, c, b)
                terms[c, b] = (read @ self._weights_u8).T
                if hidden is not None:  # rows whose inner points a rod covers: the inner mean is renormalised
                    self._renormalise_covered(terms[c, b], read, hidden.count[c, b])
        return terms

    def _read_planes(self, maps: np.ndarray, planes, map_u: np.ndarray, map_v: np.ndarray) -> np.ndarray:
        """(3 balls, N, S) uint8: ball k's samples (``map_u``, ``map_v`` (N, 3, S)) read s_k from plane k of the
        score maps (``cv2.split``): one single-channel remap per ball, the same bytes as ``read``'s."""
        n, k, s = map_u.shape
        own = np.empty((k, n, s), dtype=np.uint8)
        border = dict(borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        for ball in range(k):
            own[ball] = cv2.remap(planes[ball], map_u[:, ball], map_v[:, ball], self._interp, **border)
        return own

    def _read_hidden(
        self, own: np.ndarray, maps: np.ndarray, map_u: np.ndarray, map_v: np.ndarray, hidden: Hidden, c: int, b: slice
    ) -> None:
        """What ``channels`` says, applied to the block ``b`` of camera ``c``'s reads ``own`` (3, n, S) in place:
        the points a rod covers read 0; a row where a nearer ball hides some points reads, at each point, the
        score its channel names (read at its points from the four-channel ``maps``; ``ROD`` is channel 3, 0)."""
        ni = self.n_inner
        if hidden.covered is not None:
            np.copyto(own[:, :, :ni], np.uint8(0), where=hidden.covered[c, :, b])
        rc, rn, rk = hidden.rows
        if rc.size == 0:
            return
        start = b.start or 0
        sel = np.flatnonzero((rc == c) & (rn >= start) & (rn < start + own.shape[1]))
        if sel.size == 0:
            return
        ch = hidden.row_channels[sel]
        n, k = rn[sel] - start, rk[sel]
        g = ((ch != k[:, None].astype(ch.dtype)) & (ch != ROD)).any(axis=-1)  # rows that read another ball
        if g.any():
            out = remap_points(maps, map_u[n[g], k[g]], map_v[n[g], k[g]], self._interp)  # (R, S, 4)
            own[k[g], n[g]] = np.take_along_axis(out, ch[g][..., None].astype(np.intp), axis=-1)[..., 0]

    def _renormalise_covered(self, terms: np.ndarray, read: np.ndarray, m: np.ndarray) -> None:
        """Inner samples a rod covers (channel ``ROD``) read 0; the inner mean of their rows is taken over the
        samples the model predicts visible instead, so F's scale does not depend on how much of a ball the
        model's rods hide: mean_inner = Σ s / (n_inner - m) for the m covered points of each row (``m`` (N, 3)),
        added to ``terms`` (N, 3) in place."""
        ni = self.n_inner
        n, k = np.nonzero(m)
        if n.size:
            inner = read[k, n, :ni].sum(axis=-1, dtype=np.float32) / np.float32(255.0)
            visible = np.maximum(ni - m[n, k], 1)  # a ball the rods hide entirely keeps its (zero) inner mean
            terms[n, k] += inner * (np.float32(1.0) / visible - np.float32(1.0) / ni)

    def _extent(self, coef: np.ndarray, axis: int) -> tuple[float, float]:
        """(min, max) over one camera's silhouettes (N, 3, [x0, m0, m1]) that bound their sample points along
        one pixel axis: x0 ± (|m0| max|p_u| + |m1| max|p_v|), widened by a float32 rounding margin."""
        reach = np.abs(coef[..., 1]) * self._reach[0] + np.abs(coef[..., 2]) * self._reach[1]
        slack = 1e-3 * (1.0 + float(np.abs(coef[..., 0]).max()) * 1e-3)
        return float((coef[..., 0] - reach).min()) - slack, float((coef[..., 0] + reach).max()) + slack

    def ball_terms(self, psi: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        return self.ball_terms_on(self.project(psi), left, right)

    # --- the fitness ---------------------------------------------------------------------------------------
    def __call__(self, psi: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        """F (N,) in [0, 1] for the population ψ (N, 6) on the RGB pair (H, W, 3) uint8."""
        return self._combine(self.ball_terms(psi, left, right))

    @staticmethod
    def _combine(terms: np.ndarray) -> np.ndarray:
        return np.clip(terms.mean(axis=(0, 2)), 0.0, 1.0).astype(float)

    def evaluate(
        self, psi: np.ndarray, left: np.ndarray, right: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(F, G, per-ball match) for a population: the fitness, the coarse guide and each ball's term
        averaged over the two cameras (N, 3), sharing one projection."""
        proj = self.project(psi)
        terms = self.ball_terms_on(proj, left, right)
        F = self._combine(terms)
        G = self.guide(proj, self.guide_maps(left, right)) if self.config.guide_weight > 0 else np.zeros_like(F)
        return F, G, terms.mean(axis=0).astype(float)

    # --- the coarse guide (selection only) -----------------------------------------------------------------
    def guide_maps(self, left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per camera a (h, w, 4) float32 map (channels s_r, s_g, s_b, unused): the score of every
        ``guide_downsample``-th pixel (picked, not averaged: averaging colours would mix a ball's colour with
        the background's and score neither), blurred with each of ``guide_sigmas``, each blur divided by its
        maximum (floor 0.02, so an absent colour does not amplify noise), averaged over the scales."""
        d = self.guide_downsample
        out = []
        for image in (left, right):
            score = self.score_maps(image[d // 2 :: d, d // 2 :: d]).astype(np.float32)
            acc = np.zeros_like(score)
            for sigma in self.guide_sigmas:  # a handful of scales
                blur = cv2.GaussianBlur(score, (0, 0), sigma / d)
                peak = cv2.reduce(blur.reshape(-1, 4), 0, cv2.REDUCE_MAX).ravel()
                acc += blur * (1.0 / np.maximum(peak, 0.02 * 255.0)).astype(np.float32)
            out.append(acc * np.float32(1.0 / len(self.guide_sigmas)))
        return out[0], out[1]

    def guide(self, proj: Projection, maps: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """G (N,) in [0, 1]: the guide maps read at each ball's projected centre, mean over the balls and
        cameras (see the module docstring)."""
        d = self.guide_downsample
        total = np.zeros(proj.u.shape[1])
        balls = np.arange(3)
        for c in range(2):
            mu = ((proj.u[c] - d // 2) * (1.0 / d)).astype(np.float32)  # pixel u is at (u - d//2) / d
            mv = ((proj.v[c] - d // 2) * (1.0 / d)).astype(np.float32)
            r = remap_points(maps[c], mu, mv, cv2.INTER_LINEAR)  # (N, 3 balls, 4)
            total += r[:, balls, balls].sum(axis=1)  # ball k reads its own colour's map
        return total / 6.0

    def check_images(self, left: np.ndarray, right: np.ndarray) -> None:
        """Raise ``ValueError`` unless both images are (H, W, 3) uint8 of the rig's size."""
        cam = self.rig.camera
        for side, img in (("left", left), ("right", right)):
            if not isinstance(img, np.ndarray) or img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
                raise ValueError(
                    f"{side} image must be an (H, W, 3) uint8 array, got "
                    f"{getattr(img, 'dtype', type(img))} {getattr(img, 'shape', '')}"
                )
            if img.shape[:2] != (cam.height, cam.width):
                raise ValueError(
                    f"{side} image is {img.shape[1]}x{img.shape[0]}, the camera info says {cam.width}x{cam.height}"
                )
