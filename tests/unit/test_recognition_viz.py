"""What vs-recognition draws (vs_recognition.viz) and the camera frustums (vs_interfaces.tf_tree.frustum_lines)."""

import numpy as np
import pinocchio as pin

from vs_interfaces.camera import Pinhole
from vs_interfaces.contract import MARKER_BALLS
from vs_interfaces.se3 import se3_to_psi
from vs_interfaces.tf_tree import frustum_lines
from vs_recognition import viz


def test_balls_at_the_estimate():
    c_T_m = pin.SE3(pin.rpy.rpyToMatrix(0.2, -0.1, 0.4), np.array([0.05, -0.02, 0.9]))
    balls = viz.balls_in_camera(se3_to_psi(c_T_m))
    for k, name in enumerate(("red", "green", "blue")):
        assert np.allclose(balls[k], c_T_m.act(MARKER_BALLS[name]), atol=1e-9)


def test_population_coloured_by_fitness_elite_is_the_best():
    rng = np.random.default_rng(0)
    pop = np.column_stack([rng.uniform(-0.1, 0.1, (30, 2)), rng.uniform(0.8, 1.0, 30), rng.uniform(-0.1, 0.1, (30, 3))])
    fit = rng.uniform(0, 1, 30)
    fit[5] = np.nan
    sc = viz.scene(pop[np.nanargmax(fit)], pop, fit, predicted_psi=pop[0])
    assert sc.population.shape == (30, 3) and np.allclose(sc.population, pop[:, :3])
    hi, lo = int(np.nanargmax(fit)), int(np.nanargmin(fit))
    assert (
        sc.population_rgba[hi, 0] > sc.population_rgba[lo, 0] and sc.population_rgba[hi, 2] < sc.population_rgba[lo, 2]
    )
    assert np.allclose(sc.population_rgba[5], (0.5, 0.5, 0.5, 1.0))  # not evaluated: grey
    assert np.allclose(sc.elite, pop[hi, :3])
    assert sc.prediction.shape == (3, 3)
    assert viz.scene(pop[0], pop, fit).prediction is None


def test_frustum_corners_project_to_the_image_corners():
    cam = Pinhole.from_hfov(320, 240, 38.0)
    seg = frustum_lines(cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy, 1.2)
    assert seg.shape == (16, 3)
    corners = seg[1::4]
    assert np.allclose(corners[:, 2], 1.2)
    u = cam.fx * corners[:, 0] / corners[:, 2] + cam.cx
    v = cam.fy * corners[:, 1] / corners[:, 2] + cam.cy
    assert np.allclose(sorted(set(np.round(u, 9))), [0, 320]) and np.allclose(sorted(set(np.round(v, 9))), [0, 240])
