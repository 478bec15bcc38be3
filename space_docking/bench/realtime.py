"""(e) real time at 1 kHz: the stack, the stack with busy CPUs, a bare timer loop; the
six-joint arm with FL beside the bare loop, interleaved (issue 16)."""
from __future__ import annotations

import math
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
_RT_ZERO = re.compile(r"zero effort (\d+) periods before the first command")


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
    zero = _RT_ZERO.search(line)
    if zero:
        out["zero_effort_before_first_command"] = int(zero.group(1))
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


def bench_realtime_bare(w: Workers, duration: float, tag: str = "",
                        loop: str = "own") -> dict[str, Any]:
    """The bare 1 kHz loop and its pong (``loop``: ``own`` as the real-time plant times its
    periods, ``executor`` on an EventsExecutor timer; workers.worker_timer)."""
    from space_docking.run import REALTIME_PRIORITY
    w.worker(f"rt_pong{tag}", "pong", {"thread_priority": REALTIME_PRIORITY})
    w.worker(f"rt_timer{tag}", "timer", {"duration": duration, "period": 0.001, "loop": loop,
                                         "thread_priority": REALTIME_PRIORITY})
    try:
        return w.result(f"rt_timer{tag}", timeout=duration + 60.0)
    finally:
        w.stop(f"rt_pong{tag}")


MTA6_SCENARIO = "mta6_alpha_sweep"
MTA6_CONTROLLER = "feedback_linearization_controller"
MTA6_TARGET_RATIO = 1.5
"""Issue 16: the six-joint FL run's missed share and p99 jitter within 1.5x the bare loop's."""


def _ratio(a: float, b: float) -> float:
    """``a / b``; 1 when both are 0, inf when only ``b`` is."""
    if b > 0:
        return a / b
    return 1.0 if a == 0 else float("inf")


def rate_ratio_p_value(n_a: int, e_a: float, n_b: int, e_b: float, ratio: float) -> float:
    """How likely ``n_a`` or more events of ``a`` would be, given ``n_a + n_b`` events in all,
    were ``a``'s rate ``ratio`` times ``b``'s (Poisson counts over exposures ``e_a``, ``e_b``:
    the exact one-sided conditional test, ``n_a`` binomial with ``p = ratio e_a / (ratio e_a
    + e_b)``). Small (< 0.05): ``a``'s rate is above ``ratio`` times ``b``'s beyond chance;
    with a few missed periods in 20,000 neither way can be told apart from the counts."""
    n = n_a + n_b
    if n == 0 or n_a == 0:
        return 1.0
    p = ratio * e_a / (ratio * e_a + e_b)
    return min(1.0, sum(math.comb(n, k) * p ** k * (1 - p) ** (n - k) for k in range(n_a, n + 1)))


def bench_realtime_mta6(w: Workers, s: dict[str, Any]) -> dict[str, Any]:
    """The six-joint arm with FL at 1 kHz as ``space-docking launch mta6_alpha_sweep
    --realtime --controller feedback_linearization_controller`` runs it (plant, ik_trajectory,
    controller and bag recorder processes; plant and controller under SCHED_FIFO 50 when
    permitted), and the bare 1 kHz timer loop with a reply from a second process at the same
    priority, interleaved in this one run (bare, FL, bare, FL, ...: ``mta6_realtime_rounds``
    rounds of ``mta6_realtime_duration`` s each), so both see the same machine load.

    Both report the missed-period share (missed / (ticks + missed)) and the period jitter
    as the plant's report defines it (each interval's distance to the nearest multiple of
    1 ms: a missed period is counted as missed, not as jitter); the bare loop's
    ``|interval - 1 ms|`` is kept beside it. The ratios FL / bare of the share and of the
    p99 (over every round's periods pooled: the sums of the counts; the p99 as the mean of
    the rounds' p99s: :func:`compare_to_bare`) are checked against 1.5.

    A round is the scenario's 4 s (one sweep there and back): with the nominal model, FL in
    real time diverged at t = 4.73 s in an 8 s run (the payload at its lightest at
    3 pi / 2 s; the commands one period late in 13 % of the periods), where the lockstep
    run holds (docs/six-joint-arm.md).
    """
    from space_docking.run import launch_scenario, realtime_overrides
    ok, why = realtime_available()
    if not ok:
        raise NotAvailable(why)
    duration, rounds = float(s["mta6_realtime_duration"]), int(s["mta6_realtime_rounds"])
    over = realtime_overrides(MTA6_SCENARIO, MTA6_CONTROLLER, {
        "plant_simulator": {"dt": 0.001, "duration": duration},
        "ik_trajectory": {"planning.duration": duration}})
    bare_runs, fl_runs = [], []
    for k in range(rounds):
        bare_runs.append(bench_realtime_bare(w, duration, tag=f"_mta6_{k}"))
        with ChildCpu() as cpu:
            res = launch_scenario(MTA6_SCENARIO, w.workdir / f"realtime_mta6_{k}",
                                  overrides=over, controller=MTA6_CONTROLLER, record=True,
                                  domain_id=w.domain_id, timeout=duration + 180.0)
        text = res.logs["plant_simulator"].read_text()
        rt = parse_realtime_summary(text)
        if rt is None:
            raise RuntimeError(f"the six-joint realtime plant exited with {res.returncodes} "
                               "and no 'realtime: ... periods' summary line: "
                               + " | ".join(text.strip().splitlines()[-3:]))
        # a run that ended with an error (e.g. the loop diverged) still timed its periods:
        # kept, and the error said (the table counts such rounds against a target of 0)
        rt["error"] = None if res.ok else (text.strip().splitlines() or [""])[-1]
        prio = re.search(r"SCHED_FIFO at priority \d+|could not enable SCHED_FIFO[^:]*", text)
        rt["scheduling"] = prio.group(0) if prio else "normal"
        rt["cpu_per_period_us"] = _cpu_per_step(
            cpu, plant_log_rates(text, 0.001), ["plant_simulator", MTA6_CONTROLLER,
                                                "ik_trajectory", "bag_recorder"])
        if res.bag is not None:  # how much of the run the bag holds (the recorder keeps up?)
            from space_docking.bag import read_bag
            js = [t for name, t in read_bag(res.bag).topics.items()
                  if name.endswith("/joint_states")]
            rt["bag_states"] = js[0].message_count if js else 0
        fl_runs.append(rt)

    out = {"scenario": MTA6_SCENARIO, "controller": MTA6_CONTROLLER, "dt": 0.001,
           "duration": duration, "rounds": rounds, "order": "bare, FL" + ", bare, FL" *
           (rounds - 1), "recorded": True}
    out.update(compare_to_bare(bare_runs, fl_runs))
    return out


def compare_to_bare(bare_runs: list[dict[str, Any]], fl_runs: list[dict[str, Any]]
                    ) -> dict[str, Any]:
    """The rounds pooled and compared: missed share = the sums of missed over the sums of
    ticks + missed, p99 jitter = the mean of the rounds' p99s, the bare loop's taken off
    the 1 ms grid (``period_grid_jitter_ms``) as the plant's report takes it; the ratios
    FL / bare against :data:`MTA6_TARGET_RATIO`; the FL rounds that ended with an error
    (their periods counted all the same) and those errors."""
    def pooled(runs, jitter_key):
        periods = sum(r["periods"] for r in runs)
        missed = sum(r["missed_periods"] for r in runs)
        return {"periods": periods, "missed_periods": missed,
                "missed_share": missed / (periods + missed) if periods + missed else 0.0,
                "p99_jitter_ms": sum(r[jitter_key]["p99"] for r in runs) / len(runs),
                "p99_jitter_ms_rounds": [r[jitter_key]["p99"] for r in runs]}

    bare, fl = pooled(bare_runs, "period_grid_jitter_ms"), pooled(fl_runs, "period_jitter_ms")
    failed = [r.get("error") for r in fl_runs if r.get("error")]
    out = {"bare": bare, "fl": fl, "bare_runs": bare_runs, "fl_runs": fl_runs,
           "fl_failed_rounds": len(failed), "fl_errors": failed,
           "missed_share_ratio": _ratio(fl["missed_share"], bare["missed_share"]),
           "p99_jitter_ratio": _ratio(fl["p99_jitter_ms"], bare["p99_jitter_ms"]),
           "target_ratio": MTA6_TARGET_RATIO}
    out["within_target"] = {k: out[k] <= MTA6_TARGET_RATIO
                            for k in ("missed_share_ratio", "p99_jitter_ratio")}
    out["missed_p_value"] = rate_ratio_p_value(
        fl["missed_periods"], fl["periods"] + fl["missed_periods"], bare["missed_periods"],
        bare["periods"] + bare["missed_periods"], MTA6_TARGET_RATIO)
    return out
