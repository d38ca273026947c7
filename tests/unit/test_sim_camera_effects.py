"""vs_sim's imperfect cameras: motion blur from the motion during the exposure, lens distortion as
CameraInfo states it, shot/read noise and per-camera gains (issue #13.4)."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.camera import Pinhole, check_distortion
from vs_interfaces.contract import MARKER_BALL_RADIUS, MARKER_BALLS, MARKER_COLOURS
from vs_interfaces.se3 import psi_to_se3
from vs_sim.camera import Lighting
from vs_sim.effects import ImageEffects, MotionBlur
from vs_sim.scene import MarkerScene

D_TEST = (-0.12, 0.02, 0.001, -0.001, 0.0)
FLAT = Lighting(1.0, 0.0, 0.0)


def head_looking_up(pitch_deg=30.0, height=1.0) -> pin.SE3:
    """Σ_C at (0, 0, height) looking along world x, pitched up: behind the marker there is only TinyRenderer's
    white, so an edge pixel is a clean mix of the ball's colour and white."""
    a = np.radians(pitch_deg)
    z = np.array([np.cos(a), 0.0, np.sin(a)])
    x = np.array([0.0, -1.0, 0.0])
    return pin.SE3(np.column_stack([x, np.cross(z, x), z]), np.array([0.0, 0.0, height]))


def red_coverage(img: np.ndarray, uv: np.ndarray, half: int = 30) -> np.ndarray:
    """Fraction of each pixel covered by the red ball (flat light, white behind): linear in the green channel;
    over a window around pixel ``uv`` (the other balls are outside it), zero elsewhere."""
    g_red = MARKER_COLOURS["red"][1]
    alpha = np.zeros(img.shape[:2])
    u, v = np.rint(uv).astype(int)
    win = img[v - half : v + half, u - half : u + half].astype(float)
    assert win.shape[:2] == (2 * half, 2 * half)
    assert np.all(np.abs(win[:, :, 1] - win[:, :, 2]) <= 2)  # only red over white in the window
    alpha[v - half : v + half, u - half : u + half] = np.clip((255.0 - win[:, :, 1]) / (255.0 - g_red), 0.0, 1.0)
    return alpha


def moments_u(alpha: np.ndarray) -> tuple[float, float, float]:
    u = np.arange(alpha.shape[1])[None, :]
    m = alpha.sum()
    mu = (alpha * u).sum() / m
    return float(m), float(mu), float((alpha * (u - mu) ** 2).sum() / m)


@pytest.mark.parametrize("speed, step_px", [(0.6, 4.0), (1.2, 4.0), (1.2, 1.0)])
def test_blur_length_is_image_speed_times_exposure(speed, step_px):
    """The head moves along x_C at a known speed past a still marker at 1 m: the red ball (at exactly 1 m
    depth) smears along u over fx·v/z·T. Measured from the coverage profile: a box of length L adds L²/12 to
    the variance along u. With step_px 1 (K = L renders) and 4 (K = L/4 renders, each smeared over L/K).
    Blurs of 4.6 and 9.3 px: for much shorter ones the sharp ball's own pixel quantisation (its variance
    changes by ±0.6 px² with the sub-pixel position) would hide the L²/12 to measure."""
    exposure = 1.0 / 60.0
    w_T_c1 = head_looking_up()
    c_T_m = psi_to_se3([-0.05, 0.0, 1.0, 0.0, 0.0, 0.0])  # red ball at c = (0.10, 0, 1.0)
    w_T_m = w_T_c1 * c_T_m
    x_c = w_T_c1.rotation[:, 0]

    def pose_at(t):  # t = 0 at the end of the exposure
        return pin.SE3(w_T_c1.rotation, w_T_c1.translation + x_c * speed * t), w_T_m

    blur = MotionBlur(exposure=exposure, step_px=step_px)
    with (
        MarkerScene(rods=False, lighting=FLAT, w_T_c=w_T_c1, blur=blur) as blurred,
        MarkerScene(rods=False, lighting=FLAT, w_T_c=w_T_c1) as sharp,
    ):
        # the sharp ball's spread, averaged over the sub-pixel positions it takes during the exposure
        stills = [sharp.render_world(*pose_at(-exposure * f))[0] for f in (np.arange(8) + 0.5) / 8]
        moving, _ = blurred.render_motion(pose_at, 0.0)
        mid, _ = sharp.render_world(*pose_at(-exposure / 2))
        cam = blurred.camera
    red_opt = c_T_m.act(MARKER_BALLS["red"]) - blurred.rig.c_p_left
    assert red_opt[2] == pytest.approx(1.0)
    expected = cam.fx * speed / red_opt[2] * exposure  # image speed x exposure [px]
    uv = cam.project(red_opt)
    m0, _, _ = moments_u(red_coverage(stills[0], uv))
    var0 = np.mean([moments_u(red_coverage(s, uv))[2] for s in stills])
    m1, mu1, var1 = moments_u(red_coverage(moving, uv))
    _, mu_mid, _ = moments_u(red_coverage(mid, uv))
    length = np.sqrt(12.0 * (var1 - var0))
    assert length == pytest.approx(expected, rel=0.03), (length, expected)
    assert m1 == pytest.approx(m0, rel=0.02)  # blur spreads the ball, adds or removes none (pixel quantisation)
    assert mu1 == pytest.approx(mu_mid, abs=0.1)  # centred on the mid-exposure position
    assert expected > 2.0  # a blur worth measuring


def test_still_scene_costs_one_render_and_is_unchanged_by_the_exposure():
    T = psi_to_se3([0.0, 0.0, 1.0, 0.1, 0.0, 0.0])
    with MarkerScene(blur=MotionBlur(exposure=1 / 60)) as a, MarkerScene() as b:
        still = lambda t: (a.w_T_c, a.w_T_c * T)  # noqa: E731
        np.testing.assert_array_equal(a.render_motion(still, 1.0)[0], b.render(T)[0])
    assert MotionBlur(exposure=0.01).subframes(0.0) == 1
    assert MotionBlur(exposure=0.01, step_px=1.0, max_subframes=16).subframes(7.2) == 8
    assert MotionBlur(exposure=0.01).subframes(7.2) == 2  # default step 4 px
    assert MotionBlur(exposure=0.01, max_subframes=16).subframes(100.0) == 16
    np.testing.assert_allclose(MotionBlur(exposure=0.02).times(1.0, 4), [0.9825, 0.9875, 0.9925, 0.9975])
    for bad, name in (
        (dict(exposure=-0.01), "exposure_time"),
        (dict(step_px=0.0), "blur_step_px"),
        (dict(max_subframes=0), "blur_max_subframes"),
    ):
        with pytest.raises(ValueError, match=name):
            MotionBlur(**bad)


def test_projection_with_distortion_is_cv2_projectpoints():
    cam = Pinhole.from_hfov(320, 240, 38.0, D_TEST)
    rng = np.random.default_rng(0)
    pts = np.column_stack([rng.uniform(-0.4, 0.4, 50), rng.uniform(-0.3, 0.3, 50), rng.uniform(0.5, 2.0, 50)])
    np.testing.assert_allclose(cam.project(pts), cam.project_cv(pts), atol=1e-9)
    back = cam.undistort_pixels(cam.project(pts))
    np.testing.assert_allclose(back, cam.ideal().project(pts), atol=1e-6)
    assert np.abs(cam.project(pts) - cam.ideal().project(pts)).max() > 2.0  # the distortion is not negligible
    with pytest.raises(ValueError, match="rational_polynomial"):
        check_distortion("rational_polynomial", [0.0] * 8)
    with pytest.raises(ValueError, match="5 finite"):
        Pinhole(320, 240, 400.0, 400.0, 160.0, 120.0, (0.1, 0.0))


def _ellipse_centre(cam: Pinhole, p: np.ndarray, r: float) -> np.ndarray:
    """Centre of the ideal image of a sphere, in normalised coordinates (see test_sim_render)."""
    d = np.linalg.norm(p)
    th, al = np.arccos(p[2] / d), np.arcsin(r / d)
    radial = np.sin(2 * th) / (np.cos(2 * al) + np.cos(2 * th))
    return radial * p[:2] / np.linalg.norm(p[:2])


def coverage_centroid(img: np.ndarray, name: str, uv: np.ndarray, half: int) -> np.ndarray:
    """Coverage-weighted centroid of ball ``name`` over white, in a window around ``uv``: the coverage is
    linear in a channel the ball lacks. (A strict colour mask would not do: the lens's bilinear resampling
    blends the edge pixels, and which ones stay pure depends on the map's sub-pixel phase.)"""
    ch = 1 if name == "red" else 0
    u, v = np.rint(uv).astype(int)
    win = img[v - half : v + half + 1, u - half : u + half + 1].astype(float)
    assert win.shape[:2] == (2 * half + 1, 2 * half + 1)
    alpha = np.clip((255.0 - win[:, :, ch]) / (255.0 - MARKER_COLOURS[name][ch]), 0.0, 1.0)
    assert alpha[[0, -1]].max() == 0 and alpha[:, [0, -1]].max() == 0  # the whole ball, and only it
    ys, xs = np.mgrid[v - half : v + half + 1, u - half : u + half + 1]
    return np.array([(alpha * xs).sum(), (alpha * ys).sum()]) / alpha.sum()


@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
def test_distorted_images_put_ball_centres_where_camera_info_says(size):
    """Rendered through D, each ball's centre is within 0.3 px of where the D that CameraInfo publishes puts
    it (vs_interfaces.camera = cv2.projectPoints, applied to the centre of the sphere's perspective ellipse);
    the ideal pinhole would be off by more than 1 px."""
    poses = [
        [-0.07, 0.07, 1.0, 0.1, -0.2, 0.12],
        [0.15, -0.1, 1.2, 0.0, 0.3, 0.0],
        [-0.25, 0.12, 1.3, 0.2, 0.1, -0.3],
        [-0.05, -0.1, 0.9, 0.0, 0.0, 0.0],
    ]
    errors, ideal_errors = [], []
    with MarkerScene(*size, rods=False, lighting=FLAT, distortion=D_TEST, w_T_c=head_looking_up()) as scene:
        cam = scene.camera
        assert cam.D == D_TEST and scene.stereo.margin > 0
        for psi in poses:
            c_T_m = psi_to_se3(psi)
            for img, c_p_opt in zip(scene.render(c_T_m), (scene.rig.c_p_left, scene.rig.c_p_right)):
                balls = {}
                for name, m_p in MARKER_BALLS.items():
                    p_opt = c_T_m.act(m_p) - c_p_opt
                    balls[name] = (p_opt, cam.project(p_opt), int(cam.fx * MARKER_BALL_RADIUS / p_opt[2] * 1.3) + 3)
                for name, (p_opt, uv, half) in balls.items():
                    apart = all(np.abs(uv - uv2).max() > half + h2 for n, (_, uv2, h2) in balls.items() if n != name)
                    inside = half < uv[0] < cam.width - 1 - half and half < uv[1] < cam.height - 1 - half
                    if not (apart and inside):
                        continue  # its window would hold another ball, or not all of it
                    measured = coverage_centroid(img, name, uv, half)
                    xn, yn = _ellipse_centre(cam, p_opt, MARKER_BALL_RADIUS)
                    errors.append(measured - np.array(cam.normalised_to_pixel(xn, yn)))
                    ideal_errors.append(np.linalg.norm(measured - cam.ideal().project(p_opt)))
    errors = np.array(errors)
    assert len(errors) >= 12, len(errors)  # of 24
    assert np.linalg.norm(errors, axis=1).max() < 0.3, errors
    assert np.abs(errors.mean(axis=0)).max() < 0.1, errors  # no systematic offset
    assert max(ideal_errors) > 1.0


def test_sensor_noise_and_camera_gains():
    flat = np.full((60, 80, 3), 200, np.uint8)
    dark = np.full((60, 80, 3), 20, np.uint8)
    shot = ImageEffects(shot_noise=0.5, seed=1)
    a = shot.apply((flat, dark), 0.0, 0)
    # shot noise: variance = shot_noise x signal
    assert np.var(a[0].astype(float)) == pytest.approx(0.5 * 200, rel=0.1)
    assert np.var(a[1].astype(float)) == pytest.approx(0.5 * 20, rel=0.15)
    read = ImageEffects(noise_std=3.0, seed=1).apply((flat,), 0.0, 0)[0]
    assert np.std(read.astype(float)) == pytest.approx(3.0, rel=0.1)
    gains = ImageEffects(camera_gains=((1.0, 1.0, 1.0), (1.05, 1.0, 0.9)))
    left, right = gains.apply((flat, flat), 0.0, 0)
    assert np.array_equal(left, flat) and tuple(right[0, 0]) == (210, 200, 180)
    # float images from the exposure are quantised once, at the end
    assert ImageEffects().apply((np.full((2, 2, 3), 99.6, np.float32),), 0.0, 0)[0][0, 0, 0] == 100
    with pytest.raises(ValueError, match="shot_noise"):
        ImageEffects(shot_noise=-1.0)
    with pytest.raises(ValueError, match="camera_gains"):
        ImageEffects(camera_gains=((1.0, 1.0, 1.0), (1.0, 0.0, 1.0)))


def _ball_pixels(img, tol=40):
    return sum(int(np.all(np.abs(img.astype(int) - MARKER_COLOURS[n]) <= tol, axis=2).sum()) for n in MARKER_COLOURS)


def test_simulator_blurs_with_its_own_motion_and_hides_the_marker_for_an_interval():
    """In vs_sim's Simulator: a still arm costs one render per frame; a turning arm is blurred by its own
    simulated motion during the shutter (several renders, the balls' colour spread out); the marker is not
    drawn during hide_interval while its ground truth stays published."""
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start
    from vs_sim.params import E1_START_C_PSI_M

    sim = Simulator(SimConfig(blur=MotionBlur(exposure=1 / 60), hide_interval=(0.2, 0.3)))
    sharp = Simulator(SimConfig())
    for s in (sim, sharp):
        s.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
    try:
        f0 = sim.render_frame()
        assert sim.last_subframes == 1 and np.array_equal(f0.left, sharp.render_frame().left)
        turn = np.zeros(7)
        turn[0] = 0.3  # S1 at 0.3 rad/s: the head sweeps sideways
        frames = []
        for k in range(12):
            sim.submit_command(sim.time_ns(), [], turn)
            sharp.submit_command(sharp.time_ns(), [], turn)
            sim.advance_to_next_frame()
            sharp.advance_to_next_frame()
            frames.append((sim.render_frame(), sim.last_subframes, sharp.render_frame()))
        moving = [(f, n, g) for f, n, g in frames if f.stamp_ns * 1e-9 < 0.2 and f.index >= 4]
        assert moving and all(n > 1 for _, n, _ in moving)
        for f, _, g in moving:  # same state, same pose: the blurred frame has fewer pure ball pixels
            assert np.allclose(f.w_T_c.homogeneous, g.w_T_c.homogeneous)
            assert _ball_pixels(f.left, tol=20) < _ball_pixels(g.left, tol=20)
        hidden = [f for f, _, _ in frames if 0.2 <= f.stamp_ns * 1e-9 < 0.3]
        shown = [f for f, _, _ in frames if not 0.2 <= f.stamp_ns * 1e-9 < 0.3]
        assert len(hidden) == 3 and all(_ball_pixels(f.left) == 0 and _ball_pixels(f.right) == 0 for f in hidden)
        assert all(f.c_T_m is not None for f in hidden)  # still there, only not seen
        assert len(shown) == 9 and all(_ball_pixels(f.left) > 100 for f in shown)
    finally:
        sim.close()
        sharp.close()


def test_hiding_one_ball():
    from vs_sim.core import SimConfig, Simulator, marker_pose_from_start
    from vs_sim.params import E1_START_C_PSI_M

    sim = Simulator(SimConfig(hide_interval=(0.0, 1.0), hide_target="green"))
    sim.set_marker_pose(marker_pose_from_start(E1_START_C_PSI_M))
    try:
        f = sim.render_frame()
        counts = {n: int(np.all(np.abs(f.left.astype(int) - c) <= 40, axis=2).sum()) for n, c in MARKER_COLOURS.items()}
        assert counts["green"] == 0 and counts["red"] > 100 and counts["blue"] > 100, counts
    finally:
        sim.close()


def test_a_ball_passing_behind_the_lens_asks_for_no_smear_longer_than_the_image():
    """A swinging head that puts the marker behind its lens (a soft mount, a servo gone wild): the ball's image
    motion is not counted (it was clamped to 1 mm depth, a smear of ~10⁵ px and a kernel that hung vs-sim)."""
    from vs_interfaces.camera import StereoRig
    from vs_sim.effects import image_motion_px, line_kernel

    rig = StereoRig(Pinhole.from_hfov(320, 240, 38.0), 0.15)
    w_T_m = psi_to_se3([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])  # Σ_W = Σ_C at the first pose: the marker 1 m ahead
    turned = pin.SE3(pin.exp3(np.array([0.0, np.pi - 0.01, 0.0])), np.zeros(3))  # the head turned round
    path, mean_d = image_motion_px(rig, [(pin.SE3.Identity(), w_T_m), (turned, w_T_m)])
    assert (path, float(np.linalg.norm(mean_d))) == (0.0, 0.0)  # every ball behind the lens at the end
    slid = pin.SE3(np.eye(3), np.array([0.0, 0.0, 1.1]))  # the head slid past the marker's blue ball
    path, mean_d = image_motion_px(rig, [(pin.SE3.Identity(), w_T_m), (slid, w_T_m)])
    assert path <= np.hypot(320, 240) and np.linalg.norm(mean_d) <= np.hypot(320, 240)
    k = line_kernel(mean_d)
    assert k is None or max(k.shape) <= 2 * np.hypot(320, 240)
