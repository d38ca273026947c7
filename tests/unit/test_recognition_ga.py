"""vs_recognition.ga: the 1-Step GA's operators, constraints, elitism, determinism and re-seeding, on
plain numpy objectives (the image fitness is tested in test_recognition_fitness)."""

import numpy as np
import pytest

from vs_recognition.ga import GAConfig, OneStepGA
from vs_recognition.model import ball_centres

TARGET = np.array([0.05, -0.03, 1.1, 0.1, -0.05, 0.08])


def bump(psi, width=np.array([0.05, 0.05, 0.1, 0.1, 0.1, 0.1])):
    return np.exp(-0.5 * (((psi - TARGET) / width) ** 2).sum(axis=1))


def run(ga, objective, n):
    best = []
    for _ in range(n):
        ga.next_generation()
        ga.set_fitness(objective(ga.population))
        best.append(ga.best_fitness)
    return np.array(best)


def test_same_seed_same_run_and_different_seed_different_run():
    a, b, c = OneStepGA(GAConfig(seed=7)), OneStepGA(GAConfig(seed=7)), OneStepGA(GAConfig(seed=8))
    run(a, bump, 20), run(b, bump, 20), run(c, bump, 20)
    np.testing.assert_array_equal(a.population, b.population)
    assert not np.array_equal(a.population, c.population)


def test_elitism_never_loses_the_best_on_a_static_objective_and_converges():
    ga = OneStepGA(GAConfig(seed=1))
    best = run(ga, bump, 80)
    assert np.all(np.diff(best) >= -1e-12)  # the best survives every generation
    assert best[-1] > 0.99
    np.testing.assert_allclose(ga.best, TARGET, atol=0.01)


def test_population_stays_in_the_box_and_the_unit_ball():
    cfg = GAConfig(
        seed=2, box_min=(-0.1, -0.1, 0.6, -0.9, -0.9, -0.9), box_max=(0.1, 0.1, 1.6, 0.9, 0.9, 0.9), sigma_max=1.0
    )
    ga = OneStepGA(cfg)
    for _ in range(30):
        ga.next_generation()
        ga.shift(lambda psi: psi + np.array([0.05, 0.0, 0.0, 0.3, 0.3, 0.3]))  # pushes out of the box
        p = ga.population
        assert np.all(p >= ga.lo - 1e-12) and np.all(p <= ga.hi + 1e-12)
        assert np.all(np.linalg.norm(p[:, 3:], axis=1) <= 0.999 + 1e-12)
        ga.set_fitness(bump(p))


def test_one_generation_per_call_and_nothing_reused_from_the_old_frame():
    ga = OneStepGA(GAConfig(seed=3))
    info = ga.next_generation()
    assert info.generation == 0 and np.all(np.isnan(ga.fitness))  # the first generation: the random start
    ga.set_fitness(bump(ga.population))
    info = ga.next_generation()
    assert info.generation == 1 and ga.generation == 2
    assert np.all(np.isnan(ga.fitness))  # elites too are re-evaluated on the new frame
    with pytest.raises(ValueError, match="shape"):
        ga.set_fitness(np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        ga.set_fitness(np.full(ga.config.population, np.nan))


def test_reseeding_starts_after_patience_and_stops_when_found():
    cfg = GAConfig(seed=4, reseed_threshold=0.5, reseed_patience=3, reseed_patience_start=5, reseed_fraction=0.5)
    ga = OneStepGA(cfg)
    infos = []
    for _ in range(8):  # a fresh population that finds nothing: the start's patience (5 frames)
        infos.append(ga.next_generation())
        ga.set_fitness(np.zeros(cfg.population))
    assert [i.reseeded for i in infos] == [0, 0, 0, 0, 0, 48, 48, 48]
    ga.next_generation()
    ga.set_fitness(np.ones(cfg.population))  # found
    assert ga.found
    infos = []
    for _ in range(6):  # the target is lost: fitness 0 everywhere
        infos.append(ga.next_generation())
        ga.set_fitness(np.zeros(cfg.population))
    # once found: three frames below the threshold, then half of the 95 children of every generation
    assert [i.reseeded for i in infos] == [0, 0, 0, 48, 48, 48]
    ga.next_generation()
    ga.set_fitness(np.ones(cfg.population))  # found again
    assert ga.next_generation().reseeded == 0


def test_lost_target_is_found_again_by_reseeding():
    """The population is parked far from a target that then appears: re-seeding finds it."""
    ga = OneStepGA(
        GAConfig(seed=5, box_min=(-0.3, -0.3, 0.6, -0.3, -0.3, -0.3), box_max=(0.3, 0.3, 1.6, 0.3, 0.3, 0.3))
    )
    ga.population[:] = np.array([-0.3, -0.3, 1.6, -0.3, -0.3, -0.3])
    ga.found = True  # it had the target before (a population parked far away, not a fresh one)

    def narrow(psi):
        return bump(psi, np.array([0.02, 0.02, 0.05, 0.05, 0.05, 0.05]))

    best = run(ga, narrow, 150)
    assert best[-1] > 0.9


def test_pivot_mutation_keeps_the_pivot_ball_in_place():
    ga = OneStepGA(GAConfig(seed=6))
    psi = ga.random_individuals(200)
    out = ga.pivot_rotate(psi, np.full(len(psi), 0.4))
    moved = np.linalg.norm(ball_centres(out) - ball_centres(psi), axis=2)  # (n, 3 balls)
    fixed = (moved < 1e-9).sum(axis=1)
    assert np.all(fixed >= 1)  # the pivot never moves
    assert np.mean(fixed >= 2) > 0.3  # about half are hinges: two balls stay
    assert np.all(np.linalg.norm(out[:, 3:], axis=1) <= 1.0)  # still unit quaternions with η >= 0


@pytest.mark.parametrize(
    "bad,text",
    [
        ({"population": 1}, "population"),
        ({"elite": 100}, "elite"),
        ({"box_min": (0, 0, 0.1, 0, 0, 0)}, r"box_min\[2\] = 0.1 is outside \(0.2, 10.0\]"),
        ({"box_max": (1, 1, 1, 1, 1, 1)}, "box"),
        ({"sigma_min": 0.5}, "sigma"),
        ({"crossover_rate": 1.5}, "crossover_rate"),
        ({"initial_population": "start"}, "start_c_psi_m must be the stated start pose"),
        ({"initial_population": "start", "start_c_psi_m": (0, 0, 3.0, 0, 0, 0)}, "outside the search box"),
    ],
)
def test_invalid_configuration_is_refused(bad, text):
    with pytest.raises(ValueError, match=text):
        GAConfig(**bad).validate()


def test_ray_mutation_slides_along_the_ray_from_an_optical_centre():
    """With only ray mutations, every child's marker centre stays on the line through its parent's centre
    and one of the given origins (the optical centres): its image in that camera does not move."""
    origins = np.array([[-0.075, 0.0, 0.0], [0.075, 0.0, 0.0]])
    cfg = GAConfig(
        seed=9,
        pivot_rate=0.0,
        ray_rate=1.0,
        mutation_rate=1.0,
        crossover_rate=0.0,
        elite=0,
        tournament=1,
        box_min=(-5, -5, 0.3, -0.5, -0.5, -0.5),
        box_max=(5, 5, 9, 0.5, 0.5, 0.5),
    )
    ga = OneStepGA(cfg, ray_origins=origins)
    ga.population[:, :3] = np.random.default_rng(0).uniform([-0.2, -0.2, 0.8], [0.2, 0.2, 1.4], (cfg.population, 3))
    ga.set_fitness(np.ones(cfg.population))
    parents = ga.population.copy()
    ga.next_generation()
    children = ga.population
    assert not np.allclose(children[:, :3], 0) and np.all(children[:, 3:] == np.clip(children[:, 3:], -1, 1))
    # tournament of one: each child comes from some parent; it must lie on a ray from an origin through it
    for c in children:
        ok = False
        for p in parents:
            if not np.allclose(c[3:], p[3:]):
                continue
            for o in origins:
                a, b = c[:3] - o, p[:3] - o
                if np.linalg.norm(np.cross(a, b)) < 1e-9 * np.linalg.norm(a) * np.linalg.norm(b) + 1e-12:
                    ok = True
        assert ok


def test_hinge_sweep_turns_the_best_about_its_two_matched_balls_all_round():
    """When the best matches two balls and loses the third, some children turn it about the line through
    the two matched balls at angles spread over the whole circle; the two matched balls stay put."""
    ga = OneStepGA(
        GAConfig(
            seed=10, hinge_sweep=16, box_min=(-1, -1, 0.3, -0.99, -0.99, -0.99), box_max=(1, 1, 3, 0.99, 0.99, 0.99)
        )
    )  # an ε box that takes every turn
    ga.population[0] = np.array([0.0, 0.0, 1.0, 0.1, 0.0, 0.05])
    match = np.zeros((ga.config.population, 3))
    match[0] = [0.95, 0.9, 0.05]  # red and green matched, blue lost
    ga.set_fitness(np.r_[0.6, np.zeros(ga.config.population - 1)], ball_match=match)
    best = ga.population[0].copy()
    info = ga.next_generation()
    assert info.hinge_sweep == 16
    sweep = ga.population[ga.config.elite : ga.config.elite + 16]
    moved = np.linalg.norm(ball_centres(sweep) - ball_centres(best[None]), axis=2)
    assert np.all(moved[:, :2] < 1e-9) and np.all(moved[:, 2] > 1e-3)
    # the blue ball visits the whole circle: its positions span every direction around the hinge
    c = ball_centres(sweep)[:, 2]
    assert np.linalg.matrix_rank(c - c.mean(axis=0), tol=1e-3) == 2 and np.ptp(moved[:, 2]) > 0.2
    # no sweep when the best matches everything, or nothing
    for m in ([0.9, 0.9, 0.9], [0.1, 0.1, 0.1]):
        match[0] = m
        ga.set_fitness(np.r_[0.6, np.zeros(ga.config.population - 1)], ball_match=match)
        assert ga.next_generation().hinge_sweep == 0


def test_a_start_that_stops_improving_begins_afresh_but_a_found_target_never_does():
    cfg = GAConfig(seed=7, restart_patience=5, reseed_patience_start=1000, reseed_patience=1000)
    ga = OneStepGA(cfg)
    infos = []
    for _ in range(8):  # a fresh population on a flat, low fitness: no progress
        infos.append(ga.next_generation())
        ga.set_fitness(np.full(cfg.population, 0.2))
    # evaluated at generations 0..7; after the first value 5 frames without a rise -> the 7th generation restarts
    assert [i.restarted for i in infos] == [False] * 6 + [True, False]
    first = OneStepGA(cfg).population  # the same seed's first population
    assert not np.allclose(ga.population, first)  # a new draw from the same stream, not a replay
    # a rising fitness never restarts
    ga2 = OneStepGA(cfg)
    for k in range(12):
        assert not ga2.next_generation().restarted
        ga2.set_fitness(np.full(cfg.population, 0.1 + 0.03 * k))
    # once found (best >= reseed_threshold), a flat fitness no longer restarts it
    ga2.next_generation()
    ga2.set_fitness(np.full(cfg.population, 0.6))
    for _ in range(10):
        assert not ga2.next_generation().restarted
        ga2.set_fitness(np.full(cfg.population, 0.2))
    # and restart_patience 0 is off
    ga3 = OneStepGA(GAConfig(seed=7, restart_patience=0))
    for _ in range(10):
        assert not ga3.next_generation().restarted
        ga3.set_fitness(np.full(ga3.config.population, 0.2))


def test_a_stated_start_draws_the_first_population_round_it_and_later_immigrants_from_the_box():
    """initial_population start (vs-run --preset paper): the first population lies within start_half_width
    of start_c_psi_m; a restart still draws over the whole box (the marker may have moved since)."""
    half = np.array([0.05, 0.05, 0.08, 0.1, 0.1, 0.1])
    cfg = GAConfig(initial_population="start", start_c_psi_m=tuple(TARGET), start_half_width=tuple(half), seed=3)
    ga = OneStepGA(cfg)
    assert np.all(np.abs(ga.population - TARGET) <= half + 1e-12)
    assert np.all(np.ptp(ga.population, axis=0) > half)  # spread over the start box, not one point
    boxed = OneStepGA(GAConfig(seed=3))
    assert np.any(np.abs(boxed.population - TARGET) > half)  # the default: over the whole box
    ga.reset()
    assert np.any(np.abs(ga.population - TARGET) > 4 * half)
    # from the start box the plain GA converges on the bump at TARGET
    paper_like = dict(pivot_rate=0.0, ray_rate=0.0, hinge_sweep=0, reseed_fraction=0.0, restart_patience=0)
    near = OneStepGA(GAConfig(**paper_like, initial_population="start", start_c_psi_m=tuple(TARGET), seed=1))
    assert run(near, bump, 40)[-1] > 0.95
