"""ros2_control's topics (issue 17): the plant standing in for a ros2_control robot, a
controller in front of one.

In process: the plant in ``command_interface: ros2_control`` drops a wrong-length and a
non-finite Float64MultiArray (counted by kind) and holds the last good command, in the
``joints`` order given (not the model's); a controller reads /joint_states with the names
shuffled and answers in its ``joints`` order. Over DDS (processes, real time, 5 s): the
docking through these topics gives the same hand trajectory as the native real-time run,
within what the clock allows. Catches values applied to the wrong joints (order), a bad
message applied, a state read by position instead of by name.
"""
import math
import os
import time

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
JOINTS = ["hand_joint", "arm1_joint", "arm2_joint"]  # not the model's order


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.01)
    return cond()


def _args():
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control2")
    return sc, ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])


def test_plant_takes_ros2_control_commands(ros_context):
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    sc, args = _args()
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[
                               Parameter("mode", value="realtime"),
                               Parameter("duration", value=30.0),
                               Parameter("command_interface", value="ros2_control"),
                               Parameter("ros2_control.joints", value=JOINTS)])
    node = rclpy.create_node("robot_side", namespace=sc.namespace, context=ros_context)
    pub = node.create_publisher(Float64MultiArray, "effort_controller/commands", QOS)
    states = []
    node.create_subscription(JointState, "/joint_states", states.append, QOS)
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(node)
    assert spin_until(ex, lambda: plant._started, 15.0)
    pub.publish(Float64MultiArray(data=[3.0, 1.0, 2.0]))  # hand, arm1, arm2
    assert spin_until(ex, lambda: plant.counts["accepted"] == 1, 5.0)
    pub.publish(Float64MultiArray(data=[1.0, 2.0]))  # wrong length: dropped
    pub.publish(Float64MultiArray(data=[1.0, math.nan, 2.0]))  # non-finite: dropped
    assert spin_until(ex, lambda: plant.counts["received"] == 3, 5.0)
    n = len(states)
    assert spin_until(ex, lambda: len(states) >= n + 5, 5.0)
    # the held command, in the model's order (arm1, arm2, hand), and no stale zeroing
    assert list(states[-1].effort)[3:] == [1.0, 2.0, 3.0]
    assert plant.rejected["length_mismatch"] == 1 and plant.rejected["non_finite"] == 1
    assert plant.counts["accepted"] == 1
    plant.request_stop("test")
    spin_until(ex, lambda: plant.done.done(), 5.0)
    plant.destroy_node()
    node.destroy_node()


def test_controller_reads_joint_states_by_name(ros_context):
    """The same state with the names shuffled: the same efforts as the law in process,
    sent in the joints order."""
    from space_docking.nodes.apm_controller import ApmControl2
    from space_docking.nodes.common import make_executor
    from space_docking.sim.config import configs
    sc, args = _args()
    ctrl = ApmControl2(context=ros_context, namespace=sc.namespace, cli_args=args,
                       parameter_overrides=[Parameter("command_interface", value="ros2_control"),
                                            Parameter("ros2_control.joints", value=JOINTS)])
    node = rclpy.create_node("robot_side", namespace=sc.namespace, context=ros_context)
    got = []
    node.create_subscription(Float64MultiArray, "effort_controller/commands", got.append, QOS)
    pub = node.create_publisher(JointState, "/joint_states", QOS)
    ex = make_executor(ros_context)
    ex.add_node(ctrl)
    ex.add_node(node)
    pc, cc = configs(sc)
    q = pc.q0 + np.array([0.1, -0.2, 0.05, 0.1, 0.2, -0.1])
    v = np.array([0.01, 0.02, -0.01, 0.03, -0.02, 0.01])
    order = [5, 0, 3, 2, 4, 1]
    msg = JointState(name=[pc.model.joint_names[i] for i in order],
                     position=[float(q[i]) for i in order], velocity=[float(v[i]) for i in order])
    assert spin_until(ex, lambda: pub.get_subscription_count() >= 1
                      and ctrl.pub_cmd.get_subscription_count() >= 1, 5.0)
    pub.publish(msg)
    assert spin_until(ex, lambda: len(got) == 1, 5.0)
    tau, _ = cc.law(0.0, q, v, None)
    expected = dict(zip(pc.model.actuated_joints, np.asarray(tau).tolist()))
    assert list(got[0].data) == pytest.approx([expected[j] for j in JOINTS], rel=1e-12)
    ctrl.destroy_node()
    node.destroy_node()


def test_docking_through_ros2_control_topics_matches_native_real_time(tmp_path):
    """5 s of the docking in real time, native and through ros2_control's topics: the hand
    final positions agree to 1e-4 m (measured: identical to the last digit when no period is late)
    and the states are as many."""
    from space_docking.analysis.from_bag import load_run
    from space_docking.run import launch_scenario, realtime_overrides
    runs = {}
    for i, mode in enumerate(("native", "ros2_control")):
        ov = realtime_overrides("space_robot_control2", None, {
            "plant_simulator": {"duration": 5.0, "command_interface": mode},
            "apm_control2": {"command_interface": mode}})
        domain = 120 + (os.getpid() * 7 + 83 + i) % 100
        res = launch_scenario("space_robot_control2", tmp_path / mode, ov, domain_id=domain,
                              timeout=120)
        assert res.ok, res.returncodes
        runs[mode] = load_run(res.bag)
        # the commands went where the mode says: ros2_control's Float64MultiArray topic
        # (no native effort_command at all), or the native one
        from space_docking.bag import read_bag
        topics = read_bag(res.bag).topics
        counts = {t: topics[t].message_count for t in
                  ("/space_robot/effort_controller/commands", "/space_robot/effort_command")
                  if t in topics}
        used = ("/space_robot/effort_controller/commands" if mode == "ros2_control"
                else "/space_robot/effort_command")
        assert set(counts) == {used} and counts[used] >= 500, (mode, counts)
    a, b = runs["native"], runs["ros2_control"]
    assert a.trajectory.t.size == b.trajectory.t.size == 501
    pa = a.plant.model.end_effector(a.trajectory.q[-1])
    pb = b.plant.model.end_effector(b.trajectory.q[-1])
    assert np.abs(pa[:2] - pb[:2]).max() < 1e-4  # [m]; a late period may delay one command
