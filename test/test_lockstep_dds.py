"""Lockstep over DDS, nodes in the test process: the same numbers as the in-process loop."""
import time

import numpy as np
import pytest
from rclpy.parameter import Parameter
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from space_docking.nodes.apm_controller import ApmControl1, ApmControl2
from space_docking.nodes.common import make_executor
from space_docking.nodes.plant_simulator import PlantSimulator
from space_docking.run import simulate_scenario
from space_docking.scenario import load_scenario

DURATION = 4.0


def ros_args(scenario):
    return ["--ros-args"] + sum((["--params-file", str(f)] for f in scenario.files), [])


def run_over_dds(ctx, scenario, controller_cls, plant_overrides=(), ctrl_overrides=(),
                 deadline=60.0, with_poses=False):
    import rclpy

    ns = scenario.namespace
    plant = PlantSimulator(context=ctx, namespace=ns, cli_args=ros_args(scenario),
                           parameter_overrides=[Parameter("duration", value=DURATION),
                                                *plant_overrides])
    ctrl = controller_cls(context=ctx, namespace=ns, cli_args=ros_args(scenario),
                          parameter_overrides=list(ctrl_overrides))
    probe = rclpy.create_node("probe", namespace=ns, context=ctx)
    states, commands, poses, twists, odoms = {}, {}, {}, {}, {}

    def key(m):
        return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec

    probe.create_subscription(JointState, "joint_states",
                              lambda m: states.setdefault(key(m), (list(m.position),
                                                                   list(m.velocity))), 1000)
    probe.create_subscription(JointState, "effort_command",
                              lambda m: commands.setdefault(key(m), list(m.effort)), 1000)
    probe.create_subscription(PoseStamped, "end_effector/pose",
                              lambda m: poses.setdefault(key(m), m), 1000)
    probe.create_subscription(TwistStamped, "end_effector/twist",
                              lambda m: twists.setdefault(key(m), m), 1000)
    probe.create_subscription(Odometry, "base/odom",
                              lambda m: odoms.setdefault(key(m), m), 1000)
    ex = make_executor(ctx)
    for n in (plant, ctrl, probe):
        ex.add_node(n)
    t0 = time.monotonic()
    ex.spin_until_future_complete(plant.done, timeout_sec=deadline)
    # let the probe drain what is in flight
    end = time.monotonic() + 1.0
    while time.monotonic() < end and len(states) < plant.cfg.steps + 1:
        ex.spin_once(timeout_sec=0.05)
    wall = time.monotonic() - t0
    result = (plant.done.result() if plant.done.done() else None, states, commands, plant,
              ctrl, wall)
    if with_poses:
        result += ({"pose": poses, "twist": twists, "odom": odoms},)
    for n in (plant, ctrl, probe):
        n.destroy_node()
    return result


@pytest.mark.parametrize("name,cls", [("space_robot_control1", ApmControl1),
                                      ("space_robot_control2", ApmControl2)])
def test_lockstep_matches_in_process(ros_context, name, cls):
    sc = load_scenario(name)
    code, states, commands, plant, _, _ = run_over_dds(ros_context, sc, cls)
    assert code == 0
    ref = simulate_scenario(sc, {"plant_simulator": {"duration": DURATION}})
    traj = ref.trajectory
    dt_ns = plant.cfg.dt_ns
    keys = [k * dt_ns for k in range(traj.t.size)]
    # every state up to the last one the probe could see (the probe may miss the
    # very first one if it matched late)
    got = [k for k in keys if k in states]
    assert len(got) >= traj.t.size - 2
    idx = [keys.index(k) for k in got]
    q = np.array([states[k][0] for k in got])
    v = np.array([states[k][1] for k in got])
    # bit for bit: the same floats through the same arithmetic, float64 on the wire
    err_q = np.abs(q - traj.q[idx]).max()
    err_v = np.abs(v - traj.v[idx]).max()
    assert err_q == 0.0 and err_v == 0.0, (err_q, err_v)
    assert np.array_equal(q, traj.q[idx]) and np.array_equal(v, traj.v[idx])
    tau = np.array([commands[k] for k in got if k in commands])
    tau_ref = traj.tau[[keys.index(k) for k in got if k in commands]]
    assert len(tau) >= len(got) - 2 and np.array_equal(tau, tau_ref)


def test_joint_name_mismatch_stops_the_run(ros_context):
    sc = load_scenario("space_robot_control1")
    bad = Parameter("model.joint_names", value=["a", "b", "c"])
    code, _, _, plant, ctrl, wall = run_over_dds(
        ros_context, sc, ApmControl1, plant_overrides=[Parameter("startup_timeout", value=3.0)],
        ctrl_overrides=[bad], deadline=20.0)
    assert ctrl.done.done() and ctrl.done.result() == 1
    assert code == 1  # the plant gives up with a clear error
    assert plant.k == 0


@pytest.mark.parametrize("every", [7, 0])
def test_aux_topics_every_nth_state(ros_context, every):
    """publish.aux_every = N: end_effector/pose goes out for states 0, N, 2N, ... and the
    last one (none for 0), each the model's hand pose of that state; joint_states for
    every state, and the run is the same as with every topic every step."""
    sc = load_scenario("space_robot_control1")
    code, states, commands, plant, _, _, aux = run_over_dds(
        ros_context, sc, ApmControl1,
        plant_overrides=[Parameter("publish.aux_every", value=every)], with_poses=True)
    assert code == 0
    steps, dt_ns = plant.cfg.steps, plant.cfg.dt_ns
    expected = set() if every == 0 else {k * dt_ns for k in range(steps + 1)
                                         if k % every == 0 or k == steps}
    # the probe may miss the very first message if it matched late
    for topic, got in aux.items():
        assert set(got) <= expected and len(expected - set(got)) <= 1, (topic, sorted(got))
    assert len(states) >= steps
    ref = simulate_scenario(sc, {"plant_simulator": {"duration": DURATION}}).trajectory
    m = plant.model
    for key, msg in aux["pose"].items():
        k = key // dt_ns
        x, y, yaw = m.end_effector(ref.q[k])
        pose = msg.pose
        assert msg.header.frame_id == "space_robot"
        assert (pose.position.x, pose.position.y, pose.position.z) == \
            pytest.approx((x, y, 0.0), abs=1e-9)
        assert 2.0 * np.arctan2(pose.orientation.z, pose.orientation.w) == \
            pytest.approx(yaw, abs=1e-9)
    for key, msg in aux["twist"].items():
        k = key // dt_ns
        vx, vy, wz = m.end_effector_velocity(ref.q[k], ref.v[k])
        tw = msg.twist
        assert (tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y,
                tw.angular.z) == pytest.approx((vx, vy, 0.0, 0.0, 0.0, wz), abs=1e-9)
    for key, msg in aux["odom"].items():
        q, v = ref.q[key // dt_ns], ref.v[key // dt_ns]
        assert msg.child_frame_id == "base"
        pp, po = msg.pose.pose.position, msg.pose.pose.orientation
        assert (pp.x, pp.y, 2.0 * np.arctan2(po.z, po.w)) == pytest.approx(tuple(q[:3]), abs=1e-9)
        tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
        assert (tl.x, tl.y, ta.z) == pytest.approx(tuple(v[:3]), abs=1e-9)
    last = max(states)
    assert np.abs(np.array(states[last][0]) - ref.q[last // dt_ns]).max() <= 1e-9


class DroppingControl1(ApmControl1):
    """apm_control1 that ignores the first delivery of some states, as if lost on the way
    (the very first state included): only the plant's re-publishing can bring them back."""

    DROP = {0, 1, 57, 58, 250}  # steps whose first copy is dropped

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.dropped: list[int] = []
        self.seen: dict[int, int] = {}

    def _on_state_bytes(self, data: bytes) -> None:
        msg = self._state_wire.decode(data)
        k = round((msg.sec * 1_000_000_000 + msg.nanosec) / 10_000_000)  # dt = 0.01 s
        self.seen[k] = self.seen.get(k, 0) + 1
        if k in self.DROP and self.seen[k] == 1:
            self.dropped.append(k)
            return
        super()._on_state_bytes(data)


def test_lost_states_are_republished_and_the_run_is_unchanged(ros_context):
    """A controller that misses the first copy of five states (step 0 among them): the plant
    re-publishes each after republish_period, the run completes and equals the in-process
    run bit for bit. Catches a plant that publishes each state once only (the run would
    stop at the first lost state with a command_timeout error)."""
    sc = load_scenario("space_robot_control1")
    code, states, commands, plant, ctrl, _ = run_over_dds(ros_context, sc, DroppingControl1)
    assert code == 0, plant.error
    assert sorted(ctrl.dropped) == sorted(DroppingControl1.DROP)
    assert all(ctrl.seen[k] >= 2 for k in DroppingControl1.DROP)  # it came again
    assert plant.outcome == "complete" and plant.k == plant.cfg.steps
    assert plant.counts["published"] >= plant.cfg.steps + 1 + len(DroppingControl1.DROP)
    ref = simulate_scenario(sc, {"plant_simulator": {"duration": DURATION}}).trajectory
    keys = [k * plant.cfg.dt_ns for k in range(ref.t.size)]
    got = [i for i, k in enumerate(keys) if k in states]
    assert len(got) >= ref.t.size - 2
    q = np.array([states[keys[i]][0] for i in got])
    v = np.array([states[keys[i]][1] for i in got])
    assert np.array_equal(q, ref.q[got]) and np.array_equal(v, ref.v[got])
