"""A scenario split across two "hosts": network namespaces joined by a veth pair.

The plant in one namespace, the controller and the recorder in the other, each side
started as a user would on two hosts::

    space-docking launch SCENARIO --only plant_simulator --interface A --peers B
    space-docking launch SCENARIO --only apm_control1,bag_recorder --interface B --peers A

Shared memory off on both sides (the namespaces share /dev/shm; two hosts do not),
so every sample crosses the veth, where the tests put their faults: loss by nftables'
``numgen random`` (no netem in this kernel), a bandwidth cap by ``tc tbf``, a cut by
``ip link set down``. Traffic goes only between the tests' own addresses. Needs root,
``ip netns``, and nft for the loss cases: skipped otherwise.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import netns

pytestmark = pytest.mark.skipif(netns.unavailable() is not None,
                                reason=str(netns.unavailable()))

DURATION = 3.0  # [s] of simulated time: 300 lockstep steps at dt = 0.01 s
PROGRESS = re.compile(r"progress: t = ([\d.]+) /")


@pytest.fixture
def net():
    n = netns.Net()
    try:
        yield n
    finally:
        n.close()
        assert not n.leftovers(), "network namespaces left behind"


def _env(domain: int) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("FASTRTPS_", "FASTDDS_", "SPACE_DOCKING_DDS", "ROS_"))}
    env.update({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(domain),
                "SPACE_DOCKING_DDS_SHM": "0", "PYTHONUNBUFFERED": "1"})
    return env


class Split:
    """Both halves of one run, with the veth ends where the faults go."""

    def __init__(self, net, tmp_path: Path, domain: int, scenario: str, sets=(),
                 realtime: bool = False, controller: str = "apm_control1"):
        self.net = net
        self.a = net.namespace("p")
        self.b = net.namespace("c")
        (self.dev_a, self.addr_a), (self.dev_b, self.addr_b) = net.veth(self.a, self.b)
        self.out_a, self.out_b = tmp_path / "plant_side", tmp_path / "controller_side"
        base = [sys.executable, "-m", "space_docking.cli", "launch", scenario,
                "--domain-id", str(domain), "--no-figures"]  # metrics.json is what is read
        if realtime:
            base.append("--realtime")
        for s in sets:
            base += ["--set", s]
        self.cmd_a = base + ["--out", str(self.out_a), "--only", "plant_simulator",
                             "--interface", self.addr_a, "--peers", self.addr_b]
        self.cmd_b = base + ["--out", str(self.out_b), "--only", f"{controller},bag_recorder",
                             "--interface", self.addr_b, "--peers", self.addr_a]
        self.env = _env(domain)
        self.logs = {}

    def start(self):
        # the controller's side first: the plant waits for the recorder anyway
        self.pb = self._popen(self.b, self.cmd_b, "controller_side")
        self.pa = self._popen(self.a, self.cmd_a, "plant_side")

    def _popen(self, ns, cmd, name):
        log = self.out_a.parent / f"{name}.txt"
        self.logs[name] = log
        return self.net.popen(ns, cmd, env=self.env, stdout=open(log, "w"),
                              stderr=subprocess.STDOUT)

    def wait(self, timeout: float):
        """Both launches' exit codes; past ``timeout`` both are killed and the test fails
        with the tails of every log (what each side was waiting for)."""
        deadline = time.monotonic() + timeout
        try:
            for p in (self.pa, self.pb):
                p.wait(max(1.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            for p in (self.pa, self.pb):
                if p.poll() is None:
                    p.kill()
                    p.wait(10)
            pytest.fail(f"the split run did not end within {timeout:.0f} s\n" + self.tails())
        return self.pa.returncode, self.pb.returncode

    def tails(self, chars: int = 1500) -> str:
        logs = list(self.logs.values()) + sorted(self.out_a.glob("logs/*.log")) + \
            sorted(self.out_b.glob("logs/*.log"))
        return "\n".join(f"--- {p.relative_to(self.out_a.parent)}\n{p.read_text()[-chars:]}"
                         for p in logs if p.exists())

    def text(self, name):
        return self.logs[name].read_text()

    def both_ends(self, fn, *args):
        fn(self.a, self.dev_a, *args)
        fn(self.b, self.dev_b, *args)

    def plant_log(self) -> str:
        return (self.out_a / "logs" / "plant_simulator.log").read_text()

    def started(self) -> bool:
        p = self.out_a / "logs" / "plant_simulator.log"
        return p.exists() and "started" in p.read_text()

    def start_and_wait(self, timeout: float = 30.0) -> None:
        """Both sides started and the plant's first state out (for a fault mid-run)."""
        self.start()
        deadline = time.monotonic() + timeout
        while not self.started() and time.monotonic() < deadline:
            time.sleep(0.1)
        assert self.started(), self.text("plant_side")[-2000:]

    def progress(self) -> float:
        """The latest simulated time [s] the plant's progress lines reached (0 before
        the first)."""
        p = self.out_a / "logs" / "plant_simulator.log"
        times = PROGRESS.findall(p.read_text()) if p.exists() else []
        return float(times[-1]) if times else 0.0

    def wait_progress(self, t: float, timeout: float = 30.0) -> None:
        """Until the plant says it has reached ``t`` [s] of simulated time: a fault then
        lands mid-run however fast this machine steps (a 600-step run was seen ending
        0.5 s after its first state)."""
        deadline = time.monotonic() + timeout
        while self.progress() < t and time.monotonic() < deadline and self.pa.poll() is None:
            time.sleep(0.01)
        assert self.progress() >= t and self.pa.poll() is None, \
            f"the plant did not reach t = {t:g} s while running\n" + self.tails()


def _reference(scenario: str, duration: float, controller=None):
    from space_docking.run import simulate_scenario
    return simulate_scenario(scenario, {"plant_simulator": {"duration": duration}},
                             controller=controller).trajectory


def _recorded(split: Split):
    from space_docking.analysis.from_bag import load_run
    return load_run(split.out_b / "bag")


def _assert_bit_for_bit(split: Split, duration: float, scenario="space_robot_control1"):
    run = _recorded(split)
    ref = _reference(scenario, duration)
    assert run.trajectory.q.shape == ref.q.shape, (run.trajectory.q.shape, ref.q.shape)
    assert np.array_equal(run.trajectory.q, ref.q)
    assert np.array_equal(run.trajectory.v, ref.v)
    return run


TABLE: list[tuple[str, float, float]] = []


def _lockstep_case(net, tmp_path, domain, label, fault=None, duration=DURATION):
    split = Split(net, tmp_path, domain, "space_robot_control1",
                  sets=[f"plant_simulator.duration={duration}"])
    if fault is not None:
        fault(split)
    t0 = time.monotonic()
    split.start()
    codes = split.wait(55)
    wall = time.monotonic() - t0
    assert codes == (0, 0), split.text("plant_side")[-1500:] + split.text("controller_side")[-1500:]
    run = _assert_bit_for_bit(split, duration)
    rep = run.plant_report or {}
    rate = _rate(rep, split)
    TABLE.append((label, rate, wall))
    print(f"\n{label}: {rep.get('steps')} steps, {rate:.0f} steps/s on the plant's clock, "
          f"{wall:.1f} s wall for both launches")
    return split, rep


def _rate(rep: dict, split: Split) -> float:
    """Steps per second of the plant's loop (its run report: steps over its wall time)."""
    wall = rep.get("wall_time") or 0.0
    return rep.get("steps", 0) / wall if wall > 0 else float("nan")


@pytest.mark.slow
def test_lockstep_across_the_link_equals_in_process(net, tmp_path, ros_domain):
    """Plant and controller on two "hosts": the recorded run equals the in-process loop
    bit for bit (positions and velocities of every step).

    Catches: a split launch whose sides disagree on parameters (overrides, recorder
    pacing), a lost or duplicated command applied, SHM carrying the data instead of the
    link (then the loss cases below would not be tests)."""
    split, rep = _lockstep_case(net, tmp_path, ros_domain, "no fault")
    assert rep.get("outcome") == "complete"


@pytest.mark.slow
@pytest.mark.skipif(netns.nft_missing() is not None, reason=str(netns.nft_missing()))
@pytest.mark.parametrize("percent", [1, 5])
def test_lockstep_with_packet_loss_is_still_bit_for_bit(net, tmp_path, ros_domain, percent):
    """N % of the packets leaving each end of the link dropped (nft numgen): reliable
    delivery and the plant's re-publishing make the run the same, bit for bit; only slower.
    The drop counters prove packets were dropped.

    Catches: a plant that applies a stale command after a lost one, a controller that
    answers only once per stamp so a lost answer stalls the run into command_timeout."""
    split, _ = _lockstep_case(net, tmp_path, ros_domain + percent, f"loss {percent} %",
                              fault=lambda s: s.both_ends(s.net.loss, percent))
    dropped = net.loss_counter(split.a, split.dev_a) + net.loss_counter(split.b, split.dev_b)
    assert dropped > 0


@pytest.mark.slow
@pytest.mark.parametrize("rate", ["2mbit"])
def test_lockstep_with_bandwidth_cap_is_still_bit_for_bit(net, tmp_path, ros_domain, rate):
    """The link capped by tc tbf on both ends: bit for bit, slower."""
    _lockstep_case(net, tmp_path, ros_domain + 7, f"bandwidth {rate}",
                   fault=lambda s: s.both_ends(s.net.bandwidth, rate))


@pytest.mark.slow
def test_lockstep_short_cut_only_pauses(net, tmp_path, ros_domain):
    """The link down for less than command_timeout mid-run: the run pauses and ends bit
    for bit as without the cut. (The long cut is the next test.)

    Catches: a plant that steps on without a command during the cut, or replays a state
    from before it as new."""
    duration = 20.0
    split = Split(net, tmp_path, ros_domain + 11, "space_robot_control1",
                  sets=[f"plant_simulator.duration={duration}",
                        "plant_simulator.command_timeout=10.0"])
    split.start_and_wait()
    split.wait_progress(0.1 * duration)  # a tenth of the run (its second progress line)
    net.link(split.a, split.dev_a, False)
    time.sleep(2.0)
    running = split.pa.poll() is None  # the cut landed mid-run
    net.link(split.a, split.dev_a, True)
    codes = split.wait(55)
    assert codes == (0, 0), split.text("plant_side")[-1500:] + split.text("controller_side")[-1500:]
    assert running, "the run ended during the cut"
    run = _assert_bit_for_bit(split, duration)
    # the run waited the cut out
    assert run.plant_report["wall_time"] > 2.0, run.plant_report["wall_time"]


@pytest.mark.slow
def test_lockstep_long_cut_stops_with_command_timeout(net, tmp_path, ros_domain):
    """The link down for longer than command_timeout (1 s): the plant ends with the
    clear command_timeout error, exit 1; the controller's side sees no report, ends after
    its grace and leaves no process; the bag says cut short or was never closed with a
    report."""
    split = Split(net, tmp_path, ros_domain + 13, "space_robot_control1",
                  sets=["plant_simulator.duration=60.0", "plant_simulator.command_timeout=1.0"])
    split.start_and_wait()
    time.sleep(0.5)
    net.link(split.a, split.dev_a, False)
    try:
        split.pa.wait(20)
    finally:
        net.link(split.a, split.dev_a, True)
    assert split.pa.returncode == 1, split.text("plant_side")[-2000:]
    assert "command_timeout" in split.plant_log()
    assert "Traceback" not in split.plant_log()
    split.pb.wait(45)
    assert split.pb.returncode != 0
    assert "run_watcher" in split.text("controller_side")
    from space_docking.bag import read_bag
    b = read_bag(split.out_b / "bag")
    assert b.custom_data["space_docking.run_complete"] == "false"
    for ns in (split.a, split.b):
        assert net.ip(ns, "link", check=False) is not None
        pids = subprocess.run(["ip", "netns", "pids", ns], capture_output=True,
                              text=True).stdout.split()
        assert pids == [], f"processes left in {ns}: {pids}"


def test_zz_print_table():
    """Not a check: the steps/s of the link cases that ran in this session, as a table."""
    if not TABLE:
        pytest.skip("no link case ran")
    print("\n| link | steps/s (plant) | wall of both launches [s] |\n|---|---|---|")
    for label, rate, wall in TABLE:
        print(f"| {label} | {rate:.0f} | {wall:.1f} |")


@pytest.mark.slow
def test_realtime_cut_gives_zero_effort_then_recovers(net, tmp_path, ros_domain):
    """Real time at 100 Hz, the link down for 2 s mid-run: the plant applies zero effort
    once the held command is older than command_timeout (0.5 s), and fresh commands are
    applied again within 2 s of the link's return; the states queued in the writer's
    history during the cut reach the bag (none lost), and the controller's answers to
    them are not applied as if current (each applied effort answers a state at most 51
    steps older).

    Catches: a plant that holds the last command through the cut, one that applies the
    backlog of late answers after it, a recorder that loses what was sent during it."""
    duration = 10.0
    split = Split(net, tmp_path, ros_domain + 17, "space_robot_control1", realtime=True,
                  sets=[f"plant_simulator.duration={duration}",
                        "plant_simulator.thread_priority=0",
                        "apm_control1.thread_priority=0"])
    split.start_and_wait()
    time.sleep(3.0)
    net.link(split.a, split.dev_a, False)
    time.sleep(2.0)
    net.link(split.a, split.dev_a, True)
    t_up = time.time()
    codes = split.wait(50)
    assert codes == (0, 0), split.text("plant_side")[-1500:] + split.text("controller_side")[-1500:]
    log = split.plant_log()
    fresh = [ln for ln in log.splitlines() if "fresh effort_commands again" in ln]
    assert fresh, log[-3000:]
    t_fresh = float(fresh[-1].split("[")[2].split("]")[0])
    recovery = t_fresh - t_up
    run = _recorded(split)
    rep = run.plant_report
    rt = rep["realtime"]
    zero = rt["zero_effort_periods"]["stale"]
    lag = rt["command_lag_steps"]
    print(f"\nreal time, 2 s cut: {zero} periods of zero effort (stale), fresh commands "
          f"{recovery:.3f} s after the link returned, command lag {lag}, "
          f"{rt['stale_events']} stale event(s)")
    assert rt["stale_events"] >= 1
    assert 100 <= zero <= 300, zero  # 2 s cut less the 0.5 s timeout, at 100 Hz
    # 0.11-0.12 s typically; 1.04 s once in a loaded CI run. Both answered some of the states
    # the writer's history resent in batches (3+ steps late: 48 in a 0.11 s run, 51 in
    # that one; none applied: the check below). One by one, the backlog's answers took up
    # to 1.35 s (docs/several-hosts.md).
    assert -0.5 < recovery < 2.0, recovery
    # What the plant applied (joint_states.effort) after the cut is always the answer to a
    # state at most command_timeout (50 steps) old: the backlog of late answers to the
    # states queued during the cut is never applied as if current. The state of step k
    # carries the effort applied over [k - 1, k): an answer at most 50 steps older than
    # step k - 1, 51 than k.
    from space_docking.bag import read_bag
    bag = read_bag(split.out_b / "bag")
    ns = "/space_robot"
    answered: dict[tuple, list[int]] = {}
    for _, m in bag.messages(f"{ns}/effort_command"):
        answered.setdefault(tuple(m.effort), []).append(
            round((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec) / 1e7))
    late = []
    for _, m in bag.messages(f"{ns}/joint_states"):
        k_state = round((m.header.stamp.sec * 10**9 + m.header.stamp.nanosec) / 1e7)
        applied = tuple(m.effort[-3:])
        if any(applied):
            src = [k_state - s for s in answered.get(applied, []) if s <= k_state]
            if not src or min(src) > 51:
                late.append((k_state, src[:3]))
    assert not late, late[:5]
    # every state the plant published is in the bag, also those sent during the cut
    k = np.rint(run.trajectory.t / 0.01).astype(int)
    assert np.array_equal(k, np.arange(rep["steps"] + 1))


@pytest.mark.slow
@pytest.mark.skipif(netns.nft_missing() is not None, reason=str(netns.nft_missing()))
@pytest.mark.skipif(os.environ.get("SPACE_DOCKING_LONG_TESTS") != "1",
                    reason="about 2 minutes of real time: SPACE_DOCKING_LONG_TESTS=1 runs it")
def test_realtime_control2_docks_across_a_lossy_link(net, tmp_path, ros_domain):
    """Real time at 100 Hz, 5 % of the packets dropped each way: control 2 still docks
    without precontact; the run report counts the command lag. About 110 s of wall time
    (the docking takes 96 s of simulated time): the longest test of the suite.

    Catches: a loss pattern that starves the plant into zero effort long enough to miss
    the schedule (a long heartbeat period did that to lockstep), or a wall crossed."""
    split = Split(net, tmp_path, ros_domain + 19, "space_robot_control2", realtime=True,
                  controller="apm_control2",
                  sets=["plant_simulator.duration=100.0", "plant_simulator.thread_priority=0",
                        "apm_control2.thread_priority=0"])
    split.both_ends(net.loss, 5)
    split.start()
    codes = split.wait(150)
    assert codes == (0, 0), split.text("plant_side")[-1500:] + split.text("controller_side")[-1500:]
    m = json.loads((split.out_b / "metrics.json").read_text())
    rt = m["plant_report"]["realtime"]
    dropped = net.loss_counter(split.a, split.dev_a) + net.loss_counter(split.b, split.dev_b)
    print(f"\nreal time, control 2, 5 % loss: docked at {m['docking_time']} s, precontact "
          f"{m['precontact']}, final distance {m['final_distance'] * 1e3:.3f} mm, command lag "
          f"{rt['command_lag_steps']}, zero effort {rt['zero_effort_periods']}, "
          f"{dropped} packets dropped")
    assert dropped > 0
    assert m["precontact"] is False
    assert m["docked"] is True and m["docking_time"] is not None
