"""The plant applies commands from its expected controller only (``expected_controller``).

A guard against mistakes and stray nodes (a second controller started by hand, a
``ros2 topic pub`` left running), not authentication: without DDS Security a node name
can be forged.
"""
import time

import numpy as np
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from space_docking.nodes.apm_controller import ApmControl1
from space_docking.nodes.common import make_executor
from space_docking.nodes.plant_simulator import PlantSimulator
from space_docking.run import simulate_scenario
from space_docking.scenario import load_scenario

DURATION = 2.0


def ros_args(scenario):
    return ["--ros-args"] + sum((["--params-file", str(f)] for f in scenario.files), [])


def test_commands_of_a_stray_publisher_are_rejected_and_counted(ros_context):
    """A stray node answers every state first, with large efforts, on effort_command: the
    plant rejects each (foreign_publisher), reports the node by name and endpoint GID, and
    the run equals the in-process one bit for bit (not one stray command applied).

    Catches: a plant that applies the first answer of a step whoever sent it (the stray
    one would change the trajectory), one that counts the stray commands under another
    kind or not at all, a report that forgets the graph's foreign publishers."""
    import rclpy
    sc = load_scenario("space_robot_control1")
    ns = "/" + sc.namespace
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=ros_args(sc),
                           parameter_overrides=[
                               Parameter("duration", value=DURATION),
                               Parameter("expected_controller", value=f"{ns}/apm_control1")])
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=ros_args(sc))
    stray = rclpy.create_node("stray", namespace=sc.namespace, context=ros_context)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pub = stray.create_publisher(JointState, "effort_command", qos)
    actuated = list(plant.actuated)

    def answer(m):  # the stray node answers each state, before the controller if it can
        cmd = JointState()
        cmd.header.stamp = m.header.stamp
        cmd.name = actuated
        cmd.effort = [5.0] * len(actuated)
        pub.publish(cmd)

    stray.create_subscription(JointState, "joint_states", answer, qos)
    states = {}
    stray.create_subscription(
        JointState, "joint_states",
        lambda m: states.setdefault(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                                    (list(m.position), list(m.velocity))), qos)
    ex = make_executor(ros_context)
    for n in (stray, plant, ctrl):
        ex.add_node(n)
    ex.spin_until_future_complete(plant.done, timeout_sec=60)
    end = time.monotonic() + 1.0
    while time.monotonic() < end and len(states) < plant.cfg.steps + 1:
        ex.spin_once(timeout_sec=0.05)
    rep = plant.report()
    for n in (stray, plant, ctrl):
        n.destroy_node()
    assert plant.done.result() == 0
    c = rep["commands"]
    assert c["rejected"]["foreign_publisher"] >= plant.cfg.steps // 2, c
    assert [f["node"] for f in c["foreign_publishers"]] == [f"{ns}/stray"], c
    assert len(c["foreign_publishers"][0]["gid"]) >= 32
    ref = simulate_scenario(sc, {"plant_simulator": {"duration": DURATION}}).trajectory
    keys = [k * plant.cfg.dt_ns for k in range(ref.t.size)]
    got = [i for i, k in enumerate(keys) if k in states]
    assert len(got) >= ref.t.size - 2
    q = np.array([states[keys[i]][0] for i in got])
    v = np.array([states[keys[i]][1] for i in got])
    assert np.array_equal(q, ref.q[got]) and np.array_equal(v, ref.v[got])


def test_no_expected_controller_accepts_any_publisher(ros_context):
    """``expected_controller`` empty (a plant started by hand): the old behaviour, any
    publisher's valid command applies; nothing is counted as foreign."""
    sc = load_scenario("space_robot_control1")
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=ros_args(sc),
                           parameter_overrides=[Parameter("duration", value=0.5)])
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=ros_args(sc))
    ex = make_executor(ros_context)
    for n in (plant, ctrl):
        ex.add_node(n)
    ex.spin_until_future_complete(plant.done, timeout_sec=60)
    rep = plant.report()
    for n in (plant, ctrl):
        n.destroy_node()
    assert plant.done.result() == 0
    assert rep["commands"]["rejected"]["foreign_publisher"] == 0
    assert rep["commands"]["foreign_publishers"] == []
