"""The six-joint arm over DDS: the ik_trajectory node re-plans a pose path and refuses an
unreachable or singular one, keeping its previous trajectory; a lockstep run of the plant,
the IK node and a controller gives simulate_scenario's numbers."""
import pytest
import yaml

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("pinocchio")

import numpy as np  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from space_docking.nodes.common import make_executor  # noqa: E402
from space_docking.nodes.ik_trajectory import IkTrajectory  # noqa: E402
from space_docking.nodes.plant_simulator import PlantSimulator  # noqa: E402
from space_docking.nodes.tracking_controllers import CONTROLLERS, table_from_message  # noqa: E402
from space_docking.run import simulate_scenario  # noqa: E402
from space_docking.scenario import load_scenario  # noqa: E402
from space_docking.tracking_run import plan_trajectory, resolve_trajectory_params  # noqa: E402

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
JOINTS = ("torso_yaw", "shoulder_pitch", "elbow_roll", "elbow_pitch", "wrist_pitch",
          "wrist_roll")


def ros_args(scenario, extra=()):
    files = list(scenario.files) + list(extra)
    return ["--ros-args"] + sum((["--params-file", str(f)] for f in files), [])


def short_sweep_ik(ros_context, tmp_path):
    """mta6_alpha_sweep and its ik_trajectory node planning 0.5 s at 5 ms."""
    sc = load_scenario("mta6_alpha_sweep")
    extra = tmp_path / "short.yaml"
    extra.write_text(yaml.safe_dump({"/**/ik_trajectory": {"ros__parameters": {
        "planning": {"duration": 0.5, "dt": 0.005}}}}))
    return sc, IkTrajectory(context=ros_context, namespace=sc.namespace,
                            cli_args=ros_args(sc, [extra]))


def spin_until(ex, cond, timeout):
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end and not cond():
        ex.spin_once(timeout_sec=0.05)
    return cond()


def test_pose_path_replan_and_refusals_keep_the_previous_trajectory(ros_context, tmp_path):
    """A new sweep range is accepted and published; a centre out of reach and a singular
    home are refused with the planner's one line naming the time, nothing is published and
    a late joiner still gets the accepted table. Catches a node that publishes before the
    plan succeeded, or that drops its table on a refusal."""
    sc, ik = short_sweep_ik(ros_context, tmp_path)
    probe = rclpy.create_node("probe", namespace=sc.namespace, context=ros_context)
    got = []
    probe.create_subscription(JointTrajectory, "joint_trajectory", got.append, LATCHED)
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(probe, "ik_trajectory")
    ex = make_executor(ros_context)
    ex.add_node(ik)
    ex.add_node(probe)
    values = resolve_trajectory_params({**sc.node_params("ik_trajectory"),
                                        "planning.duration": 0.5, "planning.dt": 0.005})

    def expected(**over):
        return plan_trajectory({**values, **over})[1]

    def set_param(name, value):
        fut = client.set_parameters([Parameter(name, value=value)])
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        return fut.result().results[0]

    try:
        assert spin_until(ex, lambda: len(got) >= 1, 20.0)
        assert spin_until(ex, lambda: client.wait_for_services(timeout_sec=0.0), 10.0)
        np.testing.assert_array_equal(table_from_message(got[-1], JOINTS).positions,
                                      expected().positions)
        r = set_param("trajectory.attitude_sweep.range", [-5.0, 10.0])
        assert r.successful, r.reason
        assert spin_until(ex, lambda: len(got) >= 2, 20.0)
        accepted = expected(**{"trajectory.attitude_sweep.range": (-5.0, 10.0)})
        np.testing.assert_array_equal(table_from_message(got[-1], JOINTS).positions,
                                      accepted.positions)
        r = set_param("trajectory.attitude_sweep.center_offset", [0.0, 1.5, 0.0])
        assert not r.successful and r.reason.startswith("pose out of reach at t = 0 s")
        assert "\n" not in r.reason
        # a stretched arm held still: singular at t = 0 (both values set atomically)
        fut = client.set_parameters_atomically([
            Parameter("trajectory.attitude_sweep.home", value=[0.0, 10.0, 0.0, 0.0, -30.0, 0.0]),
            Parameter("trajectory.attitude_sweep.range", value=[0.0, 0.0])])
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        r = fut.result().result
        assert not r.successful and r.reason.startswith("singular path at t = 0 s"), r.reason
        spin_until(ex, lambda: len(got) >= 3, 0.5)
        assert len(got) == 2
        late = []
        probe.create_subscription(JointTrajectory, "joint_trajectory", late.append, LATCHED)
        assert spin_until(ex, lambda: late, 10.0)
        np.testing.assert_array_equal(table_from_message(late[-1], JOINTS).positions,
                                      accepted.positions)
    finally:
        ik.destroy_node()
        probe.destroy_node()


def test_lockstep_six_joint_run_matches_simulate_scenario(ros_context, tmp_path):
    """0.2 s of mta6_beta_sweep with SMC: plant, ik_trajectory and the controller over DDS
    in lockstep give simulate_scenario's states bit for bit. Catches a node that builds a
    different model or law than the in-process run (e.g. SMC gains sized differently)."""
    from sensor_msgs.msg import JointState

    ctrl_name = "sliding_mode_controller"
    sc = load_scenario("mta6_beta_sweep").with_controller(ctrl_name)
    extra = tmp_path / "short.yaml"
    extra.write_text(yaml.safe_dump({"/**/ik_trajectory": {"ros__parameters": {
        "planning": {"duration": 0.2}}}}))
    args = ros_args(sc, [extra])
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[Parameter("duration", value=0.2)])
    ik = IkTrajectory(context=ros_context, namespace=sc.namespace, cli_args=args)
    ctrl = CONTROLLERS[ctrl_name](context=ros_context, namespace=sc.namespace, cli_args=args)
    probe = rclpy.create_node("probe", namespace=sc.namespace, context=ros_context)
    states = {}
    probe.create_subscription(JointState, "joint_states", lambda m: states.setdefault(
        m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, list(m.position)), 1000)
    ex = make_executor(ros_context)
    for n in (plant, ik, ctrl, probe):
        ex.add_node(n)
    try:
        ex.spin_until_future_complete(plant.done, timeout_sec=120.0)
        assert plant.done.done() and plant.done.result() == 0
        spin_until(ex, lambda: len(states) >= 201, 5.0)
    finally:
        for n in (plant, ik, ctrl, probe):
            n.destroy_node()
    res = simulate_scenario(sc, {"plant_simulator": {"duration": 0.2},
                                 "ik_trajectory": {"planning.duration": 0.2}})
    q = np.array([states[k] for k in sorted(states)])
    assert q.shape == res.trajectory.q.shape
    np.testing.assert_array_equal(q, res.trajectory.q)


def test_path_goes_out_before_the_trajectory(ros_context, tmp_path):
    """desired_path (the six-joint arm's: a pose per table point) is built and sent before
    joint_trajectory: a controller starts on the trajectory, and a 1 kHz plant with its first
    command, so the heavy message must not be built while the run is starting. Catches the
    old order (trajectory first)."""
    sc, ik = short_sweep_ik(ros_context, tmp_path)
    order = []
    try:
        for name, pub in (("desired_path", ik.pub_path), ("joint_trajectory", ik.pub_traj)):
            pub.publish = (lambda msg, real=pub.publish, name=name:
                           (order.append(name), real(msg)))
        ik._publish()
        assert order == ["desired_path", "joint_trajectory"]
    finally:
        ik.destroy_node()
