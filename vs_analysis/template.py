"""The results documents' template language, their generated blocks, and the check on their numbers.

A placeholder ``{{path.into.values:fmt}}`` is filled from a JSON document (dots between the names; a stat, a dict
with a mean, prints as ``mean ± std``). A ``<!-- per-preset -->`` … ``<!-- /per-preset -->`` block is repeated
for every preset, with ``P`` in a placeholder's path standing for the preset and the ``PER_PRESET_SECTIONS`` read
under it. A placeholder of a name the ``shape`` says may be absent (a preset, experiment or variant a subset of the
reproduction lacks) reads ``NA``; any other unknown name is an error (a typo).

A generated block lies between ``<!-- name:begin -->`` and ``<!-- name:end -->``. The number check lists the
numbers a text states that none of the JSON documents it is built from contains (references, component names,
code and links are not numbers of results)."""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from collections.abc import Set as AbstractSet
from typing import Any

from .statistics import format_stat

#: section -> the names each later part of a path into it may have (the names a subset may lack)
Shape = Mapping[str, Sequence[AbstractSet[str]]]

PLACEHOLDER = re.compile(r"\{\{\s*([^}:\s]+)\s*(?::([^}]*))?\}\}")
PER_PRESET = re.compile(r"<!-- per-preset -->\n(.*?)<!-- /per-preset -->\n", re.S)
#: the sections whose paths a per-preset block reads under the preset
PER_PRESET_SECTIONS = ("summary", "claims")
#: what a placeholder of a preset, experiment or variant absent from these results (a subset) reads
NA = "n/a"


class AbsentFromResults(KeyError):
    """A placeholder names a preset, experiment or variant that these results (a subset) do not have."""


def _absent_may_be(parts: list[str], i: int, shape: Shape) -> bool:
    """Whether part ``i`` of a placeholder's path is a name of the reproduction's plan that a subset may lack
    (a known preset, experiment key or variant at its place in the path) and the rest of the path is well formed
    for it; anything else (a typo) is an error."""
    names = shape.get(parts[0])
    if names is None or i == 0 or len(parts) - 1 > len(names):
        return False
    return all(parts[j] in names[j - 1] for j in range(i, len(parts)))


def lookup(values: dict[str, Any], path: str, shape: Shape | None = None) -> Any:
    """The value at ``path`` (dots); raises :class:`AbsentFromResults` for a name ``shape`` allows to be absent,
    KeyError for any other missing name (a typo in the template)."""
    cur: Any = values
    parts = path.split(".")
    for i, p in enumerate(parts):
        if isinstance(cur, dict) and p in cur:
            cur = cur[p]
        elif isinstance(cur, list) and p.isdigit() and int(p) < len(cur):
            cur = cur[int(p)]
        elif _absent_may_be(parts, i, shape or {}):
            raise AbsentFromResults(f"placeholder {{{{{path}}}}}: {p!r} is not in these results (a subset)")
        else:
            raise KeyError(f"placeholder {{{{{path}}}}}: {p!r} is not in the results")
    return cur


def fill(text: str, values: dict[str, Any], shape: Shape | None = None) -> str:
    """``text`` with its placeholders filled from ``values``; one of a condition absent from them reads NA."""

    def one(m: re.Match[str]) -> str:
        try:
            v = lookup(values, m.group(1), shape)
        except AbsentFromResults:
            return NA
        fmt = m.group(2)
        if isinstance(v, dict) and "mean" in v:
            return format_stat(v)
        return format(v, fmt) if fmt else str(v)

    return PLACEHOLDER.sub(one, text)


def render_template(text: str, values: dict[str, Any], presets: list[str], shape: Shape | None = None) -> str:
    """Fill ``text``; a ``<!-- per-preset -->`` block is repeated per preset, with ``P`` in a placeholder's path
    standing for the preset and ``summary.…`` / ``claims.…`` read under it."""

    def bind(p: str) -> Callable[[re.Match[str]], str]:
        def one(m: re.Match[str]) -> str:
            parts = [p if x == "P" else x for x in m.group(1).split(".")]
            if parts == [p]:
                return p
            if parts[0] in PER_PRESET_SECTIONS:
                parts.insert(1, p)
            return "{{" + ".".join(parts) + (f":{m.group(2)}" if m.group(2) else "") + "}}"

        return one

    def block(m: re.Match[str]) -> str:
        return "".join(PLACEHOLDER.sub(bind(p), m.group(1)) for p in presets)

    return fill(PER_PRESET.sub(block, text), values, shape)


# --- generated blocks --------------------------------------------------------------------------------------
def _block_span(text: str, name: str) -> tuple[int, int, int]:
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    i, j = text.find(begin), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"no {begin} ... {end} block")
    return i, j, j + len(end)


def replace_block(text: str, block: str, name: str) -> str:
    """``text`` with its ``<!-- name:begin -->`` ... ``<!-- name:end -->`` block replaced by ``block``."""
    i, _, after = _block_span(text, name)
    return text[:i] + block.strip() + text[after:]


def extract_block(text: str, name: str) -> str:
    """The ``<!-- name:begin -->`` ... ``<!-- name:end -->`` block of ``text``, markers included."""
    i, _, after = _block_span(text, name)
    return text[i:after]


# --- the number check (tests/unit/test_results_doc.py) -----------------------------------------------------
NUMBER = re.compile(r"(?<![\w.])[-−]?\d+(?:\.\d+)?(?![\w])")
#: contexts whose digits are not results: code spans, link targets, HTML comments, equation/table/section
#: references, component names (ε1, E2, T60).
IGNORED = (
    re.compile(r"`[^`]*`"),
    re.compile(r"\]\([^)]*\)"),
    re.compile(r"<!--.*?-->", re.S),
    re.compile(r"\b(?:Eq|Eqs|Table|Sec|Fig)\.? ?\d+(?:[.–-]\d+)*"),
    re.compile(r"[A-Za-zεψΔ_]\d+"),
    re.compile(r"#\d+"),
    re.compile(r"\(\d\)"),  # ψ(0): the value at time zero
    re.compile(r"PA-10|1-Step"),  # the robot's and the GA's names
)


def numbers_in(text: str) -> list[str]:
    for pat in IGNORED:
        text = pat.sub(" ", text)
    return [m.group(0).replace("−", "-") for m in NUMBER.finditer(text)]


def leaf_strings(obj: Any, out: set[str] | None = None) -> set[str]:
    """Every number of a JSON document, as the strings it may be printed as (itself, and rounded to 0-4
    digits), plus the numbers inside its strings."""
    out = set() if out is None else out
    if isinstance(obj, bool) or obj is None:
        return out
    if isinstance(obj, (int, float)):
        x = float(obj)
        out.add(str(obj))
        for d in range(5):
            out.add(f"{x:.{d}f}")
            out.add(f"{round(x, d):g}")
        return out
    if isinstance(obj, str):
        out.update(numbers_in(obj))
        return out
    items: Iterable[Any] = obj.values() if isinstance(obj, dict) else obj
    for v in items:
        leaf_strings(v, out)
    if isinstance(obj, dict):
        for k in obj:
            out.update(numbers_in(str(k)))
    return out


def foreign_numbers(text: str, sources: Iterable[Any]) -> list[str]:
    """Numbers in ``text`` that none of ``sources`` (JSON documents) contains."""
    known: set[str] = set()
    for s in sources:
        leaf_strings(s, known)
    return [n for n in numbers_in(text) if n not in known and n.lstrip("-") not in known]


def template_literals(template: str) -> list[str]:
    """Numbers a template states outside its placeholders (must be none: numbers come from results.json)."""
    return numbers_in(PLACEHOLDER.sub(" ", template))
