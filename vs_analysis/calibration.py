"""The rig model calibrated on one row of Table 3 and judged on the others (issue #30 item 2); pure, no rclpy.

A calibration sweep (``sweeps/rig_calibration.yaml``: E2, T = 60 s, without MFF, the paper preset on the paper rig,
a grid over the rig's free parameters) gives, per grid condition, F̄ and the six RMS errors over the seeds.
``fit`` scores each condition against the paper's row by ``loss``: the mean of the squared deviations, each in
units of its tolerance (F̄ ± ``FBAR_TOL``, an RMS ± ``RMS_TOL`` of the paper's), so a loss at most 1 is a
condition within its tolerances on average. The best condition's parameters then run the other rows and E1
(``prediction_sweeps``), and ``judge`` compares each predicted figure with the paper's.
"""

from __future__ import annotations

from typing import Any

from vs_interfaces import paper

from .runs import figure_at as figure
from .statistics import stat

#: Table 3's figures and where a run's figures hold them
FIGURES: dict[str, str] = {
    "fbar": "fitness_mean",
    "x": "hand_error.rms_whole.x",
    "y": "hand_error.rms_whole.y",
    "z": "hand_error.rms_whole.z",
    "eps1": "hand_error.rms_whole.eps1",
    "eps2": "hand_error.rms_whole.eps2",
    "eps3": "hand_error.rms_whole.eps3",
}
FBAR_TOL = 0.03  #: the goal on rows not fitted: F̄ within ± 0.03 of the paper's
RMS_TOL = 0.30  #: ... and each RMS within ± 30 % of the paper's
#: E1's figures against the paper's settling times (Sec. 4.3) and their tolerance
E1_FIGURES: dict[str, str] = {
    "settling_position_s": "settling.position_s",
    "settling_orientation_s": "settling.orientation_s",
}
#: the sweep key that sets E2's period (the servo's goal and the scenario's, one axis)
PERIOD_AXIS = "nodes.servo.params.sinusoid_period,goal.period"


def paper_row(period_s: float, mff: bool) -> dict[str, float]:
    """Table 3's row for period T and MFF on/off, by figure."""
    return dict(zip(FIGURES, paper.TABLE3[(int(period_s), bool(mff))], strict=True))


def tolerance(name: str, paper_value: float) -> float:
    return FBAR_TOL if name == "fbar" else RMS_TOL * abs(paper_value)


def conditions(doc: dict[str, Any], figures: dict[str, str] = FIGURES) -> dict[str, dict[str, Any]]:
    """A sweep.json's runs (the failed ones left out) per condition: its axes and each figure over the seeds."""
    by: dict[str, list[dict]] = {}
    for r in doc["runs"]:
        if not r.get("failure"):
            by.setdefault(r["condition"], []).append(r)
    return {
        c: {
            "axes": rs[0]["axes"],
            "seeds": sorted(r["seed"] for r in rs),
            **{name: stat([figure(r, path) for r in rs], 5) for name, path in figures.items()},
        }
        for c, rs in by.items()
    }


def loss(cond: dict[str, Any], row: dict[str, float]) -> float | None:
    """Mean squared deviation of a condition's means from the paper's row, each in units of its tolerance."""
    terms = []
    for name, p in row.items():
        m = cond[name]["mean"]
        if m is None:
            return None
        terms.append(((m - p) / tolerance(name, p)) ** 2)
    return sum(terms) / len(terms)


def fit(doc: dict[str, Any], period_s: float = 60.0, mff: bool = False) -> dict[str, Any]:
    """Every calibration condition's loss against the paper's row (T, MFF); the best one's axes are the fit."""
    row = paper_row(period_s, mff)
    conds = conditions(doc)
    for c in conds.values():
        c["loss"] = loss(c, row)
    scored = [c for c in conds.values() if c["loss"] is not None]
    if not scored:
        raise ValueError("no calibration condition has every figure: nothing to fit")
    best = min(scored, key=lambda c: c["loss"])
    fitted = {k: v for k, v in best["axes"].items() if k not in ("preset", "mff", "feedforward")}
    return {"row": {"period_s": period_s, "mff": mff, "paper": row}, "conditions": conds, "fitted": fitted,
            "loss": best["loss"]}  # fmt: skip


def _mff_on(value: Any) -> bool:
    return str(value) not in ("off", "False", "false", "none")


def judge(e2_doc: dict[str, Any], fitted_row: tuple[float, bool], e1_doc: dict[str, Any] | None = None) -> dict:
    """Each predicted row of Table 3 (and E1's settling) against the paper's: ours (mean ± std, CI), the paper's,
    the tolerance and whether it is met; the fitted row is marked, not judged."""
    rows = []
    for c in conditions(e2_doc).values():
        period, mff = float(c["axes"][PERIOD_AXIS]), _mff_on(c["axes"]["mff"])
        ref = paper_row(period, mff)
        fitted = (period, mff) == (float(fitted_row[0]), bool(fitted_row[1]))
        cells = {}
        for name, p in ref.items():
            m = c[name]["mean"]
            within = None if m is None else abs(m - p) <= tolerance(name, p)
            cells[name] = {"ours": c[name], "paper": p, "tolerance": tolerance(name, p), "within": within}
        rows.append({"experiment": "e2", "period_s": period, "mff": mff, "fitted": fitted, "seeds": c["seeds"],
                     "figures": cells, "all_within": all(v["within"] for v in cells.values())})  # fmt: skip
    rows.sort(key=lambda r: (-r["period_s"], r["mff"]))
    if e1_doc is not None:
        s = paper.E1_SETTLING_S
        for c in conditions(e1_doc, E1_FIGURES).values():
            mff = _mff_on(c["axes"]["mff"])
            ref = {"settling_position_s": s["mff_position"] if mff else s["no_mff"],
                   "settling_orientation_s": s["mff_orientation"] if mff else s["no_mff"]}  # fmt: skip
            cells = {}
            for name, p in ref.items():
                m = c[name]["mean"]
                within = None if m is None else abs(m - p) <= RMS_TOL * p
                cells[name] = {"ours": c[name], "paper": p, "tolerance": RMS_TOL * p, "within": within}
            rows.append({"experiment": "e1", "mff": mff, "fitted": False, "seeds": c["seeds"], "figures": cells,
                         "all_within": all(v["within"] for v in cells.values())})  # fmt: skip
    predicted = [r for r in rows if not r["fitted"]]
    return {
        "rows": rows,
        "predicted_rows": len(predicted),
        "predicted_within": sum(bool(r["all_within"]) for r in predicted),
        "fbar_tol": FBAR_TOL,
        "rms_tol": RMS_TOL,
    }
