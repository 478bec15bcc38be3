"""Base class of every controller node: state in, law evaluated, effort out.

Subscribes ``joint_states``; publishes ``effort_command`` (actuated joints by
name, stamped with the state's stamp, so the plant matches answers in lockstep)
and ``~/internals`` (a JointState whose ``name``/``position`` hold what the law
computed inside: errors, potential V, kinetic energy T, Lyapunov function W).
The law is evaluated at the state's time ``t = sec + nanosec 1e-9``, exactly as
the in-process loop does, so both give the same numbers.

A free flyer's state comes in two messages with the same stamp: the arm joints in
``joint_states`` and the base pose and twist in ``base/odom``; the controller pairs them
by stamp (:class:`~space_docking.nodes.pairing.StampPairer`) and evaluates the law once both
halves of a state are in. The plant sends ``base/odom`` first; only ``joint_states`` wakes
the controller, which then takes ``base/odom`` from a subscription no executor spins (one
wake a state, not two), waiting up to ``ODOM_WAIT`` for it if it is not in yet.

A re-published state (same stamp, the plant waiting in lockstep) gets the same
answer again. With ``state_timeout > 0`` a watchdog (wall time) notices when no
state came for that long: the controller warns and stops commanding (it sends
nothing, so a real-time plant zeroes the effort after its ``command_timeout``)
until states come again, which it says too. A state that is not finite, or a law
that fails or returns a non-finite effort, is not answered (warned at most once a
second); a law that raises ends the node with an error.

Subclasses (trajectory-following controllers) override :meth:`reference` and set
``needs_reference``: no command is sent while ``reference(t)`` is None.
"""
from __future__ import annotations

import math
import time
import traceback

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from sensor_msgs.msg import JointState

from space_docking.errors import ConfigError, ProtocolError
from space_docking.models import NAME_SPEC
from space_docking.nodes.common import (MessageWait, apply_thread_priority, bytes_publisher,
                                        take_waiting, unspun_node, unspun_subscription)
from space_docking.nodes.diagnostics import controller_diagnostics
from space_docking.nodes.lifecycle_support import AUTOSTART_SPEC, guard_change_state
from space_docking.nodes.ros2_control_io import ControllerIO
from space_docking.nodes.params import check_file_values, declare, reject_unknown, \
    refuse_runtime_changes
from space_docking.nodes.wire import (JointStateData, JointStateWire, OdometryWire,
                                     WireError)
from space_docking.sim.config import controller_config, controller_specs

# As deep as the plant's: a reliable writer drops the oldest samples for a reader that
# lags by more than the depth (a recorder sharing the cores with a fast loop lost 35
# commands of 12,000 at depth 100)
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
WARN_PERIOD = 1.0  # [s] repeated warnings of one kind at most this often
# [s] how long a free flyer's joint_states waits for its base/odom when that is not in yet
# (it is sent first; over several hosts a retransmission can bring it later). Past it the
# half waits in the pairer: the next joint_states, or the plant's re-publication, pairs it.
ODOM_WAIT = 0.02


class ControllerNode(LifecycleNode):
    """A controller executable; ``law`` is its name (``apm_control1``, ``pd_controller``...).

    A lifecycle node (:mod:`space_docking.nodes.lifecycle_support`): ``configure`` declares
    and validates the parameters (a bad one fails the transition with its one-line message)
    and creates the topics; ``activate`` starts answering states; ``deactivate`` stops
    commanding; ``cleanup`` removes the topics; ``shutdown`` ends the process. With
    ``autostart`` (default true) the node configures and activates itself at start-up, and a
    bad parameter ends it with exit code 2 as before.
    """

    law_name = ""
    needs_reference = False

    def __init__(self, law: str | None = None, **kwargs):
        law = law or self.law_name
        self._cli_args = kwargs.get("cli_args")
        super().__init__(law, **kwargs)
        self.law_label = law
        self.done = Future()
        self.cfg = None
        self.model = None
        self.law = None
        self.active = False
        self.config_error: str | None = None
        self._entities: list = []  # what configure created (cleanup destroys it)
        self.ref = None  # trajectory-following controllers set a reference source
        self.state_timeout = 0.0
        self.stale = False
        self.stale_events = 0
        self.states = 0
        self.commands = 0
        self.skipped_states = 0  # states behind a newer one in a backlog, not answered
        self._js_sub = None
        self._last_state_wall: float | None = None
        self._stale_since = 0.0
        self._warned: dict[str, float] = {}
        self.bad_inputs = 0  # states not answered, efforts not sent (diagnostics)
        self._last_t = 0.0  # [s] sim time of the last state (diagnostics)
        self._last_t_ns = 0
        self._last_effort: list[float] | None = None
        self.pub_cmd = self.pub_info = None
        self._pairer = None
        self._odom_node = self._odom_sub = self._odom_wait = None  # a free flyer's base/odom
        guard_change_state(self)
        self.diagnostics = controller_diagnostics(self)
        self._autostart = declare(self, (AUTOSTART_SPEC,))["autostart"]
        if self._autostart:
            self.trigger_configure()
            if self.config_error is not None:
                raise ConfigError(self.config_error)
            self.trigger_activate()

    def lifecycle_state(self) -> str:
        return self._state_machine.current_state[1]

    # ------------------------------------------------------------------ lifecycle
    def on_configure(self, state) -> TransitionCallbackReturn:
        try:
            self._configure()
        except ConfigError as err:
            self.config_error = str(err)
            self._teardown()
            if not self._autostart:  # with autostart the process says it and exits 2
                self.get_logger().error(f"configure failed: {err}")
            return TransitionCallbackReturn.FAILURE
        except Exception as err:  # noqa: BLE001 - a bug: say it, stay unconfigured
            self.config_error = f"configure failed: {err!r}"
            self.get_logger().error(traceback.format_exc().rstrip())
            self._teardown()
            return TransitionCallbackReturn.FAILURE
        self.config_error = None
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state) -> TransitionCallbackReturn:
        self.active = True
        self._last_state_wall = None  # a quiet time while inactive is not a stale state
        self.get_logger().info("active: answering joint_states")
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state) -> TransitionCallbackReturn:
        self.active = False
        self.get_logger().info("inactive: not commanding")
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state) -> TransitionCallbackReturn:
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state) -> TransitionCallbackReturn:
        self.active = False
        self._teardown()
        if not self.done.done():
            self.done.set_result(0)
        return TransitionCallbackReturn.SUCCESS

    def _teardown(self) -> None:
        for ent in self._entities:
            try:
                if hasattr(ent, "cancel"):
                    self.destroy_timer(ent)
                elif hasattr(ent, "publish"):
                    self.destroy_publisher(ent)
                else:
                    self.destroy_subscription(ent)
            except Exception:  # noqa: BLE001 - gone already
                pass
        self._entities = []
        if self._odom_node is not None:
            self._odom_node.destroy_node()
        self._odom_node = self._odom_sub = self._odom_wait = None
        self.pub_cmd = self.pub_info = None
        self.cfg = self.model = self.law = None

    def _configure(self) -> None:
        """Declare and validate the parameters, build the law, create the topics."""
        law = self.law_label
        cli_args = self._cli_args
        model_name = declare(self, (NAME_SPEC,))["model.name"]
        specs = controller_specs(law, model_name)
        params = declare(self, specs)
        check_file_values(self, specs, cli_args)
        reject_unknown(self, (s.name for s in specs))
        refuse_runtime_changes(self)
        self.cfg = controller_config(law, params)
        self.priority = apply_thread_priority(self.cfg.values["thread_priority"])
        if self.cfg.values["thread_priority"] and not self.priority["applied"]:
            self.get_logger().warning(self.priority["detail"])
        self.model = self.cfg.model
        self.law = self.cfg.law
        # what joint_states carries (a free flyer's arm joints only; its base in base/odom)
        self.joint_names = list(getattr(self.model, "state_joint_names",
                                        self.model.joint_names))
        self._pairer = None
        if getattr(self.model, "base", "") == "free_flyer":
            from nav_msgs.msg import Odometry
            from space_docking.nodes.pairing import StampPairer
            self._pairer = StampPairer()
            # taken by the joint_states callback (_take_odom): no wake of its own
            self._odom_node = unspun_node(self, "odom")
            self._odom_sub = unspun_subscription(self._odom_node, Odometry,
                                                 self.resolve_topic_name("base/odom"), QOS)
            self._odom_wait = MessageWait(self._odom_sub, self.context)
            self._odom_wire = OdometryWire()
        self.actuated = list(self.model.actuated_joints)
        self._checked = False
        self._matched = False
        self._last_stamp = None
        self._last_command = None
        # watchdog on the state stream (wall time)
        self.state_timeout = float(self.cfg.values["state_timeout"])
        self.pub_cmd = self.create_publisher(JointState, "effort_command", QOS)
        self.pub_info = (self.create_publisher(JointState, "~/internals", QOS)
                         if self.cfg.values["publish_internals"] else None)
        self._internals_every = int(self.cfg.values["internals_every"])
        # the loop's two critical messages go as bytes (nodes/wire.py): the same
        # JointStates on the wire, a fraction of rclpy's conversion cost
        self._state_wire = JointStateWire(self.joint_names)
        # header.frame_id names the sender: the plant applies only its expected controller's
        self._command_wire = JointStateWire(self.actuated, self.get_fully_qualified_name())
        self._info_wires: dict[tuple[str, ...], JointStateWire] = {}  # per set of names
        self._r2c = None
        if self.cfg.values["command_interface"] == "ros2_control":  # ros2_control_io
            self.destroy_publisher(self.pub_cmd)
            self._r2c = ControllerIO(self)
            self.pub_cmd = self._r2c.pub
            self._entities = [p for p in (self.pub_cmd, self.pub_info) if p is not None]
            self._entities.append(self._r2c.sub)
        else:
            self._entities = [p for p in (self.pub_cmd, self.pub_info) if p is not None]
            self._js_sub = self.create_subscription(
                JointState, "joint_states", self._on_state_bytes, QOS, raw=True)
            self._entities.append(self._js_sub)
        self._send_cmd = (bytes_publisher(self.pub_cmd) if self._r2c is None  # CDR bytes:
                          else self.pub_cmd.publish)  # the loop's critical message
        if self.state_timeout > 0:
            self._entities.append(self.create_timer(
                min(0.1, self.state_timeout / 4), self._watchdog,
                clock=Clock(clock_type=ClockType.STEADY_TIME)))
        self.configure_extra()
        self.get_logger().info(f"{law}: model {model_name}, actuated {self.actuated}"
                               + (f", state_timeout {self.state_timeout:g} s"
                                  if self.state_timeout > 0 else "")
                               + (f", {self.priority['detail']}"
                                  if self.priority["applied"] else ""))

    def configure_extra(self) -> None:
        """What a subclass adds at configure (topics of its own into ``self._entities``)."""

    def reference(self, t: float):
        """The setpoint at ``t`` (None for laws with a fixed target)."""
        return None

    # ------------------------------------------------------------------ helpers
    def _warn(self, kind: str, text: str) -> None:
        self.bad_inputs += 1
        now = time.monotonic()
        if now - self._warned.get(kind, -math.inf) >= WARN_PERIOD:
            self._warned[kind] = now
            self.get_logger().warning(text)

    def _stop(self, code: int, text: str) -> None:
        self.get_logger().error(text)
        if not self.done.done():
            self.done.set_result(code)

    def _check_names(self, names) -> None:
        if list(names) != self.joint_names:
            err = ProtocolError(
                f"joint names disagree: the plant publishes {list(names)}, this controller's "
                f"model has {self.joint_names}; give both the same model parameters")
            self._stop(1, str(err))
            raise err
        self._checked = True

    def _watchdog(self) -> None:
        if self.done.done() or self._last_state_wall is None or not self.active:
            return  # no state yet: waiting for the plant is not a stale state
        quiet = time.monotonic() - self._last_state_wall
        if quiet > self.state_timeout and not self.stale:
            self.stale = True
            self.stale_events += 1
            self._stale_since = self._last_state_wall
            self.get_logger().warning(
                f"no joint_states for {quiet:.3f} s (> state_timeout = "
                f"{self.state_timeout:g} s): stopped commanding until the plant publishes again")

    # ------------------------------------------------------------------ state in
    def _outputs_matched(self) -> bool:
        """Whether every expected reader of our outputs is matched (writer side), so the
        first command is not lost to a recorder that is still matching."""
        if self._matched:
            return True
        need = self.cfg.values["start.min_subscribers"]
        ok = self.pub_cmd.get_subscription_count() >= need and (
            self.pub_info is None or self.pub_info.get_subscription_count() >= need - 1)
        self._matched = ok
        return ok

    def _on_state_bytes(self, data: bytes) -> None:
        if not self.active:
            return  # inactive (lifecycle): states are not answered
        if self._pairer is None:
            data = self._newest_state(data)
        try:
            msg = self._state_wire.decode(data)
        except WireError as err:
            self._warn("bad_state", f"joint_states not answered: {err}")
            return
        if self._pairer is not None:  # a free flyer: wait for base/odom of the same stamp
            pair = self._pairer.add_a(msg.sec * 1_000_000_000 + msg.nanosec, msg)
            if pair is None:
                pair = self._take_odom()
            if pair is not None:
                self._on_state(*pair)
            return
        self._on_state(msg)

    def _newest_state(self, data: bytes) -> bytes:
        """The newest of the joint_states waiting: this one and any already received behind
        it (taken now; the executor then finds none). A backlog (the states a plant's
        writer queued through a cut of the link, delivered at once when it returns) is
        answered at its newest state, the others counted in ``skipped_states``: answers to
        them would be stale when they arrived (measured: fresh commands 1.35 s after a 2 s
        cut under load, answering the backlog one by one). In lockstep nothing but the
        state's own re-publication can wait behind it. A free flyer's states are paired
        with base/odom by stamp and answered one by one."""
        if self._js_sub is None:
            return data
        behind = take_waiting(self._js_sub)
        if behind:
            self.skipped_states += len(behind)
            data = behind[-1][0]
        return data

    def _take_odom(self):
        """The base/odom received since the last state, taken now (the plant sends it just
        before joint_states), and, while the newest joint_states still has no partner, what
        comes within ``ODOM_WAIT``: the newest pair (an older state's when the newest one's
        base/odom did not come in time), or None."""
        pair = None
        deadline = time.monotonic() + ODOM_WAIT
        while True:
            for data, _info in take_waiting(self._odom_sub):
                pair = self._odom_pair(data) or pair
            if not self._pairer.waiting_a():
                return pair
            left = deadline - time.monotonic()
            if left <= 0 or not self._odom_wait.wait(left):
                return pair

    def _odom_pair(self, data: bytes):
        """base/odom of a free flyer, as CDR bytes (nodes/wire.py; rclpy's Odometry costs
        ~50 us more): the base pose (world) and twist (base frame, as ``split_state`` gives
        them), paired with joint_states by stamp: the pair, or None."""
        try:
            sec, nanosec, pose, twist = self._odom_wire.decode(data)
        except WireError as err:
            self._warn("bad_state", f"base/odom not used: {err}")
            return None
        return self._pairer.add_b(sec * 1_000_000_000 + nanosec, (pose, twist))

    def _on_state(self, msg: JointStateData, base=None) -> None:
        if self.done.done() or not self.active:
            return
        now = time.monotonic()
        self._last_state_wall = now
        self.states += 1
        if self.stale:
            self.stale = False
            self.get_logger().info(f"joint_states again after {now - self._stale_since:.3f} s: "
                                   "commanding again")
        if not self._checked:
            try:
                self._check_names(msg.name)
            except ProtocolError:
                return
        if not self._outputs_matched():
            return  # the plant re-publishes the state until we answer
        key = (msg.sec, msg.nanosec)
        if key == self._last_stamp and self._last_command is not None:
            self.pub_cmd.publish(self._last_command)  # a re-published state: same answer
            return
        t = msg.sec + msg.nanosec * 1e-9
        self._last_t, self._last_t_ns = t, msg.sec * 1_000_000_000 + msg.nanosec
        pos, vel = msg.position, msg.velocity
        n = len(self.joint_names)
        isfinite = math.isfinite
        if len(pos) != n or len(vel) != n \
                or not (all(map(isfinite, pos)) and all(map(isfinite, vel))) \
                or (base is not None and not all(map(isfinite, base[0] + base[1]))):
            self._warn("bad_state", f"joint_states at t = {t:.6g} s with {len(pos)} positions "
                       f"and {len(vel)} velocities, not all finite or not one per joint: "
                       "not answered")
            return
        if base is None:
            q = np.asarray(pos, dtype=float)
            v = np.asarray(vel, dtype=float)
        else:  # a free flyer: the base from base/odom of the same stamp
            q, v = self.model.join_state(pos, vel, base[0], base[1])
        ref = self.reference(t)
        if ref is None and self.needs_reference:
            return  # no trajectory yet: nothing to track
        try:
            tau, info = self.law(t, q, v, ref)
        except Exception as err:  # noqa: BLE001 - EventsExecutor would swallow it
            self.get_logger().error(traceback.format_exc().rstrip())
            self._stop(1, f"the control law failed at t = {t:.6g} s: {err!r}")
            return
        effort = (tau.tolist() if type(tau) is np.ndarray and tau.dtype == float  # the usual
                  and tau.ndim == 1 else np.asarray(tau, dtype=float).reshape(-1).tolist())
        if len(effort) != len(self.actuated) or not all(map(isfinite, effort)):
            self._warn("bad_effort", f"the law gave efforts {effort} at t = {t:.6g} s "
                       f"(expected {len(self.actuated)} finite values): not sent")
            return
        cmd = (self._command_wire.encode(msg.sec, msg.nanosec, (), (), effort)
               if self._r2c is None else self._r2c.encode(effort))
        self._send_cmd(cmd)
        self.commands += 1
        self._last_effort = effort
        self._last_stamp, self._last_command = key, cmd
        if self.pub_info is not None and (self.commands - 1) % self._internals_every == 0:
            names = tuple(info)
            wire = self._info_wires.get(names)
            if wire is None:
                wire = self._info_wires[names] = JointStateWire(names)
            self.pub_info.publish(wire.encode(msg.sec, msg.nanosec,
                                              [float(x) for x in info.values()]))
