"""``plant_simulator``: integrates a plant and publishes its state (DESIGN.md, "Lockstep and
real time").

Publishes (relative to the node's namespace): ``joint_states`` (full configuration,
base coordinates first, stamped with sim time; ``effort``: see below), ``end_effector/pose``,
``end_effector/twist``, ``base/odom`` (free-floating plants), ``/clock`` and, once at
the end of the run, ``~/run_report`` (std_msgs/String, JSON, reliable, transient local:
outcome, command counts by kind, real-time statistics). ``publish.aux_every = N`` sends the four
auxiliary topics (pose, twist, odometry, clock) with every N-th state only (0: never);
``joint_states`` carries the whole state with every step. A free-flyer (a URDF model with
``model.base: free_flyer``, a unit quaternion in its configuration) splits it: the arm
joints in ``joint_states``, the base pose (world) and twist (base frame, nav_msgs/Odometry's
``child_frame_id: base``) in ``base/odom``, both with every state and the same stamp; a
controller pairs them by stamp. Subscribes ``effort_command``
(actuated joints by name, ``header.stamp`` = stamp of the state it answers).

``mode: lockstep`` (default): publish the state at ``t_k``, wait for the command stamped
``t_k``, integrate to ``t_k+1`` with :func:`space_docking.sim.plant_step`, repeat. While
waiting it re-publishes the state every ``republish_period``; no answer for
``command_timeout`` ends the run with an error. Commands stamped for another step are
ignored and counted.

``mode: realtime``: a wall-clock (steady) timer at ``1/dt``; each period integrates
``t_k -> t_k+1`` with the latest valid command held (zero-order hold) and publishes the
new state. A command is stale when it came more than ``command_timeout`` ago (wall time) or
answers a state more than ``command_timeout`` older (sim time) than the current one; a
stale command is replaced by zero effort, with a warning, until fresh ones come back (as
ros2_control does with stale commands). Late periods are not caught up (the simulation
keeps its fixed step and runs behind the wall clock instead): they are counted as missed.
The held command usually answers the state published one period before (``lag 0``, as in
lockstep); when the answer lands after the next period starts the plant applies the
previous command (``lag 1``, a one-step delay): the lags are counted and reported.

``joint_states.effort`` of the state at ``t_k+1`` is the effort applied over
``[t_k, t_k+1)`` (``t_0``'s: zeros). Every ``effort_command`` is validated: unknown,
missing or repeated joint names, as many efforts as names, finite values, and the
``effort_limits`` (``effort_limit_policy``: ``clamp`` applies the clamped command,
``reject`` drops it). A bad command is never applied: it is counted by kind and logged at
most once per ``warn_period`` per kind. A state that stops being finite, or leaves
``divergence_limit``, ends the run with an error naming the likely cause; the last good
state stays the last one published.

The report's ``realtime`` section: ``periods`` (ticks), ``missed_periods`` (periods of
the wall-clock grid without a tick: a tick n periods late misses n), ``missed_share``
(missed / (ticks + missed)), ``overruns`` (ticks more than 1.5 dt after the previous one),
``work_overruns`` (ticks whose own work, integration and publishing, took longer than dt),
``period_jitter_ms`` (p50/p99/max of |interval - n dt|, n >= 1 the whole number of periods
the interval spans), ``work_ms``, ``real_time_factor`` (sim time / wall time),
``command_lag_steps`` (how many periods older than the current state the applied command's
state was: 0 as in lockstep, 1 a one-step delay) and ``zero_effort_periods``.

Exit codes: 0 on success (also on SIGINT/SIGTERM: the report then says ``interrupted``),
1 on a run error, 2 on a configuration error (one line, no traceback).
"""
from __future__ import annotations

import json
import math
import sys
import time
import traceback
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String

from space_docking.errors import SimulationError, SpaceDockingError
from space_docking.models import NAME_SPEC
from space_docking.nodes.common import (EXIT_OK, EXIT_RUN_ERROR, apply_thread_priority,
                                        bytes_publisher, log_info_fast, spin_node,
                                        unspun_node, unspun_subscription)
from space_docking.nodes.diagnostics import plant_diagnostics, plant_final_status
from space_docking.nodes.markers import PlantMarkers
from space_docking.nodes.plant_switch import ControllerSwitches
from space_docking.nodes.ros2_control_io import PlantCommandIO
from space_docking.nodes.params import check_file_values, declare, reject_unknown, \
    refuse_runtime_changes
from space_docking.nodes.plant_commands import (  # noqa: F401 - also importable from here
    IGNORE_KINDS, REJECT_KINDS, Throttle, _check_limits, check_command)
from space_docking.nodes.plant_lockstep import LockstepPacing
from space_docking.nodes.plant_origin import CommandOrigin
from space_docking.nodes.plant_realtime import RealtimeTicking
from space_docking.nodes.plant_startup import StartupWait
from space_docking.nodes.plant_report import (  # noqa: F401 - also importable from here
    percentiles_ms, realtime_report, summary_text)
from space_docking.nodes.wire import JointStateWire, OdometryWire, StampedWire
from space_docking.sim.config import plant_config, plant_specs
from space_docking.sim.integrate import plant_step, plant_step_lists

STATE_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COMMAND_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)  # a burst waits
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
PROGRESS_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
REPORT_TOPIC = "~/run_report"
"""std_msgs/String, JSON: the run's outcome and counts, published once at the end."""

NS = 1_000_000_000
HOUSEKEEPING_PERIOD = 0.02  # [s] start-up, lockstep timeouts and re-publishing, stop requests


def stamp_of(t_ns: int) -> Time:
    return Time(sec=t_ns // NS, nanosec=t_ns % NS)


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` about z."""
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)



def _step_note(model) -> str:
    """Which RK4 step a Pinocchio model takes: the compiled one, or the Python one and why
    (``models/native.py``); nothing for the hand-coded models."""
    compiled = getattr(model, "has_native", None)
    if compiled is None:
        return ""
    if compiled:
        return ", compiled step (models/native.cpp)"
    from space_docking.models import native
    return f", Python step ({native.status()['why']})"


class PlantSimulator(StartupWait, CommandOrigin, LockstepPacing, RealtimeTicking, Node):
    """One plant, stepped in lockstep with its controller or by a wall-clock timer.

    The wait before the start is in :class:`StartupWait` (``plant_startup``), the commands'
    origin check in :class:`CommandOrigin` (``plant_origin``), the lockstep housekeeping and
    the recorder pacing in :class:`LockstepPacing` (``plant_lockstep``), the real-time tick
    in :class:`RealtimeTicking` (``plant_realtime``), the command checks in
    ``plant_commands``, the report's sections in ``plant_report``.
    """

    def __init__(self, **kwargs):
        cli_args = kwargs.get("cli_args")
        super().__init__("plant_simulator", **kwargs)
        name = declare(self, (NAME_SPEC,))["model.name"]
        specs = plant_specs(name)
        params = declare(self, specs)
        check_file_values(self, specs, cli_args)
        reject_unknown(self, (s.name for s in specs))
        refuse_runtime_changes(self)
        self.cfg = plant_config(params)
        values = self.cfg.values
        self.mode = values["mode"]
        self.realtime = self.mode == "realtime"
        m = self.cfg.model
        self.model = m
        self.joint_names = list(m.joint_names)
        self.actuated = list(m.actuated_joints)
        self._act_index = {n: i for i, n in enumerate(self.actuated)}
        self._act_order = list(self._act_index)  # check_command's, prepared once
        lim = self.cfg.effort_limits
        self._limit_list = None if lim is None else lim.tolist()
        self._limit_policy = values["effort_limit_policy"]
        # a free flyer (a URDF model, nq != nv): joint_states carries the arm joints, its base
        # pose and twist go in base/odom with every state, the same stamp (model.split_state)
        self._split = getattr(m, "split_state", None) if getattr(m, "base", "") == \
            "free_flyer" else None
        self._state_names = list(getattr(m, "state_joint_names", m.joint_names))
        self._n_base = len(self._state_names) - len(self.actuated)
        self._task3d = getattr(m, "task_dim", 3) == 6
        self.k = 0
        # the state as lists of floats: what the messages take and, for models with
        # forward_dynamics_list, what the integrator steps (no numpy in between)
        self.q: list[float] = self.cfg.q0.tolist()
        self.v: list[float] = self.cfg.v0.tolist()
        self.tau: list[float] = [0.0] * len(self.actuated)  # effort over the last period
        self._lists = getattr(m, "forward_dynamics_list", None) is not None
        self._aux_every = int(values["publish.aux_every"])
        self._max_lead = int(values["pacing.max_recorder_lead"])
        self._recorder_k = 0  # the latest state the recorder says it has written
        self._paused_since: float | None = None
        self.pacing = {"pauses": 0, "paused_s": 0.0}
        self.done: Future = Future()
        self.exit_code = 0
        self.error: str | None = None
        self.outcome = "running"
        self.counts = {"received": 0, "accepted": 0, "clamped": 0, "published": 0}
        self.rejected = {k: 0 for k in REJECT_KINDS}
        self.ignored = {k: 0 for k in IGNORE_KINDS}
        self._last_reject: dict[str, str] = {}
        self._warn = Throttle(values["warn_period"])
        self._started = False
        self._stop_reason: str | None = None
        self._progress_every = max(1, self.cfg.steps // 20)
        self._recorder_ready = not values["start.wait_for_recorder"]
        self._last_publish = 0.0
        self._wait_since = 0.0
        self._t_run = 0.0
        self._limit = float(values["divergence_limit"])
        # real time: the held command and what the periods looked like
        self._held: tuple[np.ndarray, int, float] | None = None  # (tau, step answered, wall)
        self._stale = False
        self._stale_since = 0.0
        self.rt = {"periods": 0, "missed_periods": 0, "overruns": 0, "work_overruns": 0,
                   "stale_events": 0, "zero_effort_no_command": 0, "zero_effort_stale": 0,
                   "lag": {}, "start_wait_s": 0.0}
        self._intervals: list[float] = []
        self._work: list[float] = []
        self._last_tick: float | None = None
        self._tick_timer = None

        self.pub_state = self.create_publisher(JointState, "joint_states", STATE_QOS)
        self.pub_pose = self.create_publisher(PoseStamped, "end_effector/pose", STATE_QOS)
        self.pub_twist = self.create_publisher(TwistStamped, "end_effector/twist", STATE_QOS)
        # base/odom: the base pose (world) and twist in the base frame (child_frame_id
        # "base", as nav_msgs/Odometry defines it); a free flyer's with every state
        self.pub_odom = (self.create_publisher(Odometry, "base/odom", STATE_QOS)
                         if getattr(m, "free_floating", False) else None)
        self.pub_clock = self.create_publisher(Clock, "/clock", STATE_QOS)
        self.pub_report = self.create_publisher(String, REPORT_TOPIC, LATCHED_QOS)
        # the two messages of the loop's critical path go as bytes (nodes/wire.py): the
        # same JointStates on the wire, a fraction of rclpy's conversion cost
        self._state_wire = JointStateWire(self._state_names)
        self._expected = str(values["expected_controller"])
        self._run_controllers = {self._expected}  # and those a switch hands the plant to
        self._command_wire = JointStateWire(self.actuated, self._expected)
        self._command_topic = self.resolve_topic_name("effort_command")
        self.foreign: dict[str, str] = {}  # endpoint GID (hex) -> node of a foreign publisher
        self._graph_checked = 0.0
        if self.realtime:  # taken by each tick (plant_realtime): no wake per command
            self._command_node = unspun_node(self, "commands")
            self._command_sub = unspun_subscription(self._command_node, JointState,
                                                    self._command_topic, COMMAND_QOS)
        else:
            self._command_node = self._command_sub = None
            self.create_subscription(JointState, "effort_command",
                                     self._guarded(self._on_command_bytes), COMMAND_QOS,
                                     raw=True)
        if not self._recorder_ready:
            self.create_subscription(Bool, "bag_recorder/ready", self._on_ready, LATCHED_QOS)
        self._watcher_ready = not values["start.wait_for_watcher"]
        if not self._watcher_ready:
            self.create_subscription(Bool, "run_watcher/ready", self._on_watcher_ready,
                                     LATCHED_QOS)
        if self._max_lead > 0 and not self.realtime:
            self.create_subscription(Clock, "bag_recorder/progress",
                                     self._guarded(self._on_recorder_progress), PROGRESS_QOS)
        self._frame = self.get_namespace().strip("/") or "world"
        self._pose_wire = StampedWire(self._frame, 7)
        self._twist_wire = StampedWire(self._frame, 6)
        self._odom_wire = OdometryWire(self._frame, "base")  # covariances zero
        self._send_state = bytes_publisher(self.pub_state)  # the loop's critical messages
        self._send_odom = bytes_publisher(self.pub_odom) if self.pub_odom is not None else None
        self._clock_wire = StampedWire(None, 0)
        self._wall_clock = RclClock(clock_type=ClockType.STEADY_TIME)
        self._housekeeping = self.create_timer(HOUSEKEEPING_PERIOD, self._guarded(self._on_timer),
                                               clock=self._wall_clock)
        self._t_start = time.monotonic()
        self._last_waiting: list[str] = []
        self._waiting_logged = self._t_start
        self.diagnostics = plant_diagnostics(self)  # /diagnostics, 1 Hz wall
        self.markers = PlantMarkers(self)  # ~/markers, at most markers.rate of sim time
        self.switches = ControllerSwitches(self)  # switch.*: controllers handed over
        self.r2c = (PlantCommandIO(self) if values["command_interface"] == "ros2_control"
                    else None)  # ros2_control's topics (ros2_control_io)
        self.priority = apply_thread_priority(values["thread_priority"])
        if values["thread_priority"] and not self.priority["applied"]:
            self.get_logger().warning(self.priority["detail"])
        lim = self.cfg.effort_limits
        self.get_logger().info(
            f"{name}: {len(self.joint_names)} coordinates, dt = {self.cfg.dt:g} s x "
            f"{self.cfg.steps} steps, {self.mode}"
            + (f", effort limits {lim.tolist()} ({values['effort_limit_policy']})"
               if lim is not None else "")
            + (f", {self.priority['detail']}" if self.priority["applied"] else "")
            + _step_note(self.model))

    # ------------------------------------------------------------------ helpers
    @property
    def t_ns(self) -> int:
        return self.k * self.cfg.dt_ns

    def _guarded(self, fn):
        """A callback that ends the run with an error instead of raising into the executor
        (EventsExecutor would log it and go on, leaving the run hanging)."""
        def wrapper(*args):
            if self.done.done():
                return
            try:
                fn(*args)
            except SpaceDockingError as err:
                self._fail(err)
            except Exception as err:  # noqa: BLE001 - a bug: say where, end the run
                self.get_logger().error(traceback.format_exc().rstrip())
                self._fail(SimulationError(f"internal error in {fn.__name__}: {err!r}"))
        wrapper.__name__ = fn.__name__
        return wrapper

    def request_stop(self, reason: str = "interrupted") -> None:
        """Ask the run to end at the next period (safe from a signal handler)."""
        self._stop_reason = reason

    def _outputs(self):
        return [p for p in (self.pub_state, self.pub_pose, self.pub_twist, self.pub_odom,
                            self.pub_clock) if p is not None]

    def _start(self) -> None:
        self._started = True
        self._t_run = self._wait_since = time.monotonic()
        self._publish_state()
        if self.realtime:
            self._start_ticking()
        self.get_logger().info(f"started ({self.mode})")

    # ------------------------------------------------------------------ timers
    def _on_timer(self) -> None:
        if self._stop_reason is not None:
            self._interrupt()
            return
        now = time.monotonic()
        self._check_publishers(now)
        if not self._started:
            self.take_commands()  # (counted as ignored before the start)
            self._startup_housekeeping(now)
            return
        self.switches.poll(now)
        if self.realtime:
            return  # the tick timer does the rest
        if self.switches.holding:
            return  # the state waits for the controller switch (plant_switch)
        self._lockstep_housekeeping(now)

    def _rejections_text(self) -> str:
        bad = {k: n for k, n in self.rejected.items() if n}
        if not bad:
            return ""
        kind = max(bad, key=bad.get)
        return (f"; {sum(bad.values())} commands were rejected, mostly {kind}: "
                f"{self._last_reject.get(kind, '')}")

    # ------------------------------------------------------------------ commands
    def _reject(self, kind: str, detail: str, bucket: dict) -> None:
        bucket[kind] += 1
        self._last_reject[kind] = detail
        self._warn(self.get_logger().warning, kind,
                   f"effort_command {'rejected' if bucket is self.rejected else 'ignored'} "
                   f"({kind}): {detail}; not applied")

    def _on_command(self, sec: int, nanosec: int, names, effort) -> None:
        self.counts["received"] += 1
        kind, detail, tau, clamped = check_command(
            names, effort, self._act_index, self.cfg.effort_limits, self._limit_policy,
            self._act_order, self._limit_list)
        if kind is not None:
            self._reject(kind, detail, self.rejected)
            return
        if not self._started:
            self.ignored["before_start"] += 1
            return
        stamp_ns = sec * NS + nanosec
        if self.realtime:
            k_cmd, rem = divmod(stamp_ns, self.cfg.dt_ns)
            if rem:
                self._reject("off_grid_stamp", f"stamp {stamp_ns * 1e-9:.9f} s is not a "
                             f"multiple of dt = {self.cfg.dt:g} s", self.ignored)
                return
            if k_cmd > self.k:
                self._reject("future_step", f"stamp {stamp_ns * 1e-9:.9f} s is after the "
                             f"latest state, t = {self.t_ns * 1e-9:.9f} s", self.ignored)
                return
            if self._held is not None and k_cmd < self._held[1]:
                self.ignored["out_of_order"] += 1  # an older answer after a newer one
                return
            self._accept(clamped)
            self._held = (tau, k_cmd, time.monotonic())
            self.switches.on_command(k_cmd)
            return
        if stamp_ns != self.t_ns:
            self.ignored["other_step"] += 1  # a late or duplicate answer: harmless
            return
        self._accept(clamped)
        self._advance(tau)
        self._wait_since = time.monotonic()

    def _accept(self, clamped: bool) -> None:
        self.counts["accepted"] += 1
        if clamped:
            self.counts["clamped"] += 1
            self._warn(self.get_logger().warning, "clamped",
                       f"effort_command beyond effort_limits "
                       f"{self.cfg.effort_limits.tolist()}: clamped")

    # ------------------------------------------------------------------ stepping
    def _advance(self, tau: np.ndarray) -> None:
        """Integrate ``t_k -> t_k+1`` with ``tau`` held; publish; finish at the end."""
        t = self.t_ns * 1e-9
        tau = tau.tolist() if isinstance(tau, np.ndarray) else list(tau)
        if self._lists:
            q, v = plant_step_lists(self.model, t, self.q, self.v, tau, self.cfg.dt,
                                    self.cfg.substeps)
        else:
            q, v = plant_step(self.model, t, np.array(self.q), np.array(self.v),
                              np.array(tau), self.cfg.dt, self.cfg.substeps)
            q, v = q.tolist(), v.tolist()
        worst = max(max(q), -min(q), max(v), -min(v))  # max |q|, |v| (a third of map(abs))
        if worst > self._limit:
            aq, av = np.abs(q), np.abs(v)
            names = list(getattr(self.model, "velocity_names", self.joint_names))
            j = self.joint_names[int(np.argmax(aq))] if aq.max() >= av.max() else \
                names[int(np.argmax(av))]
            raise SimulationError(
                f"the state ran away at t = {t + self.cfg.dt:.6g} s ({j}: "
                f"|q| or |v| = {worst:.3g} > divergence_limit = {self._limit:g}): the loop "
                f"diverged; likely cause: the control period dt = {self.cfg.dt:g} s "
                "(zero-order hold) is too long for the stiffest closed-loop mode, or the "
                "gains or the effort are too large; try a smaller dt")
        self.q, self.v, self.tau = q, v, tau
        self.k += 1
        if self._recorder_behind():
            return  # _on_recorder_progress emits it once the recorder has caught up
        self._emit()

    def _emit(self) -> None:
        """Publish the new state; log progress; finish at the end."""
        if self.switches.hold(self.k):
            return  # lockstep: published once the switch is confirmed (plant_switch)
        self._publish_state()
        if self.k % self._progress_every == 0:
            log_info_fast(self.get_logger(), f"progress: t = {self.t_ns * 1e-9:.1f} / "
                          f"{self.cfg.steps * self.cfg.dt:.1f} s")
        if self.k >= self.cfg.steps:
            self._finish()

    # ------------------------------------------------------------------ output
    def _aux_due(self) -> bool:
        """Whether this state's auxiliary topics go out (``publish.aux_every``): every N-th
        state from ``t = 0`` and the last one."""
        n = self._aux_every
        return n > 0 and (self.k % n == 0 or self.k >= self.cfg.steps)

    def _publish_state(self) -> None:
        """joint_states first (the controller starts on it while the rest goes out), then,
        when due, the task pose and twist, the base odometry and /clock; a free flyer's
        base/odom goes just before its joint_states (the controller, woken by joint_states
        only, finds it in). All as CDR bytes (nodes/wire.py): the same messages on the
        wire, a fraction of the Python cost."""
        sec, nanosec = divmod(self.t_ns, NS)
        q, v = self.q, self.v
        if self._split is not None:  # a free flyer: the base in base/odom, then the arm
            jq, jv, pose, twist = self._split(q, v)
            self._send_odom(self._odom_wire.encode(sec, nanosec, (*pose, *twist)))
            self._send_state(self._state_wire.encode(sec, nanosec, jq, jv, self.tau))
        else:
            self._send_state(self._state_wire.encode(sec, nanosec, q, v,
                                                     [0.0] * self._n_base + self.tau))
        self.counts["published"] += 1
        self._last_publish = time.monotonic()
        if self.r2c is not None:
            self.r2c.publish_state(sec, nanosec, q, v, [0.0] * self._n_base + self.tau)
        aux = self._aux_due()
        if self.markers.enabled:  # a part of a marker message, unless the aux topics go out
            self.markers.with_state(self.k, self.t_ns, q, self.k >= self.cfg.steps,
                                    aux and self._aux_every > 1)  # (every state: no matter)
        if not aux:
            return
        m = self.model
        t = self.t_ns * 1e-9
        qa, va = np.array(q), np.array(v)
        if self._task3d:  # the hand's pose (position, quaternion) and twist in world axes
            self.pub_pose.publish(self._pose_wire.encode(sec, nanosec,
                                                         m.end_effector(qa, t).tolist()))
            self.pub_twist.publish(self._twist_wire.encode(
                sec, nanosec, m.end_effector_velocity(qa, va, t).tolist()))
            if self.pub_odom is not None and self._split is None:  # planar base
                self.pub_odom.publish(self._odom_wire.encode(
                    sec, nanosec, (q[0], q[1], 0.0, *yaw_quaternion(q[2]),
                                   v[0], v[1], 0.0, 0.0, 0.0, v[2])))
            self.pub_clock.publish(self._clock_wire.encode(sec, nanosec))
            return
        x, y, yaw = m.end_effector(qa, t).tolist()
        vx, vy, wz = m.end_effector_velocity(qa, va, t).tolist()
        self.pub_pose.publish(self._pose_wire.encode(sec, nanosec,
                                                     (x, y, 0.0, *yaw_quaternion(yaw))))
        self.pub_twist.publish(self._twist_wire.encode(sec, nanosec,
                                                       (vx, vy, 0.0, 0.0, 0.0, wz)))
        if self.pub_odom is not None:
            self.pub_odom.publish(self._odom_wire.encode(
                sec, nanosec, (q[0], q[1], 0.0, *yaw_quaternion(q[2]),
                               v[0], v[1], 0.0, 0.0, 0.0, v[2])))
        self.pub_clock.publish(self._clock_wire.encode(sec, nanosec))

    def destroy_node(self) -> None:
        if self._command_node is not None:
            self._command_node.destroy_node()
        super().destroy_node()

    def report(self) -> dict[str, Any]:
        """The run's outcome and counts (what ``~/run_report`` carries)."""
        wall = time.monotonic() - self._t_run if self._started else 0.0
        out: dict[str, Any] = {
            "node": self.get_fully_qualified_name(), "mode": self.mode,
            "outcome": self.outcome, "complete": self.outcome == "complete",
            "error": self.error, "t": self.t_ns * 1e-9, "steps": self.k,
            "thread_priority": dict(self.priority),
            "pacing": {"max_recorder_lead": self._max_lead, **self.pacing},
            "steps_planned": self.cfg.steps, "dt": self.cfg.dt,
            "states_published": self.counts["published"], "wall_time": wall,
            "commands": {"received": self.counts["received"],
                         "accepted": self.counts["accepted"],
                         "clamped": self.counts["clamped"],
                         "rejected": dict(self.rejected), "ignored": dict(self.ignored),
                         "foreign_publishers": [{"node": n, "gid": g}
                                                for g, n in sorted(self.foreign.items())],
                         "rejected_total": sum(self.rejected.values()),
                         "ignored_total": sum(self.ignored.values())},
        }
        if self.switches.items:
            out["switches"] = self.switches.report()
        if self.realtime:
            out["realtime"] = realtime_report(self.rt, self._intervals, self._work,
                                               self.k, self.cfg.dt, wall)
        return out

    def _summary(self, rep: dict[str, Any]) -> str:
        return summary_text(rep)

    def _end(self, outcome: str, code: int, ack_budget: float) -> None:
        """Publish the report, let subscribers take what was sent, complete ``done``."""
        if self.done.done():
            return
        self.outcome = outcome
        self.exit_code = code
        self._stop_ticking()
        self._housekeeping.cancel()
        if self.markers.enabled:
            self.markers.flush()  # a run cut short: the marker message in progress
        plant_final_status(self, self.diagnostics)
        rep = self.report()
        self.pub_report.publish(String(data=json.dumps(rep, sort_keys=True)))
        deadline = time.monotonic() + ack_budget
        for p in self._outputs() + [self.pub_report, self.diagnostics.publisher] + (
                [self.markers.publisher] if self.markers.enabled else []) + (
                [self.markers.wall_pub] if self.markers.wall_pub is not None else []):
            left = deadline - time.monotonic()
            if left <= 0:
                break
            p.wait_for_all_acked(Duration(seconds=left))
        for line in self._summary(rep).splitlines():
            self.get_logger().info(line)
        if self.error and code != EXIT_OK:
            self.get_logger().error(self.error)  # the cause, last (launch shows the last error)
        self.done.set_result(code)

    def _finish(self) -> None:
        wall = time.monotonic() - self._t_run
        self.get_logger().info(
            f"run complete: t = {self.t_ns * 1e-9:g} s, {self.k} steps, "
            f"{self.counts['published']} states published; "
            f"{self.k / max(wall, 1e-9):.0f} steps/s wall")
        self._end("complete", EXIT_OK, 5.0)

    def _fail(self, err: Exception) -> None:
        if self.done.done():
            return
        self.error = str(err)
        self.get_logger().warning(f"run cut short at t = {self.t_ns * 1e-9:g} s (step {self.k} "
                                  f"of {self.cfg.steps}); the last state published is the last "
                                  "good one")
        self._end("error", EXIT_RUN_ERROR, 2.0)

    def _interrupt(self) -> None:
        if self.done.done():
            return
        self.error = f"stopped by {self._stop_reason}"
        if self._started:
            self.get_logger().warning(f"{self.error} at t = {self.t_ns * 1e-9:g} s (step "
                                      f"{self.k} of {self.cfg.steps}): run incomplete")
        self._end("interrupted", EXIT_OK, 1.0)


def run(args: list[str] | None = None) -> int:
    """The node's process: init, spin until the run ends, exit code (see module doc).

    SIGINT and SIGTERM end the run at the next period, with the report published (a
    second signal ends the process at once): :func:`space_docking.nodes.common.spin_node`.
    """
    return spin_node(PlantSimulator, args)


def main(args=None) -> None:
    sys.exit(run(args))


if __name__ == "__main__":
    main()
