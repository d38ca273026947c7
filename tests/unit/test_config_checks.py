"""A core config's own checks involve several fields: a check of one ``from_spec()`` field alone is a second home
for that parameter's range, and belongs in its spec (bounds, exclusive bounds, ``nonzero``, ``whole``,
``increasing``), which ``vs_interfaces.params.spec_config`` checks on construction.

The check reads the source of each ``@spec_config`` class's ``validate`` and ``__post_init__``: every ``raise``
(and ``assert``) with the conditions of the ``if`` statements around it, locals followed back to the fields they
were computed from (``lo = np.asarray(self.box_min)``), and loops over field names (``for name in ("a", "b"):
getattr(self, name)``) and over literal lists or dicts of checks taken one item at a time. A raise whose conditions
read exactly one ``from_spec()`` field and nothing else of the instance is a single-field re-check."""

from __future__ import annotations

import ast
import importlib
import inspect
import pkgutil
import textwrap
from dataclasses import dataclass

import pytest

from vs_interfaces.params import ParamSpec, from_spec, spec_config

NODE_PACKAGES = ("vs_sim", "vs_servo", "vs_recognition", "vs_mobile_target")


def spec_config_classes() -> list[type]:
    out = []
    for package in NODE_PACKAGES:
        pkg = importlib.import_module(package)
        for info in pkgutil.iter_modules(pkg.__path__):
            if info.name == "node":  # the ROS side: rclpy, no config class
                continue
            module = importlib.import_module(f"{package}.{info.name}")
            out += [
                c
                for c in vars(module).values()
                if inspect.isclass(c) and c.__module__ == module.__name__ and "__param_specs__" in vars(c)
            ]
    return out


def single_field_checks(cls: type) -> list[str]:
    """``"method: field"`` for each raise in ``validate`` / ``__post_init__`` that only one ``from_spec()``
    field decides (see the module docstring)."""
    fields = set(cls.__param_specs__)  # type: ignore[attr-defined]
    tree = ast.parse(textwrap.dedent(inspect.getsource(cls)))
    found: list[str] = []

    def refs(node: ast.AST, env: dict[str, set[str]]) -> set[str]:
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "self":
            return {node.attr if node.attr in fields else f"self.{node.attr}"}
        if isinstance(node, ast.Name):
            return set(env.get(node.id, {"self"} if node.id == "self" else set()))
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "getattr":
            obj, name = node.args[0], node.args[1]
            if isinstance(obj, ast.Name) and obj.id == "self":
                if isinstance(name, ast.Constant) and isinstance(name.value, str):
                    return {name.value if name.value in fields else f"self.{name.value}"}
                return refs(name, env)  # a loop variable bound to one field name (see walk)
        return set().union(*(refs(child, env) for child in ast.iter_child_nodes(node)))

    def check(where: str, conditions: list[set[str]]) -> None:
        read = set().union(*conditions)
        if len(read) == 1 and read <= fields:
            found.append(f"{where}: {next(iter(read))}")

    literals: dict[str, list[ast.expr]] = {}  # locals holding a literal list / tuple / dict (its items)

    def items(node: ast.expr) -> list[ast.expr] | None:
        """The items a for loop takes from a literal (directly, through a local, or a dict's ``.items()``)."""
        if isinstance(node, (ast.Tuple, ast.List)):
            return list(node.elts)
        if isinstance(node, ast.Name):
            return literals.get(node.id)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "items":
            return literals.get(node.func.value.id) if isinstance(node.func.value, ast.Name) else None
        return None

    def bind(target: ast.expr, item: ast.expr, env: dict[str, set[str]]) -> None:
        if isinstance(target, ast.Tuple) and isinstance(item, ast.Tuple) and len(target.elts) == len(item.elts):
            for t, i in zip(target.elts, item.elts):
                bind(t, i, env)
        elif isinstance(target, ast.Name) and isinstance(item, ast.Constant) and isinstance(item.value, str):
            env[target.id] = {item.value if item.value in fields else f"self.{item.value}"}  # a field's name
        else:
            for n in ast.walk(target):
                if isinstance(n, ast.Name):
                    env[n.id] = refs(item, env)

    def walk(stmts: list[ast.stmt], env: dict[str, set[str]], conditions: list[set[str]], where: str) -> None:
        for st in stmts:
            if isinstance(st, ast.Assign):
                for target in st.targets:
                    bind(target, st.value, env)
                    if isinstance(target, ast.Name) and isinstance(st.value, (ast.List, ast.Tuple)):
                        literals[target.id] = list(st.value.elts)
                    elif isinstance(target, ast.Name) and isinstance(st.value, ast.Dict):
                        literals[target.id] = [ast.Tuple([k, v]) for k, v in zip(st.value.keys, st.value.values)]
            elif isinstance(st, ast.For):
                taken = items(st.iter)
                for item in taken if taken is not None else [st.iter]:  # a literal: one item at a time
                    inner = dict(env)
                    bind(st.target, item, inner)
                    walk(st.body, inner, conditions, where)
            elif isinstance(st, ast.If):
                test = refs(st.test, env)
                walk(st.body, dict(env), [*conditions, test], where)
                walk(st.orelse, dict(env), [*conditions, test], where)
            elif isinstance(st, ast.Raise):
                check(where, conditions)
            elif isinstance(st, ast.Assert):
                check(where, [*conditions, refs(st.test, env)])
            elif isinstance(st, (ast.With, ast.Try)):
                walk(st.body, env, conditions, where)

    for item in tree.body[0].body:  # type: ignore[attr-defined]
        if isinstance(item, ast.FunctionDef) and item.name in ("validate", "__post_init__"):
            walk(item.body, {}, [], item.name)
    return found


# --- the check itself catches the forms it claims to ------------------------------------------------------------
SPECS = (
    ParamSpec("a", 1.0, "a", 0.0, 10.0),
    ParamSpec("b", 2.0, "b", 0.0, 10.0),
    ParamSpec("mode", "x", "mode", choices=("x", "y")),
    ParamSpec("box", [0.0, 1.0], "box", -5.0, 5.0, length=2),
)


@dataclass(frozen=True)
@spec_config(SPECS)
class _Rechecks:
    a: float = from_spec()
    b: float = from_spec()
    box: tuple[float, ...] = from_spec()
    own: float = 0.5

    def validate(self):
        if not self.a > 0.0:  # a narrower bound than the spec's: single
            raise ValueError("a must be > 0")
        for name in ("a", "b"):  # each field alone
            v = getattr(self, name)
            if v == 0:
                raise ValueError(f"{name} must not be 0")
        lo, hi = self.box[0], self.b
        if lo >= 1.0:  # one field through a local (a tuple assignment)
            raise ValueError("box must start below 1")
        checks = [(self.a < 9.0, "a must be below 9"), (hi > lo, "b must be above box[0]")]
        for ok, msg in checks:  # a list of checks: one at a time
            if not ok:
                raise ValueError(msg)
        by_name = {"b": self.b < 8.0}
        for name, ok in by_name.items():
            if not ok:
                raise ValueError(f"{name} must be below 8")
        return self


@dataclass(frozen=True)
@spec_config(SPECS)
class _AcrossFields:
    a: float = from_spec()
    b: float = from_spec()
    mode: str = from_spec()
    own: float = 0.5

    def __post_init__(self):
        if not self.a < self.b:
            raise ValueError("a must be below b")
        if self.mode == "y":
            if self.a > 5.0:  # a only matters in mode y: two fields decide
                raise ValueError("a must be at most 5 in mode y")
        if self.own <= 0 or self.own > self.a:  # the class's own field with a parameter
            raise ValueError("own must be in (0, a]")
        ratio = self.a / self.b
        if ratio > 3.0:
            raise ValueError("a / b must be at most 3")
        for name in ("own",):  # not a parameter
            if getattr(self, name) > 1.0:
                raise ValueError("own must be at most 1")


def test_the_check_finds_single_field_rechecks_and_only_them():
    found = single_field_checks(_Rechecks)
    assert found == ["validate: a", "validate: a", "validate: b", "validate: box", "validate: a", "validate: b"]
    assert single_field_checks(_AcrossFields) == []


# --- the suite's config classes --------------------------------------------------------------------------------
CLASSES = spec_config_classes()


def test_every_config_class_of_the_node_packages_is_read():
    names = {c.__name__ for c in CLASSES}
    expected = {"SimConfig", "ImageEffects", "MotionBlur", "ServoParams", "GAConfig", "FitnessConfig"}
    expected |= {"BaselineConfig", "TargetMotionConfig", "ProfileSpec", "TurnGains", "TrackGains", "WorldConfig"}
    assert expected | {"MobileTargetConfig"} <= names, names


@pytest.mark.parametrize(
    "cls",
    CLASSES,
    ids=lambda c: f"{c.__module__}.{c.__name__}",
)
def test_no_config_class_rechecks_a_field_its_spec_bounds(cls):
    assert single_field_checks(cls) == [], (
        f"{cls.__name__} checks a from_spec() field alone: put the bound in its ParamSpec (min/max, exclusive_min/"
        "exclusive_max, nonzero, whole, increasing), where spec_config checks it on construction"
    )
