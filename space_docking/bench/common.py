"""Shared by every figure: the schema, the targets, the run sizes, the machine, timing."""
from __future__ import annotations

import gc
import os
import platform
import statistics
import subprocess
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np


SCHEMA = "space_docking.bench/1"
SCENARIO = "space_robot_control1"
NS = 1_000_000_000
RESULT_PREFIX = "BENCH_RESULT "

TARGETS = {
    "lockstep_over_transport": (">=", 0.8),       # (b)/(a)
    "fd_over_aba": ("<=", 5.0),                   # (c)
    "step3d_over_aba": ("<=", 6.0),               # (c), issue 15: the 3-D plant step
    "law2_3d_over_aba": ("<=", 10.0),             # (c), issue 15: the 3-D control law 2
    "lockstep3d_over_transport": (">=", 0.8),     # (b), issue 15: the 3-D loop over DDS
    "realtime_p99_jitter_ms": ("<=", 0.2),        # (e)
    "realtime_missed_share": ("<", 0.001),        # (e)
    "mta6_rt_missed_share_ratio": ("<=", 1.5),    # (e), issue 16: six-joint FL / bare loop
    "mta6_rt_p99_jitter_ratio": ("<=", 1.5),      # (e), issue 16
    "mta6_rt_failed_rounds": ("<=", 0),           # (e), issue 16: every FL run completes
    "recorder_lossless_msgs_per_s": (">=", 20000.0),  # (f)
    "sweep_batched_wall_s": ("<", 30.0),          # (g)
    "campaign_speedup_2_over_1": (">=", 1.7),     # (h)
    "campaign_overhead_share": ("<=", 0.05),      # (h)
}

# Sizes of a run. quick: well under a minute in all; full: a few minutes.
SETTINGS = {
    "quick": {"pingpong_round_trips": 500, "pingpong_warmup": 100, "lockstep_duration": 1.0,
              "lockstep3d_rounds": 1, "lockstep3d_round_trips": 500, "lockstep3d_warmup": 100,
              "micro_repeats": 3, "micro_calls": 200, "ode_zoh_duration": 1.0,
              "ode_continuous_duration": 2.0, "realtime_duration": 3.0, "bare_duration": 0.0,
              "mta6_realtime_duration": 1.5, "mta6_realtime_rounds": 1,
              "recorder_rates": (5000, 20000), "recorder_phase": 0.5,
              "recorder_paced_topics": 6, "recorder_paced_duration": 1.0,
              "sweep_small": {"frequencies": (1.0,), "models": ("matched",),
                              "duration": 1.0, "steady_after": 0.5},
              "sweep_full": False},
    "full": {"pingpong_round_trips": 10000, "pingpong_warmup": 500, "lockstep_duration": 30.0,
             "lockstep3d_rounds": 5, "lockstep3d_round_trips": 3000, "lockstep3d_warmup": 300,
             "micro_repeats": 15, "micro_calls": 1000, "ode_zoh_duration": 10.0,
             "ode_continuous_duration": 20.0, "realtime_duration": 60.0, "bare_duration": 20.0,
             "mta6_realtime_duration": 4.0, "mta6_realtime_rounds": 5,
             "recorder_rates": (5000, 10000, 20000, 30000, 40000), "recorder_phase": 2.0,
             "recorder_paced_topics": 6, "recorder_paced_duration": 4.0,
             "sweep_small": {"frequencies": (1.0,), "models": ("matched",),
                             "duration": 2.0, "steady_after": 1.0},
             "sweep_full": True},
}


class NotAvailable(Exception):
    """A figure that cannot be measured in this version (a feature not built yet)."""


def machine_info() -> dict[str, Any]:
    """What the numbers were measured on."""
    info: dict[str, Any] = {
        "nproc": os.cpu_count(),
        "affinity": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "cpu_model": _cpu_model(), "platform": platform.platform(),
        "python": platform.python_version(), "numpy": np.__version__,
        "load_average": list(os.getloadavg()),
    }
    for mod in ("scipy", "pinocchio", "rclpy"):
        try:
            info[mod] = _version(mod)
        except Exception:  # noqa: BLE001 - optional
            info[mod] = None
    info["git"] = _git_revision()
    return info


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _version(mod: str) -> str | None:
    from importlib import metadata
    if mod == "rclpy":
        for dist in ("ros-jazzy-rclpy", "rclpy"):
            try:
                return metadata.version(dist)
            except metadata.PackageNotFoundError:
                continue
        return None
    m = __import__(mod)
    return getattr(m, "__version__", None)


def _git_revision() -> str | None:
    here = Path(__file__).resolve().parents[2]  # the checkout: space_docking/bench/..
    try:
        rev = subprocess.run(["git", "-C", str(here), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain"],
                               capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return (rev + ("+dirty" if dirty else "")) if rev else None


def time_side_by_side(fns: dict[str, Callable[[], Any]], calls: int, repeats: int
                      ) -> dict[str, dict[str, float]]:
    """Per-call time [us] of each function, best and median over ``repeats`` rounds; the
    functions take turns within every round, so a load change hits all of them alike."""
    samples: dict[str, list[float]] = {k: [] for k in fns}
    enabled = gc.isenabled()
    gc.disable()
    try:
        for fn in fns.values():  # warm up
            fn()
        for _ in range(repeats):
            for name, fn in fns.items():
                t0 = time.perf_counter()
                for _ in range(calls):
                    fn()
                samples[name].append((time.perf_counter() - t0) / calls * 1e6)
    finally:
        if enabled:
            gc.enable()
    return {k: {"best_us": min(v), "median_us": statistics.median(v)}
            for k, v in samples.items()}


def percentiles(values: Sequence[float], scale: float = 1.0) -> dict[str, float]:
    if len(values) == 0:
        return {"p50": float("nan"), "p99": float("nan"), "max": float("nan")}
    a = np.asarray(values, dtype=float) * scale
    return {"p50": float(np.percentile(a, 50)), "p99": float(np.percentile(a, 99)),
            "max": float(a.max())}



def _json_default(x):
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    raise TypeError(f"not JSON serializable: {type(x).__name__}")
