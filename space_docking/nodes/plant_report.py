"""The plant's run report (no ROS): the ``realtime`` section from the periods' record,
and the summary lines the node logs at the end (``realtime: N periods, M missed ...``,
which ``space-docking bench`` parses).

Definitions of the fields: :mod:`space_docking.nodes.plant_simulator`.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np


def percentiles_ms(samples_s) -> dict[str, float]:
    """p50, p99 and max of a list of durations [s], in ms (zeros when empty)."""
    if len(samples_s) == 0:
        return {"p50": 0.0, "p99": 0.0, "max": 0.0}
    a = np.asarray(samples_s, dtype=float) * 1e3
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max())}


def realtime_report(rt: dict[str, Any], intervals: Sequence[float], work: Sequence[float],
                    steps: int, dt: float, wall: float) -> dict[str, Any]:
    """The report's ``realtime`` section: ``rt`` the node's counters, ``intervals`` the
    wall-clock times between ticks [s], ``work`` each tick's own work [s], ``steps`` the
    steps taken, ``dt`` the period [s], ``wall`` the run's wall time [s]."""
    total = rt["periods"] + rt["missed_periods"]
    # deviation of each period from the grid it landed on (missed ones counted apart)
    jitter = [abs(x - max(1, round(x / dt)) * dt) for x in intervals]
    return {
        "periods": rt["periods"], "missed_periods": rt["missed_periods"],
        "missed_share": rt["missed_periods"] / total if total else 0.0,
        "overruns": rt["overruns"], "work_overruns": rt["work_overruns"],
        "period_jitter_ms": percentiles_ms(jitter),
        "work_ms": percentiles_ms(work),
        "real_time_factor": (steps * dt / wall) if wall > 0 else 0.0,
        "command_lag_steps": dict(sorted(rt["lag"].items())),
        "zero_effort_periods": {"no_command_yet": rt["zero_effort_no_command"],
                                "stale": rt["zero_effort_stale"]},
        "stale_events": rt["stale_events"],
        "start_wait_s": rt["start_wait_s"],
    }


def summary_text(rep: dict[str, Any]) -> str:
    """The lines the node logs at the end of a run, from its report ``rep``."""
    c = rep["commands"]
    bad = ", ".join(f"{k} {n}" for k, n in c["rejected"].items() if n) or "none"
    ign = ", ".join(f"{k} {n}" for k, n in c["ignored"].items() if n) or "none"
    text = (f"commands: {c['received']} received, {c['accepted']} applied "
            f"({c['clamped']} clamped); rejected: {bad}; ignored: {ign}")
    rt = rep.get("realtime")
    if rt:
        j, w = rt["period_jitter_ms"], rt["work_ms"]
        lag = ", ".join(f"{k}: {n}" for k, n in rt["command_lag_steps"].items()) or "none"
        text += (f"\nrealtime: {rt['periods']} periods, {rt['missed_periods']} missed "
                 f"({100 * rt['missed_share']:.2f} %), {rt['overruns']} overruns, "
                 f"{rt['work_overruns']} work overruns; period jitter p50 {j['p50']:.3f} "
                 f"ms, p99 {j['p99']:.3f} ms, max {j['max']:.3f} ms; work p50 "
                 f"{w['p50']:.3f} ms, p99 {w['p99']:.3f} ms; real-time factor "
                 f"{rt['real_time_factor']:.3f}; command lag [steps] {lag}; zero effort "
                 f"{rt['zero_effort_periods']['no_command_yet']} periods before the first "
                 f"command, {rt['zero_effort_periods']['stale']} stale "
                 f"({rt['stale_events']} times)")
    return text
