"""The 1-Step GA: a persistent, real-coded population that evolves exactly one generation per stereo
frame pair (paper Sec. 2 and its refs [3], [11]), vectorised with numpy (no rclpy, no loop over
individuals).

Genes: ψ = [x, y, z, ε1, ε2, ε3] (metres, quaternion vector part), kept inside the search box
[``box_min``, ``box_max``] and ε inside the unit ball (|ε| <= 0.999, so η = sqrt(1 - |ε|²) >= 0 is real).

One generation (``OneStepGA.next_generation``, called once per frame *before* the frame is evaluated,
so the population held between frames is always the evaluated one):

* **elitism**: the ``elite`` best individuals are copied unchanged (they are re-evaluated on the new
  frame like everybody else: the image has changed, old fitness values are not reused);
* **selection**: tournaments of ``tournament`` individuals drawn with replacement, the fitter wins;
* **crossover**: with probability ``crossover_rate`` a child is a BLX-α blend of two winners,
  gene-wise c = p1 + u (p2 - p1), u ~ U(-α, 1 + α); otherwise a copy of the first winner;
* **mutation**: with probability ``mutation_rate`` a child gets Gaussian noise on each gene with
  probability ``gene_mutation_rate`` (at least one gene), with a step size drawn per child
  log-uniformly between ``sigma_min`` and ``sigma_max`` (fractions of the box width). The log-uniform
  mixture gives, in every generation, both large exploratory jumps and sub-millimetre refinements,
  without an adaptation state that a lost target would first have to unlearn;
* **pivot mutation**: a fraction ``pivot_rate`` of the mutated children is instead turned about one of
  the model's balls -- about the line to another ball (a hinge) or a random axis -- by an angle drawn
  like the Gaussian steps (scale ``pivot_angle`` rad at ``sigma_max``); see ``pivot_rotate``;
* **ray mutation**: a fraction ``ray_rate`` slides the position along the ray from one of the optical
  centres (``ray_origins``), by a relative step drawn like the others (scale ``ray_scale``): the model
  keeps its place in that camera's image and moves along the epipolar line in the other one -- the
  repair for a model that matches one image at the wrong depth;
* **hinge sweep**: when the best individual matches two balls (their terms, mean over both images, above
  ``hinge_match[1]``) but not the third (below ``hinge_match[0]``), ``hinge_sweep`` children are the best
  turned about the line through its two matched balls at angles spread evenly over the whole circle: a
  one-frame line search along the only degree of freedom the two matches leave (``turn``). This is the
  one place where the GA reads more than the scalar fitness (``set_fitness(..., ball_match)``);
* **re-seeding**: when the best fitness has stayed below ``reseed_threshold`` for ``reseed_patience``
  consecutive frames, a fraction ``reseed_fraction`` of the non-elite children is replaced by uniform
  samples over the whole search box (immigrants), every frame until the target is found again. Until the
  best fitness has reached ``reseed_threshold`` once (a fresh population, which is random already), the
  patience is ``reseed_patience_start`` (default: the same 3 frames). Measured: a fresh suite GA on still E1
  pairs acquired faster and stalled less often without immigrants (benchmarks/results/bench_fresh_ga_reseed.json)
  and with ``reseed_patience_start`` 90 (bench_fresh_ga_reseed_start.json; 12 seeds x 3 poses of the unit
  test: more within 60 frames), but with 90 the still-target and moving-hand starts of
  tests/graph/test_recognition_sim.py (one seed each) no longer converged in time: not the default until a
  wider benchmark decides;
* **restart of a stalled start**: while the best fitness has never reached ``reseed_threshold`` (a fresh
  population, e.g. a respawned node's), a best fitness that has not risen by ``RESTART_MIN_GAIN`` for
  ``restart_patience`` frames starts the population afresh (uniform over the box, the same RNG stream). A fresh
  GA stalls in a few percent of starts (benchmarks/results/bench_fresh_ga.json), and immigrants rarely free it;
  a new start succeeds as often as the first. Runs that keep improving never restart and stay identical bit for
  bit. Never after the first find: a lost target is better searched from the population that had it.

Tournaments and elitism rank by the *selection* score (the fitness F plus the coarse guide, see
``fitness``); the reported best individual is the one with the highest F, and it always survives.

Between frames the caller may move the population (motion feed-forward, ``mff.shift``); ``constrain``
puts it back into the box and the unit ball.

Defaults (``GAConfig``) and why: population 100, elite 5, tournament 4, crossover 0.7 (BLX-0.3),
mutation 0.9 (genes 0.5, steps 2e-4 ... 0.2 of the box width), pivot 0.5 (0.6 rad), ray 0.15 (0.2),
hinge sweep 16 children, re-seeding below F = 0.5 for 3 frames (half of the children). Tuned on vs_sim
renders of poses over the working range from random starts (share converged within 60 frames):
tournaments of 3 and a crossover rate of 0.4 converged clearly worse (15 and 17 of 24 against 21); the
ray mutation took 48 poses x 3 seeds from about 85 % to 98 %; the remaining failures were two-ball
matches with the third ball 30-50° round its hinge, which the hinge sweep removes (the benchmark's 24
poses: 21/24 -> 24/24 within 60 frames). Figures: ``benchmarks/bench_recognition.py``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from vs_interfaces.params import from_spec, spec_config

from .model import M_P_BALLS, cross, eta_of, project_to_unit_ball, rotate
from .params import DEFAULT_BOX_MAX, DEFAULT_BOX_MIN, SPECS  # noqa: F401 (the box: re-exported)


@dataclass(frozen=True)
@spec_config(SPECS)
class GAConfig:
    """Defaults and ranges: ``params.SPECS`` (checked on construction); ``validate()`` adds the checks that
    involve several fields."""

    population: int = from_spec()
    box_min: tuple[float, ...] = from_spec()
    box_max: tuple[float, ...] = from_spec()
    initial_population: str = from_spec()
    start_c_psi_m: tuple[float, ...] = from_spec()
    start_half_width: tuple[float, ...] = from_spec()
    elite: int = from_spec()
    tournament: int = from_spec()
    crossover_rate: float = from_spec()
    blx_alpha: float = from_spec()
    mutation_rate: float = from_spec()
    gene_mutation_rate: float = from_spec()
    sigma_max: float = from_spec()
    sigma_min: float = from_spec()
    pivot_rate: float = from_spec()
    pivot_angle: float = from_spec()
    ray_rate: float = from_spec()
    ray_scale: float = from_spec()
    hinge_sweep: int = from_spec()
    hinge_match: tuple[float, float] = from_spec()
    reseed_threshold: float = from_spec()
    reseed_patience: int = from_spec()
    reseed_patience_start: int = from_spec()
    reseed_fraction: float = from_spec()
    restart_patience: int = from_spec()
    seed: int = from_spec()

    def validate(self) -> GAConfig:
        """The checks that involve several fields (each field's own range: ``params.SPECS``, checked on
        construction). Each message starts with the first parameter's name."""
        lo, hi = np.asarray(self.box_min, float), np.asarray(self.box_max, float)
        if not np.all(hi > lo):
            raise ValueError(f"box_max must be above box_min in each element, got {lo.tolist()} .. {hi.tolist()}")
        if self.initial_population == "start":
            start = np.asarray(self.start_c_psi_m, float)
            if start.shape != (6,):
                raise ValueError(
                    f"start_c_psi_m must be the stated start pose (6 values) for initial_population start, "
                    f"got {start.tolist()}"
                )
            if np.any(start < lo) or np.any(start > hi):
                raise ValueError(f"start_c_psi_m {start.tolist()} lies outside the search box")
        if not self.elite < self.population:
            raise ValueError(f"elite must be in [0, population), got {self.elite}")
        if not self.tournament <= self.population:
            raise ValueError(f"tournament must be in [1, population], got {self.tournament}")
        if not self.sigma_min <= self.sigma_max:
            raise ValueError(f"sigma_min must be at most sigma_max, got {self.sigma_min}, {self.sigma_max}")
        if not self.ray_rate <= 1.0 - self.pivot_rate:
            raise ValueError(f"ray_rate must be in [0, 1 - pivot_rate], got {self.ray_rate}")
        if not self.hinge_sweep <= self.population - self.elite:
            raise ValueError(f"hinge_sweep must be in [0, population - elite], got {self.hinge_sweep}")
        return self


#: the rise of the best fitness that counts as progress for ``restart_patience``
RESTART_MIN_GAIN = 0.02


@dataclass
class GenerationInfo:
    """What one generation did (for the estimate and for tests)."""

    generation: int
    restarted: bool = False  #: a stalled start was begun afresh (a random population) in this generation
    reseeded: int = 0  #: immigrants injected into this generation
    hinge_sweep: int = 0  #: children that sweep the best's hinge (two balls matched, one lost)
    low_streak: int = 0  #: consecutive frames (before this one) whose best fitness was below threshold


class OneStepGA:
    """The persistent population. ``population`` (N, 6), ``fitness`` (N,) and ``selection`` (N,) always
    belong together; both are NaN for individuals that have not been evaluated yet.

    ``fitness`` is the model-matching fitness F (reported, thresholds, the best individual);
    ``selection`` is what tournaments and elitism rank by (F plus a coarse guide, see ``fitness``)."""

    def __init__(
        self, config: GAConfig = GAConfig(), pivots: np.ndarray = M_P_BALLS, ray_origins: np.ndarray | None = None
    ):
        self.config = config.validate()
        self.pivots = np.asarray(pivots, float)  # model points in Σ_M the pivot mutation turns about
        # points in Σ_C the ray mutation slides the position away from / towards (the optical centres)
        self.ray_origins = np.zeros((1, 3)) if ray_origins is None else np.asarray(ray_origins, float).reshape(-1, 3)
        self.lo = np.asarray(config.box_min, float)
        self.hi = np.asarray(config.box_max, float)
        self.width = self.hi - self.lo
        self.rng = np.random.default_rng(config.seed)
        self.generation = 0
        self.low_streak = 0
        self.found = False  #: the best fitness has reached reseed_threshold since the population was random
        self._plateau_best = -np.inf  # best fitness at the last rise by RESTART_MIN_GAIN (before the first find)
        self._plateau_frames = 0  # frames since that rise
        self.population = (
            self.start_individuals(config.population)
            if config.initial_population == "start"
            else self.random_individuals(config.population)
        )
        self.fitness = np.full(config.population, np.nan)
        self.selection = np.full(config.population, np.nan)
        self.ball_match: np.ndarray | None = None
        self._best = 0

    # --- helpers -----------------------------------------------------------------------------------------
    def random_individuals(self, n: int) -> np.ndarray:
        """n individuals uniform over the search box (ε then constrained to the unit ball)."""
        return self.constrain(self.lo + self.rng.random((n, 6)) * self.width)

    def start_individuals(self, n: int) -> np.ndarray:
        """n individuals uniform within start_half_width of the stated start pose (inside the search box)."""
        start, half = np.asarray(self.config.start_c_psi_m, float), np.asarray(self.config.start_half_width, float)
        lo, hi = np.maximum(start - half, self.lo), np.minimum(start + half, self.hi)
        return self.constrain(lo + self.rng.random((n, 6)) * (hi - lo))

    def constrain(self, psi: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.clip(psi, self.lo, self.hi)
        out[:, 3:] = project_to_unit_ball(out[:, 3:])
        return out

    @property
    def evaluated(self) -> bool:
        return bool(np.all(np.isfinite(self.fitness)))

    @property
    def best_index(self) -> int:
        """Index of the individual with the highest F (0 before any evaluation)."""
        return self._best

    @property
    def best(self) -> np.ndarray:
        best: np.ndarray = self.population[self._best].copy()
        return best

    @property
    def best_fitness(self) -> float:
        return float(self.fitness[self._best])

    # --- the generation ----------------------------------------------------------------------------------
    def next_generation(self) -> GenerationInfo:
        """Replace the population by the next generation (before the new frame is evaluated).

        The very first generation is the initial random population itself."""
        cfg, rng = self.config, self.rng
        info = GenerationInfo(generation=self.generation, low_streak=self.low_streak)
        if not self.found and cfg.restart_patience and self._plateau_frames >= cfg.restart_patience:
            self.reset()  # a start that stopped improving: begin afresh
            info.restarted = True
        if not self.evaluated:  # nothing to select from yet (start, or after reset)
            self.generation += 1
            return info
        n, fit = cfg.population, self.selection
        order = np.argsort(-fit, kind="stable")
        keep = order[: cfg.elite].copy()
        if cfg.elite and self.best_index not in keep:
            keep[-1] = self.best_index  # the reported best always survives
        elite = self.population[keep]
        n_child = n - cfg.elite

        # selection: tournaments (with replacement) for two parents per child
        contenders = rng.integers(0, n, size=(2 * n_child, cfg.tournament))
        winners = contenders[np.arange(2 * n_child), np.argmax(fit[contenders], axis=1)]
        p1, p2 = self.population[winners[:n_child]], self.population[winners[n_child:]]

        # crossover: BLX-alpha blend, gene-wise
        u = rng.uniform(-cfg.blx_alpha, 1.0 + cfg.blx_alpha, size=(n_child, 6))
        cross = rng.random(n_child) < cfg.crossover_rate
        children = np.where(cross[:, None], p1 + u * (p2 - p1), p1)

        # mutation: per-child log-uniform step size, per-gene mask (at least one gene)
        mutate = rng.random(n_child) < cfg.mutation_rate
        genes = rng.random((n_child, 6)) < cfg.gene_mutation_rate
        genes[np.arange(n_child), rng.integers(0, 6, n_child)] = True
        sigma = cfg.sigma_max * (cfg.sigma_min / cfg.sigma_max) ** rng.random(n_child)
        noise = rng.standard_normal((n_child, 6)) * (sigma[:, None] * self.width)
        kind = rng.random(n_child)
        pivot = mutate & (kind < cfg.pivot_rate)
        ray = mutate & (kind >= cfg.pivot_rate) & (kind < cfg.pivot_rate + cfg.ray_rate)
        gauss = mutate & ~pivot & ~ray
        children = children + np.where(gauss[:, None] & genes, noise, 0.0)
        if np.any(pivot):
            k = int(pivot.sum())
            angle = rng.standard_normal(k) * (cfg.pivot_angle * sigma[pivot] / cfg.sigma_max)
            children[pivot] = self.pivot_rotate(children[pivot], angle)
        if np.any(ray):
            children[ray] = self.ray_slide(children[ray], sigma[ray])

        # hinge sweep: the best matches two balls but not the third
        pair = self._hinge_pair()
        if pair is not None and cfg.hinge_sweep:
            k = cfg.hinge_sweep
            angles = np.linspace(-np.pi, np.pi, k + 2)[1:-1]  # the whole circle, 0 excluded
            best = np.repeat(self.population[self._best][None], k, axis=0)
            children[:k] = self.turn(best, np.full(k, pair[0]), np.full(k, pair[1]), angles)
            info.hinge_sweep = k

        # re-seeding while the target is lost (a population not yet converged once: the longer patience)
        if self.low_streak >= (cfg.reseed_patience if self.found else cfg.reseed_patience_start):
            k = int(round(cfg.reseed_fraction * n_child))
            if k:
                children[n_child - k :] = self.lo + rng.random((k, 6)) * self.width
                info.reseeded = k

        self.population = self.constrain(np.concatenate([elite, children]))
        self.fitness = np.full(n, np.nan)
        self.selection = np.full(n, np.nan)
        self.ball_match = None
        self._best = 0
        self.generation += 1
        return info

    def ray_slide(self, psi: np.ndarray, sigma: np.ndarray) -> np.ndarray:
        """Slide each pose's position (n, 6) along the ray from a random optical centre by a relative step
        drawn like the Gaussian steps (scale ``ray_scale`` at ``sigma_max``; never closer than half way)."""
        cfg, rng, k = self.config, self.rng, psi.shape[0]
        origin = self.ray_origins[rng.integers(0, len(self.ray_origins), k)]
        scale = 1.0 + np.maximum(rng.standard_normal(k) * (cfg.ray_scale * sigma / cfg.sigma_max), -0.5)
        out = psi.copy()
        out[:, :3] = origin + scale[:, None] * (psi[:, :3] - origin)
        return out

    def pivot_rotate(self, psi: np.ndarray, angle: np.ndarray) -> np.ndarray:
        """Turn each pose (n, 6) by ``angle`` (n,) [rad] about a random model point (a ball centre),
        about the line to another ball (a hinge) or about a random axis, half and half.

        A partial match -- two balls on their image, the third off -- is the typical local optimum of
        model matching; turning about the line through the two matched balls moves only the third one,
        a move that independent gene mutations almost never make."""
        rng, n, m = self.rng, int(psi.shape[0]), int(self.pivots.shape[0])
        a = rng.integers(0, m, n)
        b = (a + rng.integers(1, m, n)) % m  # another ball
        random_axis = np.where((rng.random(n) < 0.5)[:, None], np.nan, rng.standard_normal((n, 3)))
        return self.turn(psi, a, b, angle, random_axis)

    def turn(
        self, psi: np.ndarray, a: np.ndarray, b: np.ndarray, angle: np.ndarray, axis: np.ndarray | None = None
    ) -> np.ndarray:
        """Turn each pose (n, 6) by ``angle`` [rad] about model point ``a`` (indices into ``pivots``), about
        the line to model point ``b`` -- or about ``axis`` (n, 3, in Σ_C) where that is given (not NaN)."""
        r, eps = psi[:, :3], psi[:, 3:6]
        c_pivot = r + rotate(eps, self.pivots[a])
        hinge = rotate(eps, self.pivots[b] - self.pivots[a])
        if axis is not None:
            hinge = np.where(np.isnan(axis), hinge, axis)
        hinge = hinge / np.sqrt(np.maximum(np.einsum("ni,ni->n", hinge, hinge), 1e-24))[:, None]
        d_eta, d_eps = np.cos(0.5 * angle), np.sin(0.5 * angle)[:, None] * hinge  # δq
        eta = eta_of(eps)
        new_eta = d_eta * eta - np.einsum("ni,ni->n", d_eps, eps)  # δq ⊗ q: the turn in Σ_C
        new_eps = d_eta[:, None] * eps + eta[:, None] * d_eps + cross(d_eps, eps)
        new_eps *= np.where(new_eta < 0.0, -1.0, 1.0)[:, None]  # the same rotation with η >= 0
        new_r = c_pivot - rotate(new_eps, self.pivots[a])  # the pivot stays where it was
        return np.concatenate([new_r, new_eps], axis=1)

    def _hinge_pair(self) -> tuple[int, int] | None:
        """The two matched balls (a, b) when the best individual matches all balls but one, else None."""
        if self.ball_match is None or self.pivots.shape[0] != 3:
            return None
        m = self.ball_match[self._best]
        lost, matched = self.config.hinge_match
        k = int(np.argmin(m))
        others = [j for j in range(3) if j != k]
        if m[k] < lost and all(m[j] > matched for j in others):
            return others[0], others[1]
        return None

    def shift(self, delta_fn: Callable[[np.ndarray], np.ndarray]) -> None:
        """Move every individual, ψ_i <- delta_fn(ψ) (e.g. MFF), then constrain."""
        self.population = self.constrain(np.asarray(delta_fn(self.population), float))

    def set_fitness(
        self, fitness: np.ndarray, selection: np.ndarray | None = None, ball_match: np.ndarray | None = None
    ) -> None:
        """The evaluation of the current population on the current frame (``selection`` defaults to F;
        ``ball_match`` (N, n_pivots): how well each model ball matched, for the hinge sweep)."""
        f = np.asarray(fitness, float)
        sel = f if selection is None else np.asarray(selection, float)
        if f.shape != (self.config.population,) or sel.shape != f.shape:
            raise ValueError(
                f"fitness and selection must have shape ({self.config.population},), got {f.shape}, {sel.shape}"
            )
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(sel))):
            raise ValueError("fitness and selection must be finite")
        self.fitness, self.selection = f, sel
        self.ball_match = None if ball_match is None else np.asarray(ball_match, float)
        self._best = int(np.argmax(f))
        self.low_streak = self.low_streak + 1 if self.best_fitness < self.config.reseed_threshold else 0
        self.found = self.found or self.best_fitness >= self.config.reseed_threshold
        if self.best_fitness > self._plateau_best + RESTART_MIN_GAIN:
            self._plateau_best, self._plateau_frames = self.best_fitness, 0
        else:
            self._plateau_frames += 1

    def reset(self) -> None:
        """A fresh random population (same RNG stream, generation count kept)."""
        self.population = self.random_individuals(self.config.population)
        self.fitness = np.full(self.config.population, np.nan)
        self.selection = np.full(self.config.population, np.nan)
        self.ball_match = None
        self._best = 0
        self.low_streak = 0
        self.found = False
        self._plateau_best, self._plateau_frames = -np.inf, 0
