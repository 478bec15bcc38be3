"""The table's rows from the results (targets met or not), the printed table and the
JSON's plain values."""
from __future__ import annotations

import math
import statistics
from typing import Any

import numpy as np

from space_docking.bench.common import TARGETS
from space_docking.bench.numerics import ROUNDOFF


def _get(d: dict[str, Any], *path: str, default=None):
    for p in path:
        if not isinstance(d, dict) or p not in d:
            return default
        d = d[p]
    return d


def _met(key: str, value) -> bool | None:
    if key not in TARGETS or value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    op, ref = TARGETS[key]
    return {"<=": value <= ref, ">=": value >= ref, "<": value < ref, ">": value > ref}[op]


def figures(r: dict[str, Any]) -> list[dict[str, Any]]:
    """The table's rows: label, value, unit, target (and whether it is met)."""
    rows: list[dict[str, Any]] = []

    def row(section: str, label: str, value, unit: str = "", key: str | None = None,
            note: str = "") -> None:
        if isinstance(value, (np.floating, np.integer)):
            value = value.item()
        target = f"{TARGETS[key][0]} {TARGETS[key][1]:g}" if key in TARGETS else ""
        rows.append({"section": section, "figure": label, "value": value, "unit": unit,
                     "key": key, "target": target, "met": _met(key, value) if key else None,
                     "note": note})

    def na(section: str, label: str, res: dict[str, Any], key: str | None = None) -> None:
        row(section, label, None, "", key, res.get("reason") or res.get("failure", "not run"))

    def timings(t: dict[str, Any], labels) -> None:
        """One in-process row per ``(key, label)`` timed in ``t``: best, the median as a note."""
        for k, label in labels:
            if k in t:
                row("(c) in process", label, t[k]["best_us"], "us",
                    note=f"median {t[k]['median_us']:.1f} us")

    tr = [x for x in (r.get("transport"), r.get("transport_after")) if x and x.get("available")]
    a = statistics.mean(x["round_trips_per_s"] for x in tr) if tr else None
    if tr:
        for x, when in zip(tr, ("before", "after")):
            row("(a) transport", f"ping-pong round trips ({when} (b))", x["round_trips_per_s"],
                "1/s", note=f"latency p50 {x['latency_us']['p50']:.0f} us, "
                            f"p99 {x['latency_us']['p99']:.0f} us")
            row("(a) transport", "  CPU per round trip: ping, pong",
                x.get("ping_cpu_per_round_trip_us"), "us",
                note=f"pong {_fmt(x.get('pong_cpu_per_round_trip_us'))} us")
    else:
        na("(a) transport", "ping-pong round trips", r.get("transport", {}))
    xr = r.get("transport_raw") or {}
    a_raw = xr.get("round_trips_per_s") if xr.get("available") else None
    if a_raw:
        row("(a) transport", "ping-pong round trips, CDR bytes (as the nodes send)", a_raw,
            "1/s", note=f"latency p50 {xr['latency_us']['p50']:.0f} us; CPU per round trip "
                        f"{_fmt(xr.get('ping_cpu_per_round_trip_us'))} us, pong "
                        f"{_fmt(xr.get('pong_cpu_per_round_trip_us'))} us")
    for key, label in (("lockstep", "lockstep steps, no recorder"),
                       ("lockstep_recorded", "lockstep steps, with recorder"),
                       ("lockstep_js_only", "lockstep steps, joint_states only "
                                            "(publish.aux_every: 0)"),
                       ("lockstep3d", "3-D lockstep steps (Panda free flyer, control 2)")):
        x = r.get(key, {})
        if x.get("available"):
            b = x["steps_per_s"]
            row("(b) lockstep", label, b, "1/s",
                note=f"steady {x.get('steady_steps_per_s', float('nan')):.0f}/s")
            if key == "lockstep3d" and "ratio_median" in x:  # paired rounds (lockstep.py)
                pr = x["pairs"]
                row("(b) lockstep", f"  ratio (b)/(a), 3-D: median of {len(pr)} pairs run "
                    "back to back", x["ratio_median"], "", "lockstep3d_over_transport",
                    note=("steady window; " if "ratio_whole_run_median" in x else "")
                    + "pairs " + ", ".join(
                        f"{q.get('steady_steps_per_s', q['steps_per_s']):.0f}/"
                        f"{q['round_trips_per_s']:.0f} = {q['ratio']:.2f}" for q in pr)
                    + (f"; whole runs {x['ratio_whole_run_median']:.3f}"
                       if "ratio_whole_run_median" in x else "")
                    + (f"; first round against (a): {b / a:.2f}" if a else ""))
            elif a:
                tag = ", recorder" if x["record"] else (
                    ", joint_states only" if x.get("aux_every") == 0 else
                    ", 3-D" if key == "lockstep3d" else "")
                row("(b) lockstep", f"  ratio (b)/(a){tag}", b / a, "",
                    {"lockstep": "lockstep_over_transport",
                     "lockstep3d": "lockstep3d_over_transport"}.get(key),
                    note=f"against the CDR-bytes ping-pong: {b / a_raw:.2f}" if a_raw else "")
            x3 = r.get("transport_3d") or {}
            if key == "lockstep3d" and x3.get("available"):
                a3 = x3["round_trips_per_s"]
                row("(b) lockstep", "  the 3-D critical path alone (ping-pong: joint_states "
                    "+ base/odom, effort back; CDR bytes)", a3, "1/s",
                    note=f"latency p50 {x3['latency_us']['p50']:.0f} us; CPU per round trip "
                         f"{_fmt(x3.get('ping_cpu_per_round_trip_us'))} us, pong "
                         f"{_fmt(x3.get('pong_cpu_per_round_trip_us'))} us")
                row("(b) lockstep", "  ratio (b)/(that ping-pong), 3-D", b / a3, "")
            c = x.get("cpu_per_step_us") or {}
            ctl = "apm_control2" if key == "lockstep3d" else "apm_control1"
            row("(b) lockstep", "  CPU per step: plant, controller", c.get("plant_simulator"),
                "us", note=f"controller {_fmt(c.get(ctl))} us"
                + (f", recorder {_fmt(c.get('bag_recorder'))} us" if x["record"] else ""))
        else:
            na("(b) lockstep", label, x, "lockstep3d_over_transport" if key == "lockstep3d"
               else "lockstep_over_transport")
    x = r.get("inprocess", {})
    if x.get("available"):
        timings(x["timings_us"], (("forward_dynamics", "forward dynamics"),
                                  ("pinocchio_aba", "Pinocchio aba (Python)"),
                                  ("plant_step", "plant step (RK4, 4 evaluations)"),
                                  ("law_control1", "control law 1"),
                                  ("law_control2", "control law 2")))
        row("(c) in process", "  forward dynamics / aba", x.get("fd_over_aba"), "", "fd_over_aba",
            note=f"median ratio {x.get('fd_over_aba_median', float('nan')):.2f}")
        u = x.get("urdf3d")
        if u:
            timings(u["timings_us"], (("pinocchio_aba", "3-D Panda free flyer: pin.aba"),
                                      ("plant_step", "3-D: plant step (RK4)"),
                                      ("step_floor", "3-D: the step's 4 aba + 4 integrate alone"),
                                      ("law_control2", "3-D: control law 2")))
            row("(c) in process", "  3-D: plant step / aba", u["step_over_aba"], "",
                "step3d_over_aba", note=f"median ratio {_fmt(u.get('step_over_aba_median'))}"
                + (f"; floor {_fmt(u['floor_over_aba'])}" if "floor_over_aba" in u else ""))
            nat = u.get("native", {})
            row("(c) in process", "  3-D: control law 2 / aba", u["law2_over_aba"], "",
                "law2_3d_over_aba", note=f"median ratio {_fmt(u.get('law2_over_aba_median'))}"
                + ("; compiled step and law (models/native.cpp)" if nat.get("used") else
                   f"; Python step and law ({nat.get('why')})" if nat else ""))
    else:
        na("(c) in process", "forward dynamics / aba", x, "fd_over_aba")
    x = r.get("mta6", {})
    if x.get("available"):
        timings(x["timings_us"], (("pinocchio_rnea", "six-joint arm: pin.rnea"),
                                  ("feedback_linearization_controller", "six-joint arm: FL law"),
                                  ("pinocchio_aba", "six-joint arm: pin.aba"),
                                  ("plant_step", "six-joint arm: plant step"),
                                  ("plant_step_same_t",
                                   "six-joint arm: plant step at one time (bodies cached)")))
        row("(c) in process", "  six-joint: FL law / rnea", x["fl_over_rnea"], "",
            note="issue 16 asks <= 10")
        row("(c) in process", "  six-joint: plant step / aba", x["step_over_aba"], "",
            note="issue 16 asks <= 6 (time advancing: the payload body written at 2 new "
                 f"times per step; at one time {_fmt(x.get('step_same_t_over_aba'))})")
    x = r.get("ode", {})
    if x.get("available"):
        for part in ("zoh", "continuous"):
            p = x[part]
            row("(d) ODE", f"{part}: ours ({p['duration']:g} s sim)", p["ours"]["wall_s"], "s",
                note=f"error {p['ours']['error']:.1e}, {p['ours']['rhs_evaluations']} evaluations"
                     + (" (round-off: errors below 1e-12 count as equal)"
                        if p["ours"]["error"] < ROUNDOFF else ""))
            for m in p["solve_ivp"].values():
                if m.get("matched"):
                    row("(d) ODE", f"{part}: solve_ivp {m['method']}", m["wall_s"], "s",
                        note=f"rtol {m['rtol']:g}, error {m['error']:.1e}, nfev {m['nfev']}")
                else:
                    row("(d) ODE", f"{part}: solve_ivp {m['method']}", None, "s",
                        note="no tolerance tried reached our error")
            row("(d) ODE", f"  {part}: fastest solve_ivp / ours", p.get("solve_ivp_over_ours"), "")
    else:
        na("(d) ODE", "solve_ivp / ours", x)
    for key, label in (("realtime", "1 kHz stack (plant + controller)"),
                       ("realtime_awake", "1 kHz stack, --keep-cpus-awake"),
                       ("realtime_bare", "1 kHz bare timer + reply")):
        stack = key != "realtime_bare"
        x = r.get(key)
        if x is None:
            continue
        if x.get("available"):
            j = x["period_jitter_ms"]
            rtf = x.get("real_time_factor")
            row("(e) real time", f"{label}: p99 jitter", j["p99"], "ms",
                "realtime_p99_jitter_ms" if stack else None,
                note=f"p50 {j['p50']:.3f}, max {j['max']:.2f} ms"
                     + (f"; real-time factor {rtf:.3f}" if rtf else ""))
            c = x.get("cpu_per_period_us")
            if isinstance(c, dict):  # the stack: per process
                cpu = (f"; CPU per period: plant {_fmt(c.get('plant_simulator'))} us, "
                       f"controller {_fmt(c.get('apm_control1'))} us") if c else ""
            else:  # the bare loop: its timer's process
                cpu = f"; CPU per period {_fmt(c)} us (the timer's process)" if c else ""
            lag = x.get("command_lag_steps") or x.get("reply_lag_periods") or {}
            row("(e) real time", f"{label}: missed periods", x["missed_share"], "share",
                "realtime_missed_share" if stack else None,
                note=f"{x['missed_periods']} of {x['periods'] + x['missed_periods']}; lag "
                     + ", ".join(f"{k}: {n}" for k, n in lag.items()) + cpu)
        else:
            na("(e) real time", label, x,
               "realtime_p99_jitter_ms" if stack else None)
    x = r.get("mta6_realtime")
    if x is not None:
        label = "six-joint FL at 1 kHz / bare loop, interleaved"
        if x.get("available"):
            b, f = x["bare"], x["fl"]
            row("(e) real time", f"{label}: missed share ratio", x["missed_share_ratio"], "",
                "mta6_rt_missed_share_ratio",
                note=f"FL {f['missed_periods']} of {f['periods'] + f['missed_periods']} "
                     f"({100 * f['missed_share']:.2f} %), bare {b['missed_periods']} of "
                     f"{b['periods'] + b['missed_periods']} ({100 * b['missed_share']:.2f} %); "
                     f"{x['rounds']} rounds of {x['duration']:g} s"
                     + (f"; FL above {x['target_ratio']:g} x bare beyond chance: "
                        f"p = {x['missed_p_value']:.2g}"
                        " (exact test of the counts)" if "missed_p_value" in x else ""))
            row("(e) real time", "  six-joint: p99 jitter ratio", x["p99_jitter_ratio"], "",
                "mta6_rt_p99_jitter_ratio",
                note=f"FL {f['p99_jitter_ms']:.3f} ms, bare {b['p99_jitter_ms']:.3f} ms "
                     "(both off the 1 ms grid)")
            zero = [r.get("zero_effort_before_first_command") for r in x.get("fl_runs", [])]
            row("(e) real time", "  six-joint: FL rounds ended by an error",
                x.get("fl_failed_rounds", 0), "", "mta6_rt_failed_rounds",
                note=(f"{x['fl_errors'][0][-160:]}; " if x.get("fl_errors") else "")
                + "periods before the first command: " + ", ".join(_fmt(z) for z in zero)
                + "; states in the bag: " + ", ".join(
                    f"{r.get('bag_states', 'n/a')} of {r['periods'] + 1}"
                    for r in x.get("fl_runs", [])))
        else:
            na("(e) real time", label, x, "mta6_rt_missed_share_ratio")
    x = r.get("recorder", {})
    if x.get("available"):
        row("(f) recorder", "lossless rate (highest)", x["lossless_msgs_per_s"], "msg/s",
            "recorder_lossless_msgs_per_s",
            note=", ".join(f"{p['achieved_rate']:.0f}/s: {p['lost']} lost"
                           for p in x["phases"]))
    else:
        na("(f) recorder", "lossless rate", x, "recorder_lossless_msgs_per_s")
    x = r.get("recorder_1khz", {})
    if x.get("available"):
        row("(f) recorder", f"  CPU per message, {x['topics']} topics at 1 kHz each",
            x["cpu_per_message_us"], "us", note=f"{x['lost']} of {x['sent']} lost")
    else:
        na("(f) recorder", "  CPU per message at 1 kHz", x)
    x = r.get("sweep", {})
    if x.get("available"):
        sm = x["small"]
        row("(g) sweep", f"small grid ({sm['cases']} cases x {sm['duration']:g} s), batched",
            sm["batched_wall_s"], "s")
        row("(g) sweep", "  same grid, case by case", sm["case_by_case_wall_s"], "s",
            note=f"x{sm['case_by_case_over_batched']:.1f} of batched")
        f = x["full"]
        if "batched_wall_s" in f:
            row("(g) sweep", f"full sweep ({f['cases']} cases x {f['duration']:g} s), batched",
                f["batched_wall_s"], "s", "sweep_batched_wall_s")
        row("(g) sweep", "  full sweep case by case (extrapolated)",
            f["case_by_case_wall_s_extrapolated"], "s")
    else:
        na("(g) sweep", "sweep", x, "sweep_batched_wall_s")
    x = r.get("campaign", {})
    if x.get("available"):
        w1, w2 = x["workers_1"], x["workers_2"]
        row("(h) campaign", f"{x['cases']} docking cases x {x['case_duration_s']:g} s: "
            "throughput 2 workers / 1", x["speedup_2_over_1"], "", "campaign_speedup_2_over_1",
            note=f"{w1['cases_per_s']:.2f} and {w2['cases_per_s']:.2f} cases/s; cores got "
                 f"{100 * w2['core_share']:.0f} % with 2 workers")
        row("(h) campaign", "  engine overhead per case / the case's compute",
            x["overhead_share"], "", "campaign_overhead_share",
            note=f"{1000 * w1['overhead_per_case_s']:.0f} ms of {x['compute_per_case_s']:.2f} s;"
                 f" cluster start {w1['cluster_start_s']:.1f} s (once)")
    else:
        na("(h) campaign", "campaign throughput", x, "campaign_speedup_2_over_1")
    return rows


def _fmt(v) -> str:
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int):
        return f"{v:d}"
    if v == 0:
        return "0"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    if abs(v) >= 10:
        return f"{v:.1f}"
    if abs(v) >= 0.01:
        return f"{v:.3g}"
    return f"{v:.2e}"


def format_table(doc: dict[str, Any]) -> str:
    m = doc["machine"]
    lines = [f"space-docking bench{' --quick' if doc['quick'] else ''}: {m['cpu_model']}, "
             f"{m['nproc']} cores, load {' '.join(f'{x:.2f}' for x in m['load_average'])} -> "
             f"{' '.join(f'{x:.2f}' for x in m.get('load_average_after', []))}; python "
             f"{m['python']}, numpy {m['numpy']}; {doc['wall_time_s']:.0f} s"]
    rows = doc["figures"]
    wl = max(len(r["figure"]) for r in rows)
    section = None
    for r in rows:
        if r["section"] != section:
            section = r["section"]
            lines.append(section)
        met = {True: "ok", False: "MISSED", None: ""}[r["met"]]
        target = f"{r['target']:>10} {met:<6}" if r["target"] else " " * 17
        lines.append(f"  {r['figure']:<{wl}} {_fmt(r['value']):>10} {r['unit']:<5} {target}"
                     f" {r['note']}".rstrip())
    return "\n".join(lines)


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    return x
