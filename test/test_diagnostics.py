"""/diagnostics from the plant and the controllers: levels, names, counts (issue 17, Health).

The level rules are checked as plain functions; then nodes in the test process: a plant
that receives a bad command must say WARN with the rejection counted by kind, a lockstep
plant that waits for its command says STALE, a controller whose states stop says STALE, and
a plant that ends with an error sends ERROR with the cause as its last status.
"""
import time

import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from space_docking.nodes.diagnostics import (ERROR, OK, STALE, WARN, StampGaps, grown,
                                             level_of)

NS_PER_S = 1_000_000_000
QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def test_level_priority_and_growth():
    """Catches a WARN that sticks after the count stopped growing (totals compared with zero
    instead of the last status) and ERROR/STALE losing to WARN."""
    assert grown({"a": 3, "b": 1}, {"a": 3}) == {"b": 1}
    assert grown({"a": 3}, {"a": 3}) == {}
    assert level_of(grew={}) == (OK, "ok")
    assert level_of(grew={"rejected.non_finite": 2})[0] == WARN
    assert level_of(stale="quiet", grew={"x": 1})[0] == STALE
    assert level_of(error="boom", stale="quiet", grew={"x": 1}) == (ERROR, "boom")


def test_stamp_gaps_count_missing_states():
    """Stamps 0, 10, 20, 50 (a gap of 3 steps), 50 again (re-published), 40 (late), 60:
    2 states missing. Catches duplicates or late states counted as gaps."""
    g = StampGaps()
    for t in (0, 10, 20, 50, 50, 40, 60):
        g.add(t)
    assert (g.step, g.dropped) == (10, 2)
    h = StampGaps()  # the first increase is a gap; the step is learnt later
    for t in (0, 30, 40, 50):
        h.add(t)
    assert h.dropped == 2


class Listener:
    """Collects /diagnostics statuses by name; sends commands and states if asked."""

    def __init__(self, ctx, ns):
        from diagnostic_msgs.msg import DiagnosticArray
        self.node = rclpy.create_node("listener", namespace=ns, context=ctx)
        self.statuses = []
        self.node.create_subscription(
            DiagnosticArray, "/diagnostics",
            lambda m: self.statuses.extend((m.header.stamp, s) for s in m.status), QOS)
        self.cmd = self.node.create_publisher(JointState, "effort_command", QOS)
        self.state = self.node.create_publisher(JointState, "joint_states", QOS)
        self.seen = []  # the plant starts once someone listens to joint_states

    def listen_to_states(self):
        self.node.create_subscription(JointState, "joint_states", self.seen.append, QOS)

    def of(self, prefix):
        return [s for _, s in self.statuses if s.name.startswith(prefix)]


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    return cond()


def _args(name="space_robot_control1"):
    from space_docking.scenario import load_scenario
    sc = load_scenario(name)
    return sc, ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])


def _values(status):
    return {kv.key: kv.value for kv in status.values}


def test_plant_warns_on_rejected_commands_and_goes_stale(ros_context):
    """A bad command (unknown joint) -> the next status is WARN naming rejected.unknown_joint
    with its count; later, with no command at all for > 1 s, STALE; the hardware_id is the
    namespace. Catches a status that never leaves OK, or counts lost between statuses."""
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    sc, args = _args()
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[Parameter("duration", value=1.0)])
    lis = Listener(ros_context, sc.namespace)
    lis.listen_to_states()
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(lis.node)
    assert spin_until(ex, lambda: plant._started, 15.0)
    bad = JointState(name=["arm1_joint", "arm2_joint", "wrist_joint"], effort=[1.0, 2.0, 3.0])
    lis.cmd.publish(bad)
    assert spin_until(ex, lambda: any(s.level == bytes([WARN]) for s in lis.of("plant")), 5.0)
    warn = next(s for s in lis.of("plant") if s.level == bytes([WARN]))
    assert warn.name == "plant_simulator: simulation"
    assert warn.hardware_id == "space_robot"
    assert "rejected.unknown_joint +1" in warn.message
    assert _values(warn)["rejected.unknown_joint"] == "1"
    n = len(lis.of("plant"))
    assert spin_until(ex, lambda: any(s.level == bytes([STALE]) for s in lis.of("plant")[n:]),
                      5.0)
    stale = next(s for s in lis.of("plant")[n:] if s.level == bytes([STALE]))
    assert "waiting" in stale.message and _values(stale)["mode"] == "lockstep"
    plant.destroy_node()
    lis.node.destroy_node()


def test_plant_error_is_its_last_status(ros_context):
    """A run that fails (the state runs away past a tiny divergence_limit) ends with an ERROR status carrying the cause, sent before the report."""
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    sc, args = _args()
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[Parameter("duration", value=1.0),
                                                Parameter("divergence_limit", value=1.0e-3)])
    lis = Listener(ros_context, sc.namespace)
    lis.listen_to_states()
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(lis.node)
    assert spin_until(ex, lambda: plant._started, 15.0)
    lis.cmd.publish(JointState(name=["arm1_joint", "arm2_joint", "hand_joint"],
                               effort=[0.0, 0.0, 0.0]))
    assert spin_until(ex, lambda: plant.done.done(), 5.0)
    assert spin_until(ex, lambda: any(s.level == bytes([ERROR]) for s in lis.of("plant")), 3.0)
    last = lis.of("plant")[-1]
    assert last.level == bytes([ERROR]) and "divergence_limit" in last.message
    plant.destroy_node()
    lis.node.destroy_node()


def test_controller_goes_stale_when_states_stop(ros_context):
    """Two states, then silence: the controller's status turns STALE within ~2 s and carries
    the age of the last state; before any state it is OK ('no state yet'), not STALE."""
    from space_docking.nodes.apm_controller import ApmControl1
    from space_docking.nodes.common import make_executor
    sc, args = _args()
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=args)
    lis = Listener(ros_context, sc.namespace)
    ex = make_executor(ros_context)
    ex.add_node(ctrl)
    ex.add_node(lis.node)
    assert spin_until(ex, lambda: len(lis.of("apm_control1")) >= 1, 5.0)
    first = lis.of("apm_control1")[0]
    assert first.level == bytes([OK]) and "no state yet" in first.message
    assert first.name == "apm_control1: control"
    from space_docking.sim.config import plant_config
    from space_docking.scenario import load_scenario
    pc = plant_config(load_scenario("space_robot_control1").node_params("plant_simulator"))
    for k in range(2):
        st = JointState(name=list(pc.model.joint_names), position=pc.q0.tolist(),
                        velocity=[0.0] * len(pc.q0), effort=[0.0] * len(pc.q0))
        st.header.stamp.sec, st.header.stamp.nanosec = 0, k * 10_000_000
        lis.state.publish(st)
    # (answered, or the first skipped when both wait together: the newest is answered)
    assert spin_until(ex, lambda: ctrl.states + ctrl.skipped_states == 2, 5.0)
    n = len(lis.of("apm_control1"))
    assert spin_until(ex, lambda: any(s.level == bytes([STALE])
                                      for s in lis.of("apm_control1")[n:]), 4.0)
    stale = next(s for s in lis.of("apm_control1")[n:] if s.level == bytes([STALE]))
    assert float(_values(stale)["last_state_age"]) > 1.0
    assert _values(stale)["states_received"] == "2"
    ctrl.destroy_node()
    lis.node.destroy_node()


def test_report_lists_the_error_of_a_failed_run(tmp_path, ros_domain):
    """A recorded run that ends with an error (the state leaves a tiny divergence_limit at
    the first step): the bag holds the plant's ERROR status, and the report lists it with
    its sim time and cause. Catches a last status lost because the plant exits before the
    recorder took it, or a report that reads levels as text instead of bytes."""
    from space_docking.analysis.report import report_bag
    from space_docking.run import launch_scenario
    res = launch_scenario("space_robot_control1", tmp_path / "run",
                          {"plant_simulator": {"duration": 1.0, "divergence_limit": 1.0e-3}},
                          domain_id=ros_domain, timeout=120)
    assert res.returncodes["plant_simulator"] == 1
    rep = report_bag(res.bag, tmp_path / "report")
    errors = [e for e in rep.metrics["diagnostics"]["events"] if e["level"] == "ERROR"]
    assert len(errors) == 1
    ev = errors[0]
    assert ev["name"] == "plant_simulator: simulation" and "divergence_limit" in ev["message"]
    assert ev["t"] == 0.0  # the last good state is t = 0
    assert any(n.startswith("t = 0.00 s  ERROR plant_simulator: simulation:")
               for n in rep.notes)
