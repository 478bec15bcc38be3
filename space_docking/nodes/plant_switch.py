"""Controller switches within one run, driven by the plant (as ros2_control's switch).

The scenario says ``switch: {at: [95.0], deactivate: [apm_control2], activate:
[joint_hold]}``; launch passes it to the plant as ``switch.*`` and starts the controllers to
be activated with ``autostart: false``. Before the first state, the plant configures them
(``change_state`` configure: they go to ``inactive``), so their parameter checks happen
before the run starts.

Lockstep: the plant integrates to the switch step ``k`` and holds the state of ``t_k``
back; it asks the old controller to deactivate, then, confirmed, the new one to activate;
once both are confirmed it publishes the state at ``t_k``, which only the new controller
answers. So every step is answered once, by one controller, and two runs give the same bag.

Real time: the ticks go on; at ``t_k`` the plant sends both requests (deactivate first) and
measures the gap: the wall time until both are confirmed, and the periods from ``t_k`` to
the first applied command that answers a state at or after ``t_k`` (until then the old
controller's last command is held, or zero effort once it is stale). Both go into the run
report's ``switches``.

The service calls are asynchronous (the plant's executor answers them); their futures are
polled by the plant's housekeeping timer, so nothing blocks inside a callback.
"""
from __future__ import annotations

import time
from typing import Any

from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState

from space_docking.errors import ProtocolError
from space_docking.sim.config import switch_schedule


class _Switch:
    def __init__(self, k: int, off: str, on: str):
        self.k, self.off, self.on = k, off, on
        self.phase = "pending"  # pending -> deactivating -> activating -> done
        self.future = None
        self.t_request = 0.0
        self.confirmed_after: float | None = None  # [s] wall, request -> both confirmed
        self.first_command_k: int | None = None


class ControllerSwitches:
    """The switch schedule of a plant node (``plant.cfg``, ``plant.get_namespace()``)."""

    def __init__(self, plant):
        self.plant = plant
        cfg = plant.cfg
        self.items = [_Switch(k, a, b) for k, a, b in
                      switch_schedule(cfg.values, cfg.dt, cfg.steps)]
        self.timeout = float(cfg.values.get("switch.timeout", 10.0))
        self._clients: dict[str, Any] = {}
        self._configured: dict[str, Any] = {}  # node -> future of its configure (or True)
        self._next = 0
        self.holding = False

    def _client(self, node: str, kind=ChangeState, suffix="change_state"):
        key = (node, suffix)
        if key not in self._clients:
            ns = self.plant.get_namespace().rstrip("/")
            self._clients[key] = self.plant.create_client(kind, f"{ns}/{node}/{suffix}")
        return self._clients[key]

    def _request(self, node: str, transition: int):
        cl = self._client(node)
        if not cl.service_is_ready():
            return None
        req = ChangeState.Request()
        req.transition.id = transition
        return cl.call_async(req)

    # ------------------------------------------------------------------ before the run
    def ready_to_start(self) -> bool:
        """Configure every controller to be activated later; True once all are inactive."""
        if not self.items:
            return True
        ok = True
        for node in dict.fromkeys(s.on for s in self.items):
            fut = self._configured.get(node)
            if fut is True:
                continue
            if fut is None:
                self._configured[node] = self._request(node, Transition.TRANSITION_CONFIGURE)
                ok = False
            elif fut.done():
                res = fut.result()
                if res is not None and res.success:
                    self._configured[node] = True
                    self.plant.get_logger().info(f"switch: {node} configured (inactive)")
                else:
                    raise ProtocolError(f"switch: {node} refused to configure (is it a "
                                        "controller started with autostart false? its log "
                                        "says why)")
            else:
                ok = False
        return ok

    # ------------------------------------------------------------------ lockstep
    def hold(self, k: int) -> bool:
        """Lockstep: whether the state of step ``k`` must wait for a switch (it starts it)."""
        if self.plant.realtime:
            self.on_tick(k)
            return False
        if self._next >= len(self.items):
            return False
        sw = self.items[self._next]
        if k != sw.k or sw.phase == "done":
            return False
        if sw.phase == "pending":
            self._start(sw)
        self.holding = True
        return True

    def _start(self, sw: _Switch) -> None:
        sw.t_request = time.monotonic()
        sw.phase = "deactivating"
        sw.future = self._request(sw.off, Transition.TRANSITION_DEACTIVATE)
        self.plant.get_logger().info(f"switch at t = {sw.k * self.plant.cfg.dt:g} s: "
                                     f"{sw.off} -> {sw.on}")

    def poll(self, now: float) -> None:
        """Housekeeping: move the current switch on as its requests are answered."""
        if self._next >= len(self.items):
            return
        sw = self.items[self._next]
        if sw.phase in ("pending", "done"):
            return
        if now - sw.t_request > self.timeout:
            raise ProtocolError(f"switch at t = {sw.k * self.plant.cfg.dt:g} s ({sw.off} -> "
                                f"{sw.on}) not confirmed within switch.timeout = "
                                f"{self.timeout:g} s ({sw.phase})")
        if sw.future is None:  # the service was not ready yet: ask again
            node = sw.off if sw.phase == "deactivating" else sw.on
            tr = (Transition.TRANSITION_DEACTIVATE if sw.phase == "deactivating"
                  else Transition.TRANSITION_ACTIVATE)
            sw.future = self._request(node, tr)
            return
        if not sw.future.done():
            return
        res = sw.future.result()
        if res is None or not res.success:
            node = sw.off if sw.phase == "deactivating" else sw.on
            raise ProtocolError(f"switch at t = {sw.k * self.plant.cfg.dt:g} s: {node} "
                                f"refused to {sw.phase[:-3]}e")
        if sw.phase == "deactivating":
            sw.phase = "activating"
            self.plant.expect_controller(sw.on)  # from now on its commands are the ones applied
            sw.future = self._request(sw.on, Transition.TRANSITION_ACTIVATE)
            return
        sw.phase = "done"
        sw.confirmed_after = now - sw.t_request
        self._next += 1
        self.plant.get_logger().info(f"switch confirmed after {sw.confirmed_after * 1e3:.1f} "
                                     f"ms: {sw.on} active")
        if self.holding:
            self.holding = False
            self.plant._wait_since = time.monotonic()
            self.plant._emit()  # the held state, for the new controller

    # ------------------------------------------------------------------ real time
    def on_tick(self, k: int) -> None:
        """Real time: start the switch due at step ``k`` (the ticks go on)."""
        if not self.plant.realtime or self._next >= len(self.items):
            return
        sw = self.items[self._next]
        if sw.phase == "pending" and k >= sw.k:
            self._start(sw)

    def on_command(self, k_cmd: int) -> None:
        """Real time: an applied command answering the state of step ``k_cmd``."""
        for sw in self.items:
            if sw.first_command_k is None and k_cmd >= sw.k and sw.phase == "done":
                sw.first_command_k = self.plant.k

    def controllers(self) -> set[str]:
        """Every controller the schedule hands the plant to (names relative to its namespace)."""
        return {sw.on for sw in self.items}

    def report(self) -> list[dict[str, Any]]:
        dt = self.plant.cfg.dt
        return [{"at": sw.k * dt, "deactivate": sw.off, "activate": sw.on,
                 "confirmed": sw.phase == "done",
                 "confirmed_after_s": sw.confirmed_after,
                 "gap_periods": (None if sw.first_command_k is None
                                 else sw.first_command_k - sw.k)} for sw in self.items]


__all__ = ["ControllerSwitches"]
