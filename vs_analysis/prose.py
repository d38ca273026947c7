"""The sentences the results documents take from docs/RESULTS.prose.toml: what each preset is, the cause of a
claim that does not hold (with the benchmark that isolated it), and the fresh-GA configurations the paper preset's
cause quotes. The code decides where each goes (:mod:`vs_analysis.claims`, :mod:`vs_analysis.tables`); the file
holds the words. In the file a sentence may be wrapped over lines: a line break reads as one space."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from .paths import PROSE


def _text(s: str) -> str:
    """A sentence as the documents print it: the file's line breaks (and the ones round a '''…''' string) read as
    one space."""
    return s.strip("\n").replace("\n", " ")


def load(path: Path = PROSE) -> dict[str, Any]:
    return tomllib.loads(path.read_text())


_WORDS = load()

#: preset -> what it is
PRESET_TEXT: dict[str, str] = {p: _text(t) for p, t in _WORDS["presets"].items()}
#: claim -> preset ("*": every preset) -> (cause, the benchmark JSON that isolated it)
CAUSES: dict[str, dict[str, tuple[str, str | None]]] = {
    claim: {p: (_text(c["text"]), c.get("evidence")) for p, c in by_preset.items()}
    for claim, by_preset in _WORDS["causes"].items()
}
#: the paper preset's cause for every claim that does not hold, and its benchmark
PAPER_GA_CAUSE: tuple[str, str] = (_text(_WORDS["paper_ga_cause"]["text"]), _WORDS["paper_ga_cause"]["evidence"])
#: configuration of PAPER_GA_CAUSE's benchmark -> what it is ({f}: its first population's width / the nearest's)
FRESH_GA_QUOTED: dict[str, str] = {c: _text(t) for c, t in _WORDS["fresh_ga_quoted"].items()}
