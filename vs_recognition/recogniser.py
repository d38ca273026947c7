"""The estimator cores behind one interface (no rclpy), MoveIt-Servo style: the node hands a stereo pair
(and, for MFF, the arm's motion over the last frame interval) to ``step`` and gets an ``Estimate`` back
(pose, fitness, validity: what the node publishes).

* ``Estimator``           -- the common interface (``rig``, ``set_rig``, ``step``): the base class of both
* ``Recogniser``          -- the 1-Step GA with motion feed-forward (``ga``, ``fitness``, ``mff``)
* ``BaselineRecogniser``  -- the classical OpenCV pipeline (``baseline``), same call, same output

One ``Recogniser.step`` is one frame: next generation (elitism, selection, crossover, mutation,
re-seeding while lost) -> MFF shift of every individual by its own J_M q̇ Δt (Eq. 3) -> fitness of
the whole population on the new pair -> the best individual is the estimate. The estimate is valid when
its fitness reaches ``valid_threshold``.

Both estimators also track the target's own motion (``target_motion``): given the hand pose ʷT_C(q_k) of
the frame, each valid estimate updates a constant-velocity Kalman filter of ʷT̂_M = ʷT_C ᶜT̂_M, and the
estimate carries its twist ʷφ̇_M. With ``mff_target`` (``mff: hand_target``) the GA's MFF shift adds the
J_N ʷφ̇_M Δt term of Eq. (1) with the filter's converged twist of the previous frame.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from vs_interfaces.camera import StereoRig
from vs_interfaces.se3 import psi_to_se3, se3_to_psi

from . import mff as mff_core
from .baseline import Baseline, BaselineConfig
from .fitness import Fitness, FitnessConfig
from .ga import GAConfig, OneStepGA
from .lens_check import LensCheck
from .target_motion import TargetMotionConfig, TargetMotionFilter, TwistEstimate


@dataclass(frozen=True)
class Estimate:
    psi: np.ndarray  #: ᶜψ_M of the best individual [x, y, z, ε1, ε2, ε3]
    fitness: float
    generation: int
    valid: bool
    mff_applied: bool
    estimator: str
    reseeded: int = 0  #: immigrants injected in this generation
    target: TwistEstimate | None = None  #: the target's twist after this frame (None: no hand pose yet)
    mff_target_applied: bool = False  #: the MFF shift included J_N ʷφ̇_M (``mff: hand_target``)
    lens_warning: str | None = None  #: the CameraInfo's D disagrees with the images (``lens_check``)
    #: the previous frame's estimate moved by this frame's MFF shift (Eq. 3, with the J_N term when applied):
    #: where MFF predicted the marker (None: no MFF this frame, or no previous estimate)
    mff_prediction: np.ndarray | None = None

    @property
    def c_T_m(self) -> pin.SE3:
        return psi_to_se3(self.psi)


def track_target(
    target: TargetMotionFilter, stamp_s: float | None, w_T_c: pin.SE3 | None, valid: bool, psi: np.ndarray
) -> TwistEstimate | None:
    """Feed one frame's estimate to the target-motion filter: ʷT̂_M = ʷT_C(q_k) ᶜT̂_M when valid and the hand
    pose is known, else a miss (which resets the filter once the target has been lost for max_gap)."""
    if stamp_s is None:
        return target.estimate()
    if valid and w_T_c is not None:
        target.update(stamp_s, w_T_c * psi_to_se3(psi))
    else:
        target.miss(stamp_s)
    return target.estimate()


@dataclass(frozen=True)
class Frame:
    """One ``step``'s inputs (see ``Estimator.step``)."""

    left: np.ndarray
    right: np.ndarray
    motion: mff_core.Motion | None
    stamp_s: float | None
    w_T_c: pin.SE3 | None


class Estimator(ABC):
    """What the node calls on either estimator: ``rig``, ``set_rig`` and one ``step`` per stereo pair. The
    images are checked against the rig here; a subclass implements ``_estimate`` (the frame's work) and
    ``_rebuild`` (what depends on the camera parameters)."""

    name: str
    fitness: Fitness
    target: TargetMotionFilter

    @property
    def rig(self) -> StereoRig:
        return self.fitness.rig

    def set_rig(self, rig: StereoRig) -> None:
        """New camera parameters: rebuild what depends on them (the fitness, ...), keep the estimator's state."""
        if rig != self.fitness.rig:
            self._rebuild(rig)

    def step(
        self,
        left: np.ndarray,
        right: np.ndarray,
        motion: mff_core.Motion | None = None,
        *,
        stamp_s: float | None = None,
        w_T_c: pin.SE3 | None = None,
    ) -> Estimate:
        """One frame on one stereo pair (RGB uint8, the rig's size). ``motion``: the arm's q, q̇ over the
        interval since the previous pair (``None``: no MFF for this frame). ``stamp_s``, ``w_T_c``: the pair's
        stamp [s] and the hand pose ʷT_C(q_k) at it, for the target-motion filter."""
        self.fitness.check_images(left, right)
        return self._estimate(Frame(left, right, motion, stamp_s, w_T_c))

    def _track(self, frame: Frame, valid: bool, psi: np.ndarray) -> TwistEstimate | None:
        return track_target(self.target, frame.stamp_s, frame.w_T_c, valid, psi)

    @abstractmethod
    def _estimate(self, frame: Frame) -> Estimate: ...

    @abstractmethod
    def _rebuild(self, rig: StereoRig) -> None: ...


class Recogniser(Estimator):
    """The 1-Step GA estimator with motion feed-forward."""

    name = "ga"

    def __init__(
        self,
        rig: StereoRig,
        ga_config: GAConfig = GAConfig(),
        fitness_config: FitnessConfig = FitnessConfig(),
        valid_threshold: float = 0.7,
        *,
        mff_target: bool = False,
        target_config: TargetMotionConfig = TargetMotionConfig(),
    ):
        if not 0.0 <= valid_threshold <= 1.0:
            raise ValueError(f"valid_threshold must be in [0, 1], got {valid_threshold}")
        self.ga = OneStepGA(ga_config, ray_origins=np.stack([rig.c_p_left, rig.c_p_right]))
        self.fitness = Fitness(rig, fitness_config)
        self.valid_threshold = valid_threshold
        self.mff_target = bool(mff_target)
        self.target = TargetMotionFilter(target_config)
        self.lens = LensCheck(rig, fitness_config)
        self._last_psi: np.ndarray | None = None  # the previous step's estimate (for ``Estimate.mff_prediction``)

    def _rebuild(self, rig: StereoRig) -> None:
        """The fitness and the lens check follow the rig; the population is kept."""
        self.fitness = Fitness(rig, self.fitness.config)
        self.lens = LensCheck(rig, self.fitness.config)

    def _estimate(self, frame: Frame) -> Estimate:
        """One generation (see the module docstring)."""
        left, right, motion = frame.left, frame.right, frame.motion
        info = self.ga.next_generation()
        target_applied = False
        prediction = None
        if motion is not None:
            if self.mff_target:
                tw = self.target.converged_twist()  # ʷφ̇_M of the previous frame (None until converged)
                if tw is not None:
                    motion = motion.with_target(tw)
                    target_applied = True
            self.ga.shift(lambda psi: mff_core.shift(psi, motion))  # Eq. (3) (+ J_N ʷφ̇_M Δt, Eq. 1)
            if self._last_psi is not None:
                prediction = mff_core.shift(self._last_psi[None], motion)[0]  # the same shift, of the last estimate
        f, g, balls = self.fitness.evaluate(self.ga.population, left, right)
        # only what the configuration uses reaches the GA (ga_preset paper: the scalar F alone)
        w = self.fitness.config.guide_weight
        self.ga.set_fitness(f, f + w * g if w > 0 else f, balls if self.ga.config.hinge_sweep else None)
        best_f = self.ga.best_fitness
        valid = bool(best_f >= self.valid_threshold)
        psi = self.ga.best
        self._last_psi = psi.copy()
        target = self._track(frame, valid, psi)
        lens_warning = self.lens.update(psi, valid, left, right)
        return Estimate(
            psi=psi,
            fitness=best_f,
            generation=info.generation,
            valid=valid,
            mff_applied=motion is not None,
            estimator=self.name,
            reseeded=info.reseeded,
            target=target,
            mff_target_applied=target_applied,
            lens_warning=lens_warning,
            mff_prediction=prediction,
        )


class BaselineRecogniser(Estimator):
    """The classical baseline behind the same call (``motion`` is accepted and ignored: the baseline has
    no state to feed forward). ``fitness`` is the model-matching F of its pose on the same pair, so the
    two estimators' fitness values compare directly. When the balls are not found the estimate repeats
    the last pose found (ψ = [0, 0, 1, 0, 0, 0] before any) with ``valid = False``."""

    name = "baseline"

    def __init__(
        self,
        rig: StereoRig,
        config: BaselineConfig = BaselineConfig(),
        fitness_config: FitnessConfig = FitnessConfig(),
        *,
        target_config: TargetMotionConfig = TargetMotionConfig(),
    ):
        self.baseline = Baseline(rig, config)
        self.fitness = Fitness(rig, fitness_config)
        self.target = TargetMotionFilter(target_config)
        self.generation = 0
        self._last = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])

    def _rebuild(self, rig: StereoRig) -> None:
        self.baseline = Baseline(rig, self.baseline.config)
        self.fitness = Fitness(rig, self.fitness.config)

    def _estimate(self, frame: Frame) -> Estimate:
        gen = self.generation
        self.generation += 1
        res = self.baseline.estimate(frame.left, frame.right)
        if res.found:
            self._last = se3_to_psi(pin.SE3(res.c_R_m, res.c_r_m))
        f = float(self.fitness(self._last[None], frame.left, frame.right)[0])
        target = self._track(frame, res.found, self._last)
        return Estimate(
            psi=self._last.copy(),
            fitness=f,
            generation=gen,
            valid=res.found,
            mff_applied=False,
            estimator=self.name,
            target=target,
        )
