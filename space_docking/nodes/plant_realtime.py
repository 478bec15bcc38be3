"""``mode: realtime`` of the plant: one wall-clock period per tick with the held command
(zero-order hold), stale commands replaced by zero effort, the periods' statistics.

Each tick first takes the commands that came since the last one (their subscription is
on a node no executor spins, so a command wakes nobody; the latest valid one is held),
then integrates. The clock starts with the controller, as in lockstep: until the first
valid command the plant holds t = 0 and re-publishes the initial state every
``republish_period`` (a tracking controller commands only once its trajectory has come; a
clock started without it let the six-joint arm fall under zero effort for up to 0.4 s and
once diverge), and ends the run after ``startup_timeout`` without one. The report's
``start_wait_s`` says how long it waited; periods, jitter and the real-time factor count
from the first command.

:class:`RealtimeTicking` is a part of :class:`~space_docking.nodes.plant_simulator.PlantSimulator`
(a mixin): it uses the node's ``cfg``, ``k``, ``actuated``, ``rt``, ``_held``, ``_stale``,
``_stale_since``, ``_intervals``, ``_work``, ``_last_tick``, ``_t_run``, ``_stop_reason``,
``_warn``, ``_advance``, ``_interrupt``, ``_rejections_text``, ``_command_sub`` and
``_on_command_bytes``.

Run as a process (``spin_node``), the periods come from the node's own loop,
:meth:`RealtimeTicking.spin_loop`, as a ros2_control update loop's do: it sleeps to each
period's start on the wall clock's grid and runs the tick; the executor gets one turn
every :data:`HOUSEKEEPING_EVERY` seconds for everything else (start-up, the stop timer,
diagnostics, parameter services), and waits for it through the idle part of a long
period. An EventsExecutor timer at 1 kHz cost 122-172 us of CPU a period on this 2-vCPU
VM with nothing in its callback, the sleep 42-70 us (docs/six-joint-arm.md, "The plant's
own loop"). A plant that someone else's executor spins (the in-process tests) ticks on an
executor timer instead, with the same grid and the same tick.

The young generations of Python's collector are collected by the loop too, every
:data:`COLLECT_EVERY` seconds in a period with :data:`COLLECT_ROOM` left after its tick,
and the automatic collector, which runs wherever an allocation crosses its threshold, is
made ten times rarer meanwhile, so that it seldom runs inside a tick: in a six-joint FL run
at 1 kHz it had run 13 times in 4.4 s, one a generation-1 collection of 0.55 ms inside a
tick of 1.04 ms (a missed period); the loop's own take 16-18 us each (median).
"""
from __future__ import annotations

import gc
import os
import time

import numpy as np

from space_docking.errors import ProtocolError
from space_docking.nodes.common import next_period, sleep_until, spin_until_done, take_waiting


HOUSEKEEPING_EVERY = 0.0025
"""[s] how often the plant's own real-time loop lets the executor run one ready callback
between ticks (every 3rd tick at 1 kHz; every tick from 400 Hz down)."""
COLLECT_EVERY = 0.1
"""[s] between the loop's own collections of the young generations (``gc.collect(1)``)."""
COLLECT_ROOM = 0.0005
"""[s] left in a period after its tick for one of them (else it waits for such a period)."""
WAIT_MARGIN = 0.002
"""[s] the part of a period the loop sleeps through to its start; more than that is spent
waiting in the executor (periods longer than about 2 ms: the executor as before)."""


def collect_young() -> None:
    """Collect the collector's generations 0 and 1 (the real-time loop's own collection)."""
    gc.collect(1)


class RealtimeTicking:
    """The real-time tick of the plant node (see the module docstring)."""

    _own_loop = False
    _next_tick: float | None = None

    def spin_loop(self, executor, done, ok) -> None:
        """Spin this node to ``done`` (``spin_node`` calls it instead of spinning the
        executor): the executor alone until the run starts and after it ends; meanwhile
        each period is slept to its start on the grid (a late one runs at once, and a
        period missed entirely is skipped, as an rcl timer does) and ticked. The executor
        waits for callbacks through what a period leaves beyond ``WAIT_MARGIN``, and gets
        a turn (one ready callback) every ``HOUSEKEEPING_EVERY`` of ticks besides; the
        collector's young generations are collected between ticks (module docstring)."""
        if not self.realtime:
            spin_until_done(executor, done)
            return
        self._own_loop = True
        self._raise_loop_priority()
        tick = self._guarded(self._on_tick)
        dt = self.cfg.dt
        turns = collect = 0.0
        thresholds = gc.get_threshold()  # the automatic collector: 10 x rarer
        gc.set_threshold(thresholds[0] * 10, *thresholds[1:])
        try:
            while ok() and not done.done():
                due = self._next_tick
                if due is None:  # not ticking: before the start, after the end
                    executor.spin_once(timeout_sec=0.1)
                    continue
                # a long period: the executor serves what comes while it runs out
                while (left := due - time.monotonic()) > WAIT_MARGIN and \
                        self._next_tick is not None:
                    executor.spin_once(timeout_sec=left - WAIT_MARGIN)
                if self._next_tick is None:
                    continue
                sleep_until(due)
                tick()
                if self._next_tick is not None:
                    self._next_tick = next_period(due, dt, time.monotonic())
                turns += dt / HOUSEKEEPING_EVERY
                if turns >= 1.0:  # a short period: a turn between ticks, at most one a tick
                    executor.spin_once(timeout_sec=0.0)
                    turns = 0.0
                collect += dt / COLLECT_EVERY
                if collect >= 1.0 and self._next_tick is not None and \
                        self._next_tick - time.monotonic() > COLLECT_ROOM:
                    collect_young()
                    collect = 0.0
        finally:
            gc.set_threshold(*thresholds)

    def _raise_loop_priority(self) -> None:
        """The thread of this loop one SCHED_FIFO level above the process's other threads
        (``thread_priority``, when it was applied): the periods are the run's clock, and at
        one level with the controller's and the middleware's threads a period's start
        waited for a core whenever two of them ran (a real-time loop above its
        communication, as a ros2_control update thread is)."""
        pr = getattr(self, "priority", None)
        if not pr or not pr.get("applied"):
            return
        level = min(int(pr["requested"]) + 1, 99)
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(level))
        except OSError as err:
            self.get_logger().warning(f"the real-time loop's thread stays at priority "
                                      f"{pr['requested']}: {err}")
            return
        pr["loop_thread"] = level
        pr["detail"] += f"; the loop's thread at {level}"

    def _start_ticking(self) -> None:
        """The periods begin one period from now: on the node's own loop (spin_loop) or,
        when an executor spins the node, on an executor timer."""
        if self._own_loop:
            self._next_tick = time.monotonic() + self.cfg.dt
        else:
            self._tick_timer = self.create_timer(self.cfg.dt, self._guarded(self._on_tick),
                                                 clock=self._wall_clock)

    def _stop_ticking(self) -> None:
        self._next_tick = None
        if self._tick_timer is not None:
            self._tick_timer.cancel()

    def _on_tick(self) -> None:
        """Real time: one period, ``t_k -> t_k+1`` with the held command."""
        now = time.monotonic()
        if self._stop_reason is not None:
            self._interrupt()
            return
        self.take_commands()
        dt = self.cfg.dt
        rt = self.rt
        if self.k == 0 and self._held is None:
            self._await_first_command(now)
            return
        if self._last_tick is None:  # the first command: this tick ends the first period,
            started, self._t_run = self._t_run, now - dt  # which began one period ago
            rt["start_wait_s"] = max(0.0, self._t_run - started)
        else:
            interval = now - self._last_tick
            self._intervals.append(interval)
            missed = max(0, int(round(interval / dt)) - 1)
            rt["missed_periods"] += missed
            if interval > 1.5 * dt:
                rt["overruns"] += 1
        self._last_tick = now
        rt["periods"] += 1
        tau = self._held_effort(now)
        self._advance(tau)
        work = time.monotonic() - now
        self._work.append(work)
        if work > dt:
            rt["work_overruns"] += 1

    def take_commands(self) -> None:
        """The effort commands that came since the last tick, checked in the order they
        came (the latest valid one is then held). No executor dispatches them: each would
        wake the plant once more a period (nodes.common.unspun_node)."""
        if self._command_sub is not None:
            for data, _info in take_waiting(self._command_sub):
                self._on_command_bytes(data)
        if self.r2c is not None:  # ros2_control's Float64MultiArray commands
            self.r2c.take()

    def _await_first_command(self, now: float) -> None:
        """Before the first valid command: t stays 0, the initial state goes out again every
        ``republish_period``, and ``startup_timeout`` ends the wait with an error."""
        limit = self.cfg.values["startup_timeout"]
        if now - self._t_run > limit:
            self._fail(ProtocolError(
                f"no valid effort_command within startup_timeout = {limit:g} s of the start "
                "(real time: the clock starts with the first command): the controller did "
                "not start or is not active" + self._rejections_text()))
        elif now - self._last_publish > self.cfg.values["republish_period"]:
            self._publish_state()

    def _held_effort(self, now: float) -> np.ndarray:
        zero = np.zeros(len(self.actuated))
        held = self._held
        rt = self.rt
        timeout = self.cfg.values["command_timeout"]
        if held is None:
            rt["zero_effort_no_command"] += 1
            if now - self._t_run > timeout:
                self._warn(self.get_logger().warning, "no_command",
                           f"no valid effort_command since the start "
                           f"({now - self._t_run:.2f} s > command_timeout = {timeout:g} s): "
                           "applying zero effort" + self._rejections_text())
            return zero
        tau, k_cmd, t_recv = held
        if getattr(self, "_hold_last_command", False):  # ros2_control: held until replaced
            return tau
        age_wall = now - t_recv
        age_sim = (self.k - k_cmd) * self.cfg.dt
        if age_wall > timeout or age_sim > timeout:
            rt["zero_effort_stale"] += 1
            if not self._stale:
                self._stale, self._stale_since = True, now
                rt["stale_events"] += 1
            self._warn(self.get_logger().warning, "stale",
                       f"effort_command stale (received {age_wall:.3f} s ago, answers the "
                       f"state of t = {k_cmd * self.cfg.dt:.6g} s, now t = "
                       f"{self.k * self.cfg.dt:.6g} s; command_timeout = {timeout:g} s): "
                       "applying zero effort")
            return zero
        if self._stale:
            self._stale = False
            self.get_logger().info(f"fresh effort_commands again after "
                                   f"{now - self._stale_since:.3f} s of zero effort: "
                                   "normal control resumed")
        lag = self.k - k_cmd
        key = str(lag) if lag < 3 else "3+"
        rt["lag"][key] = rt["lag"].get(key, 0) + 1
        return tau
