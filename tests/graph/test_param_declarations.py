"""Each node declares its table's parameters with description, constraints and ROS range (in-process rclpy
node; the table is the one vs-run checks scenarios against)."""

import pytest

from vs_interfaces.runtime import prepare_environment


@pytest.fixture
def make_node():
    prepare_environment()
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=231)
    nodes = []

    def make(*overrides):
        args = ["--ros-args"] + [a for o in overrides for a in ("-p", o)] if overrides else []
        n = rclpy.create_node(f"decl{len(nodes)}", context=ctx, cli_args=args)
        nodes.append(n)
        return n

    yield make
    for n in nodes:
        n.destroy_node()
    rclpy.try_shutdown(context=ctx)


def test_declarations_carry_description_constraints_and_range(make_node):
    from vs_interfaces.ros_main import declare_parameters
    from vs_servo.params import SPECS as SERVO
    from vs_sim.params import SPECS as SIM

    node = make_node("k_pp:=2", "image_width:=64.0")  # an int for a float, a float for an int: accepted
    servo = declare_parameters(node, SERVO, {"joint_velocity_limits": [1.0] * 7})
    assert node.get_parameter("joint_velocity_limits").value == [1.0] * 7  # a default the node fills in
    assert servo["k_pp"] == 2 and set(servo) == {s.name for s in SERVO}
    d = node.describe_parameter("k_pp")
    assert "K_Pp of Eq. (10)" in d.description and d.additional_constraints == "in [0.0, 20.0]"
    assert d.read_only  # read once, at start: rclpy refuses a later set (tests/graph/test_read_only_params.py)
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, 20.0)
    assert node.describe_parameter("goal_mode").additional_constraints == "one of constant, sinusoid, topic"
    other = make_node("image_width:=64.0")
    sim = declare_parameters(other, SIM)
    r = other.describe_parameter("physics_rate").integer_range[0]
    assert (r.from_value, r.to_value) == (100, 20000) and sim["image_width"] == 64.0


@pytest.mark.parametrize("override,name", [("k_pp:=-1.0", "k_pp"), ("damping:=2.0", "damping")])
def test_a_value_outside_the_ros_range_is_refused_naming_the_parameter(make_node, override, name):
    from vs_interfaces.ros_main import declare_parameters
    from vs_servo.params import SPECS

    with pytest.raises(ValueError, match=rf"^parameter {name} is outside \["):
        declare_parameters(make_node(override), SPECS, {"joint_velocity_limits": [1.0] * 7})
