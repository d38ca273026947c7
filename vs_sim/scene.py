"""What the cameras see, as PyBullet bodies (no rclpy), and ``MarkerScene``, a world of its own to render.

The marker (``add_marker``): three balls of ``MARKER_BALL_RADIUS`` at ``MARKER_BALLS`` in Σ_M with
``MARKER_COLOURS``, joined to the centre by thin grey rods (optional), a visual-only body (no collision).

The environment (``add_environment``): a mid-grey 10 m x 10 m floor at z = 0 around Σ_W's origin (by default
not geometry in the render: the camera paints ``PAINTED_FLOOR`` into each image, the same pixels;
``floor="tiled"`` / ``"box"`` draw it as geometry); optionally the light-grey walls of a 10 m x 10 m x 4 m room
(``room=True``; off by default: TinyRenderer is fill-rate bound and the walls fill the whole background, which
is TinyRenderer's white without them).

``MarkerScene(...).render(c_T_m) -> (left, right)`` renders the marker at ᶜT_M relative to the stereo head, with
no arm and no ROS (the images vs_recognition's tests and benchmarks use).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Collection, Sequence
from functools import lru_cache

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
from vs_interfaces.se3 import as_se3

from .camera import Lighting, PaintedFloor, StereoCamera
from .effects import ImageEffects, MotionBlur, exposure_poses
from .params import FLOOR_MODES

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
#: The floor's top face as a ``StereoCamera`` paints it, for ``add_environment(floor="painted")``.
PAINTED_FLOOR = PaintedFloor(FLOOR_HALF[0], FLOOR_HALF[1], FLOOR_COLOUR)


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
    7 % too small in area (3.7 % in radius), so a recogniser that models true spheres would see the balls
    farther away than they are. This is an icosphere, scaled by ``silhouette_scale`` so its silhouette has the
    true sphere's area, with smooth (radial) normals so the shading is the sphere's too. ``frequency=None``:
    PyBullet's own GEOM_SPHERE (for the comparison in benchmarks/bench_still_camera.py)."""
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
    in TinyRenderer (5 px against 4 px across at 1 m), and as a few long slivers whose screen bounding boxes
    TinyRenderer scans pixel by pixel."""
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
    visual (the ``StereoCamera`` must then paint it: ``StereoCamera(rig, floor=PAINTED_FLOOR)``)."""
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
        painted = PAINTED_FLOOR if floor == "painted" else None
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
