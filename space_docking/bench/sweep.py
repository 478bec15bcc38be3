"""(g) sweep: the elbow frequency sweep batched against case by case."""
from __future__ import annotations

import time
from typing import Any

import numpy as np

from space_docking.bench.common import NotAvailable


def bench_sweep(s: dict[str, Any]) -> dict[str, Any]:
    try:
        from space_docking.analysis import sweep
    except ImportError as err:
        raise NotAvailable(f"space_docking.analysis.sweep: {err}") from None
    if not hasattr(sweep, "run_sweep"):
        raise NotAvailable("space_docking.analysis.sweep has no run_sweep")
    small = dict(s["sweep_small"])
    ctrls = tuple(sweep.CONTROLLERS)
    res_b = sweep.run_sweep(small["frequencies"], ctrls, small["models"], small["duration"],
                            batched=True, steady_after=small["steady_after"])
    res_l = sweep.run_sweep(small["frequencies"], ctrls, small["models"], small["duration"],
                            batched=False, steady_after=small["steady_after"])
    diff = np.nanmax(np.abs(res_b.max_error_deg - res_l.max_error_deg)) \
        if np.isfinite(res_b.max_error_deg).any() else float("nan")
    cases = res_b.settings["cases"]
    steps = int(round(small["duration"] / sweep.DT))
    out: dict[str, Any] = {
        "small": {"frequencies": list(small["frequencies"]), "controllers": list(ctrls),
                  "models": list(small["models"]), "duration": small["duration"],
                  "cases": cases, "steps_per_case": steps,
                  "batched_wall_s": res_b.wall_time, "case_by_case_wall_s": res_l.wall_time,
                  "case_by_case_over_batched": res_l.wall_time / res_b.wall_time,
                  "max_error_difference_deg": float(diff)}}
    full_cases = len(sweep.FREQUENCIES) * len(sweep.CONTROLLERS) * len(sweep.MODELS)
    full_steps = int(round(sweep.DURATION / sweep.DT))
    per_case_step = res_l.wall_time / (cases * steps)
    out["full"] = {"cases": full_cases, "duration": sweep.DURATION, "steps_per_case": full_steps,
                   "case_by_case_wall_s_extrapolated": per_case_step * full_cases * full_steps}
    if s["sweep_full"]:
        t0 = time.perf_counter()
        full = sweep.run_sweep()
        out["full"]["batched_wall_s"] = time.perf_counter() - t0
        out["full"]["case_by_case_over_batched_extrapolated"] = (
            out["full"]["case_by_case_wall_s_extrapolated"] / out["full"]["batched_wall_s"])
        out["full"]["diverged_cases"] = int(np.sum(full.diverged))
    return out
