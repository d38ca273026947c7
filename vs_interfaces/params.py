"""The parameter tables of the nodes: one ``ParamSpec`` per parameter and one checker (no rclpy).

Each node package keeps its own table (``SPECS`` in its ``params`` module), the single source of every
parameter's name, default, range and description (in the spirit of generate_parameter_library). The table is a
leaf: it holds the specs and the names of the modes and choices, and imports nothing of its own package.

* the pure core's config dataclass takes its defaults and range checks from it: a field declared as
  ``k_pp: float = from_spec()`` (or ``width: int = from_spec("image_width")``) in a class decorated with
  ``@spec_config(SPECS)`` gets the parameter's default, and ``__post_init__`` checks the value against the
  spec (``ValueError`` naming the parameter) before the class's own checks, which involve several fields
  (a check of one field alone belongs in its spec: bounds, open bounds, ``nonzero``, ``whole``, ``increasing``);
  ``spec_kwargs(Config, values)`` picks a config's fields out of the node's parameter values;
* each node package's ``settings`` module builds the node's settings from the resolved values:
  ``settings.build(values) -> Settings`` (``resolve`` fills in the defaults and checks each value, the cores'
  configs check what involves several parameters; ``parameter_errors`` gives every refusal one format: a
  ``ValueError`` whose message starts ``parameter <name>``);
* the node declares exactly these parameters, read-only (``ros_main.declare_parameters``: description,
  constraints, ROS ranges; a node reads its parameters once, at start), and builds its settings before
  anything runs; a bad value raises ``ValueError``, which ``ros_main.run`` turns into "refusing to start",
  exit code 2;
* ``vs-run`` checks a scenario's node parameters against the same table, then with ``settings.build``,
  before any process starts;
* each package README's parameter table is generated from it (``scripts/param_tables.py --write``,
  ``markdown_table``); a unit test fails when a README differs.

Adding a parameter: one ``ParamSpec`` in the node's ``SPECS`` (and a ``from_spec()`` field in the core's
config if the core uses it), then ``scripts/param_tables.py --write``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

KINDS = ("bool", "int", "float", "str", "float_array", "str_array")


def kind_of(default: Any) -> str:
    """The kind a default implies: ``bool``, ``int``, ``str``, ``str_array`` (a non-empty list of strings),
    ``float_array`` (any other list) or ``float``."""
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, str):
        return "str"
    if isinstance(default, list):
        return "str_array" if default and all(isinstance(x, str) for x in default) else "float_array"
    return "float"


Bound = float | tuple[float, ...] | None  # one bound for every element, or one per element (arrays)
Open = bool | tuple[bool, ...]  # the bound is exclusive (for every element, or per element)


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: Any  # None: filled in by the node (e.g. from the URDF); then None is also an accepted value
    description: str
    min: Bound = None  # inclusive bounds (exclusive with exclusive_min / exclusive_max); for arrays, of each element
    max: Bound = None
    choices: tuple[str, ...] | None = None
    lengths: tuple[int, ...] | None = None  # arrays: the allowed lengths
    length: int | None = None  # arrays: the one allowed length (the same as lengths=(length,))
    kind: str = ""  # one of KINDS; derived from the default when empty
    exclusive_min: Open = False
    exclusive_max: Open = False
    nonzero: bool = False  # numbers: 0 is refused (e.g. a signed distance whose sign is the direction)
    whole: bool = False  # floats: a whole number (``int`` parameters always are)
    increasing: bool = False  # float arrays: each value above the one before

    def __post_init__(self) -> None:
        if not self.kind:
            object.__setattr__(self, "kind", kind_of(self.default))
        elif self.kind not in KINDS:
            raise ValueError(f"ParamSpec {self.name}: kind {self.kind!r} is not one of {list(KINDS)}")
        if self.length is not None and self.lengths is None:
            object.__setattr__(self, "lengths", (self.length,))
        elif self.lengths is not None and len(self.lengths) == 1 and self.length is None:
            object.__setattr__(self, "length", self.lengths[0])
        elif self.length is not None and self.lengths != (self.length,):
            raise ValueError(f"ParamSpec {self.name}: length {self.length} contradicts lengths {self.lengths}")
        per_element = [x for x in (self.min, self.max, self.exclusive_min, self.exclusive_max) if isinstance(x, tuple)]
        if per_element and (self.length is None or any(len(x) != self.length for x in per_element)):
            raise ValueError(f"ParamSpec {self.name}: per-element bounds need one fixed length, as long as the bounds")

    def interval(self, i: int | None = None) -> str:
        """The bounds as an interval, ``[lo, hi]`` with ``(`` / ``)`` for an exclusive bound (of element ``i``
        when the bounds are per element)."""
        lo, hi, lo_open, hi_open = (_at(x, i) for x in (self.min, self.max, self.exclusive_min, self.exclusive_max))
        return f"{'(' if lo_open else '['}{lo}, {hi}{')' if hi_open else ']'}"

    @property
    def per_element(self) -> bool:
        """The bounds differ from element to element (arrays)."""
        return any(isinstance(x, tuple) for x in (self.min, self.max, self.exclusive_min, self.exclusive_max))

    def bounds_text(self) -> str:
        """The bounds in words ("" without bounds): the interval, or each element's."""
        if self.min is None and self.max is None:
            return ""
        if self.per_element:
            return "in " + ", ".join(self.interval(i) for i in range(self.length or 0))
        return f"{'each ' if self.kind == 'float_array' else ''}in {self.interval()}"

    def rules_text(self) -> list[str]:
        """The checks beyond the bounds, in words (``nonzero``, ``whole``, ``increasing``, the lengths)."""
        parts = [
            w
            for on, w in ((self.nonzero, "not 0"), (self.whole, "a whole number"), (self.increasing, "increasing"))
            if on
        ]
        if self.lengths:
            parts.append(" or ".join(str(n) for n in self.lengths) + " values")
        return parts

    @property
    def constraints(self) -> str:
        """The constraints in words (the parameter descriptor's ``additional_constraints``)."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        return "; ".join([b for b in (self.bounds_text(),) if b] + self.rules_text())


def _at(x: Any, i: int | None) -> Any:
    return x[i] if isinstance(x, tuple) and i is not None else x


def check_values(
    specs: Iterable[ParamSpec] | Mapping[str, ParamSpec], values: Mapping[str, Any], *, strict: bool = False
) -> dict[str, Any]:
    """Check each value against the spec of its name (``check_value``); a name without a spec is refused.
    Returns the clean values, in the order given."""
    by_name = specs if isinstance(specs, Mapping) else {s.name: s for s in specs}
    out: dict[str, Any] = {}
    for name, v in values.items():
        s = by_name.get(name)
        if s is None:
            raise ValueError(f"parameter {name} is unknown: the table has no such parameter")
        out[name] = check_value(s, v, strict=strict)
    return out


def resolve(specs: Iterable[ParamSpec], values: Mapping[str, Any], *, strict: bool = False) -> dict[str, Any]:
    """Every parameter's value: the table's defaults with ``values`` over them, each checked (``check_values``;
    an unknown name is refused). What a ``settings.build`` starts from."""
    specs = tuple(specs)
    return check_values(specs, {**{s.name: s.default for s in specs}, **values}, strict=strict)


@contextmanager
def parameter_errors() -> Iterator[None]:
    """Around the construction of the cores' configs in a ``settings.build``: a ``ValueError`` they raise (a check
    that involves several parameters; its message starts with the first parameter's name) comes out in the
    tables' format, ``parameter <its message>``, as ``check_value``'s refusals do: every refusal of a node's
    parameters starts ``parameter <name>``."""
    try:
        yield
    except ValueError as exc:
        raise ValueError(f"parameter {exc}") from None


def check_value(spec: ParamSpec, value: Any, *, strict: bool = False) -> Any:
    """One value against its spec; ``ValueError`` names the parameter. Returns the clean value: a float (an
    int for ``int``), a list of floats or of strings for arrays, the value itself for ``str`` and ``bool``.

    By default a number may come as anything NumPy reads as one (an int, a bool, a numeric string).
    ``strict=True`` takes only ``int``/``float`` (not ``bool``) as a number and only ``str`` as a string,
    and words the refusals of a choice and a range as ``is unknown; expected one of: a, b`` and
    ``= 1.5 is outside [0, 1]``.
    """
    name, v = spec.name, value
    if v is None and spec.default is None:
        return None
    if spec.kind == "str" or spec.choices:
        if strict and not isinstance(v, str):
            raise ValueError(f"parameter {name} must be a string, got {v!r}")
        if spec.choices and v not in spec.choices:
            if strict:
                raise ValueError(f"parameter {name} = {v!r} is unknown; expected one of: {', '.join(spec.choices)}")
            raise ValueError(f"parameter {name} = {v!r} must be one of {list(spec.choices)}")
        return v
    if spec.kind == "bool":
        if not isinstance(v, bool):
            raise ValueError(f"parameter {name} = {v!r} must be true or false")
        return v
    if spec.kind == "str_array":
        if not isinstance(v, (list, tuple)) or not all(isinstance(x, str) for x in v):
            raise ValueError(f"parameter {name} = {v!r} must be a list of strings")
        _check_length(spec, len(v), list(v))
        return list(v)
    array = spec.kind == "float_array"
    want = "a list of numbers" if array else "a number"
    if strict:
        numbers = (isinstance(v, (list, tuple)) and all(map(_is_number, v))) if array else _is_number(v)
        if not numbers:
            raise ValueError(f"parameter {name} must be {want}, got {v!r}")
    try:
        a = np.asarray(list(v) if array else [v], dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name} = {v!r} must be {want}") from None
    _check_length(spec, a.size, a.tolist())
    if not np.all(np.isfinite(a)):
        raise ValueError(f"parameter {name} must be finite, got {v!r}")
    _check_bounds(spec, a, v, array, strict)
    if spec.nonzero and np.any(a == 0):
        raise ValueError(f"parameter {name} must not be 0, got {v!r}")
    if spec.increasing and np.any(np.diff(a) <= 0):
        raise ValueError(f"parameter {name} = {a.tolist()} must increase (each value above the one before)")
    if array:
        return a.tolist()
    if a.shape != (1,):  # e.g. [0.5] for a number
        raise ValueError(f"parameter {name} = {v!r} must be {want}")
    if (spec.kind == "int" or spec.whole) and a[0] != int(a[0]):
        raise ValueError(f"parameter {name} must be a whole number, got {v!r}")
    return int(a[0]) if spec.kind == "int" else float(a[0])


def _outside(a: np.ndarray, lo: Any, hi: Any, lo_open: Any, hi_open: Any) -> np.ndarray:
    below = np.zeros(a.shape, bool) if lo is None else np.where(lo_open, a <= lo, a < lo)
    above = np.zeros(a.shape, bool) if hi is None else np.where(hi_open, a >= hi, a > hi)
    out: np.ndarray = below | above
    return out


def _check_bounds(spec: ParamSpec, a: np.ndarray, v: Any, array: bool, strict: bool) -> None:
    name = spec.name
    if spec.per_element:
        for i, x in enumerate(a.flat):
            args = (_at(b, i) for b in (spec.min, spec.max, spec.exclusive_min, spec.exclusive_max))
            if _outside(np.asarray([x]), *args).any():
                raise ValueError(f"parameter {name}[{i}] = {x:g} is outside {spec.interval(i)}")
        return
    if not np.any(_outside(a, spec.min, spec.max, spec.exclusive_min, spec.exclusive_max)):
        return
    lo_b, hi_b = "(" if spec.exclusive_min else "[", ")" if spec.exclusive_max else "]"
    if strict:
        shown = ", ".join(f"{x:g}" for x in a.flat)
        shown = f"[{shown}]" if array else shown
        raise ValueError(f"parameter {name} = {shown} is outside {lo_b}{_g(spec.min)}, {_g(spec.max)}{hi_b}")
    raise ValueError(f"parameter {name} = {v!r} is outside {lo_b}{spec.min}, {spec.max}{hi_b}")


def _check_length(spec: ParamSpec, n: int, shown: list[Any]) -> None:
    if spec.lengths is not None and n not in spec.lengths:
        raise ValueError(f"parameter {spec.name} needs {' or '.join(map(str, spec.lengths))} values, got {n}: {shown}")


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _g(bound: Any) -> str:
    return "None" if bound is None else f"{bound:g}"


# --- config dataclasses that derive from a table ------------------------------------------------------------
class _FromSpec:
    __slots__ = ("param",)

    def __init__(self, param: str | None):
        self.param = param


def from_spec(param: str | None = None) -> Any:
    """Placeholder default of a config field that is the parameter ``param`` (default: the field's own name)
    of the table given to ``@spec_config``: the decorator replaces it with the parameter's default."""
    return _FromSpec(param)


def frozen_value(v: Any) -> Any:
    """A value as a frozen dataclass field holds it: lists become tuples."""
    return tuple(v) if isinstance(v, list) else v


_C = TypeVar("_C")


def spec_config(
    specs: Iterable[ParamSpec] | Mapping[str, ParamSpec], *, strict: bool = False
) -> Callable[[type[_C]], type[_C]]:
    """Class decorator (put it *below* ``@dataclass``): the ``from_spec()`` fields of the class take their
    defaults from ``specs``, and ``__post_init__`` checks each one with ``check_value`` (storing the clean
    value: float/int, arrays as tuples) before it runs the class's own ``__post_init__``. The map
    field -> spec is kept as ``cls.__param_specs__`` (see ``spec_kwargs``)."""
    by_name = specs if isinstance(specs, Mapping) else {s.name: s for s in specs}

    def decorate(cls: type[_C]) -> type[_C]:
        fields: dict[str, ParamSpec] = dict(getattr(cls, "__param_specs__", {}))
        for name, value in list(vars(cls).items()):
            if isinstance(value, _FromSpec):
                pname = value.param or name
                if pname not in by_name:
                    raise TypeError(f"{cls.__name__}.{name}: no parameter {pname!r} in the table")
                spec = by_name[pname]
                setattr(cls, name, frozen_value(spec.default))
                fields[name] = spec
        own = vars(cls).get("__post_init__")

        def __post_init__(self: Any) -> None:
            for name, spec in fields.items():
                try:
                    clean = check_value(spec, getattr(self, name), strict=strict)
                except ValueError as exc:
                    raise ValueError(f"{type(self).__name__}: {exc}") from None
                object.__setattr__(self, name, frozen_value(clean))
            if own is not None:
                own(self)

        cls.__post_init__ = __post_init__  # type: ignore[attr-defined]
        cls.__param_specs__ = fields  # type: ignore[attr-defined]
        return cls

    return decorate


def spec_kwargs(cls: type, values: Mapping[str, Any]) -> dict[str, Any]:
    """The constructor arguments of a ``@spec_config`` class from parameter values (by parameter name;
    parameters the class does not hold are left out)."""
    specs: dict[str, ParamSpec] = cls.__param_specs__  # type: ignore[attr-defined]
    return {f: frozen_value(values[s.name]) for f, s in specs.items() if s.name in values}


# --- the README table -----------------------------------------------------------------------------------------
def _shown(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        text = f"{v:g}"
        return text if any(c in text for c in ".ein") else text + ".0"  # a float reads as one
    if isinstance(v, str):
        return v if v else '""'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_shown(x) for x in v) + "]"
    if v is None:
        return "(set by the node)"
    return str(v)


def markdown_table(specs: Iterable[ParamSpec]) -> str:
    """The parameter table for a README: name, default, constraints, description (one row per spec)."""
    rows = ["| parameter | default | constraints | description |", "|---|---|---|---|"]
    for s in specs:
        cells = (f"`{s.name}`", f"`{_shown(s.default)}`", s.constraints, s.description)
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows)


TABLE_BEGIN = "<!-- BEGIN parameter table: generated from {module}.SPECS by scripts/param_tables.py --write -->"
TABLE_END = "<!-- END parameter table -->"


def replace_table(readme: str, module: str, table: str) -> str:
    """``readme`` with the marked section of ``module``'s table replaced by ``table``; ``ValueError`` when
    the markers are missing."""
    begin = TABLE_BEGIN.format(module=module)
    i, j = readme.find(begin), readme.find(TABLE_END)
    if i < 0 or j < i:
        raise ValueError(f"no marked parameter table ({begin} ... {TABLE_END})")
    return readme[: i + len(begin)] + "\n" + table + "\n" + readme[j:]
