"""Does the CameraInfo's lens distortion agree with the images? A check on the recogniser's own evidence (no
rclpy).

The recogniser projects its model through the published plumb_bob D (``Fitness`` via
``Pinhole.normalised_to_pixel``). If the images were taken through a different lens, the model fits them
worse than it would with the right D. So, every ``every``-th frame whose estimate is valid, the best
individual is scored once more with a few *probe* lenses -- no distortion, and k1 moved by ±``k1_step`` from
the published value -- next to the published one. Over the last ``window`` checks the mean fitness of each
lens is compared: when a probe beats the published D by more than ``margin``, ``update`` returns one line
saying so (the node logs it, throttled). The estimate itself is never changed.

It is conservative: the best individual was optimised under the published D, which favours it; a probe has
to win in spite of that. What it cannot see: a wrong D whose effect on the marker's few balls is smaller
than ``margin`` (a lens error that matters less than that to the fitness does not matter to the estimate
either). Tested in ``tests/unit/test_recognition_lens_check.py`` on images rendered through a known lens.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from vs_interfaces.camera import StereoRig

from .fitness import Fitness, FitnessConfig


@dataclass(frozen=True)
class LensCheckConfig:
    every: int = 10  #: frames between checks (only frames with a valid estimate count)
    window: int = 10  #: checks averaged
    k1_step: float = 0.05  #: probes: k1 of the published D ± this, and no distortion at all
    margin: float = 0.01  #: mean-F advantage of a probe over the published D that counts as disagreement


def probe_lenses(D: tuple[float, ...], k1_step: float) -> dict[str, tuple[float, ...]]:
    d = tuple(float(x) for x in D)
    probes = {
        "published": d,
        "none": (0.0,) * 5,
        f"k1 {d[0] - k1_step:+.3f}": (d[0] - k1_step,) + d[1:],
        f"k1 {d[0] + k1_step:+.3f}": (d[0] + k1_step,) + d[1:],
    }
    return {k: v for k, v in probes.items() if k == "published" or v != d}


class LensCheck:
    def __init__(self, rig: StereoRig, fitness_config: FitnessConfig, config: LensCheckConfig = LensCheckConfig()):
        self.config = config
        self.rig = rig
        self.lenses = probe_lenses(rig.camera.D, config.k1_step)
        self.fitness = {
            name: Fitness(replace(rig, camera=replace(rig.camera, D=D)), fitness_config)
            for name, D in self.lenses.items()
        }
        self.history: deque[dict[str, float]] = deque(maxlen=config.window)
        self._count = 0
        self.reported: str | None = None

    def update(self, psi: np.ndarray, valid: bool, left: np.ndarray, right: np.ndarray) -> str | None:
        """Feed one frame's best individual; returns a message when the published D loses (else None)."""
        if not valid:
            return None
        self._count += 1
        if self._count % self.config.every:
            return None
        p = np.asarray(psi, float)[None]
        self.history.append({name: float(F(p, left, right)[0]) for name, F in self.fitness.items()})
        if len(self.history) < self.config.window:
            return None
        means = {name: float(np.mean([h[name] for h in self.history])) for name in self.lenses}
        best = max(means, key=lambda name: means[name])
        if best != "published" and means[best] - means["published"] > self.config.margin:
            k1 = self.lenses[best][0]
            self.reported = (
                f"camera_info D disagrees with the images: the model fits better with lens '{best}' "
                f"(k1 {k1:+.3f}; mean F {means[best]:.3f}) than with the published D "
                f"{list(self.lenses['published'])} (mean F {means['published']:.3f}) over the last "
                f"{len(self.history)} checks"
            )
            return self.reported
        self.reported = None
        return None
