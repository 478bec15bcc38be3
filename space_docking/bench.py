"""``space-docking bench``: the stack's speed figures, measured side by side in one run.

Each figure is measured in the same run on the same machine, so that ratios hold even on
a loaded machine whose absolute numbers drift (the JSON keeps the load average before and
after, and the machine):

(a) transport: a bare rclpy ping-pong between two processes with the stack's message
    types, sizes, QoS and executor (sensor_msgs/JointState with 6 names, positions,
    velocities, efforts one way, 3 names and efforts back; RELIABLE; EventsExecutor
    spun with ``spin_once(timeout_sec)``): round trips per second, and the CPU time each
    process spends per round trip. Measured before and after (b) in a full run; (b) is
    compared with their mean. Also with both messages as CDR bytes, as the stack's
    nodes send them (``nodes/wire.py``): (b) against that, too.
(b) lockstep: the docking loop over DDS (``space_robot_control1``; plant and controller
    processes, launched as ``space-docking launch`` does), without and with the bag
    recorder, and with the plant publishing joint_states only (``publish.aux_every: 0``,
    no pose, twist, odometry or clock): steps per second from the plant's first published state to its last (the
    plant's ``run complete`` line), also between its first and last progress lines
    (steady state, start-up transients left out); the ratio to (a); the CPU time each
    process spends per step over the steady window (read from ``/proc``: on a shared
    machine CPU per step moves less with the load than steps per second do).
(c) in process: one forward-dynamics evaluation, one plant step (RK4, effort held) and
    one control-law evaluation (control 1 and 2) [us], against Pinocchio's
    ``aba`` called from Python on the same chain (PX-PY-RZ base, revolute joints).
(d) ODE: the in-process docking simulation against scipy's ``solve_ivp`` on the same
    closed loop at equal accuracy, both errors against a fine reference:
    ``zoh``: the project's loop (``sim.simulate``: effort held over each 0.01 s period,
    one RK4 step per period) against ``solve_ivp`` restarted on every period with the
    same held effort (reference: the same loop with 64 RK4 substeps);
    ``continuous``: the law applied continuously (evaluated at every stage), fixed-step
    RK4 at 0.01 s against adaptive ``solve_ivp`` over the whole run (reference: DOP853
    at rtol 1e-12). For each method the loosest tolerance (rtol 1e-3, 1e-4, ...) whose
    error is no larger than the fixed-step one (errors below 1e-12 count as round-off,
    equal) is timed.
(e) real time at 1 kHz: the plant in ``mode: realtime`` (dt 1 ms) and the controller in
    separate processes, 60 s (10 s with ``--quick``), as ``space-docking launch
    --realtime`` runs them (``thread_priority: 50``, SCHED_FIFO when permitted): period
    jitter ``|interval - dt|`` p50/p99/max and the share of missed periods, from the
    plant's report; beside it (20 s; with ``--quick`` only when the plant has no real-time
    mode) a bare 1 kHz timer loop with a reply from a second process (DESIGN.md's
    measurement), at the same priority; and the stack again with ``--keep-cpus-awake``
    (a ``SCHED_IDLE`` spinner per CPU, :mod:`space_docking.cpu_awake`).
(f) recorder: a publisher process at increasing rates (JointState as the plant sends
    it) into the ``bag_recorder`` process; the bag is read back (:func:`read_bag`) and
    counted per rate: the highest rate recorded with nothing lost.
(g) sweep: the elbow frequency sweep (:func:`space_docking.analysis.sweep.run_sweep`),
    batched against case by case on the same small grid, and the full sweep batched
    (the case-by-case full sweep extrapolated from the small grid).

The helper processes are this module run as ``python -m space_docking.bench --worker
NAME CONFIG_JSON``; every one runs with loopback discovery on the bench's own domain
(:func:`space_docking.run.dds_env`) and is stopped before the bench returns.
"""
from __future__ import annotations

import gc
import json
import math
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

SCHEMA = "space_docking.bench/1"
SCENARIO = "space_robot_control1"
NS = 1_000_000_000
RESULT_PREFIX = "BENCH_RESULT "

TARGETS = {
    "lockstep_over_transport": (">=", 0.8),       # (b)/(a)
    "fd_over_aba": ("<=", 5.0),                   # (c)
    "realtime_p99_jitter_ms": ("<=", 0.2),        # (e)
    "realtime_missed_share": ("<", 0.001),        # (e)
    "recorder_lossless_msgs_per_s": (">=", 20000.0),  # (f)
    "sweep_batched_wall_s": ("<", 30.0),          # (g)
}

# Sizes of a run. quick: well under a minute in all; full: a few minutes.
SETTINGS = {
    "quick": {"pingpong_round_trips": 1500, "pingpong_warmup": 200, "lockstep_duration": 2.0,
              "micro_repeats": 5, "micro_calls": 300, "ode_zoh_duration": 2.0,
              "ode_continuous_duration": 4.0, "realtime_duration": 10.0, "bare_duration": 0.0,
              "recorder_rates": (5000, 20000), "recorder_phase": 1.0,
              "sweep_small": {"frequencies": (1.0,), "models": ("matched",),
                              "duration": 1.0, "steady_after": 0.5},
              "sweep_full": False},
    "full": {"pingpong_round_trips": 10000, "pingpong_warmup": 500, "lockstep_duration": 30.0,
             "micro_repeats": 15, "micro_calls": 1000, "ode_zoh_duration": 10.0,
             "ode_continuous_duration": 20.0, "realtime_duration": 60.0, "bare_duration": 20.0,
             "recorder_rates": (5000, 10000, 20000, 30000, 40000), "recorder_phase": 2.0,
             "sweep_small": {"frequencies": (1.0,), "models": ("matched",),
                             "duration": 2.0, "steady_after": 1.0},
             "sweep_full": True},
}


class NotAvailable(Exception):
    """A figure that cannot be measured in this version (a feature not built yet)."""


# ====================================================================== machine
def machine_info() -> dict[str, Any]:
    """What the numbers were measured on."""
    info: dict[str, Any] = {
        "nproc": os.cpu_count(),
        "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "cpu_model": _cpu_model(), "platform": platform.platform(),
        "python": platform.python_version(), "numpy": np.__version__,
        "load_average": list(os.getloadavg()),
    }
    for mod in ("scipy", "pinocchio", "rclpy"):
        try:
            info[mod] = _version(mod)
        except Exception:  # noqa: BLE001 - optional
            info[mod] = None
    info["git"] = _git_revision()
    return info


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _version(mod: str) -> str | None:
    from importlib import metadata
    if mod == "rclpy":
        for dist in ("ros-jazzy-rclpy", "rclpy"):
            try:
                return metadata.version(dist)
            except metadata.PackageNotFoundError:
                continue
        return None
    m = __import__(mod)
    return getattr(m, "__version__", None)


def _git_revision() -> str | None:
    here = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return (rev + ("+dirty" if dirty else "")) if rev else None


# ====================================================================== timing
def time_side_by_side(fns: dict[str, Callable[[], Any]], calls: int, repeats: int
                      ) -> dict[str, dict[str, float]]:
    """Per-call time [us] of each function, best and median over ``repeats`` rounds; the
    functions take turns within every round, so a load change hits all of them alike."""
    samples: dict[str, list[float]] = {k: [] for k in fns}
    enabled = gc.isenabled()
    gc.disable()
    try:
        for fn in fns.values():  # warm up
            fn()
        for _ in range(repeats):
            for name, fn in fns.items():
                t0 = time.perf_counter()
                for _ in range(calls):
                    fn()
                samples[name].append((time.perf_counter() - t0) / calls * 1e6)
    finally:
        if enabled:
            gc.enable()
    return {k: {"best_us": min(v), "median_us": statistics.median(v)}
            for k, v in samples.items()}


def percentiles(values: Sequence[float], scale: float = 1.0) -> dict[str, float]:
    if len(values) == 0:
        return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
    a = np.asarray(values, dtype=float) * scale
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max())}


# ====================================================================== processes
class Workers:
    """The bench's helper processes: one domain, logs in ``workdir``, all stopped at the end."""

    def __init__(self, workdir: Path, domain_id: int):
        from space_docking.run import dds_env
        self.workdir = workdir
        self.domain_id = domain_id
        self.env = dds_env(domain_id)
        self.procs: dict[str, subprocess.Popen] = {}
        self._files: list[Any] = []

    def start(self, name: str, cmd: list[str]) -> subprocess.Popen:
        log = open(self.workdir / f"{name}.log", "w")
        self._files.append(log)
        p = subprocess.Popen(cmd, env=self.env, stdout=subprocess.PIPE, stderr=log,
                             stdin=subprocess.DEVNULL, text=True, start_new_session=True)
        self.procs[name] = p
        return p

    def worker(self, name: str, role: str, cfg: dict[str, Any]) -> subprocess.Popen:
        return self.start(name, [sys.executable, "-m", "space_docking.bench", "--worker", role,
                                 json.dumps(cfg)])

    def result(self, name: str, timeout: float) -> dict[str, Any]:
        """Wait for worker ``name`` and return the JSON it printed."""
        p = self.procs[name]
        try:
            out, _ = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop(name)
            raise RuntimeError(f"worker {name} took longer than {timeout:g} s; "
                               f"log: {self._tail(name)}") from None
        for line in reversed(out.splitlines()):
            if line.startswith(RESULT_PREFIX):
                res = json.loads(line[len(RESULT_PREFIX):])
                if "error" in res:
                    raise RuntimeError(f"worker {name}: {res['error']}")
                return res
        raise RuntimeError(f"worker {name} exited with code {p.returncode} and no result; "
                           f"log: {self._tail(name)}")

    def _tail(self, name: str) -> str:
        try:
            lines = (self.workdir / f"{name}.log").read_text().strip().splitlines()
        except OSError:
            return ""
        return " | ".join(lines[-3:])

    def stop(self, *names: str) -> None:
        from space_docking.run import stop_processes
        stop_processes({n: self.procs[n] for n in (names or list(self.procs))
                        if n in self.procs}, timeout=5.0)

    def close(self) -> None:
        self.stop()
        for f in self._files:
            f.close()


def _bench_domain() -> int:
    """``$ROS_DOMAIN_ID`` when set, else one of the bench's own (10..99 by pid)."""
    env = os.environ.get("ROS_DOMAIN_ID")
    return int(env) if env else os.getpid() % 90 + 10


class ChildCpu:
    """CPU time of this process's children over time, read from ``/proc`` by a thread every
    ``period`` s while the context is open (Linux; empty elsewhere).

    ``cpu_between(name, t0, t1)``: CPU seconds the child ``name`` (see :meth:`_name`) used
    between wall-clock (epoch) times ``t0`` and ``t1``; ``per_event``: the same per event
    [us]; ``cores``: as a share of one core.
    """

    def __init__(self, period: float = 0.1):
        import threading
        self.period = period
        self.samples: dict[int, list[tuple[float, float]]] = {}
        self.names: dict[int, str] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

    def __enter__(self) -> "ChildCpu":
        if Path("/proc/self/stat").exists():
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        me = os.getpid()
        others: set[int] = set()  # processes seen not to be children: not read again
        scans = 0
        while not self._stop.is_set():
            now = time.time()
            scans += 1
            if scans % 50 == 0:
                others.clear()  # a pid may have been reused by a new child
            for entry in os.scandir("/proc"):
                if not entry.name.isdigit() or int(entry.name) in others:
                    continue
                pid = int(entry.name)
                try:
                    stat = Path(f"/proc/{pid}/stat").read_text()
                    fields = stat[stat.rindex(")") + 2:].split()
                    if int(fields[1]) != me:  # ppid
                        others.add(pid)
                        continue
                    cpu = (int(fields[11]) + int(fields[12])) / self._tick  # utime + stime
                    # read each time: a child seen between fork and exec has our command
                    # line; an exited one (a zombie) has none
                    name = self._name(Path(f"/proc/{pid}/cmdline").read_bytes())
                    if name:
                        self.names[pid] = name
                except (OSError, ValueError, IndexError):
                    continue
                self.samples.setdefault(pid, []).append((now, cpu))
            self._stop.wait(self.period)

    @staticmethod
    def _name(cmdline: bytes) -> str:
        """A child's name: its executable (a console script run by python: the script), or
        ``worker:ROLE`` for this module's workers."""
        argv = [a.decode(errors="replace") for a in cmdline.split(b"\0") if a]
        if "--worker" in argv and argv.index("--worker") + 1 < len(argv):
            return "worker:" + argv[argv.index("--worker") + 1]
        names = [os.path.basename(a) for a in argv[:2]]
        if len(names) > 1 and names[0].startswith("python"):
            return names[1]
        return names[0] if names else ""

    def _cpu_at(self, pid: int, t: float) -> float:
        pts = self.samples[pid]
        return float(np.interp(t, [p[0] for p in pts], [p[1] for p in pts]))

    def cpu_between(self, name: str, t0: float, t1: float) -> float | None:
        pids = [p for p, n in self.names.items() if n == name and len(self.samples[p]) > 1]
        if not pids or t1 <= t0:
            return None
        pid = max(pids, key=lambda p: self.samples[p][-1][1])
        pts = self.samples[pid]
        if pts[0][0] > t0 or pts[-1][0] < t1 - 2 * self.period:
            return None  # the window is not covered by the samples
        return self._cpu_at(pid, t1) - self._cpu_at(pid, t0)

    def per_event(self, name: str, t0: float, t1: float, events: float) -> float | None:
        """CPU per event [us] of child ``name`` between epoch times ``t0`` and ``t1``."""
        cpu = self.cpu_between(name, t0, t1)
        return None if cpu is None or events <= 0 else cpu / events * 1e6

    def cores(self, name: str, t0: float, t1: float) -> float | None:
        cpu = self.cpu_between(name, t0, t1)
        return None if cpu is None else cpu / (t1 - t0)


# ====================================================================== (a) transport
def bench_transport(w: Workers, s: dict[str, Any], tag: str, raw: bool = False
                    ) -> dict[str, Any]:
    """Bare ping-pong round trips per second between two processes; ``raw``: the
    messages as CDR bytes, as the stack's nodes send them (nodes/wire.py)."""
    with ChildCpu() as cpu:
        w.worker(f"pong_{tag}", "pong", {"raw": raw})
        w.worker(f"ping_{tag}", "ping", {"round_trips": s["pingpong_round_trips"],
                                         "warmup": s["pingpong_warmup"], "raw": raw})
        try:
            res = w.result(f"ping_{tag}", timeout=120.0)
            time.sleep(0.3)  # CPU samples of the pong past the window
        finally:
            w.stop(f"pong_{tag}")
    t0, t1 = res["window_epoch"]
    res["pong_cpu_per_round_trip_us"] = cpu.per_event("worker:pong", t0, t1, res["round_trips"])
    return res


# ====================================================================== (b) lockstep
_COMPLETE = re.compile(r"run complete: t = ([\d.e+-]+) s, (\d+) steps.*?; (\d+) steps/s wall")
_PROGRESS = re.compile(r"\[(\d+\.\d+)\] \[[^\]]*plant_simulator\]: progress: t = ([\d.]+) /")


def plant_log_rates(text: str, dt: float) -> dict[str, Any]:
    """Steps per second from a plant log: its ``run complete`` line (first state to last)
    and the span between its first and last progress lines (steady state; ``window``:
    their wall-clock times and the steps between them)."""
    out: dict[str, Any] = {}
    m = _COMPLETE.search(text)
    if m:
        out["steps"] = int(m.group(2))
        out["steps_per_s"] = float(m.group(3))
    prog = [(float(a), float(b)) for a, b in _PROGRESS.findall(text)]
    if len(prog) >= 2 and prog[-1][0] > prog[0][0]:
        (w0, t0), (w1, t1) = prog[0], prog[-1]
        steps = round((t1 - t0) / dt)
        out["steady_steps_per_s"] = steps / (w1 - w0)
        out["window"] = {"epoch": [w0, w1], "steps": steps}
    return out


def _cpu_per_step(cpu: ChildCpu, rates: dict[str, Any], nodes: Sequence[str]
                  ) -> dict[str, float | None]:
    """CPU [us] each node's process used per step over the plant's steady window."""
    win = rates.get("window")
    if not win:
        return {}
    (t0, t1), steps = win["epoch"], win["steps"]
    return {node: cpu.per_event(node, t0, t1, steps) for node in nodes}


def bench_lockstep(w: Workers, s: dict[str, Any], record: bool,
                   aux_every: int | None = None) -> dict[str, Any]:
    """The docking loop as launched; ``aux_every``: the plant's ``publish.aux_every``
    (None: the scenario's, every state; 0: joint_states only)."""
    from space_docking.run import launch_scenario
    name = ("lockstep_recorded" if record else "lockstep") + (
        f"_aux{aux_every}" if aux_every is not None else "")
    duration = s["lockstep_duration"]
    plant = {"duration": duration}
    if aux_every is not None:
        plant["publish.aux_every"] = aux_every
    t0 = time.monotonic()
    with ChildCpu() as cpu:
        res = launch_scenario(SCENARIO, w.workdir / name, overrides={"plant_simulator": plant},
                              record=record, domain_id=w.domain_id, timeout=600.0)
    wall = time.monotonic() - t0
    text = res.logs["plant_simulator"].read_text()
    if not res.ok:
        raise RuntimeError(f"the plant exited with {res.returncodes}: "
                           + " | ".join(text.strip().splitlines()[-3:]))
    out = {"scenario": SCENARIO, "duration": duration, "dt": 0.01, "record": record,
           "aux_every": 1 if aux_every is None else aux_every,
           "launch_wall_time": wall, **plant_log_rates(text, 0.01)}
    out["cpu_per_step_us"] = _cpu_per_step(
        cpu, out, ["plant_simulator", "apm_control1"] + (["bag_recorder"] if record else []))
    if "steps_per_s" not in out:
        raise RuntimeError("no 'run complete ... steps/s wall' line in the plant's log")
    if record and res.bag is not None:
        from space_docking.bag import read_bag
        bag = read_bag(res.bag)
        js = [t for t in bag.topics if t.endswith("/joint_states")]
        out["bag_joint_states"] = bag.topics[js[0]].message_count if js else 0
        cmd = [t for t in bag.topics if t.endswith("/effort_command")]
        out["bag_effort_commands"] = bag.topics[cmd[0]].message_count if cmd else 0
        out["bag_messages"] = bag.message_count
    return out


def profile_loop(workdir: Path, domain_id: int, duration: float = 40.0) -> list[dict[str, Any]]:
    """The lockstep docking loop with both nodes under :mod:`space_docking.loopprofile`:
    CPU time per call of each side's hot functions (``--profile-loop``)."""
    from space_docking.loopprofile import PREFIX
    from space_docking.run import dds_env, node_command, overrides_file, stop_processes
    from space_docking.scenario import load_scenario
    sc = load_scenario(SCENARIO)
    workdir.mkdir(parents=True, exist_ok=True)
    extra = [overrides_file(workdir / "overrides.yaml", sc,
                            {"plant_simulator": {"duration": duration}})]
    env = dds_env(domain_id)
    procs: dict[str, subprocess.Popen] = {}
    logs = {n: workdir / f"profile_{n}.log" for n in ("apm_control1", "plant_simulator")}
    try:
        for node in ("apm_control1", "plant_simulator"):
            cmd = node_command(sc, node, extra)
            cmd = [sys.executable, "-m", "space_docking.loopprofile", node] + cmd[1:]
            procs[node] = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                                           stderr=open(logs[node], "w"),
                                           stdin=subprocess.DEVNULL, start_new_session=True)
        if procs["plant_simulator"].wait(timeout=300) != 0:
            raise RuntimeError("the profiled plant failed: "
                               + logs["plant_simulator"].read_text()[-500:])
    finally:
        stop_processes(procs)
    rows = []
    for node, log in logs.items():
        rows += [json.loads(ln[len(PREFIX):]) for ln in log.read_text().splitlines()
                 if ln.startswith(PREFIX)]
    rate = plant_log_rates(logs["plant_simulator"].read_text(), 0.01)
    rows.append({"name": "loop: steps per second", "calls": rate.get("steps", 0),
                 "steps_per_s": rate.get("steps_per_s")})
    return rows


def format_profile(rows: list[dict[str, Any]]) -> str:
    out = ["where the lockstep loop's time goes (CPU per call, in the running nodes):"]
    for r in rows:
        if "cpu_us_per_call" in r:
            out.append(f"  {r['name']:<62} {r['cpu_us_per_call']:8.1f} us  x {r['calls']}")
        else:
            out.append(f"  {r['name']:<62} {r.get('steps_per_s') or float('nan'):8.0f}")
    return "\n".join(out)


# ====================================================================== (c) in process
def pinocchio_chain(model):
    """The planar chain in Pinocchio: PX, PY, RZ base joints, then revolute RZ joints; each
    body a point mass at mid-length with its planar inertia (as test_space_robot_model)."""
    import pinocchio as pin

    pm = pin.Model()
    pm.gravity = pin.Motion.Zero()
    eye = pin.SE3.Identity()

    def body(mass, lever, izz):
        return pin.Inertia(mass, np.array([lever, 0.0, 0.0]), np.diag([izz / 2, izz / 2, izz]))

    jx = pm.addJoint(0, pin.JointModelPX(), eye, "base_x")
    jy = pm.addJoint(jx, pin.JointModelPY(), eye, "base_y")
    parent = pm.addJoint(jy, pin.JointModelRZ(), eye, "base_yaw")
    pm.appendBodyToJoint(parent, body(model.masses[0], 0.0, model.inertias[0]), eye)
    offset = model.lengths[0] / 2.0
    for i in range(1, model.masses.size):
        place = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        parent = pm.addJoint(parent, pin.JointModelRZ(), place, f"joint_{i}")
        pm.appendBodyToJoint(parent, body(model.masses[i], model.lengths[i] / 2.0,
                                          model.inertias[i]), eye)
        offset = model.lengths[i]
    return pm, pm.createData()


def docking_state(pc, cc, t: float = 10.0):
    """A state of the reference docking run at ``t`` (in process), and the effort there."""
    from space_docking.sim.loop import simulate
    traj = simulate(pc.model, cc.law, pc.q0, pc.v0, pc.dt, t)
    return traj.q[-1].copy(), traj.v[-1].copy(), traj.tau[-1].copy()


def bench_inprocess(s: dict[str, Any]) -> dict[str, Any]:
    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    from space_docking.sim.integrate import plant_step

    pc, cc1 = configs(load_scenario("space_robot_control1"))
    _, cc2 = configs(load_scenario("space_robot_control2"))
    model = pc.model
    q, v, tau = docking_state(pc, cc1)
    law1, law2 = cc1.law, cc2.law
    fns: dict[str, Callable[[], Any]] = {
        "forward_dynamics": lambda: model.forward_dynamics(q, v, tau, 10.0),
        "plant_step": lambda: plant_step(model, 10.0, q, v, tau, pc.dt, 1),
        "law_control1": lambda: law1(10.0, q, v, None),
        "law_control2": lambda: law2(10.0, q, v, None),
        "end_effector": lambda: model.end_effector(q),
        "task_jacobian": lambda: model.task_jacobian(q),
    }
    out: dict[str, Any] = {"state_t": 10.0, "n": model.n}
    try:
        import pinocchio as pin
        pm, pdata = pinocchio_chain(model)
        tau_full = model.input_matrix @ tau
        fns["pinocchio_aba"] = lambda: pin.aba(pm, pdata, q, v, tau_full)
        ref = np.array(pin.aba(pm, pdata, q, v, tau_full))
        ours = model.forward_dynamics(q, v, tau)
        out["fd_vs_aba_rel_diff"] = float(np.max(np.abs(ours - ref)) / np.max(np.abs(ref)))
        out["pinocchio"] = pin.__version__
    except ImportError:
        out["pinocchio"] = None
    out["timings_us"] = time_side_by_side(fns, s["micro_calls"], s["micro_repeats"])
    t = out["timings_us"]
    if "pinocchio_aba" in t:
        out["fd_over_aba"] = t["forward_dynamics"]["best_us"] / t["pinocchio_aba"]["best_us"]
        out["fd_over_aba_median"] = (t["forward_dynamics"]["median_us"]
                                     / t["pinocchio_aba"]["median_us"])
    return out


# ====================================================================== (d) ODE
TOLERANCES = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11)
ATOL_OVER_RTOL = 1e-3  # atol = rtol * 1e-3 [m, rad, m/s, rad/s]
ROUNDOFF = 1e-12  # [m, rad, m/s, rad/s] errors below this are round-off (states ~10): equal


def _max_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def bench_ode(s: dict[str, Any]) -> dict[str, Any]:
    from scipy.integrate import solve_ivp

    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    from space_docking.sim.loop import simulate

    pc, cc = configs(load_scenario(SCENARIO))
    model, law, dt, n = pc.model, cc.law, pc.dt, pc.model.n
    fd = model.forward_dynamics
    out: dict[str, Any] = {"scenario": SCENARIO, "dt": dt,
                           "error_measure": "max |x - x_ref| over the states at every period "
                                    "(zoh) or every 0.1 s (continuous), x = (q, v)",
                           "atol_over_rtol": ATOL_OVER_RTOL}

    # --- zoh: the project's loop against solve_ivp restarted on every period
    T = s["ode_zoh_duration"]
    t0 = time.perf_counter()
    ours = simulate(model, law, pc.q0, pc.v0, dt, T)
    t_ours = time.perf_counter() - t0
    ref = simulate(model, law, pc.q0, pc.v0, dt, T, substeps=64)
    X_ref = np.hstack([ref.q, ref.v])
    err_ours = _max_err(np.hstack([ours.q, ours.v]), X_ref)

    def zoh_ivp(method: str, rtol: float):
        x = np.concatenate([pc.q0, pc.v0])
        X = np.empty((ref.t.size, 2 * n))
        nfev = 0
        for k in range(ref.t.size):
            t = ref.t[k]
            X[k] = x
            tau = np.asarray(law(t, x[:n], x[n:], None)[0], dtype=float)
            if k == ref.t.size - 1:
                break
            sol = solve_ivp(lambda tt, y: np.concatenate([y[n:], fd(y[:n], y[n:], tau, tt)]),
                            (t, ref.t[k + 1]), x, method=method, rtol=rtol,
                            atol=rtol * ATOL_OVER_RTOL)
            x = sol.y[:, -1]
            nfev += sol.nfev
        return X, nfev

    out["zoh"] = {"duration": T, "periods": int(ours.t.size - 1),
                  "reference": "sim.simulate with 64 RK4 substeps per period",
                  "ours": {"method": "RK4, 1 step per period (sim.simulate)",
                           "wall_s": t_ours, "error": err_ours,
                           "rhs_evaluations": 4 * int(ours.t.size - 1)},
                  "solve_ivp": _match_accuracy(
                      lambda m, r: zoh_ivp(m, r), X_ref, err_ours, ("RK45", "DOP853"))}

    # --- continuous: the law at every stage, fixed-step RK4 against adaptive solve_ivp
    T = s["ode_continuous_duration"]
    steps = int(round(T / dt))
    every = max(1, int(round(0.1 / dt)))
    t_eval = np.arange(0, steps + 1, every) * dt

    def rhs(t, y):
        q, v = y[:n], y[n:]
        return np.concatenate([v, fd(q, v, law(t, q, v, None)[0], t)])

    def rk4_continuous():
        x = np.concatenate([pc.q0, pc.v0])
        X = [x]
        for k in range(steps):
            t = k * dt
            k1 = rhs(t, x)
            k2 = rhs(t + dt / 2, x + dt / 2 * k1)
            k3 = rhs(t + dt / 2, x + dt / 2 * k2)
            k4 = rhs(t + dt, x + dt * k3)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            if (k + 1) % every == 0:
                X.append(x)
        return np.array(X)

    t0 = time.perf_counter()
    X_rk4 = rk4_continuous()
    t_rk4 = time.perf_counter() - t0
    x0 = np.concatenate([pc.q0, pc.v0])
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-14,
                    t_eval=t_eval)
    X_ref = sol.y.T
    err_rk4 = _max_err(X_rk4, X_ref)

    def cont_ivp(method: str, rtol: float):
        r = solve_ivp(rhs, (0.0, t_eval[-1]), x0, method=method, rtol=rtol,
                      atol=rtol * ATOL_OVER_RTOL, t_eval=t_eval)
        return r.y.T, r.nfev

    out["continuous"] = {"duration": T, "reference": "solve_ivp DOP853, rtol 1e-12, atol 1e-14",
                         "ours": {"method": f"RK4, fixed step {dt:g} s, law at every stage",
                                  "wall_s": t_rk4, "error": err_rk4,
                                  "rhs_evaluations": 4 * steps},
                         "solve_ivp": _match_accuracy(cont_ivp, X_ref, err_rk4,
                                                      ("RK45", "DOP853", "LSODA"))}
    for key in ("zoh", "continuous"):
        part = out[key]
        part["target_error"] = max(part["ours"]["error"], ROUNDOFF)
        best = [m for m in part["solve_ivp"].values() if m.get("matched")]
        if best:
            fastest = min(best, key=lambda m: m["wall_s"])
            part["fastest_matched"] = fastest["method"]
            part["solve_ivp_over_ours"] = fastest["wall_s"] / part["ours"]["wall_s"]
    return out


def _match_accuracy(run, X_ref, target_err: float, methods: Sequence[str]) -> dict[str, Any]:
    """For each method, the loosest tolerance of :data:`TOLERANCES` whose error is at most
    ``target_err`` (or :data:`ROUNDOFF`, when that is larger), timed; the tolerances tried
    on the way are listed."""
    target_err = max(target_err, ROUNDOFF)
    out: dict[str, Any] = {}
    for method in methods:
        tried = []
        entry: dict[str, Any] = {"method": method, "matched": False}
        for rtol in TOLERANCES:
            t0 = time.perf_counter()
            try:
                X, nfev = run(method, rtol)
            except Exception as err:  # noqa: BLE001 - a method that fails on this ODE
                tried.append({"rtol": rtol, "failed": str(err)[:200]})
                continue
            wall = time.perf_counter() - t0
            err = _max_err(X, X_ref) if X.shape == X_ref.shape else float("inf")
            tried.append({"rtol": rtol, "error": err, "wall_s": wall, "nfev": int(nfev)})
            if err <= target_err:
                entry.update(matched=True, rtol=rtol, error=err, wall_s=wall, nfev=int(nfev))
                break
        entry["tried"] = tried
        out[method] = entry
    return out


# ====================================================================== (e) real time
def realtime_available() -> tuple[bool, str]:
    from space_docking.sim.config import PLANT_SPECS
    spec = {s.name: s for s in PLANT_SPECS}.get("mode")
    if spec is None or "realtime" not in (spec.choices or ()):
        return False, "plant_simulator has no parameter mode: realtime"
    return True, ""


_RT_LINE = re.compile(r"realtime: (\d+) periods, (\d+) missed \(([\d.]+) %\)")
_RT_JITTER = re.compile(r"period jitter p50 ([\d.]+) ms, p99 ([\d.]+) ms, max ([\d.]+) ms")
_RT_WORK = re.compile(r"work p50 ([\d.]+) ms, p99 ([\d.]+) ms")
_RT_LAG = re.compile(r"command lag \[steps\] ([^;]*);")
_RT_FACTOR = re.compile(r"real-time factor ([\d.]+)")


def parse_realtime_summary(text: str) -> dict[str, Any] | None:
    """The plant's realtime summary line (periods, missed, jitter, work, lag)."""
    line = next((ln for ln in text.splitlines() if "realtime: " in ln and " periods" in ln),
                None)
    if line is None:
        return None
    m, j = _RT_LINE.search(line), _RT_JITTER.search(line)
    if not (m and j):
        return None
    periods, missed = int(m.group(1)), int(m.group(2))
    out: dict[str, Any] = {"periods": periods, "missed_periods": missed,
                           "missed_share": missed / (periods + missed) if periods else 0.0,
                           "period_jitter_ms": {"p50": float(j.group(1)),
                                                "p99": float(j.group(2)),
                                                "max": float(j.group(3))}}
    wk, lag, rtf = _RT_WORK.search(line), _RT_LAG.search(line), _RT_FACTOR.search(line)
    if wk:
        out["work_ms"] = {"p50": float(wk.group(1)), "p99": float(wk.group(2))}
    if lag:
        out["command_lag_steps"] = {k.strip(): int(n) for k, n in
                                    (p.split(":") for p in lag.group(1).split(",") if ":" in p)}
    if rtf:
        out["real_time_factor"] = float(rtf.group(1))
    return out


def bench_realtime_stack(w: Workers, s: dict[str, Any], awake: bool = False) -> dict[str, Any]:
    from space_docking.run import launch_scenario, realtime_overrides
    ok, why = realtime_available()
    if not ok:
        raise NotAvailable(why)
    duration = s["realtime_duration"]
    # as `space-docking launch --realtime` runs it: SCHED_FIFO 50 for plant and controller
    overrides = realtime_overrides(SCENARIO, None, {"plant_simulator": {
        "dt": 0.001, "duration": duration}})
    with ChildCpu() as cpu:
        res = launch_scenario(SCENARIO, w.workdir / ("realtime_awake" if awake else "realtime"),
                              overrides=overrides, record=False, domain_id=w.domain_id,
                              timeout=duration + 120.0, keep_cpus_awake=awake)
    text = res.logs["plant_simulator"].read_text()
    if not res.ok:
        raise RuntimeError(f"the realtime plant exited with {res.returncodes}: "
                           + " | ".join(text.strip().splitlines()[-3:]))
    rt = parse_realtime_summary(text)
    if rt is None:
        raise NotAvailable("the plant's log has no 'realtime: ... periods' summary line")
    prio = re.search(r"SCHED_FIFO at priority \d+|could not enable SCHED_FIFO[^:]*", text)
    return {"scenario": SCENARIO, "dt": 0.001, "duration": duration,
            "processes": "plant_simulator (mode realtime) + apm_control1", **rt,
            "keep_cpus_awake": awake,
            "scheduling": prio.group(0) if prio else "normal",
            "cpu_per_period_us": _cpu_per_step(cpu, plant_log_rates(text, 0.001),
                                               ["plant_simulator", "apm_control1"])}


def bench_realtime_bare(w: Workers, duration: float) -> dict[str, Any]:
    from space_docking.run import REALTIME_PRIORITY
    w.worker("rt_pong", "pong", {"thread_priority": REALTIME_PRIORITY})
    w.worker("rt_timer", "timer", {"duration": duration, "period": 0.001,
                                   "thread_priority": REALTIME_PRIORITY})
    try:
        return w.result("rt_timer", timeout=duration + 60.0)
    finally:
        w.stop("rt_pong")


# ====================================================================== (f) recorder
def bench_recorder(w: Workers, s: dict[str, Any]) -> dict[str, Any]:
    from space_docking.bag import read_bag
    from space_docking.run import executable

    rates = list(s["recorder_rates"])
    topics = [f"flood_{r}" for r in rates]
    bag = w.workdir / "recorder_bag"
    if bag.exists():
        shutil.rmtree(bag)
    cmd = executable("bag_recorder") + ["--ros-args", "-r", "__ns:=/bench",
                                        "-p", f"output:={bag}",
                                        "-p", "topics:=[" + ",".join(topics) + "]"]
    w.start("bag_recorder", cmd)
    w.worker("flood", "flood", {"rates": rates, "phase": s["recorder_phase"], "gap": 1.5})
    try:
        sent = w.result("flood", timeout=60.0 + len(rates) * (s["recorder_phase"] + 10.0))
    finally:
        w.stop("bag_recorder")  # SIGINT: drain, close the bag
    b = read_bag(bag)
    phases = []
    for r, topic in zip(rates, topics):
        ph = sent["phases"][str(r)]
        name = f"/bench/{topic}"
        got = b.topics[name].message_count if name in b.topics else 0
        phases.append({"rate": r, "sent": ph["sent"], "achieved_rate": ph["achieved_rate"],
                       "recorded": got, "lost": ph["sent"] - got})
    lossless = [p["achieved_rate"] for p in phases if p["lost"] == 0]
    return {"message": "sensor_msgs/JointState, 6 names/positions/velocities/efforts",
            "qos": "RELIABLE, KEEP_LAST 1000 (as joint_states)", "phase_s": s["recorder_phase"],
            "phases": phases, "bag_truncated": b.truncated,
            "lossless_msgs_per_s": max(lossless) if lossless else 0.0,
            "all_lossless": all(p["lost"] == 0 for p in phases),
            # the publisher fell short of the highest rate asked for (the limit is its own)
            "publisher_limited": phases[-1]["achieved_rate"] < 0.95 * phases[-1]["rate"]}


# ====================================================================== (g) sweep
def bench_sweep(s: dict[str, Any]) -> dict[str, Any]:
    try:
        from space_docking.analysis import sweep
    except ImportError as err:
        raise NotAvailable(f"space_docking.analysis.sweep: {err}") from None
    if not hasattr(sweep, "run_sweep"):
        raise NotAvailable("space_docking.analysis.sweep has no run_sweep")
    small = dict(s["sweep_small"])
    ctrls = tuple(sweep.CONTROLLERS)
    res_b = sweep.run_sweep(small["frequencies"], ctrls, small["models"], small["duration"],
                            batched=True, steady_after=small["steady_after"])
    res_l = sweep.run_sweep(small["frequencies"], ctrls, small["models"], small["duration"],
                            batched=False, steady_after=small["steady_after"])
    diff = np.nanmax(np.abs(res_b.max_error_deg - res_l.max_error_deg)) \
        if np.isfinite(res_b.max_error_deg).any() else float("nan")
    cases = res_b.settings["cases"]
    steps = int(round(small["duration"] / sweep.DT))
    out: dict[str, Any] = {
        "small": {"frequencies": list(small["frequencies"]), "controllers": list(ctrls),
                  "models": list(small["models"]), "duration": small["duration"],
                  "cases": cases, "steps_per_case": steps,
                  "batched_wall_s": res_b.wall_time, "case_by_case_wall_s": res_l.wall_time,
                  "case_by_case_over_batched": res_l.wall_time / res_b.wall_time,
                  "max_error_difference_deg": float(diff)}}
    full_cases = len(sweep.FREQUENCIES) * len(sweep.CONTROLLERS) * len(sweep.MODELS)
    full_steps = int(round(sweep.DURATION / sweep.DT))
    per_case_step = res_l.wall_time / (cases * steps)
    out["full"] = {"cases": full_cases, "duration": sweep.DURATION, "steps_per_case": full_steps,
                   "case_by_case_wall_s_extrapolated": per_case_step * full_cases * full_steps}
    if s["sweep_full"]:
        t0 = time.perf_counter()
        full = sweep.run_sweep()
        out["full"]["batched_wall_s"] = time.perf_counter() - t0
        out["full"]["case_by_case_over_batched_extrapolated"] = (
            out["full"]["case_by_case_wall_s_extrapolated"] / out["full"]["batched_wall_s"])
        out["full"]["diverged_cases"] = int(np.sum(full.diverged))
    return out


# ====================================================================== the run
def _section(results: dict[str, Any], key: str, fn: Callable[[], dict[str, Any]],
             log: Callable[[str], None]) -> None:
    log(f"[bench] {key} ...")
    t0 = time.monotonic()
    try:
        res = fn()
        res["available"] = True
    except NotAvailable as err:
        res = {"available": False, "reason": str(err)}
    except Exception as err:  # noqa: BLE001 - one broken figure must not hide the others
        res = {"available": False, "failure": f"{type(err).__name__}: {err}",
               "traceback": traceback.format_exc().splitlines()[-6:]}
    res["section_wall_s"] = time.monotonic() - t0
    results[key] = res
    state = "ok" if res.get("available") else res.get("reason") or res.get("failure")
    log(f"[bench] {key}: {state} ({res['section_wall_s']:.1f} s)")


def run_bench(quick: bool = False, log: Callable[[str], None] = print,
              workdir: Path | None = None, domain_id: int | None = None) -> dict[str, Any]:
    """Every figure (module docstring); the JSON document that ``cmd_bench`` writes."""
    s = SETTINGS["quick" if quick else "full"]
    t_start = time.monotonic()
    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    machine = machine_info()
    own = workdir is None
    work = Path(tempfile.mkdtemp(prefix="space_docking_bench_")) if own else Path(workdir)
    work.mkdir(parents=True, exist_ok=True)
    w = Workers(work, domain_id if domain_id is not None else _bench_domain())
    r: dict[str, Any] = {}
    try:
        _section(r, "transport", lambda: bench_transport(w, s, "before"), log)
        _section(r, "lockstep", lambda: bench_lockstep(w, s, record=False), log)
        _section(r, "lockstep_recorded", lambda: bench_lockstep(w, s, record=True), log)
        _section(r, "lockstep_js_only", lambda: bench_lockstep(w, s, False, aux_every=0), log)
        if not quick:
            _section(r, "transport_after", lambda: bench_transport(w, s, "after"), log)
        _section(r, "transport_raw", lambda: bench_transport(w, s, "raw", raw=True), log)
        _section(r, "inprocess", lambda: bench_inprocess(s), log)
        _section(r, "ode", lambda: bench_ode(s), log)
        _section(r, "realtime", lambda: bench_realtime_stack(w, s), log)
        _section(r, "realtime_awake", lambda: bench_realtime_stack(w, s, awake=True), log)
        if s["bare_duration"] > 0 or not r["realtime"].get("available"):
            _section(r, "realtime_bare",
                     lambda: bench_realtime_bare(w, s["bare_duration"] or s["realtime_duration"]),
                     log)
        _section(r, "recorder", lambda: bench_recorder(w, s), log)
        _section(r, "sweep", lambda: bench_sweep(s), log)
    finally:
        w.close()
    failed = [k for k, v in r.items() if "failure" in v]
    if own and not failed:
        shutil.rmtree(work, ignore_errors=True)
    machine["load_average_after"] = list(os.getloadavg())
    doc = {"schema": SCHEMA, "quick": quick, "settings": _jsonable(s),
           "command": "space-docking bench" + (" --quick" if quick else ""),
           "started": started, "machine": machine,
           "domain_id": w.domain_id, "results": r,
           "workdir": str(work) if (failed or not own) else None}
    doc["figures"] = figures(r)
    doc["wall_time_s"] = time.monotonic() - t_start
    return doc


# ====================================================================== the table
def _get(d: dict[str, Any], *path: str, default=None):
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return default
        d = d[p]
    return d


def _met(key: str, value) -> bool | None:
    if key not in TARGETS or value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    op, ref = TARGETS[key]
    return {"<=": value <= ref, ">=": value >= ref, "<": value < ref, ">": value > ref}[op]


def figures(r: dict[str, Any]) -> list[dict[str, Any]]:
    """The table's rows: label, value, unit, target (and whether it is met)."""
    rows: list[dict[str, Any]] = []

    def row(section: str, label: str, value, unit: str = "", key: str | None = None,
            note: str = "") -> None:
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        target = f"{TARGETS[key][0]} {TARGETS[key][1]:g}" if key in TARGETS else ""
        rows.append({"section": section, "figure": label, "value": value, "unit": unit,
                     "key": key, "target": target, "met": _met(key, value) if key else None,
                     "note": note})

    def na(section: str, label: str, res: dict[str, Any], key: str | None = None) -> None:
        row(section, label, None, "", key, res.get("reason") or res.get("failure", "not run"))

    tr = [x for x in (r.get("transport"), r.get("transport_after")) if x and x.get("available")]
    a = statistics.mean(x["round_trips_per_s"] for x in tr) if tr else None
    if tr:
        for x, when in zip(tr, ("before", "after")):
            row("(a) transport", f"ping-pong round trips ({when} (b))", x["round_trips_per_s"],
                "1/s", note=f"latency p50 {x['latency_us']['p50']:.0f} us, "
                            f"p99 {x['latency_us']['p99']:.0f} us")
            row("(a) transport", "  CPU per round trip: ping, pong",
                x.get("ping_cpu_per_round_trip_us"), "us",
                note=f"pong {_fmt(x.get('pong_cpu_per_round_trip_us'))} us")
    else:
        na("(a) transport", "ping-pong round trips", r.get("transport", {}))
    xr = r.get("transport_raw") or {}
    a_raw = xr.get("round_trips_per_s") if xr.get("available") else None
    if a_raw:
        row("(a) transport", "ping-pong round trips, CDR bytes (as the nodes send)", a_raw,
            "1/s", note=f"latency p50 {xr['latency_us']['p50']:.0f} us; CPU per round trip "
                        f"{_fmt(xr.get('ping_cpu_per_round_trip_us'))} us, pong "
                        f"{_fmt(xr.get('pong_cpu_per_round_trip_us'))} us")
    for key, label in (("lockstep", "lockstep steps, no recorder"),
                       ("lockstep_recorded", "lockstep steps, with recorder"),
                       ("lockstep_js_only", "lockstep steps, joint_states only "
                                            "(publish.aux_every: 0)")):
        x = r.get(key, {})
        if x.get("available"):
            b = x["steps_per_s"]
            row("(b) lockstep", label, b, "1/s",
                note=f"steady {x.get('steady_steps_per_s', float('nan')):.0f}/s")
            if a:
                tag = ", recorder" if x["record"] else (
                    ", joint_states only" if x.get("aux_every") == 0 else "")
                row("(b) lockstep", f"  ratio (b)/(a){tag}", b / a, "",
                    "lockstep_over_transport" if key == "lockstep" else None,
                    note=f"against the CDR-bytes ping-pong: {b / a_raw:.2f}" if a_raw else "")
            c = x.get("cpu_per_step_us") or {}
            row("(b) lockstep", "  CPU per step: plant, controller", c.get("plant_simulator"),
                "us", note=f"controller {_fmt(c.get('apm_control1'))} us"
                + (f", recorder {_fmt(c.get('bag_recorder'))} us" if x["record"] else ""))
        else:
            na("(b) lockstep", label, x, "lockstep_over_transport")
    x = r.get("inprocess", {})
    if x.get("available"):
        t = x["timings_us"]
        for k, label in (("forward_dynamics", "forward dynamics"),
                         ("pinocchio_aba", "Pinocchio aba (Python)"),
                         ("plant_step", "plant step (RK4, 4 evaluations)"),
                         ("law_control1", "control law 1"), ("law_control2", "control law 2")):
            if k in t:
                row("(c) in process", label, t[k]["best_us"], "us",
                    note=f"median {t[k]['median_us']:.1f} us")
        row("(c) in process", "  forward dynamics / aba", x.get("fd_over_aba"), "", "fd_over_aba",
            note=f"median ratio {x.get('fd_over_aba_median', float('nan')):.2f}")
    else:
        na("(c) in process", "forward dynamics / aba", x, "fd_over_aba")
    x = r.get("ode", {})
    if x.get("available"):
        for part in ("zoh", "continuous"):
            p = x[part]
            row("(d) ODE", f"{part}: ours ({p['duration']:g} s sim)", p["ours"]["wall_s"], "s",
                note=f"error {p['ours']['error']:.1e}, {p['ours']['rhs_evaluations']} evaluations"
                     + (" (round-off: errors below 1e-12 count as equal)"
                        if p["ours"]["error"] < ROUNDOFF else ""))
            for m in p["solve_ivp"].values():
                if m.get("matched"):
                    row("(d) ODE", f"{part}: solve_ivp {m['method']}", m["wall_s"], "s",
                        note=f"rtol {m['rtol']:g}, error {m['error']:.1e}, nfev {m['nfev']}")
                else:
                    row("(d) ODE", f"{part}: solve_ivp {m['method']}", None, "s",
                        note="no tolerance tried reached our error")
            row("(d) ODE", f"  {part}: fastest solve_ivp / ours", p.get("solve_ivp_over_ours"), "")
    else:
        na("(d) ODE", "solve_ivp / ours", x)
    for key, label in (("realtime", "1 kHz stack (plant + controller)"),
                       ("realtime_awake", "1 kHz stack, --keep-cpus-awake"),
                       ("realtime_bare", "1 kHz bare timer + reply")):
        stack = key != "realtime_bare"
        x = r.get(key)
        if x is None:
            continue
        if x.get("available"):
            j = x["period_jitter_ms"]
            rtf = x.get("real_time_factor")
            row("(e) real time", f"{label}: p99 jitter", j["p99"], "ms",
                "realtime_p99_jitter_ms" if stack else None,
                note=f"p50 {j['p50']:.3f}, max {j['max']:.2f} ms"
                     + (f"; real-time factor {rtf:.3f}" if rtf else ""))
            c = x.get("cpu_per_period_us") or {}
            cpu = (f"; CPU per period: plant {_fmt(c.get('plant_simulator'))} us, controller "
                   f"{_fmt(c.get('apm_control1'))} us") if c else ""
            lag = x.get("command_lag_steps") or x.get("reply_lag_periods") or {}
            row("(e) real time", f"{label}: missed periods", x["missed_share"], "share",
                "realtime_missed_share" if stack else None,
                note=f"{x['missed_periods']} of {x['periods'] + x['missed_periods']}; lag "
                     + ", ".join(f"{k}: {n}" for k, n in lag.items()) + cpu)
        else:
            na("(e) real time", label, x,
               "realtime_p99_jitter_ms" if stack else None)
    x = r.get("recorder", {})
    if x.get("available"):
        row("(f) recorder", "lossless rate (highest)", x["lossless_msgs_per_s"], "msg/s",
            "recorder_lossless_msgs_per_s",
            note=", ".join(f"{p['achieved_rate']:.0f}/s: {p['lost']} lost"
                           for p in x["phases"]))
    else:
        na("(f) recorder", "lossless rate", x, "recorder_lossless_msgs_per_s")
    x = r.get("sweep", {})
    if x.get("available"):
        sm = x["small"]
        row("(g) sweep", f"small grid ({sm['cases']} cases x {sm['duration']:g} s), batched",
            sm["batched_wall_s"], "s")
        row("(g) sweep", "  same grid, case by case", sm["case_by_case_wall_s"], "s",
            note=f"x{sm['case_by_case_over_batched']:.1f} of batched")
        f = x["full"]
        if "batched_wall_s" in f:
            row("(g) sweep", f"full sweep ({f['cases']} cases x {f['duration']:g} s), batched",
                f["batched_wall_s"], "s", "sweep_batched_wall_s")
        row("(g) sweep", "  full sweep case by case (extrapolated)",
            f["case_by_case_wall_s_extrapolated"], "s")
    else:
        na("(g) sweep", "sweep", x, "sweep_batched_wall_s")
    return rows


def _fmt(v) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return f"{v:d}"
    if v == 0:
        return "0"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    if abs(v) >= 10:
        return f"{v:.1f}"
    if abs(v) >= 0.01:
        return f"{v:.3g}"
    return f"{v:.2e}"


def format_table(doc: dict[str, Any]) -> str:
    m = doc["machine"]
    lines = [f"space-docking bench{' --quick' if doc['quick'] else ''}: {m['cpu_model']}, "
             f"{m['nproc']} cores, load {' '.join(f'{x:.2f}' for x in m['load_average'])} -> "
             f"{' '.join(f'{x:.2f}' for x in m.get('load_average_after', []))}; python "
             f"{m['python']}, numpy {m['numpy']}; {doc['wall_time_s']:.0f} s"]
    rows = doc["figures"]
    wl = max(len(r["figure"]) for r in rows)
    section = None
    for r in rows:
        if r["section"] != section:
            section = r["section"]
            lines.append(section)
        met = {True: "ok", False: "MISSED", None: ""}[r["met"]]
        target = f"{r['target']:>10} {met:<6}" if r["target"] else " " * 17
        lines.append(f"  {r['figure']:<{wl}} {_fmt(r['value']):>10} {r['unit']:<5} {target}"
                     f" {r['note']}".rstrip())
    return "\n".join(lines)


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x


def cmd_bench(args) -> int:
    """``space-docking bench [--quick] [--out FILE]``: print the table, write the JSON."""
    quick = bool(getattr(args, "quick", False))
    out = Path(getattr(args, "out", None) or "bench.json")
    if getattr(args, "profile_loop", False):
        work = Path(tempfile.mkdtemp(prefix="space_docking_profile_"))
        rows = profile_loop(work, getattr(args, "domain_id", None) or _bench_domain())
        print(format_profile(rows))
        shutil.rmtree(work, ignore_errors=True)
        return 0
    doc = run_bench(quick, log=lambda s: print(s, file=sys.stderr, flush=True),
                    domain_id=getattr(args, "domain_id", None))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2, default=_json_default, allow_nan=True) + "\n")
    tmp.replace(out)
    print(format_table(doc))
    print(f"wrote {out}")
    failed = [k for k, v in doc["results"].items() if "failure" in v]
    if failed:
        print(f"space-docking bench: error in {', '.join(failed)} (logs in {doc['workdir']})",
              file=sys.stderr)
        return 1
    return 0


def _json_default(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    raise TypeError(f"not JSON serializable: {type(x).__name__}")


# ====================================================================== workers
# Each runs in its own process (``python -m space_docking.bench --worker NAME CONFIG``),
# prints ``BENCH_RESULT {json}`` on stdout and exits. The ROS environment comes from the
# parent (dds_env). They mirror the stack: JointState both ways, RELIABLE queues as the
# plant's and the controller's, EventsExecutor spun with spin_once(timeout_sec).
STATE_NAMES = ["base_x", "base_y", "base_yaw", "arm1_joint", "arm2_joint", "hand_joint"]
COMMAND_NAMES = STATE_NAMES[3:]
DT_NS = 10_000_000  # stamps on the 0.01 s grid, as the docking run's


def _ros():
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    state_qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    command_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    return rclpy, JointState, state_qos, command_qos


def _state_message(JointState, k: int, x: float):
    from builtin_interfaces.msg import Time
    t_ns = k * DT_NS
    js = JointState()
    js.header.stamp = Time(sec=t_ns // NS, nanosec=t_ns % NS)
    js.name = STATE_NAMES
    js.position = [x, -x, 0.1 * x, 0.7, -1.5, 0.01]
    js.velocity = [0.001, -0.002, 0.0003, 0.01, -0.02, 0.003]
    js.effort = [0.0, 0.0, 0.0, 1.0, -0.5, 0.01]
    return js


def _wait_matched(ex, ok: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not ok():
        if time.monotonic() > deadline:
            raise RuntimeError(f"no {what} within {timeout:g} s")
        ex.spin_once(timeout_sec=0.05)


def worker_pong(cfg: dict[str, Any]) -> dict[str, Any]:
    """Answer every state with a 3-joint effort command stamped as the state (the controller)."""
    rclpy, JointState, state_qos, command_qos = _ros()
    from space_docking.nodes.common import make_executor
    node = rclpy.create_node("bench_pong")
    pub = node.create_publisher(JointState, "/bench/pong", command_qos)
    count = [0]
    raw = bool(cfg.get("raw"))
    if raw:  # as the stack's nodes do it (nodes/wire.py)
        from space_docking.nodes.wire import JointStateWire
        state_wire, command_wire = JointStateWire(STATE_NAMES), JointStateWire(COMMAND_NAMES)

    def on_state(msg) -> None:
        if raw:
            m = state_wire.decode(msg)
            pub.publish(command_wire.encode(m.sec, m.nanosec, (), (), m.position[3:6]))
        else:
            cmd = JointState()
            cmd.header.stamp = msg.header.stamp
            cmd.name = COMMAND_NAMES
            cmd.effort = [msg.position[3], msg.position[4], msg.position[5]]
            pub.publish(cmd)
        count[0] += 1

    node.create_subscription(JointState, "/bench/ping", on_state, state_qos, raw=raw)
    ex = make_executor()
    ex.add_node(node)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, Exception):  # noqa: BLE001 - stopped by the parent
        pass
    return {"answered": count[0]}


def worker_ping(cfg: dict[str, Any]) -> dict[str, Any]:
    """Lockstep ping-pong: publish state k, wait for the answer stamped k, publish k+1."""
    rclpy, JointState, state_qos, command_qos = _ros()
    from space_docking.nodes.common import make_executor
    n, warmup = int(cfg["round_trips"]), int(cfg["warmup"])
    node = rclpy.create_node("bench_ping")
    pub = node.create_publisher(JointState, "/bench/ping", state_qos)
    st = {"k": 0, "sent": 0.0, "t0": 0.0, "t1": 0.0, "republished": 0}
    lat: list[float] = []

    raw = bool(cfg.get("raw"))
    if raw:  # as the stack's nodes do it (nodes/wire.py)
        from space_docking.nodes.wire import JointStateWire
        state_wire, command_wire = JointStateWire(STATE_NAMES), JointStateWire(COMMAND_NAMES)

    def send() -> None:
        if raw:
            k, x = st["k"], 1e-3 * st["k"]
            sec, nanosec = divmod(k * DT_NS, NS)
            msg = state_wire.encode(sec, nanosec, [x, -x, 0.1 * x, 0.7, -1.5, 0.01],
                                    [0.001, -0.002, 0.0003, 0.01, -0.02, 0.003],
                                    [0.0, 0.0, 0.0, 1.0, -0.5, 0.01])
        else:
            msg = _state_message(JointState, st["k"], 1e-3 * st["k"])
        st["sent"] = time.perf_counter()
        pub.publish(msg)

    def on_answer(msg) -> None:
        if raw:
            m = command_wire.decode(msg)
            stamp = m.sec * NS + m.nanosec
        else:
            stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        if stamp // DT_NS != st["k"]:
            return  # an answer to a re-published state
        now = time.perf_counter()
        st["k"] += 1
        if st["k"] > warmup:
            lat.append(now - st["sent"])
        if st["k"] == warmup:
            st["t0"], st["e0"], st["c0"] = now, time.time(), time.process_time()
        if st["k"] == warmup + n:
            st["t1"], st["e1"], st["c1"] = now, time.time(), time.process_time()
            return
        send()

    sub = node.create_subscription(JointState, "/bench/pong", on_answer, command_qos, raw=raw)
    ex = make_executor()
    ex.add_node(node)
    _wait_matched(ex, lambda: pub.get_subscription_count() >= 1 and
                  sub.get_publisher_count() >= 1, 30.0, "ping-pong partner")
    send()
    deadline = time.monotonic() + 120.0
    last_k, last_change = -1, time.monotonic()
    while st["t1"] == 0.0:
        ex.spin_once(timeout_sec=0.1)
        now = time.monotonic()
        if st["k"] != last_k:
            last_k, last_change = st["k"], now
        elif now - last_change > 0.2:  # lost while matching: re-publish, as the plant does
            st["republished"] += 1
            last_change = now
            send()
        if now > deadline:
            raise RuntimeError(f"ping-pong stalled at round trip {st['k']}")
    wall = st["t1"] - st["t0"]
    node.destroy_node()
    return {"round_trips": n, "warmup": warmup, "wall_s": wall, "round_trips_per_s": n / wall,
            "latency_us": percentiles(lat, 1e6), "republished": st["republished"],
            "ping_cpu_per_round_trip_us": (st["c1"] - st["c0"]) / n * 1e6,
            "window_epoch": [st["e0"], st["e1"]]}


def worker_timer(cfg: dict[str, Any]) -> dict[str, Any]:
    """A bare 1 kHz wall-clock timer that publishes a state each period; the pong answers."""
    rclpy, JointState, state_qos, command_qos = _ros()
    from rclpy.clock import Clock, ClockType
    from space_docking.nodes.common import make_executor
    period, duration = float(cfg["period"]), float(cfg["duration"])
    node = rclpy.create_node("bench_timer")
    pub = node.create_publisher(JointState, "/bench/ping", state_qos)
    st = {"k": 0, "last": None, "stop": False}
    intervals: list[float] = []
    sent: dict[int, float] = {}
    replies: list[float] = []
    lag = {"0": 0, "1": 0, "2+": 0}

    def tick() -> None:
        if st["stop"]:
            return
        now = time.monotonic()
        if st["last"] is not None:
            intervals.append(now - st["last"])
        st["last"] = now
        st["k"] += 1
        sent[st["k"]] = now
        pub.publish(_state_message(JointState, st["k"], 1e-3 * st["k"]))
        if len(intervals) * period >= duration:
            st["stop"] = True

    def on_answer(msg) -> None:
        s = msg.header.stamp
        k = (s.sec * NS + s.nanosec) // DT_NS
        t = sent.pop(k, None)
        if t is None:
            return
        replies.append(time.monotonic() - t)
        d = st["k"] - k  # periods begun since that state: 0 = answered within its period
        lag["0" if d == 0 else "1" if d == 1 else "2+"] += 1

    sub = node.create_subscription(JointState, "/bench/pong", on_answer, command_qos)
    ex = make_executor()
    ex.add_node(node)
    _wait_matched(ex, lambda: pub.get_subscription_count() >= 1 and
                  sub.get_publisher_count() >= 1, 30.0, "timer partner")
    node.create_timer(period, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
    while not st["stop"]:
        ex.spin_once(timeout_sec=0.1)
    end = time.monotonic() + 0.2
    while time.monotonic() < end:
        ex.spin_once(timeout_sec=0.02)
    missed = sum(max(0, int(round(x / period)) - 1) for x in intervals)
    node.destroy_node()
    return {"period": period, "duration": duration, "periods": len(intervals),
            "missed_periods": missed,
            "missed_share": missed / (len(intervals) + missed) if intervals else 0.0,
            "period_jitter_ms": percentiles([abs(x - period) for x in intervals], 1e3),
            "reply_latency_ms": percentiles(replies, 1e3), "replies": len(replies),
            "reply_lag_periods": lag}


def worker_flood(cfg: dict[str, Any]) -> dict[str, Any]:
    """Publish JointState at each rate in turn, one topic per rate, into the bag recorder."""
    rclpy, JointState, state_qos, _ = _ros()
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Bool
    from space_docking.nodes.common import make_executor
    rates = [int(r) for r in cfg["rates"]]
    phase, gap = float(cfg["phase"]), float(cfg["gap"])
    node = rclpy.create_node("bench_flood", namespace="/bench")
    pubs = {r: node.create_publisher(JointState, f"flood_{r}", state_qos) for r in rates}
    ready = [False]
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Bool, "bag_recorder/ready", lambda m: ready.__setitem__(0, m.data),
                             latched)
    ex = make_executor()
    ex.add_node(node)
    _wait_matched(ex, lambda: ready[0] and all(p.get_subscription_count() >= 1
                                               for p in pubs.values()), 60.0, "recorder ready")
    out = {}
    msg = _state_message(JointState, 0, 0.0)
    for r in rates:
        pub, n = pubs[r], int(round(r * phase))
        t0 = time.perf_counter()
        i = 0
        while i < n:
            due = t0 + i / r
            now = time.perf_counter()
            if now < due:
                if due - now > 0.002:
                    time.sleep(0.001)
                continue
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i, NS)
            pub.publish(msg)
            i += 1
        wall = time.perf_counter() - t0
        out[str(r)] = {"sent": n, "wall_s": wall, "achieved_rate": n / wall}
        end = time.monotonic() + gap  # let the recorder catch up before the next rate
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    node.destroy_node()
    return {"phases": out}


WORKERS = {"pong": worker_pong, "ping": worker_ping, "timer": worker_timer,
           "flood": worker_flood}


def worker_main(argv: Sequence[str]) -> int:
    if len(argv) != 3 or argv[0] != "--worker" or argv[1] not in WORKERS:
        print(f"usage: python -m space_docking.bench --worker {{{','.join(WORKERS)}}} JSON",
              file=sys.stderr)
        return 2
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from space_docking import transport
    transport.apply()  # as every node of the stack (inherited from dds_env in a bench run)
    import rclpy
    from space_docking.nodes.common import apply_thread_priority
    cfg = json.loads(argv[2])
    # before any node: the middleware's threads inherit the policy
    priority = apply_thread_priority(int(cfg.get("thread_priority", 0)))
    rclpy.init()
    try:
        res = WORKERS[argv[1]](cfg)
        res["thread_priority"] = priority
    except Exception as err:  # noqa: BLE001 - reported to the parent
        traceback.print_exc()
        res = {"error": f"{type(err).__name__}: {err}"}
    finally:
        rclpy.try_shutdown()
    print(RESULT_PREFIX + json.dumps(res, default=_json_default), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(worker_main(sys.argv[1:]))
