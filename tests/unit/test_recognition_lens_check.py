"""The recogniser projects through the CameraInfo's lens distortion (plumb_bob D), and says so when the published D
disagrees with the images (vs_recognition.lens_check), on images rendered by vs_sim through a known lens."""

import numpy as np
import pytest

from vs_interfaces.camera import StereoRig
from vs_interfaces.se3 import psi_to_se3
from vs_recognition.fitness import FitnessConfig
from vs_recognition.ga import GAConfig
from vs_recognition.lens_check import LensCheck, LensCheckConfig
from vs_recognition.recogniser import Recogniser
from vs_sim.scene import MarkerScene

D = (-0.25, 0.0, 0.0, 0.0, 0.0)  # strong barrel distortion, so that ignoring it costs the model clearly
PSI = np.array([0.05, -0.04, 0.9, 0.05, -0.1, 0.08])  # off the axis, where the lens bends most


@pytest.fixture(scope="module")
def distorted():
    with MarkerScene(distortion=D) as scene:
        yield scene.rig, scene.render(psi_to_se3(PSI))


def _error(rig, images, seed=0, frames=80):
    rec = Recogniser(rig, GAConfig(seed=seed))
    rec.ga.population = rec.ga.constrain(PSI + np.random.default_rng(seed).uniform(-1, 1, (100, 6)) * 0.03)
    for _ in range(frames):
        e = rec.step(*images)
    return float(np.linalg.norm(e.psi[:3] - PSI[:3])), e


def test_the_model_uses_the_published_distortion(distorted):
    rig, images = distorted
    assert rig.camera.distorted
    ideal = StereoRig(rig.camera.ideal(), rig.baseline)
    with_d, e = _error(rig, images)
    without_d, _ = _error(ideal, images)
    assert with_d < 0.006 and e.valid  # 1.1 mm on the same pose without a lens; strong k1 costs a little
    assert without_d > 2 * with_d  # the same images, the lens ignored: clearly worse


def test_a_camera_info_whose_D_disagrees_with_the_images_is_reported(distorted):
    rig, images = distorted
    cfg = LensCheckConfig(every=1, window=5)
    wrong = LensCheck(StereoRig(rig.camera.ideal(), rig.baseline), FitnessConfig(), cfg)
    right = LensCheck(rig, FitnessConfig(), cfg)
    msgs_wrong = [wrong.update(PSI, True, *images) for _ in range(5)]
    msgs_right = [right.update(PSI, True, *images) for _ in range(5)]
    assert msgs_wrong[:4] == [None] * 4 and msgs_wrong[4] is not None
    assert "disagrees" in msgs_wrong[4] and "k1 -0.050" in msgs_wrong[4]
    assert msgs_right == [None] * 5
    # invalid estimates are not evidence
    fresh = LensCheck(StereoRig(rig.camera.ideal(), rig.baseline), FitnessConfig(), cfg)
    assert all(fresh.update(PSI, False, *images) is None for _ in range(10)) and not fresh.history
