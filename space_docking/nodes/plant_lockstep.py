"""``mode: lockstep`` of the plant, besides the step itself: the command timeout and
re-publishing while it waits for the answer, and pacing to the bag recorder
(``pacing.max_recorder_lead``: the plant holds a new state while the recorder's
``bag_recorder/progress`` says it is too far behind).

:class:`LockstepPacing` is a part of :class:`~space_docking.nodes.plant_simulator.PlantSimulator`
(a mixin): it uses the node's ``cfg``, ``k``, ``t_ns``, ``counts``, ``realtime``,
``pacing``, ``_max_lead``, ``_recorder_k``, ``_paused_since``, ``_wait_since``,
``_last_publish``, ``_fail``, ``_emit``, ``_publish_state`` and ``_rejections_text``.
"""
from __future__ import annotations

import time

from rosgraph_msgs.msg import Clock

from space_docking.errors import ProtocolError

NS = 1_000_000_000


class LockstepPacing:
    """Lockstep housekeeping and recorder pacing of the plant node (module docstring)."""

    def _lockstep_housekeeping(self, now: float) -> None:
        """Lockstep, every housekeeping period: the recorder's pacing timeout, the
        command timeout, re-publishing the state while waiting."""
        if self._paused_since is not None:
            limit = self.cfg.values["pacing.timeout"]
            if now - self._paused_since > limit:
                self._fail(ProtocolError(
                    f"the recorder fell behind: bag_recorder/progress says the state of "
                    f"t = {self._recorder_k * self.cfg.dt:.6g} s is written, the plant holds "
                    f"t = {self.t_ns * 1e-9:.6g} s (pacing.max_recorder_lead = "
                    f"{self._max_lead} steps) and it did not catch up within "
                    f"pacing.timeout = {limit:g} s: is bag_recorder running?"))
            return
        waiting_first = self.k == 0 and self.counts["accepted"] == 0
        name = "startup_timeout" if waiting_first else "command_timeout"
        limit = self.cfg.values[name]
        if now - self._wait_since > limit:
            self._fail(ProtocolError(
                f"no effort_command answered the state at t = {self.t_ns * 1e-9:.6g} s within "
                f"{name} = {limit:g} s (step {self.k} of {self.cfg.steps}): the controller "
                "stopped or is too slow" + self._rejections_text()))
        elif now - self._last_publish > self.cfg.values["republish_period"]:
            self._publish_state()  # duplicates are harmless: answers match by stamp

    def _recorder_behind(self) -> bool:
        """Lockstep with ``pacing.max_recorder_lead``: is the new state too far ahead of
        what the recorder has written? Then it waits (``_paused_since``)."""
        lead = self._max_lead
        if lead <= 0 or self.realtime or self.k - self._recorder_k <= lead:
            return False
        if self._paused_since is None:
            self._paused_since = time.monotonic()
            self.pacing["pauses"] += 1
        return True

    def _on_recorder_progress(self, msg: Clock) -> None:
        c = msg.clock
        self._recorder_k = max(self._recorder_k, (c.sec * NS + c.nanosec) // self.cfg.dt_ns)
        if self._paused_since is not None and not self._recorder_behind():
            self.pacing["paused_s"] += time.monotonic() - self._paused_since
            self._paused_since = None
            self._wait_since = time.monotonic()
            self._emit()
