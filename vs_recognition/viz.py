"""What vs-recognition draws for RViz / Foxglove (no rclpy): the three-ball model at the estimate, the GA's
whole population coloured by fitness with the elite highlighted, and the MFF prediction (Eq. 3), all in the
camera frame Σ_C. ``recogniser_scene`` builds the ``Scene`` of a recogniser's last step; the node turns it into a
visualization_msgs/MarkerArray.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from vs_interfaces.contract import MARKER_BALL_RADIUS, MARKER_BALLS, MARKER_COLOURS
from vs_interfaces.se3 import psi_to_se3

if TYPE_CHECKING:
    from .recogniser import Estimate, Recogniser

__all__ = ["MARKER_BALL_RADIUS", "Scene", "scene", "recogniser_scene", "balls_in_camera", "fitness_rgba"]
BALL_ORDER = ("red", "green", "blue")
M_P_BALLS = np.stack([MARKER_BALLS[k] for k in BALL_ORDER])  # (3, 3) ball centres in Σ_M
BALL_RGBA = np.array([[*(c / 255.0 for c in MARKER_COLOURS[k]), 1.0] for k in BALL_ORDER])


@dataclass(frozen=True)
class Scene:
    balls: np.ndarray  # (3, 3) the estimated model's ball centres in Σ_C
    population: np.ndarray  # (N, 3) each individual's marker centre ᶜr_M in Σ_C
    population_rgba: np.ndarray  # (N, 4) colour by fitness: blue (F = 0) -> red (F = 1)
    elite: np.ndarray  # (3,) the best individual's centre
    prediction: np.ndarray | None  # (3, 3) the MFF prediction's ball centres (None: no MFF this frame)


def balls_in_camera(psi: np.ndarray) -> np.ndarray:
    """The three ball centres of the model at ᶜψ_M, in Σ_C."""
    c_T_m = psi_to_se3(np.asarray(psi, float))
    c_p_balls: np.ndarray = (c_T_m.rotation @ M_P_BALLS.T).T + c_T_m.translation
    return c_p_balls


def fitness_rgba(fitness: np.ndarray) -> np.ndarray:
    """A blue-to-red ramp over [0, 1] (NaN, i.e. not evaluated: grey), opaque."""
    f = np.asarray(fitness, float)
    ok = np.isfinite(f)
    x = np.clip(np.where(ok, f, 0.0), 0.0, 1.0)
    rgba = np.stack([x, 0.2 * np.ones_like(x), 1.0 - x, np.ones_like(x)], axis=1)
    rgba[~ok] = (0.5, 0.5, 0.5, 1.0)
    return rgba


def scene(
    best_psi: np.ndarray, population: np.ndarray, fitness: np.ndarray, predicted_psi: np.ndarray | None = None
) -> Scene:
    pop = np.asarray(population, float).reshape(-1, 6)
    return Scene(
        balls=balls_in_camera(best_psi),
        population=pop[:, :3].copy(),
        population_rgba=fitness_rgba(fitness),
        elite=np.asarray(best_psi, float)[:3].copy(),
        prediction=None if predicted_psi is None else balls_in_camera(predicted_psi),
    )


def recogniser_scene(recogniser: Recogniser, est: Estimate) -> Scene:
    """The scene of ``recogniser``'s last ``step``, whose estimate is ``est``: the model at the estimate, the
    population that step evaluated coloured by its fitness, and the MFF prediction the step used."""
    return scene(est.psi, recogniser.ga.population, recogniser.ga.fitness, est.mff_prediction)
