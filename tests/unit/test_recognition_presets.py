"""vs_recognition.presets: ga_preset 'paper' is the plain 1-Step GA -- nothing but the scalar fitness of each
individual reaches it (no coarse guide, no pivot/ray mutation, no hinge sweep, no re-seeding); 'suite' is the
suite's GA unchanged."""

import numpy as np
import pytest

from vs_interfaces.camera import Pinhole, StereoRig
from vs_recognition import presets
from vs_recognition.fitness import Fitness, FitnessConfig
from vs_recognition.ga import GAConfig, OneStepGA
from vs_recognition.recogniser import Recogniser
from vs_recognition.settings import build


def test_suite_is_the_default_and_unchanged():
    s = build({})
    assert s.ga_preset == "suite" and s.ga == GAConfig() and s.fitness == FitnessConfig()
    assert sorted(presets.uses_image_extras(s.ga, s.fitness)) == sorted(presets.PAPER_OFF)


def test_paper_turns_every_extra_off_and_keeps_the_plain_operators():
    s = build({"ga_preset": "paper", "seed": 3, "population": 60})
    assert presets.uses_image_extras(s.ga, s.fitness) == []
    assert (s.ga.pivot_rate, s.ga.ray_rate, s.ga.hinge_sweep, s.ga.reseed_fraction, s.ga.restart_patience) == (
        0.0,
        0.0,
        0,
        0.0,
        0,
    )
    assert s.fitness.guide_weight == 0.0
    g = GAConfig()  # selection, crossover, mutation, elitism as in the suite
    assert (s.ga.elite, s.ga.tournament, s.ga.crossover_rate, s.ga.mutation_rate) == (
        g.elite,
        g.tournament,
        g.crossover_rate,
        g.mutation_rate,
    )
    assert s.ga.seed == 3 and s.ga.population == 60


@pytest.mark.parametrize(
    "values,text",
    [
        ({"ga_preset": "plain"}, "ga_preset"),
        ({"ga_preset": "paper", "pivot_rate": 0.3}, "pivot_rate"),
        ({"ga_preset": "paper", "guide_weight": 1.0}, "guide_weight"),
        ({"ga_preset": "paper", "hinge_sweep": 4}, "hinge_sweep"),
    ],
)
def test_unknown_preset_or_a_contradicting_extra_is_refused(values, text):
    with pytest.raises(ValueError, match=text):
        build(values)


def _forbid(monkeypatch, cls, name):
    def boom(*a, **k):
        raise AssertionError(f"ga_preset paper called {cls.__name__}.{name}")

    monkeypatch.setattr(cls, name, boom)


def test_paper_recogniser_reads_the_images_only_through_the_fitness(monkeypatch):
    """A lost target (blank images, F = 0 for 40 frames) would make the suite re-seed and its guide read
    the images every frame; the paper preset calls none of the extras."""
    for cls, name in (
        (Fitness, "guide_maps"),
        (Fitness, "guide"),
        (OneStepGA, "pivot_rotate"),
        (OneStepGA, "ray_slide"),
        (OneStepGA, "turn"),
    ):
        _forbid(monkeypatch, cls, name)
    rig = StereoRig(Pinhole.from_hfov(320, 240, 38.0), 0.15)
    ga, fit = presets.configs("paper", seed=1, population=40)
    rec = Recogniser(rig, ga, fit)
    cam = rig.camera
    blank = np.full((cam.height, cam.width, 3), 255, np.uint8)
    seen = []
    for _ in range(40):
        e = rec.step(blank, blank)
        seen.append((e.reseeded, rec.ga.ball_match is None, np.array_equal(rec.ga.selection, rec.ga.fitness)))
    assert all(r == (0, True, True) for r in seen)
    # and the same images do make the suite use its extras (the test above can fail)
    rec = Recogniser(rig, GAConfig(seed=1, population=40, reseed_patience_start=3), FitnessConfig())
    monkeypatch.undo()
    reseeded = [rec.step(blank, blank).reseeded for _ in range(10)]
    assert max(reseeded) > 0


def test_paper_ga_depends_on_nothing_but_the_fitness():
    """Two paper GAs with the same seed, one also handed per-ball matches and a different selection score,
    stay identical: the GA ranks, recombines and mutates on F alone."""
    cfg, _ = presets.configs("paper", seed=5, population=30)
    a, b = OneStepGA(cfg), OneStepGA(cfg)
    rng = np.random.default_rng(0)
    for _ in range(15):
        a.next_generation()
        b.next_generation()
        f = rng.random(30)
        a.set_fitness(f)
        b.set_fitness(f, None, rng.random((30, 3)))
        assert np.array_equal(a.population, b.population)
