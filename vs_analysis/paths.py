"""Where the results documents, their templates and their sources are in the repository."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs"
RESULTS_JSON = DOCS / "results" / "results.json"
RESULTS_MD = DOCS / "RESULTS.md"
TEMPLATE = DOCS / "RESULTS.template.md"
#: the sentences the code places (vs_analysis.prose)
PROSE = DOCS / "RESULTS.prose.toml"
DEVIATIONS_MD = DOCS / "DEVIATIONS.md"
DEVIATIONS_TEMPLATE = DOCS / "DEVIATIONS.template.md"
DEVIATIONS_JSON = REPO / "benchmarks" / "results" / "deviations.json"
README = REPO / "README.md"
