"""The plant's start: what it waits for before the first state (a controller, the recorder
with every topic subscribed, the controllers of a switch configured, a split run's watcher,
with ``start.wait_for_active`` the expected controller active),
said while it waits and named when ``startup_timeout`` ends the wait.

:class:`StartupWait` is a part of :class:`~space_docking.nodes.plant_simulator.PlantSimulator`
(a mixin): it uses the node's ``cfg``, ``switches``, ``r2c``, ``pub_state``, ``_outputs``,
``_recorder_ready``, ``_watcher_ready``, ``_t_start``, ``_last_waiting``,
``_waiting_logged``, ``_expected``, ``_start``, ``_fail`` and ``_rejections_text``.
"""
from __future__ import annotations

import time

from lifecycle_msgs.srv import GetState
from std_msgs.msg import Bool

from space_docking.errors import ProtocolError
from space_docking.nodes.ros2_control_io import commands_topic

STATE_RETRY = 0.5  # [s] wall time before an unanswered get_state is asked again
WAIT_LOG_PERIOD = 5.0  # [s] between two 'waiting to start' lines (1 s when what is missing
# changes; none in the first second, when discovery is still under way)


class StartupWait:
    """The plant's wait for its peers before the first state (module docstring)."""

    def _on_ready(self, msg: Bool) -> None:
        self._recorder_ready = self._recorder_ready or bool(msg.data)

    def _on_watcher_ready(self, msg: Bool) -> None:
        self._watcher_ready = self._watcher_ready or bool(msg.data)

    def _waiting_for(self) -> list[str]:
        """What the start still waits for, one phrase each (empty: it can start)."""
        missing = []
        # first: the later controllers configured (their topics are what a recorder waits for)
        if not self.switches.ready_to_start():
            missing.append("the controllers of switch.* to be configured (inactive)")
        if not self._recorder_ready:
            missing.append("bag_recorder/ready (start.wait_for_recorder is true)")
        cmd_topic = "effort_command" if self.r2c is None else commands_topic(self.cfg.values)
        if self.count_publishers(self.resolve_topic_name(cmd_topic)) < 1:
            missing.append(f"a controller (no publisher of {cmd_topic})")
        if not self._controller_active():
            missing.append(f"{self._expected} to be active (start.wait_for_active; its "
                           f"lifecycle state: {self._active_label or 'no answer yet'})")
        if not self._watcher_ready:  # a launch on another host must see the report
            missing.append("run_watcher/ready (start.wait_for_watcher: the other host's "
                           "launch)")
        state_pub = self.pub_state if self.r2c is None else self.r2c.pub  # the controller's
        n_state = state_pub.get_subscription_count()
        if not self.cfg.values["start.wait_for_recorder"]:
            if n_state < 1:
                missing.append(f"a subscriber of {state_pub.topic_name}")
            return missing
        # The recorder subscribes to every topic; the controller to joint_states as well.
        need = 2 if self.r2c is None else 1
        if n_state < need:
            missing.append(f"{need} subscribers of {state_pub.topic_name} (controller and "
                           f"recorder; {n_state} now)")
        silent = [p.topic_name for p in self._outputs() if p is not state_pub
                  and p.get_subscription_count() < 1]
        if silent:
            missing.append("a subscriber of " + ", ".join(silent) + " (start.wait_for_recorder:"
                           " the recorder must record every topic the plant publishes)")
        return missing

    def _controller_active(self) -> bool:
        """start.wait_for_active: whether expected_controller's get_state said 'active' (asks
        again, asynchronously, each time the previous answer came, or after
        :data:`STATE_RETRY` without one: a server that answers before it has discovered the
        client's reply reader drops the answer, as seen over a slow link; polled by
        housekeeping)."""
        if getattr(self, "_active_seen", False) or not self.cfg.values["start.wait_for_active"] \
                or not self._expected:
            return True
        if not hasattr(self, "_active_client"):
            self._active_client = self.create_client(GetState, f"{self._expected}/get_state")
            self._active_future = None
            self._active_label = ""
        fut = self._active_future
        now = time.monotonic()
        if fut is not None and not fut.done() and now - self._active_asked > STATE_RETRY:
            self._active_client.remove_pending_request(fut)  # lost: ask again
            self._active_future = fut = None
        if fut is not None and fut.done():
            res = fut.result()
            self._active_label = res.current_state.label if res is not None else ""
            self._active_future = fut = None
            if self._active_label == "active":
                self._active_seen = True
                self.destroy_client(self._active_client)
                return True
        if fut is None and self._active_client.service_is_ready():
            self._active_future = self._active_client.call_async(GetState.Request())
            self._active_asked = now
        return False

    def _can_start(self) -> bool:
        return not self._waiting_for()

    def _startup_housekeeping(self, now: float) -> None:
        """Before the start, every housekeeping period: start, say what is missing, or give
        up after ``startup_timeout`` naming what was still missing."""
        missing = self._waiting_for()
        limit = self.cfg.values["startup_timeout"]
        if not missing:
            self._start()
        elif now - self._t_start > limit:
            recorder = any("recorder" in m for m in missing)
            controller = any(m.startswith("a controller") for m in missing)
            inactive = any("to be active" in m for m in missing)
            hint = ("is bag_recorder running, in this namespace, recording every topic "
                    "of the plant?" if recorder else
                    f"is a lifecycle manager (space-docking launch, ros2 launch, "
                    f"space-docking lifecycle) activating {self._expected}?" if inactive else
                    f"is a controller running in namespace '{self.get_namespace()}' with "
                    "matching joint names?" if controller else
                    "is every node of the run started, in this namespace and domain?")
            self._fail(ProtocolError(
                f"the run did not start within startup_timeout = {limit:g} s: still "
                f"waiting for {'; '.join(missing)}; {hint}" + self._rejections_text()))
        elif now - self._t_start > 1.0 and (
                now - self._waiting_logged > WAIT_LOG_PERIOD
                or (missing != self._last_waiting and now - self._waiting_logged > 1.0)):
            self._last_waiting, self._waiting_logged = missing, now
            self.get_logger().info(f"waiting to start ({now - self._t_start:.0f} s of "
                                   f"startup_timeout = {limit:g} s): for "
                                   + "; ".join(missing))
