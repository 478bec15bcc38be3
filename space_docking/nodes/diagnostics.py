"""Node health on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), 1 Hz of wall time.

Every node of the stack publishes one ``DiagnosticStatus`` per second (a steady wall-clock
timer, so a lockstep run faster or slower than real time still reports once a second):

- ``name``: ``<node>: <task>`` (``plant_simulator: simulation``, ``apm_control2: control``,
  ``bag_recorder: recording``); ``hardware_id``: the plant's namespace (``space_robot``).
- ``level``: ``OK``; ``WARN`` when, since the last status, something was rejected, missed
  or dropped (the counts stay in ``values`` as totals); ``ERROR`` when the run ended with an
  error (the plant's last status, sent before its report); ``STALE`` when the node's input
  stopped (the plant waits for commands, the controller for states).
- ``values``: the numbers, as key/value strings (``missed_periods``, ``rejected.unknown_joint``...).

The header stamp is the sim time the node last saw (the plant's ``t``, the controller's last
state, the recorder's last ``joint_states``), so ``space-docking report`` can say when a
warning happened in the run's own time. The decisions (which level, which message) are
plain functions of the counts (:func:`level_of`), tested without ROS.
"""
from __future__ import annotations

import time
from typing import Any, Callable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy

OK, WARN, ERROR, STALE = 0, 1, 2, 3
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}
TOPIC = "/diagnostics"
QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
PERIOD = 1.0  # [s] wall time between two statuses
STALE_AFTER = 1.0  # [s] wall time without input before a started node says STALE
NS = 1_000_000_000

Status = tuple[int, str, dict[str, Any]]
"""(level, message, values) of one status."""


def grown(now: Mapping[str, float], before: Mapping[str, float]) -> dict[str, float]:
    """The counters of ``now`` that grew since ``before``, with their increase."""
    return {k: v - before.get(k, 0) for k, v in now.items() if v > before.get(k, 0)}


def level_of(*, error: str | None = None, stale: str | None = None,
             grew: Mapping[str, float] | None = None, ok: str = "ok") -> tuple[int, str]:
    """Level and message: ERROR over STALE over WARN (counters that grew) over OK."""
    if error:
        return ERROR, error
    if stale:
        return STALE, stale
    if grew:
        return WARN, ", ".join(f"{k} +{v:g}" for k, v in sorted(grew.items()))
    return OK, ok


def _text(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


class NodeDiagnostics:
    """Publishes ``collect()``'s status for ``node`` once per ``period`` of wall time.

    ``collect() -> (level, message, values)``; ``stamp_ns() -> int`` the sim time to stamp
    it with. :meth:`publish` sends a status at once (the plant's last one).
    """

    def __init__(self, node, task: str, hardware_id: str, collect: Callable[[], Status],
                 stamp_ns: Callable[[], int] = lambda: 0, period: float = PERIOD):
        self.node = node
        self.name = f"{node.get_name()}: {task}"
        self.hardware_id = hardware_id
        self.collect = collect
        self.stamp_ns = stamp_ns
        self.sent = 0
        self.last_level: int | None = None
        self.publisher = node.create_publisher(DiagnosticArray, TOPIC, QOS)
        self.timer = node.create_timer(period, self._on_timer,
                                       clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_timer(self) -> None:
        try:
            level, message, values = self.collect()
        except Exception as err:  # noqa: BLE001 - a status must never take the node down
            level, message, values = ERROR, f"diagnostics failed: {err!r}", {}
        self.publish(level, message, values)

    def publish(self, level: int, message: str, values: Mapping[str, Any]) -> None:
        t = int(self.stamp_ns())
        arr = DiagnosticArray()
        arr.header.stamp.sec, arr.header.stamp.nanosec = divmod(max(t, 0), NS)
        st = DiagnosticStatus(level=bytes([level]), name=self.name, message=message,
                              hardware_id=self.hardware_id)
        st.values = [KeyValue(key=str(k), value=_text(v)) for k, v in values.items()]
        arr.status = [st]
        self.publisher.publish(arr)
        self.sent += 1
        self.last_level = level

    def stop(self) -> None:
        self.timer.cancel()


def hardware_id_of(node) -> str:
    return node.get_namespace().strip("/") or "world"


# ---------------------------------------------------------------------------- the plant
def plant_diagnostics(plant) -> NodeDiagnostics:
    """The plant's status: mode, time, real-time figures, commands rejected by kind."""
    seen: dict[str, float] = {}

    def collect() -> Status:
        rt = plant.rt
        counters = {f"rejected.{k}": n for k, n in plant.rejected.items() if n}
        counters["missed_periods"] = rt["missed_periods"]
        counters["zero_effort_periods"] = (rt["zero_effort_stale"]
                                           + (rt["zero_effort_no_command"]
                                              if plant._held is not None else 0))
        grew = grown(counters, seen)
        seen.update(counters)
        now = time.monotonic()
        wall = now - plant._t_run if plant._started else 0.0
        values: dict[str, Any] = {
            "mode": plant.mode, "t": plant.t_ns * 1e-9, "steps": plant.k,
            "steps_planned": plant.cfg.steps, "outcome": plant.outcome,
            "commands_received": plant.counts["received"],
            "commands_accepted": plant.counts["accepted"],
            "commands_clamped": plant.counts["clamped"],
            "commands_rejected": sum(plant.rejected.values()),
            "commands_ignored": sum(plant.ignored.values()),
            "real_time_factor": (plant.t_ns * 1e-9 / wall) if wall > 0 else 0.0,
            **counters,
        }
        for lag, n in sorted(rt["lag"].items()):
            values[f"command_lag.{lag}"] = n
        stale = None
        if plant._started and not plant.done.done():
            if plant.realtime and plant._stale:
                stale = f"effort_command stale for {now - plant._stale_since:.1f} s: zero effort"
            elif not plant.realtime and now - plant._wait_since > STALE_AFTER:
                stale = (f"waiting {now - plant._wait_since:.1f} s for the effort_command "
                         f"of t = {plant.t_ns * 1e-9:.6g} s")
        state = "running" if plant._started else "waiting to start"
        level, message = level_of(stale=stale, grew=grew, ok=f"{plant.mode}, {state}")
        return level, message, values

    return NodeDiagnostics(plant, "simulation", hardware_id_of(plant), collect,
                           lambda: plant.t_ns)


def plant_final_status(plant, diag: NodeDiagnostics) -> None:
    """The plant's last status, sent as the run ends: ERROR with the cause on an error."""
    _, _, values = diag.collect()
    diag.stop()
    if plant.outcome == "error":
        level, message = ERROR, plant.error or "run error"
    elif plant.outcome == "complete":
        level, message = OK, "run complete"
    else:
        level, message = WARN, plant.error or plant.outcome
    diag.publish(level, message, values)


# ---------------------------------------------------------------------------- controllers
def controller_diagnostics(ctrl) -> NodeDiagnostics:
    """A controller's status: its state, the age of the last state, saturation."""
    seen: dict[str, float] = {}

    def collect() -> Status:
        limits = getattr(ctrl.model, "effort_limits", None)
        now = time.monotonic()
        age = None if ctrl._last_state_wall is None else now - ctrl._last_state_wall
        saturated = False
        if limits is not None and ctrl._last_effort is not None and ctrl.active:
            saturated = any(abs(e) >= lim for e, lim in zip(ctrl._last_effort, limits)
                            if lim == lim and lim != float("inf"))
        state = getattr(ctrl, "lifecycle_state", lambda: "active")()
        values = {"state": state, "states_received": ctrl.states + ctrl.skipped_states,
                  "commands_sent": ctrl.commands, "stale_events": ctrl.stale_events,
                  "states_skipped": ctrl.skipped_states,
                  "last_state_age": -1.0 if age is None else age,
                  "last_state_t": ctrl._last_t, "saturation_active": saturated}
        counters = {"stale_events": ctrl.stale_events, "bad_inputs": ctrl.bad_inputs}
        grew = grown(counters, seen)
        seen.update(counters)
        stale = None
        if ctrl.stale or (age is not None and age > max(STALE_AFTER, ctrl.state_timeout)
                          and state == "active"):
            stale = f"no joint_states for {age:.1f} s"
        level, message = level_of(stale=stale, grew=grew,
                                  ok=f"{state}" + ("" if age is not None else ", no state yet"))
        return level, message, values

    return NodeDiagnostics(ctrl, "control", hardware_id_of(ctrl), collect,
                           lambda: ctrl._last_t_ns)


# ---------------------------------------------------------------------------- the recorder
def recorder_diagnostics(rec) -> NodeDiagnostics:
    """The recorder's status: messages written, how far behind, states dropped."""
    seen: dict[str, float] = {}

    def collect() -> Status:
        counters = {"dropped_states": rec.dropped_states}
        grew = grown(counters, seen)
        seen.update(counters)
        values = {"messages_written": rec.received, "states_written": rec._states_written,
                  "behind_by": rec.behind_by, "dropped_states": rec.dropped_states,
                  "topics_waiting": len(rec.pending)}
        for topic, n in rec.counts.items():
            values[f"written.{topic}"] = n
        level, message = level_of(grew=grew, ok=f"recording, {rec.received} messages")
        return level, message, values

    return NodeDiagnostics(rec, "recording", hardware_id_of(rec), collect,
                           lambda: rec.last_state_ns)


# ---------------------------------------------------------------------------- trajectory
def trajectory_diagnostics(node) -> NodeDiagnostics:
    """``ik_trajectory``'s status: the trajectories published, the current one's span."""
    def collect() -> Status:
        table = node.table
        values = {"trajectories_published": node.revision, "points": len(table),
                  "start_time": float(table.start_time), "end_time": float(table.end_time),
                  "type": node.values.get("trajectory.type", "")}
        return OK, f"trajectory {node.revision} published", values

    return NodeDiagnostics(node, "trajectory", hardware_id_of(node), collect)


class StampGaps:
    """Counts states missing from a stream of stamps: a step of the run is the smallest
    increase seen; an increase of n steps means n - 1 states dropped. Re-published and
    out-of-order stamps (not larger than the latest) count nothing."""

    def __init__(self) -> None:
        self.last: int | None = None
        self.step: int | None = None
        self.increases: dict[int, int] = {}  # increase [ns] -> how often (a few distinct)
        self.dropped = 0

    def add(self, t_ns: int) -> None:
        if self.last is None:
            self.last = t_ns
            return
        if t_ns <= self.last:
            return
        inc, self.last = t_ns - self.last, t_ns
        if self.step is None or inc < self.step:
            self.step = inc
        self.increases[inc] = self.increases.get(inc, 0) + 1
        if len(self.increases) > 1000:  # stamps off any grid: no step to count gaps in
            self.increases = {self.step: 1}
        self.dropped = sum(n * max(0, round(g / self.step) - 1)
                           for g, n in self.increases.items())


__all__ = ["NodeDiagnostics", "plant_diagnostics", "plant_final_status",
           "controller_diagnostics", "recorder_diagnostics", "trajectory_diagnostics", "StampGaps", "level_of", "grown",
           "OK", "WARN", "ERROR", "STALE", "LEVEL_NAMES", "TOPIC"]
