"""Every node reads its parameters once, at start, and declares them read-only: a runtime ``ros2 param set`` (a
``set_parameters`` request through rclpy's parameter client) is refused by rclpy itself, and the value stays.

The four nodes run in one graph (``shared_ros_graph``), idle: vs-sim waits in its start gate for a node that never
comes, so nothing is published and the others wait for their inputs."""

from __future__ import annotations

import pytest
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient

from vs_interfaces.health import HEALTH_SPECS

pytestmark = pytest.mark.graph

#: executable -> (its ROS node name, a parameter of its table and a value of the parameter's type it does not have)
NODES = {
    "vs-sim": ("vs_sim", "camera_fps", 60.0),
    "vs-recognition": ("vs_recognition", "population", 50),
    "vs-servo": ("vs_servo", "k_pp", 2.0),
    "vs-mobile-target": ("vs_mobile_target", "turn_period", 20.0),
}
#: declared by every node beside its table (ros_main.NodeHealth)
SHARED = (HEALTH_SPECS[0].name, "/joint_states")
CASES = [(exe, param, value) for exe, (_, param, value) in NODES.items()]
CASES += [(exe, *SHARED) for exe in NODES]


@pytest.fixture(scope="class")
def graph(shared_ros_graph):
    g = shared_ros_graph
    for exe in NODES:
        params = {"startup_wait_for_nodes": ["no_such_node"], "startup_timeout": 3600.0} if exe == "vs-sim" else {}
        g.start_node(exe, params)
    return g


class TestRuntimeParameterSets:
    @pytest.mark.parametrize("exe, param, value", CASES, ids=[f"{c[0]}:{c[1]}" for c in CASES])
    def test_a_set_of_a_read_only_parameter_is_refused_and_the_value_stays(self, graph, exe, param, value):
        g = graph
        client = AsyncParameterClient(g.node, NODES[exe][0])
        g.spin_until(lambda: client.services_are_ready(), 90, what=f"{exe}'s parameter services")
        before = client.get_parameters([param])
        g.spin_until(before.done, 30, what=f"{exe}'s {param}")
        old = Parameter.from_parameter_msg(_named(param, before.result().values[0])).value
        assert old != value, f"pick a value {param} does not have"

        done = client.set_parameters([Parameter(param, value=value)])
        g.spin_until(done.done, 30, what=f"the answer to setting {exe}'s {param}")
        (result,) = done.result().results
        assert not result.successful and "read-only" in result.reason, result

        after = client.get_parameters([param])
        g.spin_until(after.done, 30, what=f"{exe}'s {param} after the set")
        assert Parameter.from_parameter_msg(_named(param, after.result().values[0])).value == old
        described = client.describe_parameters([param])
        g.spin_until(described.done, 30, what=f"{exe}'s {param} descriptor")
        assert described.result().descriptors[0].read_only


def _named(name, value):
    from rcl_interfaces.msg import Parameter as ParameterMsg

    return ParameterMsg(name=name, value=value)
