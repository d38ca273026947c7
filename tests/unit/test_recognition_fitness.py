"""vs_recognition.fitness on images rendered by vs_sim's camera code: a correct pose scores about 0.9,
a wrong one about 0, the score map is the tabulated formula, and the optimum resolves depth far better
than one pixel of disparity."""

import numpy as np
import pinocchio as pin
import pytest

from vs_interfaces.contract import MARKER_BALLS
from vs_interfaces.paper import E1_START_C_PSI_M
from vs_interfaces.se3 import psi_to_se3, se3_to_psi
from vs_recognition.fitness import Fitness, FitnessConfig, chromaticity, sample_pattern
from vs_recognition.model import BALL_RGB

E1_START = np.array(E1_START_C_PSI_M)
POSES = [
    E1_START,
    np.array([0.0, 0.0, 0.8, 0.0, 0.0, 0.0]),
    np.array([0.05, -0.04, 1.4, -0.15, 0.1, 0.2]),
    np.array([-0.1, 0.05, 1.2, 0.2, 0.05, -0.1]),
]


@pytest.fixture(scope="module")
def renders(scene):
    return [scene.render(psi_to_se3(p)) for p in POSES]


@pytest.fixture(scope="module")
def fit(scene):
    return Fitness(scene.rig)


def test_correct_pose_scores_about_0_9_and_wrong_poses_about_0(fit, renders):
    rng = np.random.default_rng(0)
    for psi, (L, R) in zip(POSES, renders):
        assert 0.85 <= fit(psi[None], L, R)[0] <= 1.0
        wrong = psi + np.concatenate([rng.choice([-1, 1], 3) * rng.uniform(0.08, 0.2, 3), np.zeros(3)])
        assert fit(wrong[None], L, R)[0] < 0.05
    # a model entirely off the image reads black and scores exactly 0
    assert fit(np.array([[5.0, 5.0, 1.0, 0, 0, 0]]), *renders[0])[0] == 0.0


def test_partial_matches_get_partial_credit(fit, renders):
    """Turning the marker about the line through its red and green balls moves only the blue ball: four of
    the six ball-camera terms stay, F drops to about 2/3 -- the partial credit the GA climbs on."""
    psi, (L, R) = POSES[1], renders[1]
    assert np.all(fit.ball_terms(psi[None], L, R)[:, 0] > 0.85)
    T = psi_to_se3(psi)
    p_red, p_green = T.act(MARKER_BALLS["red"]), T.act(MARKER_BALLS["green"])
    axis = (p_green - p_red) / np.linalg.norm(p_green - p_red)
    dR = pin.exp3(np.radians(30.0) * axis)
    turned = pin.SE3(dR @ T.rotation, p_red + dR @ (T.translation - p_red))
    terms = fit.ball_terms(se3_to_psi(turned)[None], L, R)[:, 0]
    assert np.all(terms[:, :2] > 0.85) and np.all(terms[:, 2] < 0.05)
    assert 0.55 < fit(se3_to_psi(turned)[None], L, R)[0] < 0.7


def test_fitness_falls_off_monotonically_with_lateral_error(fit, renders):
    psi, (L, R) = POSES[0], renders[0]
    offsets = np.array([0.0, 0.002, 0.004, 0.008, 0.016, 0.032])
    pop = np.tile(psi, (len(offsets), 1))
    pop[:, 0] += offsets
    f = fit(pop, L, R)
    assert np.all(np.diff(f) < 0), f


def test_score_table_is_the_formula(fit):
    rng = np.random.default_rng(1)
    colours = rng.integers(0, 256, (2000, 3)).astype(np.uint8)
    exact = fit.score(colours)
    table = fit.score_maps(colours.reshape(1, -1, 3))[0, :, :3] / 255.0
    err = np.abs(table - exact)
    assert err.mean() < 0.02 and err.max() < 0.3  # 5-bit quantisation of the colour
    # the nominal colours score 1 for their own ball and 0 for the others; grey and white score 0
    s = fit.score(BALL_RGB)
    np.testing.assert_allclose(np.diag(s), 1.0)
    assert np.all(s[~np.eye(3, dtype=bool)] == 0)
    assert np.all(fit.score([[110, 110, 110], [255, 255, 255], [0, 0, 0]]) == 0)
    # shading (a white light scales all channels) keeps the chromaticity
    np.testing.assert_allclose(chromaticity(0.6 * BALL_RGB), chromaticity(BALL_RGB))


def test_depth_optimum_is_sub_pixel(fit, renders, scene):
    """The 1-D optimum of F along the line of sight lies within a fraction of the depth that one pixel of
    disparity is worth (28 mm at 1.4 m): the fitness resolves better than whole pixels."""
    ds = np.arange(-0.03, 0.0301, 0.0005)
    for psi, (L, R) in zip(POSES, renders):
        pop = np.tile(psi, (len(ds), 1))
        pop[:, :3] *= (1.0 + ds / psi[2])[:, None]  # slide along the ray through the marker centre
        best = ds[np.argmax(fit(pop, L, R))]
        one_px = scene.rig.depth_per_pixel_disparity(psi[2])
        assert abs(best) <= 0.25 * one_px, (psi, best, one_px)


def test_pattern_and_config_validation():
    pattern, n_inner = sample_pattern(FitnessConfig())
    r = np.linalg.norm(pattern, axis=1)
    assert n_inner == 128 and pattern.shape == (256, 2)
    assert np.all((r[:128] >= 0.8 - 1e-9) & (r[:128] <= 0.98)) and np.all((r[128:] >= 1.02) & (r[128:] <= 1.2))
    # spread by area: each half of an annulus' area holds half of its points
    assert abs(np.sum(r[:128] ** 2 < (0.8**2 + 0.98**2) / 2) - 64) <= 1
    for bad, text in (
        ({"samples_inner": 0}, "samples_inner"),
        ({"inner_radii": (0.5, 1.2)}, "inner_radii"),
        ({"outer_radii": (0.9, 1.3)}, "outer_radii"),
        ({"interpolation": "cubic"}, "interpolation"),
        ({"self_occlusion": "rods"}, "self_occlusion"),
        ({"guide_sigmas": ()}, "guide_sigmas"),
    ):
        with pytest.raises(ValueError, match=text):
            FitnessConfig(**bad).validate()


def test_images_of_the_wrong_size_or_type_are_refused(fit, renders):
    L, R = renders[0]
    fit.check_images(L, R)
    with pytest.raises(ValueError, match="320x240"):
        fit.check_images(L[:100], R)
    with pytest.raises(ValueError, match="uint8"):
        fit.check_images(L.astype(np.float32), R)


def test_large_populations_are_evaluated_like_small_ones(fit, renders):
    """OpenCV's remap limits map dimensions to 32767: a population of 12000 (36000 ball rows) must give the
    same fitness as evaluating it in small pieces."""
    L, R = renders[0]
    rng = np.random.default_rng(5)
    pop = POSES[0] + rng.normal(0, [0.01, 0.01, 0.02, 0.02, 0.02, 0.02], (12000, 6))
    F_all, G_all, B_all = fit.evaluate(pop, L, R)
    idx = rng.choice(12000, 200, replace=False)
    F_part, G_part, B_part = fit.evaluate(pop[idx], L, R)
    np.testing.assert_allclose(F_all[idx], F_part, atol=1e-6)
    np.testing.assert_allclose(G_all[idx], G_part, atol=1e-6)
    np.testing.assert_allclose(B_all[idx], B_part, atol=1e-6)


def test_the_fitness_is_continuous_in_the_pose(fit, renders):
    """Bilinear reading: a shift of the pose by a tenth of a pixel changes F; nearest-pixel reading keeps F
    on a step for most such shifts (it changes only when a sample crosses a pixel boundary)."""
    psi, (L, R) = POSES[1], renders[1]
    px = psi[2] / fit.rig.camera.fx  # metres per pixel at this depth
    shifts = psi + np.outer(np.arange(1, 6) * 0.1 * px, [1, 0, 0, 0, 0, 0])
    f0 = fit(psi[None], L, R)[0]
    assert np.all(np.abs(fit(shifts, L, R) - f0) > 1e-5)
    near = Fitness(fit.rig, FitnessConfig(interpolation="nearest", samples_inner=8, samples_outer=8))
    fn = near(np.stack([psi, psi + [0.01 * px, 0, 0, 0, 0, 0]]), L, R)
    assert fn[0] == fn[1]


#: 1.1 m, turned 25 deg about -y_C: the blue ball (nearer) covers part of the red ball in the left image
OVERLAP = se3_to_psi(pin.SE3(pin.exp3(np.radians(-25.0) * np.array([0.0, 1.0, 0.0])), np.array([0.0, 0.0, 1.1])))


def test_a_ball_the_model_itself_hides_reads_the_nearer_balls_colour(scene):
    L, R = scene.render(psi_to_se3(OVERLAP))
    seen = Fitness(scene.rig, FitnessConfig(self_occlusion="balls"))
    blind = Fitness(scene.rig, FitnessConfig(self_occlusion="none"))
    ch = seen.channels(seen.project(OVERLAP[None]))
    assert ch is not None and np.any(ch[0, 0, 0] == 2) and np.all(ch[1, 0, 0] == 0)  # red partly behind blue (left)
    assert np.all(ch[:, 0, 0, seen.n_inner :] == 0)  # the strip keeps its own ball's score
    red_left = seen.ball_terms(OVERLAP[None], L, R)[0, 0, 0]
    assert red_left > 0.85 > blind.ball_terms(OVERLAP[None], L, R)[0, 0, 0]
    apart = np.array([0.0, 0.0, 1.1, 0.0, 0.0, 0.0])
    assert seen.channels(seen.project(apart[None])) is None  # no overlap: nothing to test per sample


def test_the_still_estimate_is_unbiased_within_the_bounds_at_an_overlapping_pose(scene):
    """Issue #13's bias bounds at one grid pose of benchmarks/bench_bias.py (where one ball hides part of
    another): the mean of the GA's estimate over 20 frames after 40, tracking from near the truth."""
    from vs_recognition import presets
    from vs_recognition.recogniser import Recogniser

    L, R = scene.render(psi_to_se3(OVERLAP))
    rec = Recogniser(scene.rig, *presets.configs("suite", seed=0))
    rng = np.random.default_rng([0, 7])
    near = np.array([0.03, 0.03, 0.05, 0.05, 0.05, 0.05])
    rec.ga.population = rec.ga.constrain(OVERLAP + rng.uniform(-1.0, 1.0, (rec.ga.config.population, 6)) * near)
    errs = [rec.step(L, R).psi - OVERLAP for _ in range(60)][40:]
    mean = np.mean(errs, axis=0)
    bounds = np.array([0.5e-3, 0.5e-3, 1.0e-3, 1e-3, 1e-3, 1e-3])
    assert np.all(np.abs(mean) <= bounds), mean


@pytest.mark.parametrize(
    "depth, tilt_deg, least",
    [
        (0.8, 25.0, {1: 4}),  # green's rod runs in front of its ball
        (1.4, 25.0, {1: 4}),
        (1.4, -25.0, {0: 1}),  # red's rod leaves its ball at the limb (the bias benchmark's worst pose before)
    ],
)
def test_the_models_rods_lie_where_the_rendered_rods_are(scene, depth, tilt_deg, least):
    """``self_occlusion="balls_rods"``: the inner samples the model says its rods cover read mostly grey (s_k below
    0.35 on average) in vs_sim's render, the other inner samples read their ball; a rod behind its ball covers
    nothing. The render's rods are the 8 mm cylinder's true width (about 2.6 px at 1.4 m) and the model's band is
    a little wider (its rod's nearest depth, 2 % more): the samples at the band's edge read part of the ball.
    ``least``: ball -> the fewest samples its rod covers in the left image."""
    psi = se3_to_psi(pin.SE3(pin.exp3(np.radians(tilt_deg) * np.array([1.0, 0.0, 0.0])), np.array([0.0, 0.0, depth])))
    L, R = scene.render(psi_to_se3(psi))
    fit = Fitness(scene.rig, FitnessConfig(self_occlusion="balls_rods"))
    proj = fit.project(psi[None])
    ch = fit.channels(proj)
    assert ch is not None
    covered = ch[:, 0, :, : fit.n_inner] == 3  # (2 cameras, 3 balls, inner samples)
    assert not np.any(covered[:, 2])  # blue's rod runs away from the camera, behind it
    for ball, n in least.items():
        assert covered[0, ball].sum() >= n, covered.sum(axis=-1)
    map_u, map_v = fit.sample_maps(proj)
    for c, image in enumerate((L, R)):
        maps, u0, v0 = fit.box_scores(image, map_u[c], map_v[c])
        own = fit.read(maps, map_u[c] - np.float32(u0), map_v[c] - np.float32(v0))[:, 0, : fit.n_inner] / 255.0
        if covered[c].any():
            assert own[covered[c]].mean() < 0.35
        assert own[~covered[c]].mean() > 0.85
    balls = Fitness(scene.rig, FitnessConfig(self_occlusion="balls"))
    assert balls.channels(balls.project(psi[None])) is None  # "balls": no rods, and no ball hides another here


def _reference_terms(fit: Fitness, psi: np.ndarray, L: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The ball terms computed the direct way, the reference ``ball_terms_on`` (which reads in blocks of
    individuals and fixes up only the partly hidden rows) must equal: one remap of the whole population, every
    sample's channel gathered."""
    import cv2

    from vs_recognition.fitness import remap_points

    proj = fit.project(psi)
    map_u, map_v = fit.sample_maps(proj)
    ch = fit.channels(proj)
    terms = np.zeros(map_u.shape[:3], dtype=np.float32)
    interp = {"bilinear": cv2.INTER_LINEAR, "nearest": cv2.INTER_NEAREST}[fit.config.interpolation]
    for c, image in enumerate((L, R)):
        maps, u0, v0 = fit.box_scores(image, map_u[c], map_v[c])
        if maps is None:
            continue
        out = remap_points(maps, map_u[c] - np.float32(u0), map_v[c] - np.float32(v0), interp)
        if ch is None:
            read = out[:, np.arange(3), :, np.arange(3)]
        else:
            read = np.take_along_axis(out, ch[c][..., None], axis=-1)[..., 0].transpose(1, 0, 2)
        terms[c] = (read @ fit.weights.astype(np.float32) / np.float32(255.0)).T
        if ch is not None:  # a row whose inner points a rod covers (channel 3): the inner mean over the others
            ni = fit.n_inner
            visible = (ch[c][..., :ni] != 3).sum(axis=-1)  # (N, 3)
            inner = read.transpose(1, 0, 2)[..., :ni].sum(axis=-1) / np.float32(255.0)  # (N, 3)
            terms[c] += np.where(visible < ni, inner / np.maximum(visible, 1) - inner / ni, 0.0).astype(np.float32)
    return terms


@pytest.fixture(scope="module")
def barrel():
    from vs_sim.scene import MarkerScene

    with MarkerScene(distortion=(-0.05, 0.0, 0.0, 0.0, 0.0)) as scene:
        yield scene


@pytest.mark.parametrize("occlusion", ["balls", "balls_rods", "none"])
@pytest.mark.parametrize("lens", ["ideal", "barrel"])
def test_the_block_reading_gives_the_reference_terms_on_random_populations(request, occlusion, lens):
    """``ball_terms_on`` (blocks of ``READ_BLOCK`` individuals, each block's pixel maps computed in the block
    or, with lens distortion, sliced; only partly hidden rows gathered) equals the whole-population reading
    at float32 rounding, on populations about a pose where one ball hides part of another (and one far off,
    partly off the image), larger than a block and not a multiple of it."""
    from vs_recognition.fitness import READ_BLOCK

    scene = request.getfixturevalue("scene" if lens == "ideal" else "barrel")
    L, R = scene.render(psi_to_se3(OVERLAP))
    fit = Fitness(scene.rig, FitnessConfig(self_occlusion=occlusion))
    assert fit.rig.camera.distorted == (lens == "barrel")
    rng = np.random.default_rng([3, len(occlusion)])
    near, wide = np.array([0.005, 0.005, 0.01, 0.05, 0.05, 0.05]), np.array([0.2, 0.15, 0.3, 1.0, 1.0, 1.0])
    for spread, top in ((near, 0.5), (wide, 0.0)):
        psi = OVERLAP + rng.uniform(-1.0, 1.0, (2 * READ_BLOCK + 7, 6)) * spread
        proj = fit.project(psi)
        ch = fit.channels(proj)
        if occlusion != "none":
            assert ch is not None and np.any(ch != np.arange(3, dtype=np.int8)[:, None])  # some rows read others
        got = fit.ball_terms_on(proj, L, R)
        ref = _reference_terms(fit, psi, L, R)
        assert np.any(ref > top)  # the population sees the marker (near: well; wide: some samples)
        np.testing.assert_allclose(got, ref, rtol=1e-5, atol=1e-6)


def test_a_ray_meets_a_rod_before_a_ball_only_where_the_rod_is_in_front():
    """``rod_before_ball`` on hand-made geometry (camera at the origin looking along +z): a ball at 1 m, a
    rod across it in front, behind, too short to reach the ray, beside the ray, along the ray (end on, parallel
    to the axis: the end cap covers), and a rod's part inside its own ball (not drawn)."""
    from vs_recognition.model import rod_before_ball

    r, r_rod = 0.025, 0.004
    ball = np.array([0.0, 0.0, 1.0])
    x = np.array([1.0, 0.0, 0.0])

    def hit(d, rod_ball, axis, length):
        return bool(
            rod_before_ball(
                np.array([d], float),
                ball[None],
                np.array([rod_ball], float),
                np.array([axis], float),
                np.array([length]),
                r,
                r_rod,
            )[0]
        )

    ahead = [0.0, 0.0, 1.0]
    assert hit(ahead, [-0.1, 0.0, 0.9], x, 0.2)  # a rod across the ball, 0.1 m in front
    assert not hit(ahead, [-0.1, 0.0, 1.1], x, 0.2)  # the same rod behind it
    assert not hit(ahead, [-0.1, 0.0, 0.9], x, 0.05)  # ends before the ray (x from -0.075 to -0.05)
    assert not hit([0.0, 0.01, 1.0], [-0.1, 0.0, 0.9], x, 0.2)  # passes 9 mm beside the ray (radius 4 mm)
    assert hit([0.0, 0.003, 1.0], [-0.1, 0.0, 0.9], x, 0.2)  # 2.7 mm beside it: on the rod
    assert hit(ahead, [0.0, 0.0, 1.0], [0.0, 0.0, -1.0], 0.15)  # its own rod pointing at the camera, end on
    assert not hit(ahead, [0.0, 0.0, 1.0], [0.0, 0.0, 1.0], 0.15)  # pointing away: behind its ball
    # the rod of the ball itself, leaving it sideways: the ray through the ball's centre meets the sphere first
    assert not hit(ahead, [0.0, 0.0, 1.0], x, 0.15)


@pytest.mark.parametrize("pattern", ["rim", "disc"])
def test_the_rod_windows_find_every_point_the_exact_test_covers(scene, pattern):
    """``rod_cover`` (a compiled loop) tests only a few candidate points per row (an angular window for a ball's
    own rod, a depth bound and a band for another ball's); the points it finds must equal the exact ray test
    (``model.rod_before_ball``, numpy) run on every inner point against every rod, on random populations over
    the grid's tilts and beyond (and with the refs' whole-disc pattern, whose window takes every point)."""
    cfg = FitnessConfig() if pattern == "rim" else FitnessConfig(samples_inner=64, inner_radii=(0.0, 0.95))
    fit = Fitness(scene.rig, cfg)
    rng = np.random.default_rng(11)
    psi = []
    tilts = ([0, 0, 0], [25, 0, 0], [-25, 0, 0], [0, 25, 0], [0, -25, 0], [40, 40, 0], [0, 0, 60], [80, 0, 0])
    # on the axis and towards the image's edges and corners (a rod seen off the axis looks wider)
    for at in ([0.0, 0.0, 1.1], [0.3, 0.0, 1.1], [-0.25, 0.2, 1.0], [0.3, -0.22, 1.1]):
        for tilt in tilts:
            base = se3_to_psi(pin.SE3(pin.exp3(np.radians(tilt)), np.array(at)))
            psi.append(base + rng.normal(0.0, [0.05, 0.05, 0.2, 0.1, 0.1, 0.1], (12, 6)))
    proj = fit.project(np.concatenate(psi))
    # the rods' covers alone, before balls hide balls (``channels``)
    got = fit.rod_cover(proj)
    rods, ni = proj.rods, fit.n_inner
    n_ind = proj.xn.shape[1]
    c, n, k, s = (a.ravel() for a in np.meshgrid(*map(np.arange, (2, n_ind, 3, ni)), indexing="ij"))
    pu, pv = fit._pattern_u[s], fit._pattern_v[s]
    qx = proj.xn[c, n, k] + proj.m00[c, n, k] * pu + proj.m01[c, n, k] * pv
    qy = proj.yn[c, n, k] + proj.m01[c, n, k] * pu + proj.m11[c, n, k] * pv
    d = np.stack([qx, qy, np.ones(qx.size)], axis=-1)
    covered = np.zeros(qx.size, dtype=bool)
    for j in range(3):
        covered |= rods.covers(d, c, n, k, np.full_like(k, j))
    expect = covered.reshape(2, n_ind, 3, ni)
    assert expect.sum() > 100
    assert got is not None
    np.testing.assert_array_equal(got[0].transpose(0, 2, 1, 3), expect)
    np.testing.assert_array_equal(got[1], expect.sum(axis=-1))


def test_read_only_images_score_like_writable_ones(fit, renders):
    """The node's images are views of message buffers (read-only): the compiled table look-up takes them, and
    scores them, their crops and subsampled views like writable copies."""
    L, R = renders[0]
    ro = [img.copy() for img in (L, R)]
    for img in ro:
        img.flags.writeable = False
    pop = np.tile(POSES[0], (5, 1)) + np.linspace(0.0, 0.01, 5)[:, None]
    for got, want in zip(fit.evaluate(pop, *ro), fit.evaluate(pop, L, R)):
        np.testing.assert_array_equal(got, want)
    for view in (lambda a: a, lambda a: a[10:90, 30:200], lambda a: a[3::8, 3::8]):
        np.testing.assert_array_equal(fit.score_maps(view(ro[0])), fit.score_maps(view(L)))
