"""(a) transport: a bare rclpy ping-pong between two worker processes."""
from __future__ import annotations

import time
from typing import Any

from space_docking.bench.processes import ChildCpu, Workers


def bench_transport(w: Workers, s: dict[str, Any], tag: str, raw: bool = False,
                    shape: str = "planar") -> dict[str, Any]:
    """Bare ping-pong round trips per second between two processes; ``raw``: the
    messages as CDR bytes, as the stack's nodes send them (nodes/wire.py); ``shape``
    ``3d``: the 3-D loop's critical path, as bytes (joint_states of 7 joints and base/odom
    one way, paired by stamp; 7 efforts back)."""
    with ChildCpu() as cpu:
        w.worker(f"pong_{tag}", "pong", {"raw": raw, "shape": shape})
        w.worker(f"ping_{tag}", "ping", {"round_trips": s["pingpong_round_trips"],
                                         "warmup": s["pingpong_warmup"], "raw": raw,
                                         "shape": shape})
        try:
            res = w.result(f"ping_{tag}", timeout=120.0)
            time.sleep(0.3)  # CPU samples of the pong past the window
        finally:
            w.stop(f"pong_{tag}")
    t0, t1 = res["window_epoch"]
    res["pong_cpu_per_round_trip_us"] = cpu.per_event("worker:pong", t0, t1, res["round_trips"])
    res["shape"] = shape
    return res
