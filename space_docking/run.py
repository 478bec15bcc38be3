"""Running a scenario: in process (the sim/ loop) or as separate node processes over DDS.

Three layers, as in Drake's examples: :func:`simulate_scenario` runs the loop,
:mod:`space_docking.scenario` reads the files, :mod:`space_docking.analysis`
computes metrics. :func:`launch_scenario` starts every node of a scenario as its
own process (plant, controller, bag recorder) on a domain of its own with
discovery on loopback only, waits for the plant to finish and stops the others.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import yaml

from space_docking import transport
from space_docking.analysis.metrics import metrics_for
from space_docking.control import uses_trajectory
from space_docking.cpu_awake import KeepCpusAwake
from space_docking.errors import ConfigError, SpaceDockingError
from space_docking.jsonfile import _jsonable, write_json
from space_docking.scenario import Scenario, load_scenario
from space_docking.sim.config import ControllerConfig, Overrides, PlantConfig, configs
from space_docking.sim.loop import Trajectory, simulate
from space_docking.tracking_run import reference_from_params

# configs, metrics_for and write_json live in lower layers (sim.config, analysis.metrics,
# jsonfile) and stay importable from here.


@dataclass
class RunResult:
    scenario: Scenario
    plant: PlantConfig
    controller: ControllerConfig
    trajectory: Trajectory
    metrics: dict[str, Any] = field(default_factory=dict)


RECORDER_LEAD = 200
"""``pacing.max_recorder_lead`` of a recorded lockstep launch [steps]: the plant stays at
most this far ahead of what the recorder has written (each topic's backlog then stays
well inside the writers' and the recorder's queues of 1000)."""

REALTIME_PRIORITY = 50
"""``thread_priority`` of the plant and the controller in real time (ros2_control's default)."""


def realtime_overrides(scenario: Scenario | str, controller: str | None,
                       overrides: Overrides | None = None) -> dict[str, dict[str, Any]]:
    """Overrides that run ``scenario`` in real time: the plant on a wall-clock timer,
    stale commands (0.5 s) zeroed, the controller stopping on a stale state (0.5 s), both
    under SCHED_FIFO at ``REALTIME_PRIORITY`` (``thread_priority``; warned when refused)."""
    sc = load_scenario(scenario) if not isinstance(scenario, Scenario) else scenario
    if controller:
        sc = sc.with_controller(controller)
    out = {k: dict(v) for k, v in (overrides or {}).items()}
    plant = out.setdefault("plant_simulator", {})
    plant.setdefault("mode", "realtime")
    plant.setdefault("command_timeout", 0.5)
    plant.setdefault("thread_priority", REALTIME_PRIORITY)
    if sc.controller:
        ctrl = out.setdefault(sc.controller, {})
        ctrl.setdefault("state_timeout", 0.5)
        ctrl.setdefault("thread_priority", REALTIME_PRIORITY)
    return out


def reference_for(scenario: Scenario, pc: PlantConfig, overrides: Overrides | None = None):
    """The setpoint source ``ref(t)`` of a trajectory-following run, or None.

    The ``ik_trajectory`` node's parameters plan the trajectory (the same function
    the node calls); ``ref(t)`` interpolates its table at the state's time, as the
    controller nodes do.
    """
    if "ik_trajectory" not in scenario.nodes:
        return None
    params = {**scenario.node_params("ik_trajectory"), **(overrides or {}).get("ik_trajectory",
                                                                               {})}
    return reference_from_params(params, pc)


def simulate_scenario(scenario: Scenario | str, overrides: Overrides | None = None,
                      controller: str | None = None,
                      progress: Callable[[float], None] | None = None) -> RunResult:
    """Run ``scenario`` in process with the plant's and the controller's own models."""
    sc = load_scenario(scenario) if not isinstance(scenario, Scenario) else scenario
    if controller:
        sc = sc.with_controller(controller)
    from space_docking.catalog import check_overrides
    overrides = check_overrides(sc, overrides)  # a node or parameter the run ignores: refused
    pc, cc = configs(sc, overrides)
    ref = reference_for(sc, pc, overrides)
    traj = simulate(pc.model, cc.law, pc.q0, pc.v0, pc.dt, pc.steps * pc.dt, pc.substeps,
                    ref=ref, effort_limits=pc.effort_limits, progress=progress)
    return RunResult(sc, pc, cc, traj, metrics_for(pc, cc, traj, ref))


def save_trajectory(path: Path, traj: Trajectory) -> None:
    """The sampled run as ``.npz`` (t, q, v, tau and the law's internals)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, t=traj.t, q=traj.q, v=traj.v, tau=traj.tau,
                        joint_names=np.array(traj.joint_names),
                        **{f"info_{k}": v for k, v in traj.info.items()})


# ---------------------------------------------------------------------------- over DDS
def executable(name: str) -> list[str]:
    """The command that starts node ``name``: its console script beside this Python."""
    here = Path(sys.executable).parent / name
    if here.exists():
        return [str(here)]
    found = shutil.which(name)
    if found:
        return [found]
    raise SpaceDockingError(f"executable '{name}' not found next to {sys.executable} or on "
                            "PATH: is space_docking installed (pip install . or colcon build)?")


def dds_env(domain_id: int | None = None, link: "transport.Link | None" = None) -> dict[str, str]:
    """Environment for a run's processes: a domain of the run's own, the stack's transport
    profile (:mod:`space_docking.transport`: loopback only, or ``link``) unless the user
    has settings of their own."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = env.get("ROS_AUTOMATIC_DISCOVERY_RANGE") or "LOCALHOST"
    transport.apply(env, link)
    if domain_id is None:
        domain_id = int(env.get("ROS_DOMAIN_ID") or 0) or (os.getpid() % 90 + 10)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env.setdefault("PYTHONUNBUFFERED", "1")
    env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
    return env


def _ros_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_ros_value(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(v)


def overrides_file(path: Path, scenario: Scenario, overrides: Overrides) -> Path:
    """A params file with per-node overrides, loaded last so that it wins.

    (rcl gives a params file precedence over ``-p``, so overrides of values that
    the scenario's files set must come as a file of their own.)
    """
    ns = "/" + scenario.namespace.strip("/") if scenario.namespace.strip("/") else ""
    data = {f"{ns}/{node}": {"ros__parameters": dict(params)}
            for node, params in overrides.items() if params}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(data, default_flow_style=None, sort_keys=True))
    return path


def node_command(scenario: Scenario, node: str, extra_files: Sequence[Path] = ()) -> list[str]:
    """``NODE --ros-args -r __ns:=/ns --params-file ...`` for one node of a scenario."""
    cmd = executable(node) + ["--ros-args", "-r", f"__node:={node}"]
    if scenario.namespace:
        cmd += ["-r", f"__ns:=/{scenario.namespace.strip('/')}"]
    for f in list(scenario.files) + list(extra_files):
        cmd += ["--params-file", str(f)]
    return cmd


def stop_processes(procs: Mapping[str, subprocess.Popen], timeout: float = 10.0,
                   first: int = signal.SIGINT) -> None:
    """``first`` (SIGINT, or the signal that stopped the launcher) to each, then SIGTERM,
    then SIGKILL: no orphan node survives a launch."""
    steps = [(first, timeout)] + [(s, 3.0) for s in (signal.SIGTERM, signal.SIGKILL)
                                  if s != first]
    for sig, wait in steps:
        alive = [p for p in procs.values() if p.poll() is None]
        if not alive:
            return
        for p in alive:
            try:
                p.send_signal(sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        for p in alive:
            try:
                p.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass


class Stopped(KeyboardInterrupt):
    """The launcher got SIGTERM or SIGHUP: its nodes get SIGTERM (not the SIGINT of an
    ordinary stop), so their logs and the launcher's last line name the true cause."""

    def __init__(self, signum: int):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = signum


def _raise_on_termination():
    """SIGTERM and SIGHUP raise KeyboardInterrupt, so a stopped launcher stops its nodes."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise Stopped(signum)

    return {sig: signal.signal(sig, handler) for sig in (signal.SIGTERM, signal.SIGHUP)}


def _restore_signals(previous) -> None:
    for sig, h in (previous or {}).items():
        signal.signal(sig, h)


PR_SET_PDEATHSIG = 1  # prctl(2)


def child_setup() -> None:
    """In a node's process before exec: the signal mask is inherited across exec (a node
    must see SIGINT), and SIGTERM comes when the launcher dies (``PR_SET_PDEATHSIG``), so a
    launcher killed outright (SIGKILL, a crash) leaves no node behind either. SIGINT's
    disposition is reset too: a launcher started as a shell's background job inherits
    SIGINT ignored, which exec keeps, and its nodes (in sessions of their own, out of the
    terminal's reach) would then ignore the launcher's own stop."""
    signal.pthread_sigmask(signal.SIG_SETMASK, set())
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the launcher's own stop still runs
        pass


def _ignore_signals():
    """While the launcher stops its nodes: a second Ctrl-C or SIGTERM must not cut the stop
    short (it ends with SIGKILL within seconds anyway). The previous handlers, to restore."""
    import threading
    if threading.current_thread() is not threading.main_thread():
        return None
    return {sig: signal.signal(sig, signal.SIG_IGN)
            for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}


class _signals_deferred:
    """Block SIGINT/SIGTERM/SIGHUP for a few lines (delivered when the block ends)."""

    SIGS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}

    def __enter__(self):
        self.old = signal.pthread_sigmask(signal.SIG_BLOCK, self.SIGS)

    def __exit__(self, *exc):
        signal.pthread_sigmask(signal.SIG_SETMASK, self.old)
        return False


@dataclass
class LaunchResult:
    out: Path
    returncodes: dict[str, int]
    bag: Path | None
    logs: dict[str, Path]
    wall_time: float
    domain_id: int | None = None

    @property
    def ok(self) -> bool:
        """The plant (or, with the plant on another host, the run's report) says complete."""
        code = self.returncodes.get("plant_simulator", self.returncodes.get(WATCHER))
        return code == 0


WATCHER = "run_watcher"
"""Stands for the plant when ``only`` leaves it out: waits for its run report."""
WATCHER_GRACE = 5.0
"""[s] the watcher waits for a report after the plant left the graph (which DDS notices at
once when the plant exits cleanly, after its lease of 20 s when the link is cut)."""


def split_nodes(scenario: Scenario, only: Sequence[str] | str | None, record: bool) -> list[str]:
    """The nodes this host starts (``--only NODE[,NODE]``), checked against the scenario's."""
    allnodes = list(scenario.nodes) + (["bag_recorder"] if record else [])
    if only is None:
        return allnodes
    if isinstance(only, str):
        only = [n.strip() for n in only.split(",") if n.strip()]
    bad = [n for n in only if n not in allnodes]
    if bad or not only:
        raise ConfigError(f"--only {','.join(only)!s}: expected nodes of the scenario, "
                          f"comma-separated, among {', '.join(allnodes)}")
    return [n for n in allnodes if n in only]


def launch_link(link: "transport.Link | None") -> "transport.Link | None":
    """Refuse a host-to-host link when the user's own DDS settings would win over it."""
    if link is None or link.loopback:
        return link
    why = transport.decide(dict(os.environ))
    if why is not None:
        raise ConfigError(f"--interface/--peers: the stack's transport profile cannot be "
                          f"applied because of {why}; unset it or put the interface and "
                          "peers in your own profile")
    return link


def launch_scenario(scenario: Scenario | str, out: Path, overrides: Overrides | None = None,
                    controller: str | None = None, record: bool = True,
                    domain_id: int | None = None,
                    progress: Callable[[str], None] | None = None,
                    timeout: float | None = None,
                    keep_cpus_awake: bool = False,
                    only: Sequence[str] | str | None = None,
                    link: "transport.Link | None" = None,
                    lifecycle_timeout: float | None = None) -> LaunchResult:
    """Start the scenario's nodes as processes over DDS (lockstep) and wait for the plant.

    ``only``: start just these nodes (``bag_recorder`` among them when ``record``): a
    scenario split across hosts, each side launched with the same scenario, overrides
    and ``record``, its own ``only`` and ``link`` (:class:`space_docking.transport.Link`:
    the interface DDS may use, the peers). The side with the plant ends the run; a side
    without it waits for the plant's run report (:mod:`space_docking.nodes.run_watcher`)
    and then stops its nodes, so its recorder closes the bag.

    The controllers that run from the start are started with ``autostart: false``;
    :mod:`space_docking.nodes.lifecycle_manager` (one more process) configures, then
    activates each, every transition within ``lifecycle_timeout`` seconds of wall time
    (default :data:`MANAGER_TIMEOUT`), and the plant waits for the controller to be active
    (``start.wait_for_active``). A refused transition raises ConfigError, no answer
    SpaceDockingError, both one line naming the node and the transition (the node's own
    error line after it), every process stopped. A switch's later controllers are
    configured and activated by the plant (:mod:`space_docking.nodes.plant_switch`).

    Each node's output goes to ``out/logs/NODE.log``; the bag (when ``record``) to
    ``out/bag``. Every process is stopped before this returns, also on error or
    Ctrl-C. ``keep_cpus_awake``: one ``SCHED_IDLE`` spinner per CPU for the run
    (:mod:`space_docking.cpu_awake`; for real-time runs on a virtual machine).
    """
    sc = load_scenario(scenario) if not isinstance(scenario, Scenario) else scenario
    if controller:
        sc = sc.with_controller(controller)
    from space_docking.catalog import check_overrides
    from space_docking.domains import allocate_domain
    # a node or parameter the run would ignore: refused, before overrides.yaml is written
    overrides = check_overrides(sc, overrides, ["bag_recorder"] if record else [])
    for node, carried in sc.carried.items():  # --controller: the task the old one had
        overrides[node] = {**carried, **overrides.get(node, {})}
    if lifecycle_timeout is None:
        lifecycle_timeout = MANAGER_TIMEOUT
    if not lifecycle_timeout > 0:
        raise ConfigError(f"--lifecycle-timeout {lifecycle_timeout:g}: expected a wall time "
                          "> 0 [s]")
    pc, cc = configs(sc, overrides)  # fail here, before any process starts
    plan = launch_plan(sc, pc, cc, overrides, record)
    overrides = plan.overrides
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    logs_dir = out / "logs"
    logs_dir.mkdir(exist_ok=True)
    local = split_nodes(sc, only, record)
    if only is not None and domain_id is None and not os.environ.get("ROS_DOMAIN_ID"):
        raise ConfigError("--only: needs --domain-id D (or ROS_DOMAIN_ID), the same on every "
                          "host of the run; a domain picked on each host would differ")
    link = launch_link(link)
    lease = allocate_domain(domain_id)  # a domain of the run's own unless one is given
    if progress is not None:
        progress(f"domain: {lease.describe()}")
    env = dds_env(lease.domain_id, link)
    ns = "/" + sc.namespace.strip("/") if sc.namespace.strip("/") else ""
    bag = out / "bag" if record and "bag_recorder" in local else None
    if bag is not None and bag.exists():
        shutil.rmtree(bag)
    procs: dict[str, subprocess.Popen] = {}
    previous = _raise_on_termination()
    logs: dict[str, Path] = {}
    handles = []
    t0 = time.monotonic()
    awake = KeepCpusAwake() if keep_cpus_awake else None
    try:
        if awake is not None:
            awake.start()
        order = plan.order
        if "plant_simulator" in local and len(local) < len(split_nodes(sc, None, record)):
            # the other side's run_watcher must know this plant before it starts: a short
            # run could otherwise end before the watcher discovers it, and that side hangs
            overrides.setdefault("plant_simulator", {})["start.wait_for_watcher"] = True
        extra = [overrides_file(out / "params" / "overrides.yaml", sc, overrides)]
        order = [n for n in order if n in local]
        if "plant_simulator" not in local:
            order.insert(0, WATCHER)  # first: the plant waits for it (start.wait_for_watcher)
        managed = [f"{ns}/{n}" for n in plan.managed if n in local]
        # first, so that its start-up overlaps the nodes': it waits for their services
        if managed:  # configure, then activate, each (lifecycle_manager), bounded in time
            log = logs_dir / f"{MANAGER}.log"
            fh = open(log, "w")
            handles.append(fh)
            logs[MANAGER] = log
            with _signals_deferred():
                procs[MANAGER] = subprocess.Popen(
                    [sys.executable, "-m", "space_docking.nodes.lifecycle_manager",
                     "--timeout", repr(float(lifecycle_timeout))] + managed, env=env, stdout=fh,
                    stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    start_new_session=True, preexec_fn=child_setup)
        for node in order:
            if node == WATCHER:
                cmd = [sys.executable, "-m", "space_docking.nodes.run_watcher", "--grace",
                       str(WATCHER_GRACE), "--ros-args", "-r", f"__ns:={ns or '/'}"]
            elif node == "bag_recorder":
                params = {"output": str(bag), **plan.recorder}
                cmd = executable("bag_recorder") + ["--ros-args", "-r", f"__ns:={ns or '/'}"]
                for k, v in params.items():
                    cmd += ["-p", f"{k}:={_ros_value(v)}"]
                if overrides.get("bag_recorder"):  # --set bag_recorder.X: the file wins
                    cmd += ["--params-file", str(extra[0])]
            else:
                cmd = node_command(sc, node, extra)
            log = logs_dir / f"{node}.log"
            fh = open(log, "w")
            handles.append(fh)
            logs[node] = log
            with _signals_deferred():  # no Ctrl-C between Popen and bookkeeping
                procs[node] = subprocess.Popen(cmd, env=env, stdout=fh,
                                               stderr=subprocess.STDOUT,
                                               stdin=subprocess.DEVNULL,
                                               start_new_session=True,
                                               preexec_fn=child_setup)
        main = "plant_simulator" if "plant_simulator" in procs else WATCHER
        plant = procs[main]
        last = ""
        deadline = None if timeout is None else time.monotonic() + timeout
        while plant.poll() is None:
            time.sleep(0.2)
            for name, p in procs.items():
                if name == MANAGER and p.poll() is not None and p.returncode != 0:
                    raise manager_failure(p.returncode, logs)
                if name != main and p.poll() is not None and p.returncode != 0:
                    raise SpaceDockingError(f"{name} exited with code {p.returncode} before the "
                                            f"run ended: {last_line(logs[name])}")
            if progress is not None:
                line = last_progress(logs[main])
                if line and line != last:
                    progress(line)
                    last = line
            if deadline is not None and time.monotonic() > deadline:
                raise SpaceDockingError(f"the run took longer than {timeout:g} s of wall time")
    finally:
        why = sys.exc_info()[1]
        calm = _ignore_signals()
        # a launcher stopped by SIGTERM/SIGHUP passes SIGTERM on (a node would die of SIGHUP)
        stop_processes(procs, first=signal.SIGTERM if isinstance(why, Stopped) else signal.SIGINT)
        _restore_signals(calm)
        if awake is not None:
            awake.stop()
        for fh in handles:
            fh.close()
        _restore_signals(previous)
        lease.release()
    codes = {n: p.returncode for n, p in procs.items()}
    return LaunchResult(out, codes, bag, logs, time.monotonic() - t0, lease.domain_id)


@dataclass
class LaunchPlan:
    """What :func:`launch_scenario` starts, and what ``space-docking launch-file`` writes:
    the nodes in start order, the per-node parameter overrides (a params file loaded after
    the scenario's files), the recorder's parameters (but ``output``)."""

    scenario: Scenario
    order: list[str]
    overrides: dict[str, dict[str, Any]]
    recorder: dict[str, Any]
    lifecycle: list[str]  # the controller nodes (lifecycle nodes)
    managed: list[str] = field(default_factory=list)  # configured and activated by launch


def launch_plan(sc: Scenario, pc: PlantConfig, cc: ControllerConfig,
                overrides: Overrides | None = None, record: bool = True) -> LaunchPlan:
    """The nodes of a launch and the parameters launch adds to the scenario's files."""
    from space_docking.control import LAWS
    overrides = {k: dict(v) for k, v in (overrides or {}).items()}
    from space_docking.sim.scene import target_lengths
    if "target.pose" in cc.values and pc.values.get("markers.rate", 0) > 0 \
            and len(cc.values["target.pose"]) in target_lengths(pc.model, pc.q0) \
            and not pc.values.get("markers.target"):  # the plant draws the target
        overrides.setdefault("plant_simulator", {}).setdefault(
            "markers.target", [float(x) for x in cc.values["target.pose"]])
    from space_docking.sim.config import switch_schedule
    given = {f"switch.{k}": list(sc.settings.get(f"switch.{k}", ()))
             for k in ("at", "deactivate", "activate")}
    within = switch_schedule(given, pc.dt, pc.steps)  # the switches this run reaches
    switch = {"switch.at": [k * pc.dt for k, _, _ in within],
              "switch.deactivate": [a for _, a, _ in within],
              "switch.activate": [b for _, _, b in within]}
    if switch["switch.at"]:  # the plant drives the switches; the later controllers wait
        overrides.setdefault("plant_simulator", {}).update(switch)
        for node in dict.fromkeys(switch["switch.activate"]):
            overrides.setdefault(node, {})["autostart"] = False
            if record:
                overrides[node]["start.min_subscribers"] = 2
    nodes = list(sc.nodes)
    order = (["bag_recorder"] if record else []) + [n for n in nodes
                                                    if n != "plant_simulator"] + \
        ["plant_simulator"]
    if record:
        plant_ov = overrides.setdefault("plant_simulator", {})
        plant_ov["start.wait_for_recorder"] = True
        plant_ov.setdefault("pacing.max_recorder_lead", RECORDER_LEAD)
        overrides.setdefault(cc.name, {})["start.min_subscribers"] = 2
    # commands are applied from the scenario's controller only (a switch hands the plant
    # on to the controller it activates: plant_switch)
    ns = "/" + sc.namespace.strip("/") if sc.namespace.strip("/") else ""
    overrides.setdefault("plant_simulator", {}).setdefault("expected_controller",
                                                           f"{ns}/{cc.name}")
    # the controllers that run from the start: launch configures and activates them itself
    # (lifecycle_manager); the plant waits for the one it expects to be active
    managed = [n for n in nodes if n in LAWS and n not in switch["switch.activate"]]
    for node in managed:
        overrides.setdefault(node, {})["autostart"] = False
    if cc.name in managed:
        overrides["plant_simulator"].setdefault("start.wait_for_active", True)
    topics = recorded_topics(pc, cc) + [
        f"{n}/internals" for n in dict.fromkeys(switch["switch.activate"]) if n != cc.name]
    recorder = {"topics": topics, "metadata": json.dumps(run_metadata(sc, pc, cc))}
    return LaunchPlan(sc, order, overrides, recorder, [n for n in nodes if n in LAWS],
                      managed)


def recorded_topics(pc: PlantConfig, cc: ControllerConfig) -> list[str]:
    """Everything the scenario's nodes publish (relative to the scenario's namespace)."""
    topics = ["joint_states", "effort_command", "end_effector/pose", "end_effector/twist",
              "/clock", "plant_simulator/run_report", "/diagnostics"]
    if getattr(pc.model, "free_floating", False):
        topics.append("base/odom")
    if cc.values.get("command_interface") == "ros2_control":  # ros2_control's topics
        topics[topics.index("effort_command")] = \
            cc.values["ros2_control.effort_controller"].rstrip("/") + "/commands"
        topics.append(cc.values["ros2_control.joint_states"])
    from space_docking.sim.scene import can_draw
    from space_docking.sim.urdf_scene import is_urdf_model
    if is_urdf_model(pc.model):  # the plant's URDF, once (transient local)
        topics.append("robot_description")
    if pc.values.get("markers.rate", 0) > 0 and can_draw(pc.model, pc.q0, pc.wall):
        topics.append("plant_simulator/markers")
        if pc.wall is not None:
            topics.append("plant_simulator/wall_distance")
    if cc.values.get("publish_internals", True):
        topics.append(f"{cc.name}/internals")
    if uses_trajectory(cc.name):
        topics += ["joint_trajectory", "desired_path"]
    return topics


def run_metadata(sc: Scenario, pc: PlantConfig, cc: ControllerConfig) -> dict[str, str]:
    """What a bag stores about its own run: the scenario and every resolved parameter."""
    return {
        "scenario": sc.name,
        "scenario_path": str(sc.path),
        "namespace": sc.namespace,
        "controller": cc.name,
        "plant_parameters": json.dumps(pc.values, default=_jsonable, sort_keys=True),
        "controller_parameters": json.dumps(cc.values, default=_jsonable, sort_keys=True),
    }


MANAGER = "lifecycle_manager"
MANAGER_TIMEOUT = 30.0  # [s] wall time for each lifecycle transition launch asks for


def manager_failure(code: int, logs: dict[str, Path]) -> SpaceDockingError:
    """The launcher's one line for a failed lifecycle transition: the node, the transition,
    and the node's own last error line (its configure names the parameter)."""
    from space_docking.nodes.lifecycle_manager import EXIT_REFUSED, failure_of
    line = last_line(logs[MANAGER])
    got = failure_of(line)
    if got is None:
        return SpaceDockingError(f"{MANAGER} exited with code {code}: {line}")
    node, transition = got
    why = last_line(logs.get(node.rsplit("/", 1)[-1], Path("/nonexistent")))
    why = why.split("]: ", 1)[-1] if "error" in why.lower() else ""  # the node's error line
    text = f"{node}: lifecycle transition '{transition}' failed" + (
        f" ({line.split(': ', 3)[-1]})" if code != EXIT_REFUSED else "") + (
        f": {why}" if why else "")
    return ConfigError(text) if code == EXIT_REFUSED else SpaceDockingError(text)


def last_line(path: Path) -> str:
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    except OSError:
        return ""
    for ln in reversed(lines):
        if "error" in ln.lower():
            return ln.strip()
    return lines[-1].strip() if lines else ""


def last_progress(path: Path) -> str:
    try:
        text = path.read_text()
    except OSError:
        return ""
    for ln in reversed(text.splitlines()):
        if "progress:" in ln:
            return ln.split("progress:", 1)[1].strip()
        if "waiting to start (" in ln:  # the plant's start-up wait, said while it waits
            return ln[ln.index("waiting to start ("):].strip()
    return ""


__all__ = ["RunResult", "LaunchResult", "simulate_scenario", "launch_scenario", "configs",
           "metrics_for", "write_json", "save_trajectory"]
