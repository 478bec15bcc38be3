"""(e) real time at 1 kHz: the stack, the stack with busy CPUs, a bare timer loop."""
from __future__ import annotations

import re
from typing import Any

from space_docking.bench.common import NotAvailable, SCENARIO
from space_docking.bench.processes import ChildCpu, Workers
from space_docking.bench.lockstep import _cpu_per_step, plant_log_rates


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
