"""Lockstep over DDS with a free flyer (issue 15): the arm joints in ``joint_states``, the
base pose and twist in ``base/odom`` with the same stamp, paired by the controller; the run
equals the in-process one bit for bit.

Nodes in the test process (as test_lockstep_dds.py); the 3-D control-2 scenario shortened
to 2 s (200 states). Catches: a controller that evaluates the law on a joint state paired
with another step's odometry, an odometry twist in world axes where the model takes the base
frame, a quaternion reordered on the way, any float lost in transit.
"""
import time

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from space_docking.nodes.apm_controller import ApmControl2
from space_docking.nodes.common import make_executor
from space_docking.nodes.plant_simulator import PlantSimulator
from space_docking.run import simulate_scenario
from space_docking.scenario import load_scenario
from test_lockstep_dds import ros_args

DURATION = 2.0


def run_over_dds(ctx, scenario, deadline=60.0, duration=DURATION, setup=None):
    """Plant, controller and a probe recording joint_states, base/odom, effort_command and
    the controller's internals by stamp [ns]; ``setup(plant, ctrl)`` before they spin."""
    import rclpy

    ns = scenario.namespace
    plant = PlantSimulator(context=ctx, namespace=ns, cli_args=ros_args(scenario),
                           parameter_overrides=[Parameter("duration", value=duration)])
    ctrl = ApmControl2(context=ctx, namespace=ns, cli_args=ros_args(scenario))
    if setup is not None:
        setup(plant, ctrl)
    probe = rclpy.create_node("probe", namespace=ns, context=ctx)
    got = {"states": {}, "odom": {}, "commands": {}, "internals": {}}

    def key(m):
        return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec

    for topic, typ, name in (("joint_states", JointState, "states"),
                             ("base/odom", Odometry, "odom"),
                             ("effort_command", JointState, "commands"),
                             ("apm_control2/internals", JointState, "internals")):
        probe.create_subscription(typ, topic, lambda m, d=got[name]: d.setdefault(key(m), m),
                                  1000)
    ex = make_executor(ctx)
    for n in (plant, ctrl, probe):
        ex.add_node(n)
    ex.spin_until_future_complete(plant.done, timeout_sec=deadline)
    end = time.monotonic() + 1.0
    while time.monotonic() < end and len(got["internals"]) < plant.cfg.steps + 1:
        ex.spin_once(timeout_sec=0.05)
    code = plant.done.result() if plant.done.done() else None
    for n in (plant, ctrl, probe):
        n.destroy_node()
    return code, plant, ctrl, got


def test_free_flyer_lockstep_equals_in_process(ros_context):
    sc = load_scenario("space_robot3d_control2")
    code, plant, ctrl, got = run_over_dds(ros_context, sc)
    assert code == 0
    states, odoms, commands, internals = (got[k] for k in ("states", "odom", "commands",
                                                            "internals"))
    ref = simulate_scenario(sc, {"plant_simulator": {"duration": DURATION}}).trajectory
    model = plant.model
    dt_ns = plant.cfg.dt_ns
    keys = [k * dt_ns for k in range(ref.t.size)]
    seen = [k for k in keys if k in states and k in odoms]
    assert len(seen) >= ref.t.size - 2
    for key in seen:
        i = keys.index(key)
        o = odoms[key]
        p, r = o.pose.pose.position, o.pose.pose.orientation
        lin, ang = o.twist.twist.linear, o.twist.twist.angular
        assert o.child_frame_id == "base"
        q, v = model.join_state(states[key].position, states[key].velocity,
                                (p.x, p.y, p.z, r.x, r.y, r.z, r.w),
                                (lin.x, lin.y, lin.z, ang.x, ang.y, ang.z))
        np.testing.assert_array_equal(q, ref.q[i])  # bit for bit
        np.testing.assert_array_equal(v, ref.v[i])
        if key in commands:
            np.testing.assert_array_equal(commands[key].effort, ref.tau[i])
        if key in internals:  # W = T + V: T needs the base twist the controller paired
            info = dict(zip(internals[key].name, internals[key].position))
            assert info["W"] == ref.info["W"][i] and info["T"] == ref.info["T"][i]
    assert sum(k in internals for k in seen) >= len(seen) - 2
    assert list(states[seen[0]].name) == list(model.actuated_joints)  # the arm joints only
    assert ctrl.commands >= ref.t.size - 1


def test_odometry_after_its_joint_states_is_waited_for(ros_context):
    """The plant sends base/odom before joint_states and only joint_states wakes the
    controller, which takes base/odom from a subscription no executor spins. Here every
    base/odom goes out 5 ms after its joint_states (as a retransmission over several hosts
    can bring it): the controller waits for it (ODOM_WAIT) and answers the state on its
    first delivery, with the same numbers as in process. Without the wait each state would
    be answered only on the plant's re-publication, 0.2 s later (republish_period)."""
    import threading

    timers = []

    def late_odometry(plant, ctrl):
        publish = plant._send_odom  # what the plant sends base/odom with

        def later(data):
            t = threading.Timer(0.005, publish, (data,))
            timers.append(t)
            t.start()
        plant._send_odom = later
        assert not any(sub.topic_name.endswith("/base/odom") for sub in ctrl.subscriptions)

    sc = load_scenario("space_robot3d_control2")
    code, plant, ctrl, got = run_over_dds(ros_context, sc, duration=0.5, setup=late_odometry)
    for t in timers:
        t.join()
    assert code == 0
    steps = plant.cfg.steps
    assert plant.counts["published"] <= steps + 1 + 3  # re-published: a few at most
    ref = simulate_scenario(sc, {"plant_simulator": {"duration": 0.5}}).trajectory
    commands = got["commands"]
    answered = [k for k in range(steps) if k * plant.cfg.dt_ns in commands]
    assert len(answered) >= steps - 2
    for k in answered:
        np.testing.assert_array_equal(commands[k * plant.cfg.dt_ns].effort, ref.tau[k])
