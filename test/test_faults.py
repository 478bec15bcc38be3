"""Faults: a controller killed (lockstep and real time), a numerical blow-up, and launch
leaving no process behind on success, on error, on Ctrl-C, SIGTERM and SIGHUP.

Processes are found by a marker in their command line (the run's own output folder or
params file) and signalled by pid, never by name.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from space_docking.bag import read_bag
from space_docking.nodes.common import (make_executor, take_waiting, unspun_node,
                                        unspun_subscription)
from space_docking.nodes.plant_simulator import LATCHED_QOS
from space_docking.scenario import load_scenario

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
NS_PER_S = 1_000_000_000


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * NS_PER_S + msg.header.stamp.nanosec


def processes_with(marker: str) -> dict[int, list[str]]:
    """Live processes whose command line holds ``marker`` (pid -> argv)."""
    out = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/cmdline", "rb") as f:
                argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        except OSError:
            continue
        if any(marker in a for a in argv):
            out[int(d)] = argv
    return out


def node_name(argv: list[str]) -> str:
    """The executable's name: a console script runs as ``python SCRIPT ...``."""
    first = Path(argv[0]).name
    return Path(argv[1]).name if first.startswith("python") and len(argv) > 1 else first


def wait_for(cond, timeout, step=0.05):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        time.sleep(step)
    return cond()


def log_has(path: Path, text: str) -> bool:
    try:
        return text in path.read_text()
    except OSError:
        return False


def overrides(path: Path, ns: str, **nodes) -> Path:
    import yaml
    path.write_text(yaml.safe_dump({f"/{ns}/{n}": {"ros__parameters": p}
                                    for n, p in nodes.items()}))
    return path


# ----------------------------------------------------------------- lockstep: killed controller
def test_lockstep_controller_killed_plant_stops_bag_says_cut_short(tmp_path, ros_env):
    """SIGKILL the controller mid-run: the plant ends after command_timeout (1 s) with one
    clear error; the bag holds every state up to then and says the run was cut short."""
    from space_docking.run import executable, node_command, recorded_topics, run_metadata
    from space_docking.run import configs, _ros_value
    sc = load_scenario("space_robot_control1")
    ov = overrides(tmp_path / "ov.yaml", sc.namespace,
                   plant_simulator={"duration": 600.0, "command_timeout": 1.0,
                                    "start.wait_for_recorder": True})
    pc, cc = configs(sc)
    bag = tmp_path / "bag"
    rec_cmd = executable("bag_recorder") + ["--ros-args", "-r", f"__ns:=/{sc.namespace}"]
    for k, v in {"output": str(bag),
                 "topics": recorded_topics(pc, cc) + ["plant_simulator/run_report"],
                 "metadata": json.dumps(run_metadata(sc, pc, cc))}.items():
        rec_cmd += ["-p", f"{k}:={_ros_value(v)}"]
    logs = {n: tmp_path / f"{n}.log" for n in ("bag_recorder", "apm_control1", "plant")}
    procs = {}
    try:
        for name, cmd in (("bag_recorder", rec_cmd),
                          ("apm_control1", node_command(sc, "apm_control1", [ov])),
                          ("plant", node_command(sc, "plant_simulator", [ov]))):
            procs[name] = subprocess.Popen(cmd, env=ros_env, stdout=open(logs[name], "w"),
                                           stderr=subprocess.STDOUT)
        assert wait_for(lambda: log_has(logs["plant"], "started"), 30.0), \
            logs["plant"].read_text()
        time.sleep(1.5)
        procs["apm_control1"].kill()
        t_kill = time.monotonic()
        procs["plant"].wait(20)
        waited = time.monotonic() - t_kill
        procs["bag_recorder"].send_signal(signal.SIGINT)
        assert procs["bag_recorder"].wait(15) == 0
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()
    text = logs["plant"].read_text()
    assert procs["plant"].returncode == 1, text[-2000:]
    assert "Traceback" not in text
    assert 1.0 <= waited < 8.0, waited  # command_timeout, then the report and acks
    errors = [ln for ln in text.splitlines() if "[ERROR]" in ln and "command_timeout" in ln]
    assert len(errors) == 1 and "the controller stopped" in errors[0], errors
    b = read_bag(bag)
    assert not b.truncated
    assert b.custom_data["space_docking.run_complete"] == "false"
    assert b.custom_data["space_docking.run_outcome"] == "error"
    assert "command_timeout" in b.custom_data["space_docking.run_error"]
    rep = json.loads(b.custom_data["space_docking.run_report"])
    k_end = rep["steps"]
    assert 0 < k_end < rep["steps_planned"]
    stamps = {stamp_ns(m) for _, m in b.messages(f"/{sc.namespace}/joint_states")}
    expected = {k * pc.dt_ns for k in range(k_end + 1)}
    assert stamps == expected  # every state up to the last one, nothing lost
    cmds = {stamp_ns(m) for _, m in b.messages(f"/{sc.namespace}/effort_command")}
    # every command that was applied, but perhaps the last: SIGKILL can land after the
    # controller's writer delivered it to the plant and before it reached the recorder
    # (one send per reader), and nothing retransmits for a dead writer (seen once in CI)
    assert cmds >= {k * pc.dt_ns for k in range(k_end - 1)}
    assert len(b.messages(f"/{sc.namespace}/plant_simulator/run_report")) == 1
    print(f"\nlockstep, controller killed: plant ended {waited:.2f} s later at step {k_end}; "
          f"bag: {len(stamps)} of {k_end + 1} states, {len(cmds)} commands")


# ----------------------------------------------------------------- real time: kill and restart
def test_realtime_controller_killed_and_restarted(tmp_path, ros_env, ros_context):
    """Real time at 100 Hz, command_timeout 0.3 s: the controller is killed, the plant goes
    to zero effort and keeps publishing; a new controller process brings control back.
    Once it has, the plant is stopped with SIGINT: it ends the run cleanly and reports."""
    from space_docking.run import node_command
    sc = load_scenario("space_robot_control1")
    ov = overrides(tmp_path / "ov.yaml", sc.namespace,
                   plant_simulator={"mode": "realtime", "duration": 60.0,
                                    "command_timeout": 0.3})
    states, report = {}, []
    sent = {}  # stamp -> when the plant's writer sent it (DDS source timestamp, ns, epoch)
    probe = rclpy.create_node("probe", namespace=sc.namespace, context=ros_context)
    # joint_states taken with their message info (a callback of two arguments, message and
    # info, fails in this EventsExecutor: SystemError)
    state_node = unspun_node(probe, "states")
    state_sub = unspun_subscription(state_node, JointState,
                                    probe.resolve_topic_name("joint_states"), QOS)

    def take_states() -> None:
        now = time.monotonic()
        for m, info in take_waiting(state_sub, raw=False):
            states.setdefault(stamp_ns(m), (now, list(m.effort)[3:]))
            sent.setdefault(stamp_ns(m), info["source_timestamp"])

    commands = []  # (arrival, stamp) of every effort_command the probe saw
    probe.create_subscription(
        JointState, "effort_command",
        lambda m: commands.append((time.monotonic(), stamp_ns(m))), QOS)
    probe.create_subscription(String, "plant_simulator/run_report",
                              lambda m: report.append(json.loads(m.data)), LATCHED_QOS)
    ex = make_executor(ros_context)
    ex.add_node(probe)

    def spin(seconds, cond=lambda: False):
        end = time.monotonic() + seconds
        while time.monotonic() < end and not cond():
            ex.spin_once(timeout_sec=0.02)
            take_states()

    ctrl_cmd = node_command(sc, "apm_control1", [ov])
    procs = []
    try:
        procs.append(subprocess.Popen(ctrl_cmd, env=ros_env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.STDOUT))
        plant = subprocess.Popen(node_command(sc, "plant_simulator", [ov]), env=ros_env,
                                 stdout=open(tmp_path / "plant.log", "w"),
                                 stderr=subprocess.STDOUT)
        procs.append(plant)
        spin(30.0, lambda: len(states) >= 150)
        procs[0].kill()
        procs[0].wait()
        t_kill, epoch_kill = time.monotonic(), time.time_ns()
        spin(1.0)
        procs.append(subprocess.Popen(ctrl_cmd, env=ros_env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.STDOUT))
        t_restart, epoch_restart = time.monotonic(), time.time_ns()

        def back():
            return any(t > t_restart and any(e) for t, e in states.values())

        spin(30.0, back)
        spin(0.5)
        plant.send_signal(signal.SIGINT)
        spin(15.0, lambda: plant.poll() is not None and report)
    finally:
        for p in procs:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        state_node.destroy_node()
        probe.destroy_node()
    log = (tmp_path / "plant.log").read_text()
    assert plant.returncode == 0, log[-2000:]
    rep = report[-1]
    assert rep["outcome"] == "interrupted" and rep["error"] == "stopped by SIGINT"
    rt = rep["realtime"]
    keys = sorted(states)
    # kept publishing: every state from the first the probe saw (it may match late) to the end
    assert np.all(np.diff(keys) == 10_000_000) and keys[-1] == rep["steps"] * 10_000_000
    arrivals = np.array([states[k][0] for k in keys])
    # the outage in the plant's own time: a state more than command_timeout after the last
    # command of the killed controller has zero effort, however late it was computed or
    # arrived (CI once stalled 0.5 s after the kill: wall-clock windows do not bound it).
    # That last command may have reached the plant and not the probe: one step of slack.
    # The killed controller's commands answer every state from t = 0 on; the new one's
    # begin after a gap (the probe may match the new one too late to see any): the first run
    # of consecutive stamps is the killed controller's.
    cmd_stamps = np.unique([s for _, s in commands])
    assert cmd_stamps[0] == 0
    breaks = np.flatnonzero(np.diff(cmd_stamps) > 10_000_000)
    last_cmd = cmd_stamps[breaks[0] if len(breaks) else -1]
    outage = [k for k in keys
              if k > last_cmd + 300_000_000 + 10_000_000 and states[k][0] < t_restart]
    assert outage and all(not any(states[k][1]) for k in outage)  # zero effort
    after = [k for k in keys if states[k][0] > t_restart and any(states[k][1])]
    assert after, "control never came back"
    assert "normal control resumed" in log and "applying zero effort" in log
    # the plant's sends between the kill and the restart, by when its writer sent them: a
    # stall of this process (CI once: no state arrived here for 0.94 s while the plant's
    # own report had no missed period) does not move them
    sends = np.array(sorted(v for v in sent.values() if epoch_kill < v < epoch_restart))
    assert sends.size > 50, sends.size  # about 100 in the second between them
    gap = np.diff(sends).max() * 1e-9
    arrival_gap = np.diff(arrivals[(arrivals > t_kill) & (arrivals < t_restart)]).max()
    t_back = states[after[0]][0]
    stale = rt["zero_effort_periods"]["stale"]
    print(f"\nreal time, controller killed: {stale} periods at zero "
          f"effort, back {t_back - t_restart:.2f} s after the restart; largest "
          f"gap between states sent during the outage {gap * 1e3:.1f} ms (arriving here: "
          f"{arrival_gap * 1e3:.1f} ms)")
    assert rt["stale_events"] == 1
    # the plant keeps its period through the outage (11-12 ms: docs/robustness.md); one that
    # waited for commands would leave a gap of command_timeout (0.3 s) or the whole outage
    assert gap < 0.1, gap
    # a new controller process is answering within seconds (README ~3 s: start-up, discovery)
    assert t_back - t_restart < 10.0
    # every zero-effort state the probe saw after the kill is a stale period of the report
    zero_seen = sum(1 for k in keys if states[k][0] > t_kill and not any(states[k][1]))
    assert abs(zero_seen - stale) <= 1, (zero_seen, stale)
    # and they span the outage: from command_timeout after the kill to control's return,
    # one per 10 ms period (a few missed under load)
    span = (t_back - t_kill - 0.3) / 0.01
    assert 0.7 * span <= stale <= 1.05 * span + 3, (stale, span)


# ----------------------------------------------------------------- numerical blow-up
def test_blow_up_stops_with_the_likely_cause_and_the_last_good_state(ros_context):
    """config/space_robot_control1_zoh01.yaml (0.1 s hold) diverges within seconds."""
    from space_docking.nodes.apm_controller import ApmControl1
    from space_docking.nodes.plant_simulator import PlantSimulator
    sc = load_scenario("space_robot_control1_zoh01")
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args)
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=args)
    probe = rclpy.create_node("probe", namespace=sc.namespace, context=ros_context)
    states = {}
    probe.create_subscription(JointState, "joint_states",
                              lambda m: states.__setitem__(stamp_ns(m), np.array(m.position)),
                              QOS)
    ex = make_executor(ros_context)
    for n in (plant, ctrl, probe):
        ex.add_node(n)
    end = time.monotonic() + 30.0
    while not plant.done.done() and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    assert plant.done.result() == 1
    assert "diverged" in plant.error and "dt = 0.1 s" in plant.error, plant.error
    assert plant.report()["outcome"] == "error"
    last = states[max(states)]
    assert max(states) == plant.t_ns
    assert np.all(np.isfinite(last)) and np.array_equal(last, plant.q)
    assert np.abs(last).max() <= plant.cfg.values["divergence_limit"]
    print(f"\nblow-up: {plant.error}")
    for n in (plant, ctrl, probe):
        n.destroy_node()


# ----------------------------------------------------------------- launch cleans up
LAUNCHER = r"""
import os, sys
from pathlib import Path
from space_docking.run import launch_scenario
out, duration, domain = Path(os.environ["T_OUT"]), float(os.environ["T_DURATION"]), \
    int(os.environ["T_DOMAIN"])
try:
    res = launch_scenario("space_robot_control1", out, domain_id=domain,
                          overrides={"plant_simulator": {"duration": duration}})
    print("codes", res.returncodes, flush=True)
    sys.exit(0 if res.ok else 1)
except KeyboardInterrupt:
    print("interrupted", flush=True)
    sys.exit(130)
except Exception as err:
    print("error:", err, flush=True)
    sys.exit(1)
"""


def _log_tails(out: Path) -> str:
    """The last lines of every node's log of a launch in ``out`` (what each waited for)."""
    logs = sorted((out / "logs").glob("*.log")) if (out / "logs").is_dir() else []
    return "no plant 'started' line; " + (" | ".join(
        f"{f.name}: " + " / ".join(f.read_text(errors="replace").splitlines()[-4:])
        for f in logs) or f"no log in {out / 'logs'}")


@pytest.mark.parametrize("case", ["success", "controller_killed", "ctrl_c", "sigterm",
                                  "sighup", "sigterm_twice", "launcher_killed"])
def test_launch_leaves_no_process(tmp_path, ros_env, ros_domain, case):
    """However the launcher ends, no node survives it: its own stop (SIGINT, then SIGTERM,
    then SIGKILL), with a second signal during that stop too (sigterm_twice), and the
    kernel's SIGTERM to every node when the launcher itself is SIGKILLed (launcher_killed:
    PR_SET_PDEATHSIG; without it the nodes outlive the launcher, as a recorder and a
    controller outlived a campaign's killed launch once in CI)."""
    out = tmp_path / "run"
    env = dict(ros_env, T_OUT=str(out), T_DOMAIN=str(ros_domain),
               # 600 s: the run cannot end by itself before the signal, on any machine
               # (60 s did once on a fast VM: the launcher exited 0 before its Ctrl-C)
               T_DURATION="1.0" if case == "success" else "600.0")
    launcher = subprocess.Popen([sys.executable, "-c", LAUNCHER], env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    marker = str(out)
    try:
        if case != "success":
            plant_log = out / "logs" / "plant_simulator.log"
            assert wait_for(lambda: log_has(plant_log, "started"), 60.0), _log_tails(out)
            nodes = {pid: node_name(a) for pid, a in processes_with(marker).items()}
            names = sorted(nodes.values())
            assert names == ["apm_control1", "bag_recorder", "plant_simulator"], names
            time.sleep(0.5)
            if case == "controller_killed":
                pid = next(p for p, n in nodes.items() if n == "apm_control1")
                os.kill(pid, signal.SIGKILL)
            elif case == "launcher_killed":
                launcher.kill()
            else:  # a stopped launcher (Ctrl-C, kill, a closed terminal) stops its nodes
                launcher.send_signal({"ctrl_c": signal.SIGINT, "sigterm": signal.SIGTERM,
                                      "sigterm_twice": signal.SIGTERM,
                                      "sighup": signal.SIGHUP}[case])
                if case == "sigterm_twice":
                    time.sleep(0.3)
                    launcher.send_signal(signal.SIGTERM)
        text, _ = launcher.communicate(timeout=60)
        # the nodes' own stop (the recorder closing its bag) takes a moment after that
        wait_for(lambda: not processes_with(marker), 20.0)
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
    expected_code = {"success": 0, "controller_killed": 1, "ctrl_c": 130, "sigterm": 130,
                     "sighup": 130, "sigterm_twice": 130, "launcher_killed": -9}[case]
    left = processes_with(marker)
    for pid in left:  # a failed case must not leave the nodes running (by pid, never by name)
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    assert launcher.returncode == expected_code, text
    assert not left, left
    b = read_bag(out / "bag")
    assert not b.truncated
    if case == "success":
        assert "'plant_simulator': 0" in text
        assert b.custom_data.get("space_docking.run_complete") == "true", b.custom_data
    else:
        assert b.custom_data.get("space_docking.run_complete") == "false", b.custom_data
        if case == "controller_killed":
            assert "apm_control1 exited with code -9" in text
    print(f"\nlaunch {case}: exit {launcher.returncode}, {len(left)} processes left; bag "
          f"{b.message_count} messages, run_complete "
          f"{b.custom_data.get('space_docking.run_complete')} "
          f"({b.custom_data.get('space_docking.run_outcome')})")
