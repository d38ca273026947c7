"""vs_sim's stereo renderer (camera, scene, effects) draws the marker exactly where vs_interfaces.camera projects it."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.camera import Pinhole
from vs_interfaces.contract import (
    CAMERA_HFOV_DEG,
    MARKER_BALL_RADIUS,
    MARKER_BALLS,
    MARKER_COLOURS,
    STEREO_BASELINE,
    W_T_E0,
)
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import psi_to_se3
from vs_sim.camera import Lighting, gl_projection, gl_view
from vs_sim.effects import ImageEffects
from vs_sim.scene import MarkerScene

E1_START = list(E1_START_C_PSI_M)
POSES = [E1_START, [0, 0, 0.8, 0, 0, 0], [0.15, -0.1, 1.2, 0.0, 0.3, 0.0], [-0.25, 0.12, 1.3, 0.2, 0.1, -0.3]]


def sphere_image_centre(cam: Pinhole, p: np.ndarray, r: float) -> np.ndarray:
    """Exact centre of the ellipse a sphere (centre p in the optical frame, radius r) projects to: the
    midpoint of the image of its two extreme rays in the radial direction, tan(θ±α)."""
    d = np.linalg.norm(p)
    th, al = np.arccos(p[2] / d), np.arcsin(r / d)
    radial = np.sin(2 * th) / (np.cos(2 * al) + np.cos(2 * th))
    xy = radial * p[:2] / np.linalg.norm(p[:2])
    return np.array([cam.fx * xy[0] + cam.cx, cam.fy * xy[1] + cam.cy])


def ball_mask(img, name, tol=2):
    return np.all(np.abs(img.astype(int) - np.array(MARKER_COLOURS[name])) <= tol, axis=2)


@pytest.fixture(scope="module")
def flat_scenes():
    """Flat lighting (ambient only) and no rods: every ball pixel has exactly the nominal colour."""
    scenes = {
        size: MarkerScene(*size, rods=False, lighting=Lighting(1.0, 0.0, 0.0)) for size in ((320, 240), (640, 480))
    }
    yield scenes
    for s in scenes.values():
        s.close()


def test_projection_matrices_reproduce_the_pinhole():
    cam = Pinhole.from_hfov(320, 240, CAMERA_HFOV_DEG)
    P = gl_projection(cam, 0.02, 30.0)
    w_T_opt = pin.SE3(pin.utils.rpyToMatrix(0.1, -0.2, 0.3), np.array([0.3, -0.2, 0.5]))
    rng = np.random.default_rng(0)
    opt_p = np.column_stack([rng.uniform(-0.3, 0.3, 20), rng.uniform(-0.2, 0.2, 20), rng.uniform(0.5, 3, 20)])
    w_p = (w_T_opt.rotation @ opt_p.T).T + w_T_opt.translation
    clip = (P @ gl_view(w_T_opt) @ np.column_stack([w_p, np.ones(20)]).T).T
    ndc = clip[:, :3] / clip[:, 3:]
    # TinyRenderer's sampling: column u at window x = u, row v at window y = H - 1 - v
    u = (ndc[:, 0] + 1) * cam.width / 2
    v = cam.height - 1 - (ndc[:, 1] + 1) * cam.height / 2
    np.testing.assert_allclose(np.column_stack([u, v]), cam.project(opt_p), atol=1e-9)
    assert np.all(np.abs(ndc[:, 2]) < 1)
    with pytest.raises(ValueError, match="near"):
        gl_projection(cam, 0.0, 1.0)


@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
def test_ball_centres_render_where_the_camera_model_projects_them(flat_scenes, size):
    scene = flat_scenes[size]
    errors = []
    for psi in POSES:
        c_T_m = psi_to_se3(psi)
        left, right = scene.render(c_T_m)
        assert left.shape == right.shape == (size[1], size[0], 3) and left.dtype == np.uint8
        for img, c_p_opt in ((left, scene.rig.c_p_left), (right, scene.rig.c_p_right)):
            for name, m_p in MARKER_BALLS.items():
                p_opt = c_T_m.act(m_p) - c_p_opt
                mask = ball_mask(img, name)
                assert mask.sum() > 100, f"{name} ball hardly visible at {psi}"
                ys, xs = np.nonzero(mask)
                measured = np.array([xs.mean(), ys.mean()])
                exact = sphere_image_centre(scene.camera, p_opt, MARKER_BALL_RADIUS)
                # the sphere's ellipse centre differs from the projected centre by < 0.3 px here
                assert np.linalg.norm(exact - scene.camera.project(p_opt)) < 0.3
                errors.append(measured - exact)
                assert np.linalg.norm(measured - scene.camera.project(p_opt)) < 0.5, (name, psi, measured)
    errors = np.array(errors)
    assert np.abs(errors).max() < 0.5
    assert np.all(np.abs(errors.mean(axis=0)) < 0.1)  # no systematic offset


def test_disparity_matches_baseline_and_depth(flat_scenes):
    scene = flat_scenes[(320, 240)]
    for z in (0.8, 1.0, 1.3):
        left, right = scene.render(psi_to_se3([0, 0, z, 0, 0, 0]))
        xl = np.nonzero(ball_mask(left, "blue"))[1].mean()
        xr = np.nonzero(ball_mask(right, "blue"))[1].mean()
        z_blue = z - 0.150  # blue ball on -z_M, towards the camera
        assert xl - xr == pytest.approx(scene.camera.fx * STEREO_BASELINE / z_blue, abs=0.5)


def test_default_lighting_keeps_nominal_colours_at_ball_centres():
    with MarkerScene() as scene:
        c_T_m = psi_to_se3(E1_START)
        left, right = scene.render(c_T_m)
        for img, c_p_opt in ((left, scene.rig.c_p_left), (right, scene.rig.c_p_right)):
            for name, m_p in MARKER_BALLS.items():
                u, v = np.rint(scene.camera.project(c_T_m.act(m_p) - c_p_opt)).astype(int)
                np.testing.assert_allclose(img[v, u].astype(int), MARKER_COLOURS[name], atol=6, err_msg=name)
        # rendering is deterministic
        l2, r2 = scene.render(c_T_m)
        assert np.array_equal(left, l2) and np.array_equal(right, r2)


def test_marker_out_of_view_leaves_no_ball_pixels():
    with MarkerScene() as scene:
        left, right = scene.render(psi_to_se3([0, 0, -1.0, 0, 0, 0]))  # behind the cameras
        for img in (left, right):
            for name in MARKER_BALLS:
                assert ball_mask(img, name, tol=40).sum() == 0


def test_render_world_places_head_and_marker_freely():
    w_T_c = pin.SE3(W_T_E0[:3, :3], np.array([0.5, 0.2, 0.6]))
    c_T_m = psi_to_se3([0.02, -0.03, 0.9, 0, 0, 0])
    with MarkerScene(rods=False, lighting=Lighting(1.0, 0.0, 0.0)) as scene:
        a = scene.render_world(w_T_c, w_T_c * c_T_m)
        scene.w_T_c = w_T_c
        b = scene.render(c_T_m)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_image_effects_are_off_by_default_and_deterministic():
    img = np.full((24, 32, 3), 100, np.uint8)
    assert ImageEffects().apply((img,), 1.0, 3)[0] is img
    fx = ImageEffects(noise_std=5.0, seed=7)
    a = fx.apply((img, img), 0.0, 3)
    b = fx.apply((img, img), 0.0, 3)
    assert np.array_equal(a[0], b[0]) and not np.array_equal(a[0], a[1])  # cameras get independent noise
    assert not np.array_equal(a[0], fx.apply((img,), 0.0, 4)[0])  # new noise each frame
    assert np.std(a[0].astype(float) - 100) == pytest.approx(5.0, rel=0.1)
    bright = ImageEffects(brightness_amplitude=0.2, brightness_period=4.0)
    assert bright.apply((img,), 1.0, 0)[0][0, 0, 0] == 120  # peak of the sine at t = T/4
    assert bright.apply((img,), 3.0, 0)[0][0, 0, 0] == 80
    with pytest.raises(ValueError, match="noise_std"):
        ImageEffects(noise_std=-1)
    with pytest.raises(ValueError, match="brightness_amplitude"):
        ImageEffects(brightness_amplitude=1.5)


def exact_sphere_raster(cam: Pinhole, p: np.ndarray, r: float) -> tuple[np.ndarray, tuple[slice, slice]] | None:
    """The analytic projection of a sphere (centre p in the optical frame), sampled like the renderer: pixel
    (u, v) is inside iff its central ray, through (u - cx)/fx, (v - cy)/fy, passes within r of p. Returns
    (mask, (rows, cols)) over a window around the ball, or None if that window is not wholly in the image."""
    d_p = np.linalg.norm(p)
    reach = cam.fx * r / np.sqrt(d_p * d_p - r * r) * 1.2 + 3  # > the ellipse's half-axes here
    u0, v0 = cam.project(p)
    c0, c1, r0, r1 = int(u0 - reach), int(u0 + reach) + 1, int(v0 - reach), int(v0 + reach) + 1
    if p[2] <= r or c0 < 1 or r0 < 1 or c1 > cam.width - 1 or r1 > cam.height - 1:
        return None
    u, v = np.meshgrid(np.arange(c0, c1), np.arange(r0, r1))
    d = np.stack([(u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, np.ones(u.shape)], axis=-1)
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    t = d @ p
    mask = (t > 0) & (p @ p - t * t <= r * r)
    assert not (mask[[0, -1]].any() or mask[:, [0, -1]].any())  # the window holds the whole silhouette
    return mask, (slice(r0, r1), slice(c0, c1))


def _cones_overlap(p: np.ndarray, q: np.ndarray, r: float) -> bool:
    """Do the silhouettes of two spheres of radius r (centres p, q in the optical frame) touch or overlap?"""
    angle = np.arccos(np.clip(p @ q / np.linalg.norm(p) / np.linalg.norm(q), -1, 1))
    return bool(angle < np.arcsin(r / np.linalg.norm(p)) + np.arcsin(r / np.linalg.norm(q)) + 0.01)


@pytest.mark.parametrize("size", [(320, 240), pytest.param((640, 480), marks=pytest.mark.slow)])
def test_ball_silhouettes_are_the_true_50mm_spheres(flat_scenes, size):
    """Each ball's silhouette has the area of the analytic projection of a 50 mm sphere within 0.5 % at
    every distance in 0.5-2 m: the sum over 12 random placements per distance of every ball wholly in view
    and apart from the others (summing averages out the pixel quantisation of the edges; at least 20 balls
    count at each distance). PyBullet's own GEOM_SPHERE (a 42-vertex polyhedron) fails this by 7 %."""
    scene = flat_scenes[size]
    rng = np.random.default_rng(3)
    for z in (0.5, 0.8, 1.1, 1.4, 1.7, 2.0):
        rendered = exact = counted = 0
        for _ in range(12):
            c_T_m = psi_to_se3([*rng.uniform(-0.1, 0.0, 2) * z, z, *rng.uniform(-0.3, 0.3, 3)])
            left, right = scene.render(c_T_m)
            for img, c_p_opt in ((left, scene.rig.c_p_left), (right, scene.rig.c_p_right)):
                centres = {name: c_T_m.act(m_p) - c_p_opt for name, m_p in MARKER_BALLS.items()}
                for name, p_opt in centres.items():
                    ball = exact_sphere_raster(scene.camera, p_opt, MARKER_BALL_RADIUS)
                    if ball is None or any(
                        _cones_overlap(p_opt, q, MARKER_BALL_RADIUS) for n, q in centres.items() if n != name
                    ):
                        continue  # not wholly in view, or another ball's silhouette touches it
                    truth, window = ball
                    assert ball_mask(img, name)[window].sum() == ball_mask(img, name).sum()
                    rendered += ball_mask(img, name)[window].sum()
                    exact += truth.sum()
                    counted += 1
        assert counted >= 20, (size, z, counted)
        assert rendered / exact == pytest.approx(1.0, abs=0.005), (size, z, rendered / exact)


@pytest.mark.parametrize(
    "floor, lighting",
    [("tiled", Lighting()), ("painted", Lighting()), ("painted", Lighting(ambient=0.35, diffuse=0.7))],
)
def test_floor_modes_render_the_box_floor_s_image(floor, lighting):
    """The floor drawn as tiles (``floor_visual``) or painted into a render without it (``PaintedFloor``, both
    faster in TinyRenderer) gives the image of the GEOM_BOX floor: the marker's pixels identical or within 1 grey
    level, the rest of the image too, from head poses that see the floor at different angles (the E1 start, a
    few around it, looking down at 0.3 / 0.6 / 1.0 rad from 1.2 m: the floor's far edge in view, and straight
    down at the marker sunk half into the floor: the painted floor must hide what is below it)."""
    import pybullet as pb

    from vs_interfaces.camera import StereoRig
    from vs_sim.camera import StereoCamera
    from vs_sim.scene import PAINTED_FLOOR, add_environment, add_marker, set_body_pose

    rig = StereoRig(Pinhole.from_hfov(320, 240, CAMERA_HFOV_DEG), STEREO_BASELINE)
    w_T_c0 = pin.SE3(W_T_E0) if not isinstance(W_T_E0, pin.SE3) else W_T_E0
    rng = np.random.default_rng(3)
    heads = [(h, h * psi_to_se3(E1_START_C_PSI_M)) for h in [w_T_c0]] + [
        (h, h * psi_to_se3(E1_START_C_PSI_M))
        for h in (w_T_c0 * pin.exp6(pin.Motion(np.r_[rng.normal(0, 0.05, 3), rng.normal(0, 0.15, 3)])) for _ in "ab")
    ]
    w_R_h = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # optical z along x_W, y down
    for tilt in (0.3, 0.6, 1.0):  # optical z from horizontal (x_W) down towards the floor, camera 1.2 m up
        h = pin.SE3(pin.utils.rpyToMatrix(0.0, tilt, 0.0) @ w_R_h, np.array([0.0, 0.0, 1.2]))
        heads.append((h, h * psi_to_se3(E1_START_C_PSI_M)))
    down = pin.SE3(pin.utils.rpyToMatrix(np.pi, 0.0, 0.0), np.array([0.3, 0.1, 0.6]))  # optical z = -z_W
    heads.append((down, pin.SE3(np.eye(3), np.array([0.3, 0.1, 0.0]))))  # balls half below z = 0
    setups = []
    for mode in ("box", floor):
        c = pb.connect(pb.DIRECT)
        add_environment(c, floor=mode)
        painted = PAINTED_FLOOR if mode == "painted" else None
        setups.append((c, add_marker(c), StereoCamera(rig, lighting=lighting, floor=painted)))
    try:
        n_marker = n_floor = 0
        for w_T_c, w_T_m in heads:
            renders = []
            for c, body, stereo in setups:
                set_body_pose(c, body, pin.SE3(np.eye(3), np.array([0.0, 0.0, -50.0])))  # out of view
                empty = stereo.render(c, w_T_c)
                set_body_pose(c, body, w_T_m)
                renders.append((stereo.render(c, w_T_c), empty))
            (box, box_empty), (other, other_empty) = renders
            for b, b0, t, t0 in zip(box, box_empty, other, other_empty):
                marker = np.any(b != b0, axis=2)
                n_marker += int(marker.sum())
                d = np.abs(b.astype(int) - t.astype(int))
                assert d[marker].max() <= 1, "marker pixels changed"
                assert np.mean(np.any(d > 1, axis=2)) <= 1e-3, "background changed"
                assert np.array_equal(b0 != 255, t0 != 255), "the floor covers other pixels"
                floor_px = np.all(b0 != 255, axis=2)
                n_floor += int(floor_px.sum())
        assert n_marker > 1000 and n_floor > 100_000  # marker and floor in view: the comparison means something
    finally:
        for c, _, _ in setups:
            pb.disconnect(c)


def test_painted_floor_refuses_specular_lighting_and_unknown_modes():
    import pybullet as pb

    from vs_interfaces.camera import StereoRig
    from vs_sim.camera import StereoCamera
    from vs_sim.scene import PAINTED_FLOOR, add_environment

    rig = StereoRig(Pinhole.from_hfov(64, 48, CAMERA_HFOV_DEG), STEREO_BASELINE)
    with pytest.raises(ValueError, match="specular"):
        StereoCamera(rig, lighting=Lighting(specular=0.3), floor=PAINTED_FLOOR)
    c = pb.connect(pb.DIRECT)
    try:
        with pytest.raises(ValueError, match="floor must be one of"):
            add_environment(c, floor="carpet")
    finally:
        pb.disconnect(c)


@pytest.mark.parametrize("distortion", [False, True])
def test_cropped_render_is_the_full_render(distortion):
    """The Simulator draws only the rectangle of the marker and of the arm's moving links
    (``StereoCamera.bounds``) and paints the rest: the same image as drawing it all, at the E1 start, at arm
    poses around it (joints moved by up to ~0.6 rad) with the marker at random places in and partly out of
    view, with the marker hidden (then TinyRenderer is not called at all), through the lens."""
    from vs_sim.core import SimConfig, Simulator
    from vs_sim.scene import set_body_pose
    from vs_sim.world import HIDDEN_POSE

    cfg = SimConfig(distortion=(-0.05, 0.01, 0.0, 0.0, 0.0)) if distortion else SimConfig()
    sim = Simulator(cfg)
    try:
        assert sim.stereo.bounds is not None
        client, stereo = sim.world.client, sim.stereo
        rng = np.random.default_rng(5)
        cases = [(np.asarray(cfg.q_start), np.asarray(E1_START_C_PSI_M))]
        for _ in range(6):
            psi = (
                np.asarray(E1_START_C_PSI_M)
                + np.r_[rng.normal(0, 0.15, 2), rng.normal(0, 0.2, 1), rng.normal(0, 0.3, 3)]
            )
            cases.append((np.asarray(cfg.q_start) + rng.normal(0, 0.3, 7), psi))
        cases.append((np.asarray(cfg.q_start), None))  # the marker hidden
        cropped_px = 0
        for q, psi in cases:
            sim.world.reset(q)
            w_T_c = sim.world.w_T_c()
            if psi is None:
                set_body_pose(client, sim.world.marker, HIDDEN_POSE)
            else:
                set_body_pose(client, sim.world.marker, w_T_c * psi_to_se3(psi))
            bounds = stereo.bounds
            crop = stereo.render(client, w_T_c)
            stereo.bounds = None
            full = stereo.render(client, w_T_c)
            stereo.bounds = bounds
            for a, b in zip(crop, full):
                d = np.abs(a.astype(int) - b.astype(int)).max(axis=2)
                assert d.max() <= 1 and np.mean(d > 0) <= 1e-3, (int(d.max()), int((d > 0).sum()))
            for wo in stereo.optical_poses(w_T_c):
                r = stereo._rect(wo, bounds())
                cropped_px += (
                    stereo.render_camera.width * stereo.render_camera.height
                    if r is None
                    else ((r[2] - r[0]) * (r[3] - r[1]) if r else 0)
                )
                if psi is None:
                    assert r == ()  # nothing in view: TinyRenderer not called
        full_px = 2 * len(cases) * stereo.render_camera.width * stereo.render_camera.height
        assert cropped_px < 0.6 * full_px  # the rectangles were smaller than the image: the test means something
    finally:
        sim.close()


@pytest.mark.parametrize("frequency", [1, 2, 6])
def test_geodesic_sphere_is_a_closed_outward_round_mesh(frequency):
    """The balls' mesh (``unit_geodesic_sphere``): 20 f² faces on 10 f² + 2 shared vertices, every edge in exactly
    two faces with opposite directions (no crack TinyRenderer could show), every face counter-clockwise seen from
    outside; at the default frequency, scaled by ``silhouette_scale``, its outline seen from 400 random directions
    stays within 0.5 % of the radius and its area within 0.15 % of the true circle's (0.05 px at a ball 12 px wide)."""
    import cv2

    from vs_sim.scene import SPHERE_FREQUENCY, silhouette_scale, unit_geodesic_sphere

    v, f = unit_geodesic_sphere(frequency)
    assert len(f) == 20 * frequency**2 and len(v) == 10 * frequency**2 + 2
    np.testing.assert_allclose(np.linalg.norm(v, axis=1), 1.0)
    edges = {}
    for tri in f:
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            edges[(int(a), int(b))] = edges.get((int(a), int(b)), 0) + 1
    assert all(n == 1 and edges.get((b, a)) == 1 for (a, b), n in edges.items())
    a, b, c = (v[f[:, i]] for i in range(3))
    assert np.all(np.einsum("ij,ij->i", np.cross(b - a, c - a), a + b + c) > 0)
    if frequency != SPHERE_FREQUENCY:
        return
    v = v * silhouette_scale(v, f)
    rng = np.random.default_rng(1)
    th = np.linspace(0.0, 2 * np.pi, 720, endpoint=False)
    dirs = np.stack([np.cos(th), np.sin(th)], axis=-1)
    for _ in range(400):
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        e1 = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
        e1 /= np.linalg.norm(e1)
        flat = np.stack([v @ e1, v @ np.cross(d, e1)], axis=-1)
        assert np.all(np.abs((flat @ dirs.T).max(axis=0) - 1.0) < 0.005)
        area = cv2.contourArea(cv2.convexHull(flat.astype(np.float32))) / np.pi
        assert abs(area - 1.0) < 0.0015


def test_rods_render_their_true_width():
    """The marker's rods (``add_rod_visual``) seen across their axis at 1 m are 2 r fx / z wide: the mean count of
    rod pixels per image column along a rod 8 deg off the image's x axis (so the edges cross the pixel grid at every
    phase), over rolls of the rod about its axis, is within 0.3 px of it (at 640x480: 7.4 px); PyBullet's own
    GEOM_CYLINDER of the same radius is drawn over a pixel wider."""
    import pybullet as pb

    from vs_interfaces.camera import StereoRig
    from vs_interfaces.contract import MARKER_ROD_RADIUS
    from vs_sim.camera import StereoCamera
    from vs_sim.scene import ROD_COLOUR, add_rod_visual

    rig = StereoRig(Pinhole.from_hfov(640, 480, CAMERA_HFOV_DEG), STEREO_BASELINE)
    cam = StereoCamera(rig, lighting=Lighting(1.0, 0.0, 0.0))
    left, _ = cam.optical_poses(pin.SE3.Identity())
    tilt = np.radians(8.0)
    widths = {}
    for kind in ("mesh", "pybullet"):
        counts = []
        for roll in np.linspace(0.0, np.pi / 2, 5):
            c = pb.connect(pb.DIRECT)
            try:
                if kind == "mesh":
                    vis = add_rod_visual(c, MARKER_ROD_RADIUS, 0.12, ROD_COLOUR)
                else:
                    vis = pb.createVisualShape(
                        pb.GEOM_CYLINDER,
                        radius=MARKER_ROD_RADIUS,
                        length=0.12,
                        rgbaColor=list(ROD_COLOUR),
                        physicsClientId=c,
                    )
                # the rod's axis (its z) along the camera's x turned by tilt about the optical axis, 1 m ahead
                R = pin.utils.rpyToMatrix(0.0, 0.0, tilt) @ pin.utils.rpyToMatrix(0.0, np.pi / 2, 0.0)
                R = R @ pin.utils.rpyToMatrix(0.0, 0.0, roll)
                q = pin.Quaternion(R).coeffs()
                pb.createMultiBody(0, -1, vis, list(left.translation + [0.0, 0.0, 1.0]), list(q), physicsClientId=c)
                img = cam.render_view(c, left)
            finally:
                pb.disconnect(c)
            cols = np.any(img != 255, axis=2).sum(axis=0)
            counts.append(cols[cols > 0][15:-15].mean() * np.cos(tilt))  # away from the ends, across the rod
        widths[kind] = float(np.mean(counts))
    true = 2 * MARKER_ROD_RADIUS * rig.camera.fx / 1.0
    assert abs(widths["mesh"] - true) < 0.3, (widths, true)
    assert widths["pybullet"] - true > 1.0, (widths, true)


def test_supersampled_render_averages_each_pixel_s_area_and_keeps_the_balls_in_place():
    """``StereoCamera.supersample`` 3 (bench_loop_bias's pixel-area variant): the marker's edge pixels take
    values between ball and background, and each ball's colour-weighted centre stays where the one-ray render
    puts it (the fine camera's principal point is the area-average's own)."""
    from vs_sim.core import SimConfig, Simulator
    from vs_sim.scene import set_body_pose

    sim = Simulator(SimConfig())
    try:
        client, stereo = sim.world.client, sim.stereo
        w_T_c = sim.world.w_T_c()
        set_body_pose(client, sim.world.marker, w_T_c * psi_to_se3(E1_START_C_PSI_M))
        one, _ = stereo.render(client, w_T_c)
        stereo.supersample = 3
        area, _ = stereo.render(client, w_T_c)
        for ch in range(3):  # red, green, blue balls: their channel's excess over the other two
            others = [c for c in range(3) if c != ch]
            excess = [
                np.clip(img[..., ch].astype(float) - img[..., others].max(axis=2), 0, None) for img in (one, area)
            ]
            centres = []
            for m in excess:
                v, u = np.indices(m.shape)
                centres.append(np.array([(u * m).sum(), (v * m).sum()]) / m.sum())
            assert np.linalg.norm(centres[0] - centres[1]) < 0.15, centres  # k c would be 1/3 px off per axis
            assert abs(excess[1].sum() / excess[0].sum() - 1.0) < 0.05  # the ball's light kept, spread over its edge
            top = excess[0].max()
            partial = [int(np.sum((m > 0.1 * top) & (m < 0.5 * top))) for m in excess]
            assert partial[1] > 1.5 * partial[0], partial  # edge pixels partly covered: between ball and background
    finally:
        sim.close()
