"""Every bad effort_command is rejected or clamped, counted by kind, never applied silently.

One message of each kind against a plant in the test process (lockstep and real time),
then a flood: a second publisher, in a process of its own, sends bad commands for 5 s at
>= 10,000 a second while plant and controller run in lockstep; the run must finish and
give the same trajectory as the in-process loop (bit for bit), with the rejections counted.

This file is also the flood's program: ``python test_command_validation.py flood ...``.
"""
import json
import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

ACTUATED = ["arm1_joint", "arm2_joint", "hand_joint"]
NS_PER_S = 1_000_000_000
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COMMAND_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * NS_PER_S + msg.header.stamp.nanosec


def command(t_ns, names=ACTUATED, effort=(1.0, 2.0, 3.0)):
    m = JointState()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(t_ns), NS_PER_S)
    m.name = list(names)
    m.effort = [float(x) for x in effort]
    return m


# One bad command of each kind that the plant rejects (effort_limits 50 N m, 'reject').
BAD = {
    "length_mismatch": dict(effort=(1.0, 2.0)),
    "unknown_joint": dict(names=["arm1_joint", "arm2_joint", "wrist_joint"]),
    "missing_joint": dict(names=ACTUATED[:2], effort=(1.0, 2.0)),
    "duplicate_joint": dict(names=["arm1_joint", "arm1_joint", "hand_joint"]),
    "non_finite": dict(effort=(1.0, math.nan, 3.0)),
    "over_limit": dict(effort=(1.0e6, 0.0, 0.0)),
}


# ------------------------------------------------------------------ the flood (a process)
def flood(namespace: str, seconds: float, rate: float, out: str) -> None:
    """Publish ``seconds * rate`` bad commands, at ``rate`` per second at most and for
    ``seconds`` at least, from the moment the plant subscribes; write what was sent (per
    kind, rate achieved, when) to ``out``.

    Commands of the BAD kinds carry the stamp of the latest state seen (the one the plant
    waits for, or close); well-formed ones carry stamps 1000 steps away from it. (A
    well-formed command stamped for the step the plant waits for is, to any plant, an
    answer: the protocol has no sender check, so a flood cannot be allowed to send one.)
    """
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import qos_profile_sensor_data

    from rclpy.context import Context

    ctx = Context()  # a process of its own, but still no global context
    rclpy.init(context=ctx)
    node = rclpy.create_node("flooder", namespace=namespace, context=ctx)
    pub = node.create_publisher(JointState, "effort_command", COMMAND_QOS)
    latest = [None]
    node.create_subscription(JointState, "joint_states",
                             lambda m: latest.__setitem__(0, stamp_ns(m)),
                             qos_profile_sensor_data)
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    give_up = time.monotonic() + 60.0
    while pub.get_subscription_count() < 1 and time.monotonic() < give_up:
        ex.spin_once(timeout_sec=0.01)
    latest[0] = latest[0] or 0
    kinds = list(BAD) + ["non_finite_inf", "other_step_next", "other_step_prev"]
    variants = {k: command(0, **BAD[k]) for k in BAD}
    variants["non_finite_inf"] = command(0, effort=(math.inf, 0.0, -math.inf))
    variants["other_step_next"] = command(0)
    variants["other_step_prev"] = command(0)
    sent = {k: 0 for k in kinds}
    dt_ns = 10_000_000
    t0 = time.monotonic()
    end = t0 + seconds
    n = 0
    total = int(seconds * rate)
    while True:
        now = time.monotonic()
        if now >= end and n >= total:  # a fixed number, however long a loaded machine takes
            break
        if n > (now - t0) * rate:  # ahead of the target rate
            time.sleep(0.0005)
            continue
        ex.spin_once(timeout_sec=0.0)
        stamp = latest[0]
        for i in range(50):
            kind = kinds[(n + i) % len(kinds)]
            msg = variants[kind]
            t = stamp + (1000 * dt_ns if kind == "other_step_next" else
                         -1000 * dt_ns if kind == "other_step_prev" else 0)
            if t < 0:
                t = stamp + 2000 * dt_ns
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t, NS_PER_S)
            pub.publish(msg)
            sent[kind] += 1
        n += 50
    elapsed = time.monotonic() - t0
    with open(out, "w") as f:
        json.dump({"sent": sent, "total": n, "seconds": elapsed, "rate": n / elapsed,
                   "start": t0, "end": t0 + elapsed}, f)
    node.destroy_node()
    ctx.try_shutdown()


# ------------------------------------------------------------------ tests
def _nodes():
    from space_docking.scenario import load_scenario
    sc = load_scenario("space_robot_control1")
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    return sc, args


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    return cond()


class Commander:
    """Stands in for the controller: sends what the test says, records the states."""

    def __init__(self, ctx, ns):
        self.node = rclpy.create_node("commander", namespace=ns, context=ctx)
        self.pub = self.node.create_publisher(JointState, "effort_command", COMMAND_QOS)
        self.states = {}
        self.node.create_subscription(
            JointState, "joint_states",
            lambda m: self.states.setdefault(stamp_ns(m), list(m.effort)[3:]), QOS)


@pytest.mark.parametrize("policy", ["reject", "clamp"])
def test_each_bad_kind_is_rejected_and_counted_lockstep(ros_context, policy):
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    sc, args = _nodes()
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[
                               Parameter("duration", value=0.05),
                               Parameter("effort_limits", value=[50.0, 50.0, 50.0]),
                               Parameter("effort_limit_policy", value=policy)])
    cmd = Commander(ros_context, sc.namespace)
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(cmd.node)
    assert spin_until(ex, lambda: 0 in cmd.states, 10.0)
    batch = [k for k in BAD if not (policy == "clamp" and k == "over_limit")]
    for kind in batch:  # all stamped for the state the plant waits for
        cmd.pub.publish(command(0, **BAD[kind]))
    cmd.pub.publish(command(0, effort=(1.0, math.inf, 3.0)))
    cmd.pub.publish(command(5 * plant.cfg.dt_ns))  # valid, for another step
    spin_until(ex, lambda: plant.counts["received"] >= len(batch) + 2, 5.0)
    assert plant.k == 0  # nothing applied
    cmd.pub.publish(command(0, effort=(1.0, 2.0, 3.0)))
    assert spin_until(ex, lambda: plant.k == 1 and 10_000_000 in cmd.states, 5.0)
    assert cmd.states[10_000_000] == [1.0, 2.0, 3.0]
    # over the limit at step 1: clamped and applied, or rejected (then a valid one)
    cmd.pub.publish(command(plant.t_ns, effort=(80.0, -60.0, 3.0)))
    if policy == "reject":
        spin_until(ex, lambda: plant.rejected["over_limit"] == 2, 5.0)
        assert plant.k == 1
        cmd.pub.publish(command(plant.t_ns, effort=(4.0, 5.0, 6.0)))
    assert spin_until(ex, lambda: 20_000_000 in cmd.states, 5.0)
    expected = {"reject": [4.0, 5.0, 6.0], "clamp": [50.0, -50.0, 3.0]}[policy]
    assert cmd.states[20_000_000] == expected
    rep = plant.report()
    c = rep["commands"]
    over = {"reject": 2, "clamp": 0}[policy]
    assert c["rejected"] == {"length_mismatch": 1, "unknown_joint": 1, "missing_joint": 1,
                             "duplicate_joint": 1, "non_finite": 2, "over_limit": over,
                             "undecodable": 0, "foreign_publisher": 0}
    assert c["ignored"]["other_step"] == 1
    assert c["clamped"] == (1 if policy == "clamp" else 0)
    assert c["accepted"] == 2
    plant.destroy_node()
    cmd.node.destroy_node()


def test_realtime_ignores_commands_for_states_not_published(ros_context):
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    sc, args = _nodes()
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[Parameter("mode", value="realtime"),
                                                Parameter("duration", value=0.5)])
    cmd = Commander(ros_context, sc.namespace)
    ex = make_executor(ros_context)
    ex.add_node(plant)
    ex.add_node(cmd.node)
    assert spin_until(ex, lambda: 0 in cmd.states, 10.0)
    cmd.pub.publish(command(0, effort=(7.0, 8.0, 9.0)))
    assert spin_until(ex, lambda: plant._held is not None, 2.0)
    k = plant.k
    cmd.pub.publish(command((k + 50) * plant.cfg.dt_ns))  # a state not yet published
    cmd.pub.publish(command(k * plant.cfg.dt_ns + 1))  # between two steps
    cmd.pub.publish(command(0, effort=(1.0, math.nan, 0.0)))
    assert spin_until(ex, lambda: plant.done.done(), 10.0)
    c = plant.report()["commands"]
    assert c["ignored"]["future_step"] == 1 and c["ignored"]["off_grid_stamp"] == 1
    assert c["rejected"]["non_finite"] == 1
    # the held command stays in force until it goes stale (0.5 s run, 5 s timeout)
    applied = {tuple(e) for t, e in cmd.states.items() if t > 0}
    assert applied <= {(7.0, 8.0, 9.0), (0.0, 0.0, 0.0)} and (7.0, 8.0, 9.0) in applied
    plant.destroy_node()
    cmd.node.destroy_node()


FLOOD_SECONDS = 5.0
FLOOD_RATE = 15_000.0  # [msg/s] at most; 75,000 messages are sent in all
DURATION = 3600.0  # [s] of sim time: never reached; the run is stopped once the flood ends,
#                  so the test does not depend on how fast the plant steps


def test_flood_of_bad_commands_changes_nothing(ros_context, ros_env, tmp_path):
    from space_docking.nodes.apm_controller import ApmControl1
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    from space_docking.run import simulate_scenario
    sc, args = _nodes()
    limits = {"effort_limits": [5000.0, 5000.0, 5000.0], "effort_limit_policy": "reject"}
    out = tmp_path / "flood.json"
    proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), "flood",
                             "/" + sc.namespace, str(FLOOD_SECONDS), str(FLOOD_RATE), str(out)],
                            env=ros_env)
    try:
        # the flood starts once the plant subscribes: create the plant when it is up
        probe = rclpy.create_node("probe", namespace=sc.namespace, context=ros_context)
        topic = f"/{sc.namespace}/effort_command"
        ex = make_executor(ros_context)
        ex.add_node(probe)
        assert spin_until(ex, lambda: probe.count_publishers(topic) >= 1, 60.0)
        plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                               # 60 s: the flood can starve this one executor for seconds
                               # on a loaded machine (CI once: no answer to step 1 in 5 s)
                               parameter_overrides=[Parameter("duration", value=DURATION),
                                                    Parameter("command_timeout", value=60.0)] +
                               [Parameter(k, value=v) for k, v in limits.items()])
        ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=args)
        states = {}
        probe.create_subscription(JointState, "joint_states",
                                  lambda m: states.setdefault(stamp_ns(m), (list(m.position),
                                                                            list(m.velocity))),
                                  QOS)
        ex.add_node(plant)
        ex.add_node(ctrl)
        assert spin_until(ex, lambda: proc.poll() is not None or plant.done.done(), 120.0)
        spin_until(ex, lambda: plant.done.done(), 0.5)  # a little more lockstep after it
        plant.request_stop("flood over")
        assert spin_until(ex, lambda: plant.done.done(), 30.0), plant.k
        t_done = time.monotonic()
        spin_until(ex, lambda: len(states) >= plant.k + 1, 1.0)
        proc.wait(30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0
    sent = json.loads(out.read_text())
    assert plant.done.result() == 0, plant.error
    rep = plant.report()
    c = rep["commands"]
    print(f"\nflood: {sent['total']} sent in {sent['seconds']:.2f} s = {sent['rate']:.0f} msg/s; "
          f"plant received {c['received']}, applied {c['accepted']}, rejected "
          f"{c['rejected']}, ignored {c['ignored']}; run {plant.k} steps in "
          f"{rep['wall_time']:.1f} s wall")
    # the whole flood was sent (no floor on its rate: a loaded machine sends it slower)
    assert sent["total"] >= FLOOD_SECONDS * FLOOD_RATE and sent["seconds"] >= FLOOD_SECONDS - 0.01
    assert sent["end"] < t_done  # the plant ran through the whole flood
    assert plant.k > 0
    assert c["accepted"] == plant.k  # one command applied per step, none else
    assert all(c["rejected"][k] > 0 for k in BAD)
    # what reached the plant, counted by kind, is at most what was sent of that kind
    assert c["rejected"]["non_finite"] <= sent["sent"]["non_finite"] + \
        sent["sent"]["non_finite_inf"]
    ref = simulate_scenario(sc, {"plant_simulator": {"duration": plant.k * plant.cfg.dt,
                                                     **limits}})
    traj = ref.trajectory
    dt_ns = plant.cfg.dt_ns
    keys = [k * dt_ns for k in range(traj.t.size)]
    got = [i for i, k in enumerate(keys) if k in states]
    assert len(got) >= traj.t.size - 2
    q = np.array([states[keys[i]][0] for i in got])
    v = np.array([states[keys[i]][1] for i in got])
    assert np.array_equal(q, traj.q[got]) and np.array_equal(v, traj.v[got])  # bit for bit
    for n in (plant, ctrl, probe):
        n.destroy_node()


if __name__ == "__main__" and len(sys.argv) == 6 and sys.argv[1] == "flood":
    flood(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), sys.argv[5])


@pytest.mark.parametrize("policy", ["clamp", "reject"])
def test_the_checks_fast_path_agrees_with_its_general_path(policy):
    """check_command with the plant's prepared order and limits (the fast path: a command
    in joint order) against the same commands with their names reversed (the general path,
    which sorts them back): the same kind, the same clamping, the same efforts, on 2,000
    random commands within, at and beyond the limits, some not finite. Catches a fast path
    that skips a check or reorders the efforts."""
    from space_docking.nodes.plant_commands import check_command
    rng = np.random.default_rng(5)
    names = [f"j{i}" for i in range(7)]
    index = {n: i for i, n in enumerate(names)}
    limits = rng.uniform(10.0, 90.0, 7)
    kinds = set()
    for k in range(2000):
        effort = (rng.uniform(-1.3, 1.3, 7) * limits).tolist()
        if k % 50 == 0:
            effort[k % 7] = math.nan
        if k % 97 == 0:
            effort[k % 7] = float(limits[k % 7])  # at the limit: allowed
        fast = check_command(names, effort, index, limits, policy, list(index),
                             limits.tolist())
        slow = check_command(names[::-1], effort[::-1], index, limits, policy)
        kinds.add(fast[0])
        assert fast[0] == slow[0] and fast[3] == slow[3], (k, fast, slow)
        if fast[0] is None:
            assert np.array_equal(np.asarray(fast[2]), slow[2]), k
    assert kinds == {None, "non_finite"} | ({"over_limit"} if policy == "reject" else set())
