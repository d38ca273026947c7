"""Experiment presets of ``vs-run --preset NAME``: one name sets the parameters of every node that together
make "the paper's method" or "the suite's method" (data only, no rclpy).

* ``suite`` -- the suite's GA (``ga_preset: suite``: coarse guide, pivot/ray mutations, hinge sweep,
  re-seeding), a servo that holds still on an invalid estimate (``on_invalid: hold``) and the same imperfect
  cameras as ``paper`` (vs-sim ``realistic: true``), so that the two presets differ only in the method. Its
  feed-forward modes are chosen per run (``--mff hand_target --feedforward goal_target``), not by the preset.
* ``paper`` -- the plain 1-Step GA of the paper (``ga_preset: paper``), a servo that uses every estimate the
  GA gives, valid or not (``on_invalid: use``), no goal/target feed-forward in the servo (the controller of
  Eq. 10-12 with the scenario's gains), and imperfect cameras (vs-sim ``realistic: true``).

* ``paper_start`` -- ``paper`` with the GA's first population drawn round the experiment's stated start pose
  (vs-recognition ``initial_population: start`` round the scenario's ``start_c_psi_m``, the paper's ᶜψ_M(0) of
  Sec. 4.3) instead of over the whole search box: every experiment of the paper starts from a stated pose, and
  the plain GA mostly acquires from a first population round the true pose, rarely from the whole box
  (benchmarks/results/bench_fresh_ga_start.json). Only scenarios that state a start pose (E1, E2) can run it.

A preset is applied to the loaded scenario before ``--set`` overrides, so ``--set`` still wins. MFF is not
part of a preset: it is the variable the experiments compare (``--mff on|off``).
"""

from __future__ import annotations

import copy
from typing import Any

#: preset -> executable -> parameters.
PRESETS: dict[str, dict[str, dict[str, Any]]] = {
    "suite": {
        "vs-recognition": {"ga_preset": "suite"},
        "vs-servo": {"on_invalid": "hold"},
        "vs-sim": {"realistic": True},
    },
    "paper": {
        "vs-recognition": {"ga_preset": "paper"},
        "vs-servo": {"on_invalid": "use", "feedforward": "none"},
        "vs-sim": {"realistic": True},
    },
}
#: paper_start: paper, with the GA's first population round the scenario's stated start pose
PRESETS["paper_start"] = {exe: dict(params) for exe, params in PRESETS["paper"].items()}
PRESETS["paper_start"]["vs-recognition"]["initial_population"] = "start"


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
