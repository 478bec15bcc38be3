"""A controller that finds several joint_states waiting answers the newest only: a backlog
(the states a plant's writer queued through a cut of the link, delivered at once when it
returns) is skipped to its end instead of answered one by one, each answer stale on arrival.
"""
import time

import numpy as np
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from space_docking.nodes.apm_controller import ApmControl1
from space_docking.nodes.common import make_executor
from space_docking.scenario import load_scenario

BACKLOG = 40


def test_a_backlog_of_states_is_answered_at_its_newest(ros_context):
    """40 states published while the controller does not spin, then it spins: one answer,
    stamped with the last state's stamp, 39 counted as skipped; a state that comes alone
    afterwards is answered as usual.

    Catches: a controller that answers the backlog state by state (40 answers, the last
    one 39 states late), one that answers the oldest, one that forgets to count."""
    import rclpy
    sc = load_scenario("space_robot_control1")
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=args)
    node = rclpy.create_node("backlog", namespace=sc.namespace, context=ros_context)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(JointState, "joint_states", qos)
    answers = []
    node.create_subscription(JointState, "effort_command",
                             lambda m: answers.append(m.header.stamp.nanosec), qos)
    ex_node, ex_ctrl = make_executor(ros_context), make_executor(ros_context)
    ex_node.add_node(node)
    ex_ctrl.add_node(ctrl)
    end = time.monotonic() + 20.0
    while time.monotonic() < end and not (pub.get_subscription_count() >= 1
                                          and ctrl.pub_cmd.get_subscription_count() >= 1):
        ex_node.spin_once(timeout_sec=0.02)
        ex_ctrl.spin_once(timeout_sec=0.02)
    q = np.zeros(len(ctrl.joint_names))

    def state(k):
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = 0, k * 1_000_000
        m.name = list(ctrl.joint_names)
        m.position, m.velocity = q.tolist(), q.tolist()
        m.effort = q.tolist()
        return m

    for k in range(BACKLOG):
        pub.publish(state(k))
    time.sleep(0.5)  # all of them in the controller's reader
    end = time.monotonic() + 5.0
    while time.monotonic() < end and not answers:
        ex_ctrl.spin_once(timeout_sec=0.05)
        ex_node.spin_once(timeout_sec=0.01)
    for _ in range(20):  # anything more it would send
        ex_ctrl.spin_once(timeout_sec=0.02)
        ex_node.spin_once(timeout_sec=0.02)
    assert answers == [(BACKLOG - 1) * 1_000_000], answers
    assert ctrl.skipped_states == BACKLOG - 1 and ctrl.states == 1
    pub.publish(state(BACKLOG))
    end = time.monotonic() + 5.0
    while time.monotonic() < end and len(answers) < 2:
        ex_ctrl.spin_once(timeout_sec=0.05)
        ex_node.spin_once(timeout_sec=0.01)
    assert answers[1:] == [BACKLOG * 1_000_000] and ctrl.skipped_states == BACKLOG - 1
    node.destroy_node()
    ctrl.destroy_node()


def test_internals_every_n_commands(ros_context):
    """internals_every = 3: ~/internals goes out with commands 1, 4, 7 (the states of stamps
    0, 3, 6 ms), every command still answered. Catches a controller that ignores the
    parameter, or counts from the wrong command."""
    import rclpy
    from rclpy.parameter import Parameter
    sc = load_scenario("space_robot_control1")
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=args,
                       parameter_overrides=[Parameter("internals_every", value=3)])
    node = rclpy.create_node("every", namespace=sc.namespace, context=ros_context)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(JointState, "joint_states", qos)
    answers, internals = [], []
    node.create_subscription(JointState, "effort_command",
                             lambda m: answers.append(m.header.stamp.nanosec), qos)
    node.create_subscription(JointState, f"{ctrl.get_name()}/internals",
                             lambda m: internals.append(m.header.stamp.nanosec), qos)
    ex = make_executor(ros_context)
    ex.add_node(node)
    ex.add_node(ctrl)
    end = time.monotonic() + 20.0
    while time.monotonic() < end and not (pub.get_subscription_count() >= 1
                                          and ctrl.pub_cmd.get_subscription_count() >= 1
                                          and ctrl.pub_info.get_subscription_count() >= 1):
        ex.spin_once(timeout_sec=0.02)
    q = [0.0] * len(ctrl.joint_names)
    for k in range(7):
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = 0, k * 1_000_000
        m.name, m.position, m.velocity, m.effort = list(ctrl.joint_names), q, q, q
        pub.publish(m)
        end = time.monotonic() + 5.0
        while time.monotonic() < end and len(answers) < k + 1:
            ex.spin_once(timeout_sec=0.02)
    for _ in range(10):
        ex.spin_once(timeout_sec=0.02)
    assert answers == [k * 1_000_000 for k in range(7)], answers
    assert internals == [0, 3_000_000, 6_000_000], internals
    node.destroy_node()
    ctrl.destroy_node()


def test_a_free_flyers_base_odom_is_taken_for_the_newest_state(monkeypatch):
    """``ControllerNode._take_odom`` on scripted arrivals (no DDS): base/odom already in is
    taken without waiting; when the newest joint_states' partner is not in yet, it waits for
    it (up to ODOM_WAIT) even if an older state could be paired now, and answers the newest;
    when it never comes, the older pair; with nothing at all, None.

    Catches: waiting when the partner is already in, answering an older state while the
    newest one's partner comes within the wait (one period behind from then on, in real
    time), giving up without the older pair."""
    from space_docking.nodes import controller as cmod
    from space_docking.nodes.pairing import StampPairer

    class Arrivals:  # base/odom stamps in the reader, and what each wait brings
        def __init__(self, now, later):
            self.queue, self.later, self.waits = list(now), list(later), []

        def take(self, _sub):
            out, self.queue = [(stamp, None) for stamp in self.queue], []
            return out

        def wait(self, timeout):
            self.waits.append(timeout)
            assert 0 < timeout <= cmod.ODOM_WAIT
            if not self.later:
                return False
            self.queue.append(self.later.pop(0))
            return True

    def take_odom(js, now, later):
        arr = Arrivals(now, later)
        monkeypatch.setattr(cmod, "take_waiting", arr.take)
        node = type("Stub", (), {})()
        node._pairer = StampPairer()
        node._odom_wait = arr
        node._odom_sub = None
        node._odom_pair = lambda stamp: node._pairer.add_b(stamp, f"o{stamp}")
        for stamp in js:
            node._pairer.add_a(stamp, f"j{stamp}")
        return cmod.ControllerNode._take_odom(node), len(arr.waits)

    assert take_odom([10], now=[10], later=[]) == (("j10", "o10"), 0)
    assert take_odom([10, 20], now=[10], later=[20]) == (("j20", "o20"), 1)
    assert take_odom([10, 20], now=[10], later=[]) == (("j10", "o10"), 1)
    assert take_odom([10], now=[], later=[]) == (None, 1)
