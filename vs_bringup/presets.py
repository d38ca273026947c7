"""Experiment presets of ``vs-run --preset NAME``: one name sets the parameters of every node that together
make "the paper's method" or "the suite's method" (data only, no rclpy).

* ``suite`` -- the suite's GA (``ga_preset: suite``: coarse guide, pivot/ray mutations, hinge sweep,
  re-seeding), a servo that holds still on an invalid estimate (``on_invalid: hold``) and the same imperfect
  cameras as ``paper`` (vs-sim ``realistic: true``), so that the two presets differ only in the method. Its
  feed-forward modes are chosen per run (``--mff hand_target --feedforward goal_target``), not by the preset.
* ``paper`` -- the paper's method as the paper states it: the plain 1-Step GA (``ga_preset: paper``) with its
  first population round the experiment's stated start pose (vs-recognition ``initial_population: start`` round
  the scenario's ``start_c_psi_m``: E1's and E2's ᶜψ_M(0) of Sec. 4.3, E3's derived from Eq. 15, 20 and 24 in
  docs/DEVIATIONS.md), a servo that holds the hand still until the GA's first valid estimate (``wait_for_valid``)
  and from then on uses every estimate the GA gives, valid or not (``on_invalid: use``), the PD
  controller of Eq. 10-11 (``k_vp``, ``k_vo`` = ``PAPER_K_V``, tuned once on E1: docs/DEVIATIONS.md) with no
  goal/target feed-forward, and imperfect cameras (vs-sim ``realistic: true``).
* ``paper_random_start`` -- ``paper`` with the GA's first population over the whole search box (the GA's
  default): an isolating experiment (acquisition from nowhere, which the paper never shows), not the paper.

A preset is applied to the loaded scenario before ``--set`` overrides, so ``--set`` still wins. MFF is not
part of a preset: it is the variable the experiments compare (``--mff on|off``).
"""

from __future__ import annotations

import copy
from typing import Any

#: K_V of Eq. 10-11 for the paper preset (k_vp = k_vo, dimensionless): chosen once, the most E1 runs settled
#: (sweeps/paper_kv.yaml) among the values that keep the still camera's marker in every run (paper_kv_still.yaml): both
#: in benchmarks/results/, the tables in docs/DEVIATIONS.md
PAPER_K_V = 0.1
#: preset -> executable -> parameters.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "suite": {
        "vs-recognition": {"ga_preset": "suite"},
        "vs-servo": {"on_invalid": "hold"},
        "vs-sim": {"realistic": True},
    },
    "paper": {
        "vs-recognition": {"ga_preset": "paper", "initial_population": "start"},
        "vs-servo": {
            "on_invalid": "use",
            "wait_for_valid": True,
            "feedforward": "none",
            "k_vp": PAPER_K_V,
            "k_vo": PAPER_K_V,
        },
        "vs-sim": {"realistic": True},
    },
}
#: paper_random_start: paper, with the GA's first population over the whole search box
PRESETS["paper_random_start"] = {exe: dict(params) for exe, params in PRESETS["paper"].items()}
PRESETS["paper_random_start"]["vs-recognition"]["initial_population"] = "box"


def names() -> list[str]:
    return sorted(PRESETS)


def apply(data: dict[str, Any], preset: str) -> dict[str, Any]:
    """``data`` (a loaded scenario mapping) with the preset's parameters set on every node of the matching
    executable. ``ValueError`` names an unknown preset."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r} (known: {', '.join(names())})")
    out = copy.deepcopy(data)
    nodes = out.get("nodes")
    if isinstance(nodes, dict):
        for spec in nodes.values():
            if isinstance(spec, dict) and spec.get("executable") in PRESETS[preset]:
                params = spec.get("params")
                if not isinstance(params, dict):
                    params = spec["params"] = {}
                params.update(PRESETS[preset][spec["executable"]])
    return out
