"""Real-time mode: a wall-clock timer, the latest command held, stale commands zeroed.

Nodes in the test process (one EventsExecutor) at 100 Hz, where a Python plant keeps
up; the 1 kHz measurement runs plant and controller as two processes, as a real-time
run would, and reports what it measured (speed is measured, not asserted: DESIGN.md).
"""
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from space_docking.nodes.apm_controller import ApmControl1
from space_docking.nodes.common import make_executor
from space_docking.nodes.plant_simulator import LATCHED_QOS, PlantSimulator
from space_docking.scenario import load_scenario
from space_docking.sim.integrate import plant_step

SC = load_scenario("space_robot_control1")
NS = SC.namespace
ARGS = ["--ros-args"] + sum((["--params-file", str(f)] for f in SC.files), [])
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
BIN = Path(sys.executable).parent


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    return cond()


class Probe:
    """Records joint_states, effort_command and the plant's run report."""

    def __init__(self, ctx, commands=True):
        self.node = rclpy.create_node("probe", namespace=NS, context=ctx)
        self.states, self.commands, self.report = {}, {}, None
        self.node.create_subscription(JointState, "joint_states", self._state, QOS)
        if commands:
            self.node.create_subscription(
                JointState, "effort_command",
                lambda m: self.commands.setdefault(stamp_ns(m), list(m.effort)), QOS)
        self.node.create_subscription(String, "plant_simulator/run_report", self._report,
                                      LATCHED_QOS)

    def _state(self, m):
        self.states.setdefault(stamp_ns(m), (np.array(m.position), np.array(m.velocity),
                                             np.array(m.effort), time.monotonic()))

    def _report(self, m):
        self.report = json.loads(m.data)


def plant(ctx, **overrides):
    over = {"mode": "realtime", "duration": 1.0, "command_timeout": 0.5, **overrides}
    return PlantSimulator(context=ctx, namespace=NS, cli_args=ARGS,
                          parameter_overrides=[Parameter(k, value=v) for k, v in over.items()])


def test_realtime_holds_the_latest_command(ros_context):
    """Each 10 ms period integrates with the command held at its start (zero-order hold).

    Check, state by state, that x_k+1 = plant_step(x_k, tau) with tau the effort the plant
    says it applied, and that tau is exactly one of the controller's commands, answering
    x_k (lag 0) or an older state; the lags the probe finds are the plant's own counts.
    """
    p = plant(ros_context)
    c = ApmControl1(context=ros_context, namespace=NS, cli_args=ARGS)
    probe = Probe(ros_context)
    ex = make_executor(ros_context)
    for n in (p, c, probe.node):
        ex.add_node(n)
    assert spin_until(ex, lambda: p.done.done(), 30.0)
    assert spin_until(ex, lambda: probe.report is not None, 5.0)
    assert p.done.result() == 0
    rep = probe.report
    rt = rep["realtime"]
    steps, dt, dt_ns = p.cfg.steps, p.cfg.dt, p.cfg.dt_ns
    assert rep["outcome"] == "complete" and rep["steps"] == steps == 100
    assert rt["periods"] == steps
    assert 0.0 <= rt["missed_share"] < 1.0
    assert set(rt["period_jitter_ms"]) == {"p50", "p99", "max"}
    lags: dict[str, int] = {}
    zero = 0
    for k in range(steps):
        if k * dt_ns not in probe.states or (k + 1) * dt_ns not in probe.states:
            continue
        q, v, _, _ = probe.states[k * dt_ns]
        q1, v1, eff1, _ = probe.states[(k + 1) * dt_ns]
        tau = eff1[3:]
        qn, vn = plant_step(p.model, k * dt, q, v, tau, dt, 1)
        assert np.array_equal(qn, q1) and np.array_equal(vn, v1), k  # bit for bit
        answered = [j for j in range(k, -1, -1) if probe.commands.get(j * dt_ns) == list(tau)]
        if not answered:
            assert not tau.any(), (k, tau)  # no command yet: zero effort
            zero += 1
            continue
        lag = k - answered[0]
        key = str(lag) if lag < 3 else "3+"
        lags[key] = lags.get(key, 0) + 1
    seen = sum(lags.values()) + zero
    assert seen >= steps - 2
    if seen == steps:
        assert lags == rt["command_lag_steps"]
        assert zero == rt["zero_effort_periods"]["no_command_yet"]
    print(f"\n100 Hz in process: lags {lags}, jitter {rt['period_jitter_ms']}, "
          f"missed {rt['missed_periods']}, RTF {rt['real_time_factor']:.3f}")
    for n in (p, c, probe.node):
        n.destroy_node()


def test_a_known_stall_is_counted(ros_context):
    """One tick's work stalls for 55 ms at 100 Hz (a test-side sleep inside the plant's
    integration step): that tick is a work overrun, the next one comes >= 55 ms later, an
    overrun that misses the 5 grid periods in between (55 ms = 5.5 periods rounds to 6), and
    the simulation runs behind the wall clock instead of catching up (by 4 periods or more:
    real-time factor <= 1 / 1.035). The plant's counts are checked against the test's own
    clock, taken at each step (missed = sum of round(interval / dt) - 1, overruns = intervals
    > 1.5 dt,
    work overruns = steps longer than dt, jitter = |interval - n dt|). Catches counters
    that stay at zero or miscount, and a plant that catches up late periods."""
    p = plant(ros_context)
    c = ApmControl1(context=ros_context, namespace=NS, cli_args=ARGS)
    probe = Probe(ros_context, commands=False)
    starts, works = [], []
    advance = p._advance

    def stalled_advance(tau):
        t0 = time.monotonic()
        starts.append(t0)
        if len(starts) == 31:
            time.sleep(0.055)
        advance(tau)
        works.append(time.monotonic() - t0)

    p._advance = stalled_advance
    ex = make_executor(ros_context)
    for n in (p, c, probe.node):
        ex.add_node(n)
    assert spin_until(ex, lambda: p.done.done(), 30.0)
    assert spin_until(ex, lambda: probe.report is not None, 5.0)
    assert p.done.result() == 0
    rt = probe.report["realtime"]
    dt = p.cfg.dt
    intervals = np.diff(starts)
    assert len(starts) == rt["periods"] == 100
    assert intervals[30] >= 0.055  # the stalled step to the next one
    missed = int(sum(max(0, round(x / dt) - 1) for x in intervals))
    overruns = int(np.sum(intervals > 1.5 * dt))
    work_overruns = int(np.sum(np.array(works) > dt))
    jitter_max = max(abs(x - max(1, round(x / dt)) * dt) for x in intervals)
    assert rt["missed_periods"] >= 5 and rt["overruns"] >= 1 and rt["work_overruns"] >= 1, rt
    # the test's clock and the plant's differ by microseconds: a count may differ by one
    # only when an interval falls within microseconds of a rounding edge
    assert abs(rt["missed_periods"] - missed) <= 1, (rt, missed)
    assert abs(rt["overruns"] - overruns) <= 1, (rt, overruns)
    assert abs(rt["work_overruns"] - work_overruns) <= 1, (rt, work_overruns)
    # the plant's tick clock and the test's (inside the tick) differ by the callback's own
    # latency: 0.0x ms on an idle machine, 1.7 ms at load average 6 (seen once)
    assert rt["period_jitter_ms"]["max"] == pytest.approx(jitter_max * 1e3, abs=2.5)
    assert rt["missed_share"] == pytest.approx(rt["missed_periods"]
                                               / (rt["periods"] + rt["missed_periods"]))
    # behind the wall clock by at least 4 periods (the late tick lands between grid points,
    # the next one keeps the grid): measured 0.958-0.962; a plant that caught up: ~0.998
    assert rt["real_time_factor"] <= 1.0 / 1.035
    for n in (p, c, probe.node):
        n.destroy_node()


class PausingController:
    """Answers every state with a constant effort, except for a pause of wall time."""

    EFFORT = [1.0, -2.0, 0.5]  # [N m]

    def __init__(self, ctx, pause_from, pause_to):
        self.node = rclpy.create_node("fake_controller", namespace=NS, context=ctx)
        self.pub = self.node.create_publisher(JointState, "effort_command", QOS)
        self.node.create_subscription(JointState, "joint_states", self._on_state, QOS)
        self.t0 = None
        self.window = (pause_from, pause_to)

    def _on_state(self, m):
        now = time.monotonic()
        self.t0 = self.t0 or now
        if self.window[0] <= now - self.t0 < self.window[1]:
            return
        cmd = JointState()
        cmd.header.stamp = m.header.stamp
        cmd.name = ["arm1_joint", "arm2_joint", "hand_joint"]
        cmd.effort = self.EFFORT
        self.pub.publish(cmd)


def test_stale_command_gives_zero_effort_then_control_resumes(ros_context):
    """The controller goes silent for 0.6 s (command_timeout 0.2 s): the plant keeps its
    period, applies zero effort once the held command is stale, and the held effort again
    as soon as commands come back."""
    p = plant(ros_context, duration=2.0, command_timeout=0.2)
    fake = PausingController(ros_context, 0.5, 1.1)
    probe = Probe(ros_context, commands=False)
    ex = make_executor(ros_context)
    for n in (p, fake.node, probe.node):
        ex.add_node(n)
    assert spin_until(ex, lambda: p.done.done(), 30.0)
    assert spin_until(ex, lambda: probe.report is not None, 5.0)
    assert p.done.result() == 0
    keys = sorted(probe.states)
    assert len(keys) >= p.cfg.steps  # it kept publishing throughout
    assert np.all(np.diff(keys) == p.cfg.dt_ns)
    effort = [tuple(probe.states[k][2][3:]) for k in keys[1:]]
    held, zero = tuple(PausingController.EFFORT), (0.0, 0.0, 0.0)
    assert set(effort) <= {held, zero}
    # zero effort appears in one stretch (besides the first period), held before and after
    runs = [e for i, e in enumerate(effort) if i == 0 or e != effort[i - 1]]
    assert runs[-3:] == [held, zero, held], runs
    n_zero = sum(e == zero for e in effort[5:])
    # pause 0.6 s - timeout 0.2 s ~ 40 periods of 10 ms at zero effort (jitter aside)
    assert 20 <= n_zero <= 60, n_zero
    rt = probe.report["realtime"]
    assert rt["stale_events"] == 1
    assert rt["zero_effort_periods"]["stale"] == n_zero
    for n in (p, fake.node, probe.node):
        n.destroy_node()


def _run(ex, nodes, probe, p):
    for n in nodes:
        ex.add_node(n)
    assert spin_until(ex, lambda: p.done.done(), 30.0)
    assert spin_until(ex, lambda: probe.report is not None, 5.0)
    for n in nodes:
        n.destroy_node()
    return probe.report


def test_clock_starts_with_the_first_command(ros_context):
    """A controller silent for its first 0.5 s of states (a tracking controller waiting for
    its trajectory): the plant holds t = 0, re-publishes the initial state, then runs the
    whole duration with the controller's effort from the first period on; the report's
    start_wait_s says how long it waited and no period had zero effort.

    Catches: a real-time clock started before the controller commands (the six-joint arm
    fell under zero effort for up to 0.4 s and FL once diverged so)."""
    p = plant(ros_context, duration=0.5, republish_period=0.05)
    fake = PausingController(ros_context, 0.0, 0.5)
    probe = Probe(ros_context, commands=False)
    rep = _run(make_executor(ros_context), (p, fake.node, probe.node), probe, p)
    rt = rep["realtime"]
    assert p.done.result() == 0 and rep["outcome"] == "complete"
    assert rep["steps"] == p.cfg.steps == rt["periods"]
    assert 0.45 <= rt["start_wait_s"] <= 1.5, rt["start_wait_s"]
    assert rt["zero_effort_periods"] == {"no_command_yet": 0, "stale": 0}
    keys = sorted(probe.states)
    assert keys[0] == 0 and np.all(np.diff(keys) == p.cfg.dt_ns)
    assert all(tuple(probe.states[k][2][3:]) == tuple(PausingController.EFFORT)
               for k in keys[1:])
    # the run's wall time counts from the first command: about 0.5 s, not 1 s
    assert rt["real_time_factor"] > 0.6, rt["real_time_factor"]


def test_no_command_ends_the_start_after_startup_timeout(ros_context):
    """A controller that never answers: the real-time plant ends with one error naming
    startup_timeout, at t = 0 (not a run of zero effort)."""
    p = plant(ros_context, duration=0.5, startup_timeout=0.4)
    fake = PausingController(ros_context, 0.0, 1e9)
    probe = Probe(ros_context, commands=False)
    rep = _run(make_executor(ros_context), (p, fake.node, probe.node), probe, p)
    assert p.done.result() != 0 and rep["outcome"] == "error"
    assert "startup_timeout = 0.4 s" in rep["error"] and rep["steps"] == 0, rep["error"]


def test_controller_stops_commanding_when_states_stop(ros_context):
    """state_timeout 0.3 s: states for 0.4 s, none for 0.7 s, then states again."""
    c = ApmControl1(context=ros_context, namespace=NS, cli_args=ARGS,
                    parameter_overrides=[Parameter("state_timeout", value=0.3)])
    node = rclpy.create_node("fake_plant", namespace=NS, context=ros_context)
    pub = node.create_publisher(JointState, "joint_states", QOS)
    got = []
    node.create_subscription(JointState, "effort_command",
                             lambda m: got.append((time.monotonic(), stamp_ns(m))), QOS)
    ex = make_executor(ros_context)
    ex.add_node(c)
    ex.add_node(node)
    assert spin_until(ex, lambda: pub.get_subscription_count() >= 1, 10.0)
    q0 = [0.0, 0.0, 0.0, 0.7853981633974483, -1.5707963267948966, 0.0]
    k = 0

    def publish_for(seconds):
        nonlocal k
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            js = JointState()
            js.header.stamp.sec, js.header.stamp.nanosec = divmod(k * 10_000_000, 10**9)
            js.name = c.joint_names
            js.position, js.velocity = q0, [0.0] * 6
            pub.publish(js)
            k += 1
            spin_until(ex, lambda: False, 0.01)

    publish_for(0.4)
    assert not c.stale and c.stale_events == 0
    spin_until(ex, lambda: c.stale, 1.0)
    t_quiet = time.monotonic()
    spin_until(ex, lambda: False, 0.3)
    assert c.stale and c.stale_events == 1
    n_before = len(got)
    publish_for(0.3)
    spin_until(ex, lambda: len(got) >= n_before + 5, 2.0)
    assert not c.stale and c.stale_events == 1
    assert len(got) > n_before  # commanding again
    assert all(t < t_quiet or t > t_quiet + 0.25 for t, _ in got)
    c.destroy_node()
    node.destroy_node()


def test_jitter_at_1khz_two_processes(ros_env, tmp_path):
    """Plant (dt = 1 ms) and apm_control1 as two processes: the report's statistics.

    Reproduce by hand (same numbers in the plant's last log line):
        plant_simulator --ros-args -r __ns:=/space_robot --params-file config/space_robot.yaml
          --params-file config/space_robot_control1.yaml --params-file OVERRIDES
    with OVERRIDES setting mode: realtime, dt: 0.001, duration: 1.0 (and apm_control1 beside).
    """
    over = tmp_path / "rt.yaml"
    over.write_text("/**/plant_simulator:\n  ros__parameters:\n    mode: realtime\n"
                    "    dt: 0.001\n    duration: 1.0\n    command_timeout: 0.5\n"
                    "    thread_priority: 50\n")
    base = ["--ros-args", "-r", "__ns:=/space_robot"] + ARGS[1:]
    ctrl = subprocess.Popen([str(BIN / "apm_control1")] + base, env=ros_env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    try:
        out = subprocess.run([str(BIN / "plant_simulator")] + base + ["--params-file", str(over)],
                             env=ros_env, capture_output=True, text=True, timeout=60)
    finally:
        ctrl.send_signal(2)
        ctrl.wait(10)
    assert out.returncode == 0, out.stderr[-2000:]
    line = [ln for ln in out.stderr.splitlines() if "realtime: " in ln]
    assert line, out.stderr[-2000:]
    print("\n1 kHz, two processes:", line[-1].split("realtime: ", 1)[1])
    assert "1000 periods" in line[-1] and "period jitter p50" in line[-1]
    # the scheduling asked for is either in force or refused with a warning, never silent
    assert ("SCHED_FIFO at priority 50 (" in out.stderr) != \
        ("could not enable SCHED_FIFO at priority 50" in out.stderr), out.stderr[-2000:]


PRIORITY_PROBE = """
import json, os, threading, time
from space_docking.nodes.common import apply_thread_priority
before = threading.Thread(target=time.sleep, args=(1.0,))
before.start()
res = apply_thread_priority({prio})
after = threading.Thread(target=time.sleep, args=(0.5,))
after.start()
tasks = [int(t) for t in os.listdir("/proc/self/task")]
print(json.dumps({{"res": res, "policies": [os.sched_getscheduler(t) for t in tasks],
                  "priorities": [os.sched_getparam(t).sched_priority for t in tasks]}}))
"""


@pytest.mark.parametrize("prio", [0, 20])
def test_thread_priority_reaches_every_thread(prio):
    """thread_priority: every thread of the process (those before and after the call) runs
    SCHED_FIFO at that priority, or, refused, all stay SCHED_OTHER and the result says so."""
    import os
    out = subprocess.run([sys.executable, "-c", PRIORITY_PROBE.format(prio=prio)],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    assert len(got["policies"]) >= 3  # main, before, after (and any the imports made)
    if prio == 0:
        assert not got["res"]["applied"] and set(got["policies"]) == {os.SCHED_OTHER}
    elif got["res"]["applied"]:
        assert set(got["policies"]) == {os.SCHED_FIFO}, got
        assert set(got["priorities"]) == {prio}, got
    else:  # no privilege here: refused, reported, nothing half-applied
        assert "could not enable SCHED_FIFO at priority 20" in got["res"]["detail"]
        assert set(got["policies"]) == {os.SCHED_OTHER}, got


LOG_PROBE = """
import rclpy
from rclpy.logging import LoggingSeverity
from space_docking.nodes.common import log_info_fast
rclpy.init(args=[])  # a process of its own, on the test's domain (ros_env)
node = rclpy.create_node("log_probe", namespace="/ns")
log = node.get_logger()
log.info("progress: t = 0.2 / 4.0 s")
log_info_fast(log, "progress: t = 0.2 / 4.0 s")
log.set_level(LoggingSeverity.WARN)
log_info_fast(log, "not shown: below the level")
"""


def test_the_fast_log_line_is_rclpys_line(ros_env):
    """log_info_fast (the 1 kHz plant's progress line, without rclpy's caller look-up):
    the same console line as ``logger.info``, timestamp aside, and the logger's level
    still holds."""
    import re
    env = dict(ros_env, RCUTILS_COLORIZED_OUTPUT="0")
    out = subprocess.run([sys.executable, "-c", LOG_PROBE], capture_output=True, text=True,
                         timeout=60, env=env)
    assert out.returncode == 0, out.stderr
    lines = [re.sub(r"\[\d+\.\d+\]", "[T]", ln) for ln in out.stderr.splitlines()
             if "log_probe" in ln]
    assert lines == ["[INFO] [T] [ns.log_probe]: progress: t = 0.2 / 4.0 s"] * 2, out.stderr


GC_PROBE = """
import gc, sys
from rclpy.node import Node
from rclpy.task import Future
from space_docking.nodes.common import spin_node

class Probe(Node):
    def __init__(self):
        super().__init__("gc_probe")
        self.done = Future()
        self.held = [[i] for i in range(50_000)]  # what a node builds as it starts
        self.create_timer(0.05, self.check)

    def check(self):
        print(gc.get_freeze_count(), flush=True)
        self.done.set_result(0)

sys.exit(spin_node(Probe))
"""


def test_a_spinning_node_has_its_start_up_objects_out_of_the_collectors_reach(ros_env):
    """spin_node freezes the heap as the node starts to spin (a full collection over the
    start-up's objects took 27 ms, a gap in a 1 kHz run): the objects the node built are
    in the permanent generation once it spins."""
    out = subprocess.run([sys.executable, "-c", GC_PROBE], capture_output=True, text=True,
                         timeout=60, env=ros_env)
    assert out.returncode == 0, out.stderr
    assert int(out.stdout.split()[-1]) >= 50_000, out.stdout


def test_keep_cpus_awake_spins_at_the_lowest_class_and_stops():
    """KeepCpusAwake: one spinner per CPU, SCHED_IDLE (any other thread preempts it),
    really burning CPU while it lasts, and none left afterwards."""
    import os
    from space_docking.cpu_awake import KeepCpusAwake

    def cpu_s(pid):
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    with KeepCpusAwake(2) as awake:
        pids = awake.pids
        assert len(pids) == 2
        end = time.monotonic() + 30.0
        while time.monotonic() < end and any(os.sched_getscheduler(p) != os.SCHED_IDLE
                                             for p in pids):
            time.sleep(0.02)
        assert [os.sched_getscheduler(p) for p in pids] == [os.SCHED_IDLE] * 2
        used = [cpu_s(p) for p in pids]
        # each burns CPU: 0.05 s each, however long a loaded machine takes to give it
        # (SCHED_IDLE gets what nothing else wants; 0.5 s on an idle machine)
        while time.monotonic() < end and not all(
                cpu_s(p) - a > 0.05 for p, a in zip(pids, used)):
            time.sleep(0.05)
        assert all(cpu_s(p) - a > 0.05 for p, a in zip(pids, used)), used
    assert not any(Path(f"/proc/{p}").exists() for p in pids)


def test_launch_realtime_end_to_end(tmp_path, ros_env, ros_domain):
    """`space-docking launch SCENARIO --realtime` (three processes, a bag, the report), 1 s
    at 100 Hz: exit 0; the plant ran on its timer (mode realtime, 100 periods, every applied
    command answering a state, thread_priority applied or refused with a reason); the bag
    is complete with every state. Catches a --realtime that does not reach the plant or the
    controller, or a real-time run that never finishes or records nothing."""
    out = tmp_path / "run"
    proc = subprocess.run([str(BIN / "space-docking"), "launch", "space_robot_control1",
                           "--realtime", "--out", str(out), "--domain-id", str(ros_domain),
                           "--set", "plant_simulator.duration=1.0"],
                          env=ros_env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    m = json.loads((out / "metrics.json").read_text())
    rep = m["plant_report"]
    assert rep["mode"] == "realtime" and rep["outcome"] == "complete" and rep["steps"] == 100
    rt = rep["realtime"]
    assert rt["periods"] == 100
    assert sum(rt["command_lag_steps"].values()) + sum(rt["zero_effort_periods"].values()) \
        == 100
    assert rt["zero_effort_periods"]["stale"] == 0 and rt["stale_events"] == 0
    prio = rep["thread_priority"]
    assert prio["requested"] == 50
    assert prio["applied"] or "could not enable SCHED_FIFO" in prio["detail"], prio
    from space_docking.bag import read_bag
    b = read_bag(out / "bag")
    assert not b.truncated and b.custom_data["space_docking.run_complete"] == "true"
    stamps = {stamp_ns(msg) for _, msg in b.messages(f"/{NS}/joint_states")}
    assert stamps == {k * 10_000_000 for k in range(101)}


def test_realtime_commands_wake_no_callback(ros_context):
    """In real time the plant's tick takes the commands that came since the last tick: the
    node has no effort_command subscription for an executor to dispatch (a wake per command,
    a second wake per period), yet the graph shows one, and commands held at a tick are
    applied (test_realtime_holds_the_latest_command). Catches the callback coming back.
    Lockstep keeps its callback (the command is what steps the plant)."""
    p = plant(ros_context)
    lock = PlantSimulator(context=ros_context, namespace="/lockstep_probe", cli_args=ARGS)
    try:
        topic = p.resolve_topic_name("effort_command")
        assert topic not in {s.topic_name for s in p.subscriptions}
        assert p._command_sub is not None and p._command_sub.topic_name == topic
        assert p.count_subscribers(topic) >= 1
        assert "/lockstep_probe/effort_command" in {s.topic_name for s in lock.subscriptions}
    finally:
        p.destroy_node()
        lock.destroy_node()


def test_own_loop_ticks_without_an_executor_timer(ros_context, monkeypatch):
    """Run as a process the plant times its periods itself (``spin_loop``, as spin_node calls
    it): no executor timer, each period slept to on the grid, the executor given a turn
    between ticks. Here the plant's loop runs in this thread and the controller and the
    probe on an executor of their own in another; every period is ticked and every state
    is the step of the one before with the effort the plant applied, bit for bit. Fails
    when the loop is gone (no ``spin_loop``), when the plant falls back to a timer, or
    when the loop loses or repeats periods. The loop also collects the collector's young
    generations itself, between ticks, every 0.1 s, the automatic threshold ten times
    higher meanwhile and as before after it."""
    import gc
    import threading

    from space_docking.nodes import plant_realtime
    before = gc.get_threshold()
    collections, in_tick = [], [False]
    monkeypatch.setattr(plant_realtime, "collect_young",
                        lambda: collections.append((in_tick[0], gc.get_threshold())))
    p = plant(ros_context)
    tick = p._on_tick

    def timed_tick():
        in_tick[0] = True
        try:
            tick()
        finally:
            in_tick[0] = False

    p._on_tick = timed_tick
    c = ApmControl1(context=ros_context, namespace=NS, cli_args=ARGS)
    probe = Probe(ros_context, commands=False)
    ex_p, ex_c = make_executor(ros_context), make_executor(ros_context)
    ex_p.add_node(p)
    for n in (c, probe.node):
        ex_c.add_node(n)
    stop = threading.Event()
    th = threading.Thread(target=lambda: [ex_c.spin_once(timeout_sec=0.02)
                                          for _ in iter(stop.is_set, True)], daemon=True)
    th.start()
    try:
        p.spin_loop(ex_p, p.done, ros_context.ok)
        end = time.monotonic() + 5.0
        while probe.report is None and time.monotonic() < end:
            time.sleep(0.02)
    finally:
        stop.set()
        th.join(5.0)
    assert p.done.done() and p.done.result() == 0
    assert p._own_loop and p._tick_timer is None
    assert 8 <= len(collections) <= 11  # 1 s of ticks, one every 0.1 s
    assert all(not inside and th == (10 * before[0], *before[1:]) for inside, th in collections)
    assert gc.get_threshold() == before
    rep = probe.report
    assert rep is not None and rep["outcome"] == "complete"
    steps, dt, dt_ns = p.cfg.steps, p.cfg.dt, p.cfg.dt_ns
    assert rep["realtime"]["periods"] == steps == 100
    checked = 0
    for k in range(steps):
        if k * dt_ns in probe.states and (k + 1) * dt_ns in probe.states:
            q, v, _, _ = probe.states[k * dt_ns]
            q1, v1, eff1, _ = probe.states[(k + 1) * dt_ns]
            qn, vn = plant_step(p.model, k * dt, q, v, eff1[3:], dt, 1)
            assert np.array_equal(qn, q1) and np.array_equal(vn, v1), k
            checked += 1
    assert checked >= steps - 2
    for n in (p, c, probe.node):
        n.destroy_node()


@pytest.mark.parametrize("due, now, expected", [
    (10.0, 10.3, 11.0),   # on time: the next period on the grid
    (10.0, 11.0, 12.0),   # ended exactly at the next start: that one counts as lost
    (10.0, 12.7, 13.0),   # two periods lost: the first grid time after now
    (10.0, 10.999, 11.0),
])
def test_next_period_is_the_rcl_timers_grid(due, now, expected):
    """``next_period`` against the grid written out: due + m dt, the least such time after
    now (m >= 1), with dt = 1."""
    from space_docking.nodes.common import next_period
    assert next_period(due, 1.0, now) == expected


LOOP_PRIORITY_PROBE = """
import json, os, threading
from space_docking.nodes.common import apply_thread_priority
from space_docking.nodes.plant_realtime import RealtimeTicking
stop = threading.Event()
other = threading.Thread(target=stop.wait)
other.start()
class Plant(RealtimeTicking):
    def get_logger(self):
        raise AssertionError("no warning expected")
p = Plant()
p.priority = apply_thread_priority({prio})
p._raise_loop_priority()
stop.set()
print(json.dumps({{"res": p.priority, "main": os.sched_getparam(0).sched_priority,
                  "other": os.sched_getparam(other.native_id).sched_priority}}))
"""


@pytest.mark.parametrize("prio", [0, 20])
def test_the_real_time_loop_runs_one_level_above_the_other_threads(prio):
    """The plant's own real-time loop raises its thread one SCHED_FIFO level above the
    process's other threads (the controller's and the middleware's run at
    ``thread_priority``: at one level with them a period's start waited for a core); with
    normal scheduling, or SCHED_FIFO refused, nothing changes."""
    out = subprocess.run([sys.executable, "-c", LOOP_PRIORITY_PROBE.format(prio=prio)],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    if got["res"]["applied"]:
        assert (got["main"], got["other"]) == (prio + 1, prio)
        assert got["res"]["loop_thread"] == prio + 1
        assert got["res"]["detail"].endswith(f"the loop's thread at {prio + 1}")
    else:
        assert (got["main"], got["other"]) == (0, 0) and "loop_thread" not in got["res"]
