"""Managed controllers (issue 17): every controller a lifecycle node, driven through its
services; an impossible transition refused without harm; autostart keeps today's runs.

Catches: a controller that answers states while inactive or after deactivate, a configure
that accepts a bad parameter (or cannot be retried after the fix), an invalid transition
that raises inside the executor (the node would stop answering its services), autostart
that no longer exits 2 with one line on a bad parameter.
"""
import subprocess
import time

import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    return cond()


def _setup(ros_context, overrides):
    from space_docking.nodes.apm_controller import ApmControl1
    from space_docking.nodes.common import make_executor
    from space_docking.scenario import load_scenario
    from space_docking.sim.config import plant_config
    sc = load_scenario("space_robot_control1")
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=args,
                       parameter_overrides=overrides)
    pc = plant_config(sc.node_params("plant_simulator"))
    tester = rclpy.create_node("tester", namespace=sc.namespace, context=ros_context)
    got = []
    tester.create_subscription(JointState, "effort_command", got.append, QOS)
    pub = tester.create_publisher(JointState, "joint_states", QOS)
    ex = make_executor(ros_context)
    ex.add_node(ctrl)
    ex.add_node(tester)

    def state(k):
        st = JointState(name=list(pc.model.joint_names), position=pc.q0.tolist(),
                        velocity=[0.0] * len(pc.q0), effort=[0.0] * len(pc.q0))
        st.header.stamp.sec, st.header.stamp.nanosec = 0, k * 10_000_000
        pub.publish(st)

    return ctrl, tester, ex, got, state


def test_transitions_through_the_services(ros_context):
    from space_docking.nodes.lifecycle_support import LifecycleClient
    ctrl, tester, ex, got, send_state = _setup(
        ros_context, [Parameter("autostart", value=False),
                      Parameter("state_timeout", value=-1.0)])
    cl = LifecycleClient(tester, "/space_robot/apm_control1")
    assert cl.state(ex) == "unconfigured"
    assert ctrl.cfg is None and ctrl.pub_cmd is None  # nothing made before configure
    # impossible from unconfigured: refused, the node still answers
    assert cl.transition("activate", ex) is False
    assert cl.state(ex) == "unconfigured"
    # a bad parameter fails configure with its one-line message; fixed, configure succeeds
    assert cl.transition("configure", ex) is False
    assert ctrl.config_error.startswith("parameter 'state_timeout' = -1.0")
    assert "\n" not in ctrl.config_error
    assert cl.state(ex) == "unconfigured"
    res = ctrl.set_parameters([Parameter("state_timeout", value=0.0)])
    assert res[0].successful, res
    assert ctrl.get_parameter("state_timeout").value == 0.0
    assert cl.transition("configure", ex) is True, ctrl.config_error
    assert cl.state(ex) == "inactive"
    assert "activate" in cl.transitions(ex)
    # inactive: states are not answered
    assert spin_until(ex, lambda: ctrl.pub_cmd.get_subscription_count() >= 1, 5.0)
    send_state(0)
    spin_until(ex, lambda: ctrl.states > 0, 1.0)
    assert got == [] and ctrl.states == 0
    assert cl.transition("activate", ex) is True
    send_state(1)
    assert spin_until(ex, lambda: len(got) == 1, 5.0)
    assert got[0].header.stamp.nanosec == 10_000_000
    assert cl.transition("deactivate", ex) is True
    send_state(2)
    spin_until(ex, lambda: len(got) > 1, 1.0)
    assert len(got) == 1  # deactivated: no command for the new state
    assert cl.transition("deactivate", ex) is False  # not from inactive
    assert cl.transition("cleanup", ex) is True
    assert cl.state(ex) == "unconfigured" and ctrl.pub_cmd is None
    assert cl.transition("shutdown", ex) is True
    assert ctrl.done.done() and ctrl.done.result() == 0
    ctrl.destroy_node()
    tester.destroy_node()


def test_autostart_answers_at_once(ros_context):
    """Default autostart: configured and active from the constructor (today's launches)."""
    ctrl, tester, ex, got, send_state = _setup(ros_context, [])
    assert ctrl.lifecycle_state() == "active"
    assert spin_until(ex, lambda: ctrl.pub_cmd.get_subscription_count() >= 1, 5.0)
    send_state(0)
    assert spin_until(ex, lambda: len(got) == 1, 5.0)
    ctrl.destroy_node()
    tester.destroy_node()


def test_autostart_bad_parameter_exits_2_with_one_line(ros_env):
    from space_docking.run import executable
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control1")
    cmd = executable("apm_control1") + ["--ros-args", "-r", "__ns:=/space_robot"]
    for f in sc.files:
        cmd += ["--params-file", str(f)]
    cmd += ["-p", "state_timeout:=-1.0"]
    res = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "parameter 'state_timeout' = -1.0" in lines[0], res.stderr


def test_lifecycle_command_on_a_running_node(ros_env):
    """space-docking lifecycle NODE [TRANSITION] against a node process: shows the state,
    refuses an impossible transition (exit 1) and the node survives it."""
    import os
    from space_docking.run import executable
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control1")
    cmd = executable("apm_control1") + ["--ros-args", "-r", "__ns:=/space_robot"]
    for f in sc.files:
        cmd += ["--params-file", str(f)]
    cmd += ["-p", "autostart:=false"]
    proc = subprocess.Popen(cmd, env=ros_env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    cli = executable("space-docking") + ["lifecycle", "/space_robot/apm_control1"]
    try:
        def run(*extra):
            return subprocess.run(cli + list(extra), env=ros_env, capture_output=True,
                                  text=True, timeout=60)
        r = run()
        assert r.returncode == 0, r.stderr
        assert "unconfigured" in r.stdout and "configure" in r.stdout
        r = run("activate")
        assert r.returncode == 1 and "refused" in r.stdout
        r = run("configure")
        assert r.returncode == 0 and "unconfigured -> inactive" in r.stdout, r.stdout
        assert proc.poll() is None
        r = run("shutdown")
        assert r.returncode == 0, r.stdout + r.stderr
        assert proc.wait(10) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    del os
