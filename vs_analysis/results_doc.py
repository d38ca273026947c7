"""The results documents, assembled and written: docs/RESULTS.md (and README's results table) from
docs/results/results.json, and docs/DEVIATIONS.md from benchmarks/results/deviations.json. Every number in them
is a value of those files.

``vs-run --reproduce`` writes the runs' figures into results.json; :func:`complete` adds, by code, the paper's
numbers, the statistics over the seeds of every condition (:mod:`vs_analysis.runs`), the claims and their
verdicts (:mod:`vs_analysis.claims`), the commits and the thresholds. :func:`render` then writes the tables
(:mod:`vs_analysis.tables`) and fills the hand-written discussion (docs/RESULTS.template.md) whose numbers are
placeholders (:mod:`vs_analysis.template`). tests/unit/test_results_doc.py checks that RESULTS.md is what this
module builds from results.json, that it states no number results.json does not contain, and that README's
results table is RESULTS.md's. No rclpy (matplotlib only in :mod:`vs_analysis.results_plots`).

A subset of the reproduction (``vs-run --reproduce --only e2``) renders too: a placeholder naming a preset,
experiment or variant these results do not have reads "n/a" (``SHAPE``: the names complete() gives); any other
unknown name is an error.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .claims import (
    CLAIM_IDS,
    FLAT_FBAR,
    FLAT_X_RATIO,
    GA_FAILS_INVALID_PCT,
    MIN_BAND_EXITS,
    MIN_EPS,
    MIN_FBAR,
    MIN_LAG_S,
    MIN_MM,
    MIN_OSCILLATION_S,
    MIN_SETTLING_S,
    NOT_APPLICABLE,
    STILL_FBAR,
    claims,
    errors_vs_paper,
    paper_claims,
)
from .metrics import ORIENTATION_BAND, POSITION_BAND_M
from .paths import DEVIATIONS_JSON, DEVIATIONS_MD, DEVIATIONS_TEMPLATE, README, RESULTS_JSON, RESULTS_MD, TEMPLATE
from .prose import PRESET_TEXT
from .runs import (
    COLUMNS,
    EXPERIMENT_KEYS,
    VARIANT_TEXT,
    column_value,
    commits,
    normalise_run,
    paper_numbers,
    presets,
    summarise,
    timing_estimate,
)
from .statistics import ALPHA, stat
from .tables import (
    BLOCK,
    MIN_SEEDS,
    claims_table,
    deviations_e1_rows,
    deviations_kv_rows,
    deviations_kv_still_rows,
    e1_table,
    e2_table,
    e3_table,
    header,
    plots_section,
    runs_table,
    summary_block,
)
from .template import Shape, extract_block, fill, render_template, replace_block

#: the settling band of vs_analysis.metrics, as the document prints it
SETTLING_BAND = {"position_mm": round(POSITION_BAND_M * 1000, 6), "eps": ORIENTATION_BAND}

_PRESETS = set(PRESET_TEXT) | {"paper", "suite"}
#: section -> the names each later part of a path into it may have (the shape complete() gives them)
SHAPE: Shape = {
    "summary": [
        _PRESETS,
        set(EXPERIMENT_KEYS),
        set(VARIANT_TEXT),
        set(COLUMNS) | {"seeds", "runs", "dirty", "commits", "duration_s"},
        {"n", "missing", "mean", "std", "ci95", "values"},
    ],
    "claims": [
        _PRESETS,
        set(CLAIM_IDS),
        {"claim", "verdict", "figure", "metric", "threshold", "min_effect", "plot", "cause", "evidence"},
    ],
    "claims_count": [_PRESETS, {"holds", "of"}],
    "preset_text": [_PRESETS],
    "errors_vs_paper": [_PRESETS],
}


def complete(results: dict[str, Any]) -> dict[str, Any]:
    """results.json with the derived sections (paper, summary, claims, commits) recomputed from its runs."""
    runs = [normalise_run(r) for r in results["runs"]]
    out = dict(results)
    out.setdefault("jobs", 1)  # session-1 results ran one run at a time
    out["paper"] = paper_numbers()
    out["summary"] = summarise(runs)
    out["claims"] = claims(out["summary"], results.get("preset_experiments"))
    out["paper_claims"] = paper_claims(out["paper"])
    out["commits"] = commits(runs)
    out["preset_text"] = {p: PRESET_TEXT.get(p, p) for p in out["summary"]}
    out["thresholds"] = {
        "alpha": ALPHA,
        "min_effect": {
            "settling_s": MIN_SETTLING_S,
            "band_exits": MIN_BAND_EXITS,
            "oscillation_s": MIN_OSCILLATION_S,
            "fbar": MIN_FBAR,
            "position_mm": MIN_MM,
            "eps": MIN_EPS,
            "lag_s": MIN_LAG_S,
        },
        "flat_fbar": FLAT_FBAR,
        "flat_x_ratio": FLAT_X_RATIO,
        "still_fbar": STILL_FBAR,
        "ga_fails_invalid_pct": GA_FAILS_INVALID_PCT,
        "min_seeds": MIN_SEEDS,
        "settling_band": SETTLING_BAND,
    }
    out["claims_count"] = {
        p: {
            "holds": sum(c["verdict"].startswith("holds") for c in cl.values()),
            "of": sum(c["verdict"] != NOT_APPLICABLE for c in cl.values()),
        }
        for p, cl in out["claims"].items()
    }
    out["timing_estimate"] = timing_estimate(runs, results.get("plan_full"), int(out["jobs"]))
    out["timing_by_experiment"] = {
        k: stat([column_value(r["figures"], "wall_s") for r in runs if r["key"] == k], 0)
        for k in EXPERIMENT_KEYS
        if any(r["key"] == k for r in runs)
    }
    return out


def render(results: dict[str, Any], template: str | None = None, source: Path = RESULTS_JSON) -> str:
    """RESULTS.md's text from ``results`` (read from ``source``, which the header names)."""
    lines = header(results, source)
    lines += ["## Summary", "", *summary_block(results), ""]
    lines += claims_table(results) + e1_table(results) + e2_table(results) + e3_table(results)
    lines += plots_section()
    if template is None and TEMPLATE.exists():
        template = TEMPLATE.read_text()
    if template:
        values = results | {"errors_vs_paper": errors_vs_paper(results)}
        lines += [render_template(template, values, presets(results["summary"]), SHAPE).rstrip(), ""]
    lines += runs_table(results)
    lines += [
        "## Deviations from the paper",
        "",
        "Listed once, with their measured justification, in [DEVIATIONS.md](DEVIATIONS.md).",
    ]
    return "\n".join(lines) + "\n"


def build(results_path: Path = RESULTS_JSON, doc: Path = RESULTS_MD, readme: Path | None = README) -> dict[str, Any]:
    """Complete results.json (derived sections), write RESULTS.md and README's results block; returns it."""
    results = complete(json.loads(results_path.read_text()))
    results_path.write_text(json.dumps(results, indent=1, ensure_ascii=False, default=float) + "\n")
    text = render(results, source=results_path)
    doc.write_text(text)
    if readme is not None and readme.exists():
        readme.write_text(replace_block(readme.read_text(), extract_block(text, BLOCK), BLOCK))
    return results


def write_deviations(
    src: Path = DEVIATIONS_JSON, template: Path = DEVIATIONS_TEMPLATE, out: Path = DEVIATIONS_MD
) -> Path:
    """DEVIATIONS.md from deviations.json and its template (``{{f.…}}``: the figures, ``{{e1_table}}``)."""
    doc = json.loads(src.read_text())
    values = {"f": doc["figures"], "provenance": doc["provenance"]}
    tables = {
        "e1_table": "\n".join(deviations_e1_rows(doc["figures"])),
        "kv_table": "\n".join(deviations_kv_rows(doc["figures"])),
        "kv_still_table": "\n".join(deviations_kv_still_rows(doc["figures"])),
    }
    body = fill(template.read_text(), values | tables)
    out.write_text(body)
    return out
