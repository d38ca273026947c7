"""Scenario files are data only and are validated before anything starts."""
import pytest
import yaml

from vs_bringup import scenario as sc


def _write(tmp_path, data, name="s.yaml"):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return p


GOOD = {"name": "t", "duration": 2.0, "nodes": {"sim": {"executable": "vs-sim", "params": {"a": 1}}}}


def test_builtin_scenarios_validate():
    names = sc.builtin_names()
    for required in ("e1_step", "e2_dynamic", "e3_moving_target"):
        assert required in names
    for n in names:
        s = sc.load(n)
        assert s["duration"] > 0
        for mff, mode in ((True, "hand"), (False, "off"), ("on", "hand"), ("off", "off"), ("hand", "hand"),
                          ("hand_target", "hand_target")):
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
    s = sc.load("e1_step", sets=["duration=3.5", "nodes.servo.params.new_param=[1.0, 2.0]"])
    assert s["duration"] == 3.5
    assert s["nodes"]["servo"]["params"]["new_param"] == [1.0, 2.0]
    with pytest.raises(sc.ScenarioError, match="expected key=value"):
        sc.load("e1_step", sets=["duration"])


def test_unknown_scenario_lists_builtins():
    with pytest.raises(sc.ScenarioError, match="e1_step"):
        sc.load("no_such_scenario")


def test_start_order_puts_sim_last():
    s = sc.load("e3_moving_target")
    order = sc.start_order(s)
    assert s["nodes"][order[-1]]["executable"] == "vs-sim"
