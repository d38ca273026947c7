"""Scenario files: which nodes run, with which parameters, for how long, and what is recorded.

A scenario is data only (YAML loaded with ``yaml.safe_load``; no code is executed, and only the suite's
own node executables can be started). It is validated before anything starts: an unknown key or a bad
value raises ``ScenarioError`` naming the file and the key. Each node's parameters are checked against
that node's parameter table (``SPECS`` in ``vs_<node>/params.py``, a leaf: no rclpy, no core, no robot model;
``check_node_tables``): an unknown name, a value of the wrong type or out of range is refused naming the file
(or the ``--set``/``--preset`` that gave it), the key and the allowed names or range; then the node's own
conversion, the one it runs at start (``vs_<node>/settings.py`` ``build``, the same in every package; it builds
the cores' configurations, and vs-sim's checks the start pose against the URDF), checks what involves several
parameters (``check_node_settings``).

Schema (see ``vs_bringup/scenarios/*.yaml``)::

    name: e1_step                  # required
    description: free text
    duration: 30.0                 # sim seconds, > 0
    clock_mode: lockstep           # lockstep | realtime (passed to vs-sim as clock_mode)
    rig: ideal                     # ideal | paper: the real rig's imperfections (vs_sim.rig; passed to vs-sim as rig)
    seed: 1                        # passed to every node that declares a 'seed' parameter (GA)
    mff: hand                      # vs_recognition.params.MFF_MODES (or its aliases: true / on = hand, false
                                   # = off), passed to vs-recognition as 'mff' (vs-run --mff overrides)
    start_c_psi_m: [x, y, z, e1, e2, e3]  # the experiment's stated start pose c_psi_m(0) (optional; E1-E3):
                                   # vs-sim's c_psi_m_at_start (the still marker is placed so that the start
                                   # hand pose sees it there; not with marker_source topic, whose marker places
                                   # itself) and vs-recognition's start_c_psi_m (the GA's first population with
                                   # initial_population start)
    goal: {...}                    # informative copy of the servo goal, for analysis (optional)
    record: {topics: [], images: all, image_every_n: 10, flush_interval: 1.0,
             respawn: false, respawn_delay: 1.0, max_respawns: 3}  # a respawned recorder writes run.1.mcap ...
    nodes:
      <name>:
        executable: vs-sim         # one of EXECUTABLES
        params: {key: value}       # scalars or lists of scalars
        respawn: false             # restart the node if it dies (as launch's respawn)
        respawn_delay: 1.0         # seconds before restarting
        max_respawns: 3
        ready_timeout: 60.0        # seconds to wait until the node is up
"""

from __future__ import annotations

import copy
import importlib
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from vs_recognition.params import MFF_MODES, mff_mode

from . import presets

#: Executables a scenario may start, and the ROS node name each one creates (used to see it is up).
EXECUTABLES: dict[str, str] = {
    "vs-sim": "vs_sim",
    "vs-mobile-target": "vs_mobile_target",
    "vs-recognition": "vs_recognition",
    "vs-servo": "vs_servo",
}
TOP_KEYS = {
    "name",
    "description",
    "duration",
    "clock_mode",
    "rig",
    "seed",
    "mff",
    "start_c_psi_m",
    "goal",
    "record",
    "nodes",
    "paper",
    "stop_on_settle",
}
RESPAWN_KEYS = {"respawn", "respawn_delay", "max_respawns"}
RECORD_KEYS = {"topics", "images", "image_every_n", "flush_interval", "enabled"} | RESPAWN_KEYS
NODE_KEYS = {"executable", "params", "ready_timeout"} | RESPAWN_KEYS
#: The package of each executable (its name with underscores): its ``params`` module is the table (``SPECS``,
#: ``SPEC_BY_NAME``; no rclpy, no core), its ``settings`` module the conversion the node runs on its values at
#: start (``build(values)``, ``ValueError`` "parameter <name> ..." on a bad value or combination).
PACKAGES: dict[str, str] = {exe: exe.replace("-", "_") for exe in EXECUTABLES}
#: Node parameters vs-run fills in from scenario-wide keys (``node_params``): executable -> param -> key.
FROM_TOP_KEYS = {
    "vs-sim": {"clock_mode": "clock_mode", "rig": "rig", "c_psi_m_at_start": "start_c_psi_m"},
    "vs-recognition": {"mff": "mff", "seed": "seed", "start_c_psi_m": "start_c_psi_m"},
}
#: ... of which vs-run always takes the scenario's value when it states one (the node's own is refused when it
#: differs): the start pose is stated once, for every node that needs it.
FORCED_FROM_TOP_KEYS = {
    "vs-sim": {"c_psi_m_at_start": "start_c_psi_m"},
    "vs-recognition": {"mff": "mff", "start_c_psi_m": "start_c_psi_m"},
}
#: vs-run's own option for a scenario-wide key (named in a refusal beside ``--set``).
CLI_OPTIONS = {"mff": "--mff"}
#: Start order: the recorder is started by vs-run first; the sim last (it drives the clock).
START_ORDER = ("vs-mobile-target", "vs-recognition", "vs-servo", "vs-sim")


class ScenarioError(ValueError):
    pass


def builtin_dir() -> Path:
    return Path(str(resources.files("vs_bringup").joinpath("scenarios")))


def builtin_names() -> list[str]:
    return sorted(p.stem for p in builtin_dir().glob("*.yaml"))


def resolve_path(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ScenarioError(f"scenario file {p} does not exist")
        return p
    cand = builtin_dir() / f"{name_or_path}.yaml"
    if not cand.is_file():
        raise ScenarioError(f"unknown scenario {name_or_path!r}; built-in: {', '.join(builtin_names())}")
    return cand


def _scalar(v) -> bool:
    return isinstance(v, (bool, int, float, str))


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_value(where: str, key: str, v) -> None:
    if _scalar(v):
        return
    if isinstance(v, list) and v and all(_scalar(x) for x in v) and len({type(x) for x in v}) == 1:
        return
    if isinstance(v, list) and v and all(_number(x) for x in v):
        return
    raise ScenarioError(
        f"{where}: key {key!r}: parameter values must be scalars or non-empty lists of one scalar type, got {v!r}"
    )


def validate(data: Any, source: str = "<scenario>") -> dict:
    """Check a loaded scenario; return a normalised deep copy with defaults filled in."""
    where = f"scenario file {source}"
    if not isinstance(data, dict):
        raise ScenarioError(f"{where}: the top level must be a mapping")
    s = copy.deepcopy(data)
    for k in s:
        if k not in TOP_KEYS:
            raise ScenarioError(f"{where}: unknown key {k!r} (allowed: {', '.join(sorted(TOP_KEYS))})")
    if not isinstance(s.get("name"), str) or not s["name"]:
        raise ScenarioError(f"{where}: key 'name' is required (a non-empty string)")
    dur = s.get("duration", 30.0)
    if isinstance(dur, bool) or not isinstance(dur, (int, float)) or not dur > 0:
        raise ScenarioError(f"{where}: key 'duration' must be a positive number of sim seconds, got {dur!r}")
    s["duration"] = float(dur)
    cm = s.setdefault("clock_mode", "lockstep")
    if cm not in ("lockstep", "realtime"):
        raise ScenarioError(f"{where}: key 'clock_mode' must be lockstep or realtime, got {cm!r}")
    rig = s.setdefault("rig", "ideal")
    if rig not in ("ideal", "paper"):
        raise ScenarioError(f"{where}: key 'rig' must be ideal or paper, got {rig!r}")
    seed = s.setdefault("seed", 1)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"{where}: key 'seed' must be a non-negative integer, got {seed!r}")
    mff = mff_mode(s.setdefault("mff", "hand"))
    if mff not in MFF_MODES:
        raise ScenarioError(
            f"{where}: key 'mff' = {s['mff']!r} is unknown; expected one of: "
            f"{', '.join(MFF_MODES)} (or true/on = hand, false = off)"
        )
    s["mff"] = mff
    start = s.get("start_c_psi_m")
    if start is not None and not (isinstance(start, list) and len(start) == 6 and all(_number(x) for x in start)):
        raise ScenarioError(
            f"{where}: key 'start_c_psi_m' must be the start pose [x, y, z, e1, e2, e3] (6 numbers), got {start!r}"
        )
    rec = s.setdefault("record", {})
    if not isinstance(rec, dict):
        raise ScenarioError(f"{where}: key 'record' must be a mapping")
    for k in rec:
        if k not in RECORD_KEYS:
            raise ScenarioError(f"{where}: unknown key 'record.{k}' (allowed: {', '.join(sorted(RECORD_KEYS))})")
    rec.setdefault("enabled", True)
    rec.setdefault("topics", [])
    rec.setdefault("images", "all")
    if isinstance(rec["images"], bool):  # YAML 1.1 reads a bare off/on as a boolean
        rec["images"] = "all" if rec["images"] else "off"
    rec.setdefault("image_every_n", 10)
    rec.setdefault("flush_interval", 1.0)
    if rec["images"] not in ("off", "every_n", "all"):
        raise ScenarioError(f"{where}: key 'record.images' must be off, every_n or all, got {rec['images']!r}")
    if not isinstance(rec["topics"], list) or not all(isinstance(t, str) and t.startswith("/") for t in rec["topics"]):
        raise ScenarioError(f"{where}: key 'record.topics' must be a list of absolute topic names")
    _check_respawn(where, "record", rec)
    nodes = s.get("nodes")
    if not isinstance(nodes, dict) or not nodes:
        raise ScenarioError(f"{where}: key 'nodes' must be a non-empty mapping of node name -> spec")
    for name, spec in nodes.items():
        w = f"nodes.{name}"
        if not isinstance(name, str) or not name.replace("_", "").isalnum():
            raise ScenarioError(f"{where}: node name {name!r} must be alphanumeric/underscore")
        if not isinstance(spec, dict):
            raise ScenarioError(f"{where}: key {w!r} must be a mapping")
        for k in spec:
            if k not in NODE_KEYS:
                raise ScenarioError(f"{where}: unknown key '{w}.{k}' (allowed: {', '.join(sorted(NODE_KEYS))})")
        exe = spec.get("executable")
        if exe not in EXECUTABLES:
            raise ScenarioError(
                f"{where}: key '{w}.executable' must be one of the suite's nodes "
                f"({', '.join(EXECUTABLES)}), got {exe!r}"
            )
        params = spec.setdefault("params", {})
        if not isinstance(params, dict):
            raise ScenarioError(f"{where}: key '{w}.params' must be a mapping")
        for k, v in params.items():
            _check_value(where, f"{w}.params.{k}", v)
        spec.setdefault("ready_timeout", 60.0)
        t = spec["ready_timeout"]
        if isinstance(t, bool) or not isinstance(t, (int, float)) or t < 0:
            raise ScenarioError(f"{where}: key '{w}.ready_timeout' must be a non-negative number")
        _check_respawn(where, w, spec)
    return s


def _check_respawn(where: str, w: str, spec: dict) -> None:
    """The respawn keys of a node (or of ``record``): their defaults, then their types."""
    spec.setdefault("respawn", False)
    spec.setdefault("respawn_delay", 1.0)
    spec.setdefault("max_respawns", 3)
    if not isinstance(spec["respawn"], bool):
        raise ScenarioError(f"{where}: key '{w}.respawn' must be true or false")
    d = spec["respawn_delay"]
    if isinstance(d, bool) or not isinstance(d, (int, float)) or d < 0:
        raise ScenarioError(f"{where}: key '{w}.respawn_delay' must be a non-negative number")
    n = spec["max_respawns"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 0:
        raise ScenarioError(f"{where}: key '{w}.max_respawns' must be a non-negative integer")


def parse_set(item: str) -> tuple[list[str], Any]:
    """``a.b.c=value`` -> (["a", "b", "c"], YAML-parsed value)."""
    if "=" not in item:
        raise ScenarioError(f"--set {item!r}: expected key=value (e.g. nodes.servo.params.k_pp=2.0)")
    key, raw = item.split("=", 1)
    parts = [p for p in key.strip().split(".") if p]
    if not parts:
        raise ScenarioError(f"--set {item!r}: empty key")
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"--set {item!r}: value is not valid YAML: {exc}") from None
    return parts, value


def apply_sets(data: dict, sets: list[str]) -> dict:
    out = copy.deepcopy(data)
    for item in sets:
        parts, value = parse_set(item)
        cur = out
        for p in parts[:-1]:
            nxt = cur.get(p)
            if nxt is None:
                nxt = cur[p] = {}
            if not isinstance(nxt, dict):
                raise ScenarioError(f"--set {item!r}: {p!r} is not a mapping")
            cur = nxt
        cur[parts[-1]] = value
    return out


def load(
    name_or_path: str, *, sets: list[str] | None = None, mff: bool | str | None = None, preset: str | None = None
) -> dict:
    """Load, override and validate a scenario (built-in name or path); ``preset`` (``vs_bringup.presets``)
    is applied before ``sets``."""
    if preset is not None and preset not in presets.PRESETS:
        raise ScenarioError(f"--preset: unknown preset {preset!r} (known: {', '.join(presets.names())})")
    path = resolve_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ScenarioError(f"scenario file {path}: not valid YAML: {exc}") from None
    return from_data(data, str(path), sets=sets, mff=mff, preset=preset)


def from_data(
    data: Any, source: str, *, sets: list[str] | None = None, mff: bool | str | None = None, preset: str | None = None
) -> dict:
    """``load`` on a scenario already read (``source`` names it in errors): e.g. the resolved scenario a recording's
    metadata holds (``vs-replay``)."""
    if preset is not None and preset not in presets.PRESETS:
        raise ScenarioError(f"--preset: unknown preset {preset!r} (known: {', '.join(presets.names())})")
    origins: dict[tuple[str, ...], str] = {}  # key path -> what set it, when not the file
    if preset is not None and isinstance(data, dict):
        data = presets.apply(data, preset)
        for name, spec in (data.get("nodes") or {}).items():
            for k in presets.PRESETS[preset].get(spec.get("executable") if isinstance(spec, dict) else None, {}):
                origins[("nodes", name, "params", k)] = f"--preset {preset}"
    if sets:
        data = apply_sets(data if isinstance(data, dict) else {}, sets)
        for item in sets:
            parts, value = parse_set(item)
            origins[tuple(parts)] = f"--set {item}"
            for sub in _leaf_keys(value):  # e.g. --set nodes.servo.params={k_pp: 1.0}
                origins[tuple(parts) + sub] = f"--set {item}"
    if mff is not None and isinstance(data, dict):
        data["mff"] = mff
        origins[("mff",)] = f"--mff {mff}"
    s = validate(data, source)
    s["_source"] = source
    s["_preset"] = preset or ""
    check_start_pose(s, source)
    check_node_params(s, source, origins)
    return s


def check_start_pose(s: dict, source: str = "<scenario>") -> None:
    """A recogniser whose GA starts round the stated start pose (``initial_population: start``, the preset
    paper) needs one: the scenario's ``start_c_psi_m``, which vs-run also gives the sim (``node_params``), so
    the GA starts round the pose where the marker is. Else ``ScenarioError``."""
    for name, spec in s["nodes"].items():
        if spec["executable"] != "vs-recognition" or node_params(s, name).get("initial_population") != "start":
            continue
        if len(node_params(s, name).get("start_c_psi_m") or []) != 6:
            raise ScenarioError(
                f"scenario file {source}: nodes.{name}: initial_population start (the preset paper) needs the "
                "stated start pose (the scenario's start_c_psi_m, 6 values); this scenario states none (the built-in "
                "E1, E2 and E3 state the paper's c_psi_m(0))"
            )


def _leaf_keys(value: Any, prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    if not isinstance(value, dict):
        return [prefix] if prefix else []
    return [k for key, v in value.items() for k in _leaf_keys(v, prefix + (str(key),))]


def param_table(executable: str):
    """The ``params`` module of an executable (its ``SPECS``; imports no rclpy, no core, no robot model)."""
    return importlib.import_module(f"{PACKAGES[executable]}.params")


def node_settings(executable: str):
    """The ``settings`` module of an executable (``build(values) -> Settings``: the node's conversion at start;
    imports the package's cores)."""
    return importlib.import_module(f"{PACKAGES[executable]}.settings")


def _origin(source: str, origins: dict[tuple[str, ...], str]):
    def where(path: tuple[str, ...]) -> str:
        for n in range(len(path), 0, -1):  # the most specific --set that covers the key
            if path[:n] in origins:
                return origins[path[:n]]
        return f"scenario file {source}"

    return where


def check_node_params(s: dict, source: str = "<scenario>", origins: dict[tuple[str, ...], str] | None = None) -> None:
    """Every node's parameters (as ``node_params`` passes them): against its executable's table
    (``check_node_tables``), then through the node's own conversion at start (``check_node_settings``)."""
    check_node_tables(s, source, origins)
    check_node_settings(s, source, origins)


def check_node_tables(s: dict, source: str = "<scenario>", origins: dict[tuple[str, ...], str] | None = None) -> None:
    """Every node's parameters (as ``node_params`` passes them) against its executable's table: an unknown
    name, a wrong type or a value out of range raises ``ScenarioError`` naming where the value came from
    (the scenario file, a ``--set`` or a ``--preset``), the key and what is allowed. Reads only the tables."""
    from vs_interfaces.health import HEALTH_SPECS  # declared by every node (ros_main)
    from vs_interfaces.params import check_value

    shared = {p.name: p for p in HEALTH_SPECS}
    where = _origin(source, origins or {})
    for name, spec in s["nodes"].items():
        exe = spec["executable"]
        table = param_table(exe)
        by_name = {**table.SPEC_BY_NAME, **shared}
        params = node_params(s, name)
        for key, top in FORCED_FROM_TOP_KEYS.get(exe, {}).items():
            if top in s and key in spec["params"] and _table_value(exe, key, spec["params"][key]) != params[key]:
                path = ("nodes", name, "params", key)
                option = f" or vs-run {CLI_OPTIONS[top]}" if top in CLI_OPTIONS else ""
                raise ScenarioError(
                    f"{where(path)}: key {'.'.join(path)!r} = {spec['params'][key]!r} would be "
                    f"replaced by the scenario's {top!r} ({params[key]!r}); set {top!r} instead "
                    f"(--set {top}=...{option})"
                )
        for key, value in params.items():
            top = FROM_TOP_KEYS.get(exe, {}).get(key)
            path = (top,) if top and key not in spec["params"] else ("nodes", name, "params", key)
            dotted = ".".join(path)
            if key not in by_name:
                raise ScenarioError(
                    f"{where(path)}: key {dotted!r}: {exe} has no parameter {key!r}; "
                    f"its parameters: {', '.join(sorted(by_name))}"
                )
            p = by_name[key]
            try:
                check_value(p, _table_value(exe, key, value), strict=True)
            except ValueError as exc:
                raise ScenarioError(f"{where(path)}: key {dotted!r}: {exc} (allowed: {_allowed(p)})") from None


def check_node_settings(s: dict, source: str = "<scenario>", origins: dict[tuple[str, ...], str] | None = None) -> None:
    """Every node's parameters through the conversion the node runs at start (``settings.build``): what involves
    several parameters (e.g. a camera_fps that does not divide physics_rate) raises ``ScenarioError`` naming the
    origins of the node's values."""
    where = _origin(source, origins or {})
    for name, spec in s["nodes"].items():
        exe = spec["executable"]
        table = param_table(exe)
        params = node_params(s, name)
        try:
            node_settings(exe).build({k: v for k, v in params.items() if k in table.SPEC_BY_NAME})
        except ValueError as exc:
            given = {where(("nodes", name, "params", k)) for k in spec["params"]} | {f"scenario file {source}"}
            raise ScenarioError(f"{' / '.join(sorted(given))}: nodes.{name} ({exe}): {exc}") from None


def _table_value(executable: str, key: str, value: Any) -> Any:
    """A value as the node reads it (vs-recognition's ``mff`` takes its aliases, true / false for hand / off)."""
    return mff_mode(value) if executable == "vs-recognition" and key == "mff" else value


def _allowed(spec) -> str:
    kind = {
        "bool": "true or false",
        "int": "a whole number",
        "float": "a number",
        "str": "a string",
        "float_array": "a list of numbers",
        "str_array": "a list of strings",
    }[spec.kind]
    return kind + (f", {spec.constraints}" if spec.constraints else "")


RECORDER_NODE = "vs_record"  #: vs-record's node name


def node_params(s: dict, name: str) -> dict:
    """Parameters of node ``name`` with the scenario-wide values (clock mode, seed, mff, the start pose) filled in."""
    spec = s["nodes"][name]
    params = dict(spec["params"])
    exe = spec["executable"]
    start = s.get("start_c_psi_m")
    if exe == "vs-sim":
        params.setdefault("clock_mode", s["clock_mode"])
        params.setdefault("rig", s["rig"])
        if start is not None and params.get("marker_source") != "topic":  # a topic's marker (E3) places itself
            params["c_psi_m_at_start"] = list(start)
        # frame 0 (and in realtime, sim time) only after the whole graph (recorder included) has matched and stayed
        # so 3 s
        params.setdefault("startup_settle", 3.0)
        others = [EXECUTABLES[sp["executable"]] for n, sp in s["nodes"].items() if sp["executable"] != "vs-sim"]
        recorder = [RECORDER_NODE] if s["record"]["enabled"] else []
        params.setdefault("startup_wait_for_nodes", recorder + others or [""])
    if exe == "vs-recognition":
        params["mff"] = s["mff"]
        if start is not None:
            params["start_c_psi_m"] = list(start)
        # wait (wall clock) for a late frame joint state rather than skip MFF: reproducible under load
        params.setdefault("joint_state_wait", 0.5)
        params.setdefault("seed", s["seed"])
        # its first messages reach the recorder also when it joins a running graph (a respawn, issue #17): when
        # the recorder records every topic, it must be seen subscribing to each of the node's
        rec = s["record"]
        if rec["enabled"] and not rec["topics"]:
            params.setdefault("publish_match_wait_for_nodes", [RECORDER_NODE])
    return params


def start_order(s: dict) -> list[str]:
    return sorted(s["nodes"], key=lambda n: START_ORDER.index(s["nodes"][n]["executable"]))
