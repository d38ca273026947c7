"""Scenario files are data only and are validated before anything starts."""

import pytest
import yaml

from vs_bringup import scenario as sc


def _write(tmp_path, data, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return p


GOOD = {"name": "t", "duration": 2.0, "nodes": {"sim": {"executable": "vs-sim", "params": {"camera_fps": 30}}}}


def test_builtin_scenarios_validate():
    names = sc.builtin_names()
    for required in ("e1_step", "e2_dynamic", "e3_moving_target"):
        assert required in names
    for n in names:
        s = sc.load(n)
        assert s["duration"] > 0
        for mff, mode in (
            (True, "hand"),
            (False, "off"),
            ("on", "hand"),
            ("off", "off"),
            ("hand", "hand"),
            ("hand_target", "hand_target"),
        ):
            s = sc.load(n, mff=mff)
            rec = [k for k, v in s["nodes"].items() if v["executable"] == "vs-recognition"]
            assert rec and all(sc.node_params(s, k)["mff"] == mode for k in rec)


def test_unknown_mff_mode_is_refused_naming_it():
    with pytest.raises(sc.ScenarioError, match="key 'mff' = 'hand_and_foot' is unknown"):
        sc.load("e1_step", mff="hand_and_foot")
    with pytest.raises(sc.ScenarioError, match="'mff'"):
        sc.load("e1_step", sets=["mff=sideways"])


@pytest.mark.parametrize(
    "mutate,match",
    [
        (lambda d: d.update(durations=3), "unknown key 'durations'"),
        (lambda d: d.update(duration=-1), "key 'duration' must be a positive number"),
        (lambda d: d.update(clock_mode="fast"), "key 'clock_mode' must be lockstep or realtime"),
        (lambda d: d["nodes"]["sim"].update(executable="rm"), "key 'nodes.sim.executable' must be one of"),
        (lambda d: d["nodes"]["sim"].update(exec="vs-sim"), "unknown key 'nodes.sim.exec'"),
        (lambda d: d["nodes"]["sim"]["params"].update(x={"nested": 1}), "key 'nodes.sim.params.x'"),
        (lambda d: d.update(record={"images": "sometimes"}), "key 'record.images'"),
        (lambda d: d.update(seed=1.5), "key 'seed' must be a non-negative integer"),
        (lambda d: d.pop("name"), "key 'name' is required"),
        (lambda d: d["nodes"]["sim"].update(respawn="yes"), "key 'nodes.sim.respawn'"),
    ],
)
def test_bad_scenarios_name_file_and_key(tmp_path, mutate, match):
    import copy

    d = copy.deepcopy(GOOD)
    mutate(d)
    p = _write(tmp_path, d)
    with pytest.raises(sc.ScenarioError, match=match) as e:
        sc.load(str(p))
    assert str(p) in str(e.value)


def test_yaml_is_data_only(tmp_path):
    p = _write(tmp_path, "name: !!python/object/apply:os.system ['echo pwned']\nnodes: {}\n")
    with pytest.raises(sc.ScenarioError, match="not valid YAML"):
        sc.load(str(p))


def test_set_overrides_and_parse():
    s = sc.load("e1_step", sets=["duration=3.5", "nodes.servo.params.goal_c_psi_m=[0.0, 0.0, 1.0, 0.0, 0.0, 0.0]"])
    assert s["duration"] == 3.5
    assert s["nodes"]["servo"]["params"]["goal_c_psi_m"] == [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    with pytest.raises(sc.ScenarioError, match="expected key=value"):
        sc.load("e1_step", sets=["duration"])


def test_unknown_scenario_lists_builtins():
    with pytest.raises(sc.ScenarioError, match="e1_step"):
        sc.load("no_such_scenario")


def test_start_order_puts_sim_last():
    s = sc.load("e3_moving_target")
    order = sc.start_order(s)
    assert s["nodes"][order[-1]]["executable"] == "vs-sim"


# --- node parameters against the nodes' tables (vs_*/params.py SPECS) ----------------------------------------
def _e1_with_servo_params(tmp_path, **params):
    d = yaml.safe_load((sc.builtin_dir() / "e1_step.yaml").read_text())
    d["nodes"]["servo"]["params"].update(params)
    return _write(tmp_path, d, "mine.yaml")


@pytest.mark.parametrize(
    "params,sets,match",
    [
        # unknown name: the allowed names are listed
        (
            {"kp_position": 2.0},
            [],
            r"key 'nodes.servo.params.kp_position': vs-servo has no parameter 'kp_position'; "
            r"its parameters: .*\bk_pp\b",
        ),
        (
            {},
            ["nodes.servo.params.kp_position=2.0"],
            r"^--set nodes.servo.params.kp_position=2.0: key "
            r"'nodes.servo.params.kp_position': vs-servo has no parameter",
        ),
        # wrong type
        (
            {"k_pp": "fast"},
            [],
            r"key 'nodes.servo.params.k_pp': parameter k_pp must be a number, got 'fast' "
            r"\(allowed: a number, in \[0.0, 20.0\]\)",
        ),
        (
            {},
            ["nodes.servo.params.k_pp=fast"],
            r"^--set nodes.servo.params.k_pp=fast: key 'nodes.servo.params.k_pp': "
            r"parameter k_pp must be a number",
        ),
        (
            {"goal_mode": 3},
            [],
            r"key 'nodes.servo.params.goal_mode': parameter goal_mode must be a string.*"
            r"one of constant, sinusoid, topic",
        ),
        ({}, ["nodes.sim.params.render_room=1"], r"^--set nodes.sim.params.render_room=1: .*must be true or false"),
        # out of range
        ({"k_pp": -1.0}, [], r"key 'nodes.servo.params.k_pp': parameter k_pp = -1 is outside \[0, 20\]"),
        (
            {},
            ["nodes.servo.params.k_pp=25"],
            r"^--set nodes.servo.params.k_pp=25: key 'nodes.servo.params.k_pp': "
            r"parameter k_pp = 25 is outside \[0, 20\]",
        ),
        ({}, ["nodes.servo.params.goal_c_psi_m=[0, 0, 1]"], r"^--set .*goal_c_psi_m needs 6 values"),
        (
            {},
            ["nodes.servo.params.feedforward=psychic"],
            r"^--set .*feedforward = 'psychic' is unknown; "
            r"expected one of: none, goal, goal_target",
        ),
        (
            {},
            ["nodes.recognition.params.target_twist_shrinkage=-1"],
            r"^--set .*target_twist_shrinkage = -1 is outside \[0, 1000\]",
        ),
    ],
)
def test_node_parameters_are_checked_against_the_nodes_tables(tmp_path, params, sets, match):
    p = _e1_with_servo_params(tmp_path, **params)
    with pytest.raises(sc.ScenarioError, match=match) as e:
        sc.load(str(p), sets=sets)
    if not sets:
        assert str(e.value).startswith(f"scenario file {p}: ")


def test_preset_values_and_combinations_are_checked_naming_their_origin(tmp_path):
    with pytest.raises(
        sc.ScenarioError,
        match=r"^--set nodes.sim.params.physics_rate=1000 / scenario file .*: "
        r"nodes.sim \(vs-sim\): parameter camera_fps 30.0 Hz must divide",
    ):
        sc.load("e1_step", sets=["nodes.sim.params.physics_rate=1000"])  # each value fine, the pair is not
    assert sc.load("e2_dynamic", preset="paper")["nodes"]["sim"]["params"]["realistic"] is True


def test_a_node_mff_that_the_scenario_mff_would_replace_is_refused():
    """--set nodes.recognition.params.mff that the scenario's own mff would replace is refused, naming the key to
    set instead (so a run never records another MFF mode than the one asked for)."""
    with pytest.raises(
        sc.ScenarioError,
        match=r"^--set nodes.recognition.params.mff=hand_target: key "
        r"'nodes.recognition.params.mff' = 'hand_target' would be replaced by "
        r"the scenario's 'mff' \('hand'\); set 'mff' instead",
    ):
        sc.load(
            "e2_dynamic",
            sets=["nodes.servo.params.feedforward=goal_target", "nodes.recognition.params.mff=hand_target"],
        )
    s = sc.load("e2_dynamic", sets=["nodes.servo.params.feedforward=goal_target", "mff=hand_target"])
    assert sc.node_params(s, "recognition")["mff"] == "hand_target"
    assert sc.load("e2_dynamic", sets=["nodes.recognition.params.mff=true"])["mff"] == "hand"  # the same: fine


def test_every_builtin_scenario_and_preset_passes_the_tables():
    from vs_bringup import presets

    for n in sc.builtin_names():
        for preset in (None, *presets.names()):
            s = sc.load(n, preset=preset)
            for name in s["nodes"]:
                table = sc.param_table(s["nodes"][name]["executable"])
                assert set(sc.node_params(s, name)) <= set(table.SPEC_BY_NAME)


def test_the_parameters_every_node_declares_are_accepted():
    s = sc.load("e1_step", sets=["nodes.servo.params.fault_inject_raise=/recognition/pose_estimate"])
    assert sc.node_params(s, "servo")["fault_inject_raise"] == "/recognition/pose_estimate"
    with pytest.raises(sc.ScenarioError, match="fault_inject_raise must be a string"):
        sc.load("e1_step", sets=["nodes.servo.params.fault_inject_raise=3"])


def test_the_help_example_is_accepted_and_reaches_the_node(capsys):
    import re

    from vs_bringup import run

    with pytest.raises(SystemExit):
        run.main(["run", "--help"])
    helptext = " ".join(capsys.readouterr().out.split())
    example = re.search(r"(nodes\.\w+\.params\.\w+)=(\S+?)[ ,)]", helptext)
    assert example, helptext
    s = sc.load("e1_step", sets=[example.group(0)[:-1]])
    node, key = example.group(1).split(".")[1], example.group(1).split(".")[3]
    assert sc.node_params(s, node)[key] == yaml.safe_load(example.group(2))


def test_vs_run_exits_2_before_any_process(tmp_path, capsys):
    from vs_bringup import run

    out = tmp_path / "o"
    assert run.main(["e1_step", "--set", "nodes.servo.params.kp_position=2.0", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("vs-run: --set nodes.servo.params.kp_position=2.0: key 'nodes.servo.params.kp_position'")
    assert "k_pp" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.process
def test_checking_a_scenario_imports_no_rclpy():
    import subprocess
    import sys

    code = (
        "import sys; from vs_bringup import scenario as sc; sc.load('e3_moving_target', preset='paper'); "
        "bad = [m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.')]; assert not bad, bad"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


@pytest.mark.process
def test_the_tables_and_their_check_import_no_robot_model():
    """Importing the scenario checker and every node's table, and checking every built-in scenario against the
    tables, loads no Pinocchio and reads no URDF: the tables are leaves (only ``settings.build``, the node's own
    conversion, builds the cores)."""
    import subprocess
    import sys

    code = (
        "import sys, builtins; from pathlib import Path\n"
        "opened = []; real_open = builtins.open\n"
        "def spy(f, *a, **k):\n"
        "    opened.append(str(f)); return real_open(f, *a, **k)\n"
        "builtins.open = spy\n"
        "from vs_bringup import scenario as sc\n"
        "for exe in sc.PACKAGES: sc.param_table(exe)\n"
        "for n in sc.builtin_names():\n"
        "    s = sc.validate(__import__('yaml').safe_load(Path(sc.resolve_path(n)).read_text()), n)\n"
        "    sc.check_start_pose(s); sc.check_node_tables(s)\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('pinocchio', 'pybullet', 'rclpy')]\n"
        "assert not bad, bad\n"
        "assert not [f for f in opened if f.endswith('.urdf')], opened\n"
        "nodes = ('vs_sim', 'vs_servo', 'vs_recognition', 'vs_mobile_target')\n"
        "own = [m for m in sys.modules if m.split('.')[0] in nodes and m.split('.')[-1] not in ('params', *nodes)]\n"
        "assert not own, own  # only the tables of the node packages\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr


def test_the_start_pose_is_stated_once_and_reaches_both_nodes():
    s = sc.load("e1_step", preset="paper")
    assert sc.node_params(s, "recognition")["start_c_psi_m"] == sc.node_params(s, "sim")["c_psi_m_at_start"]
    assert sc.node_params(s, "sim")["c_psi_m_at_start"] == s["start_c_psi_m"]
    moved = [0.0, 0.0, 1.2, 0.0, 0.0, 0.0]
    s = sc.load("e1_step", preset="paper", sets=[f"start_c_psi_m={moved}"])  # moves the marker and the GA
    assert sc.node_params(s, "sim")["c_psi_m_at_start"] == moved == sc.node_params(s, "recognition")["start_c_psi_m"]
    for key in ("nodes.sim.params.c_psi_m_at_start", "nodes.recognition.params.start_c_psi_m"):
        with pytest.raises(
            sc.ScenarioError, match=rf"^--set {key}=.*would be replaced by the scenario's 'start_c_psi_m'"
        ):
            sc.load("e1_step", preset="paper", sets=[f"{key}={moved}"])
    with pytest.raises(
        sc.ScenarioError, match=r"^--set start_c_psi_m=.*: key 'start_c_psi_m': parameter start_c_psi_m"
    ):
        sc.load("e1_step", sets=["start_c_psi_m=[0.0, 0.0, 12.0, 0.0, 0.0, 0.0]"])  # outside the recogniser's range
    with pytest.raises(sc.ScenarioError, match="key 'start_c_psi_m' must be the start pose"):
        sc.load("e1_step", sets=["start_c_psi_m=[0.0, 0.0, 1.2]"])
    e3 = sc.load("e3_moving_target")  # the marker rides the robot: the start pose is the recogniser's only
    assert "c_psi_m_at_start" not in sc.node_params(e3, "sim")
    assert sc.node_params(e3, "recognition")["start_c_psi_m"] == e3["start_c_psi_m"]


@pytest.mark.parametrize(
    "value,mode", [(True, "hand"), ("true", "hand"), ("on", "hand"), (False, "off"), ("false", "off")]
)
def test_the_scenario_mff_takes_the_recognisers_aliases(value, mode):
    from vs_recognition.params import MFF_ALIASES

    assert MFF_ALIASES[value] == mode
    s = sc.load("e1_step", sets=[f"mff='{value}'" if isinstance(value, str) else f"mff={str(value).lower()}"])
    assert s["mff"] == mode == sc.node_params(s, "recognition")["mff"]
    with pytest.raises(sc.ScenarioError, match="key 'mff' = 'hands' is unknown"):
        sc.load("e1_step", sets=["mff=hands"])


def test_the_paper_preset_needs_a_stated_start_pose(tmp_path):
    """The paper's GA starts round ᶜψ_M(0): a scenario that states none is refused with the reason, before any node
    starts (the random-start variant runs it)."""
    text = (sc.builtin_dir() / "e3_moving_target.yaml").read_text()
    lines = [ln for ln in text.splitlines() if not ln.startswith("start_c_psi_m:")]
    assert len(lines) == len(text.splitlines()) - 1
    f = tmp_path / "no_start.yaml"
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(sc.ScenarioError, match="initial_population start .* needs the stated start pose"):
        sc.load(str(f), preset="paper")
    assert sc.node_params(sc.load(str(f), preset="paper_random_start"), "recognition")["initial_population"] == "box"
