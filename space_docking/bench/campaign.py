"""(h) campaign: the Dask engine's throughput with 1 and 2 workers, and its per-case
overhead, on 60 s docking cases (``space_robot_control2``, the gain kp varied).

- ``compute_per_case_s``: each case run alone in this process (``simulate_scenario``),
  the mean wall time: the case's own compute;
- for 1 and 2 local workers (a LocalCluster started beforehand, not timed): the wall time
  from the first submission to the last record written (``Summary.cases_wall``), the
  throughput (cases per second) and the per-case overhead of the engine,
  ``(workers * cases_wall - sum of the cases' own wall times in the workers) / cases``:
  scheduling, pickling the job, sending the record back, writing it atomically;
- ``speedup_2_over_1``: throughput with 2 workers over 1 (target >= 1.7 on 2 cores);
- ``overhead_share``: 1 worker's overhead per case over the case's compute (target
  <= 5 %);
- ``core_share``: the CPU time the workers' cases got over ``workers * cases_wall``:
  below 1 when other processes hold the cores (a speedup below 2 is then the machine's,
  not the engine's).
The cluster's start-up (``cluster_start_s``) is reported apart: it is paid once per
campaign, not per case.
"""
from __future__ import annotations

import io
import tempfile
import time
from pathlib import Path
from typing import Any

from space_docking.bench.common import TARGETS, NotAvailable

SETTINGS = {"quick": {"cases": 2, "duration": 5.0}, "full": {"cases": 8, "duration": 60.0}}


def _spec_text(cases: int, duration: float) -> str:
    kps = ", ".join(f"{120.0 + 120.0 * i / max(1, cases - 1):.6f}" for i in range(cases))
    return (f"scenario: space_robot_control2\nset:\n  plant_simulator.duration: {duration!r}\n"
            f"grid:\n  apm_control2.gains.kp: [{kps}]\n"
            "metrics: [docking_time, min_signed_distance]\n"
            "success: {min_signed_distance: '> -1e-4'}\n")


def bench_campaign(quick: bool = False) -> dict[str, Any]:
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise NotAvailable("dask[distributed] is not installed (pip install "
                           "'space_docking[campaign]')") from None
    from space_docking.campaign.engine import connect, run_campaign
    from space_docking.campaign.spec import parse_spec
    from space_docking.run import simulate_scenario

    s = SETTINGS["quick" if quick else "full"]
    spec = parse_spec(_spec_text(s["cases"], s["duration"]))
    alone = []
    for case in spec.cases:
        t0 = time.perf_counter()
        simulate_scenario(spec.scenario, case.overrides, case.controller)
        alone.append(time.perf_counter() - t0)
    compute = sum(alone) / len(alone)
    out: dict[str, Any] = {"cases": len(spec.cases), "case_duration_s": s["duration"],
                           "compute_per_case_s": compute}
    with tempfile.TemporaryDirectory(prefix="space_docking_bench_campaign_") as tmp:
        for n in (1, 2):
            t0 = time.monotonic()
            client, cluster = connect(None, n)
            start = time.monotonic() - t0
            client.close()
            cluster.close()
            summary = run_campaign(spec, Path(tmp) / f"w{n}", workers=n, stream=io.StringIO())
            own = sum(r["wall_time"] for r in summary.rows)
            recs = summary_records(Path(tmp) / f"w{n}")
            cpu = sum(r["cpu_time"] for r in recs)
            out[f"workers_{n}"] = {
                "cluster_start_s": start, "cases_wall_s": summary.cases_wall,
                "cases_per_s": len(spec.cases) / summary.cases_wall,
                "case_wall_in_worker_s": own / len(spec.cases),
                "overhead_per_case_s": (n * summary.cases_wall - own) / len(spec.cases),
                "cpu_per_case_s": cpu / len(spec.cases),
                "core_share": cpu / (n * summary.cases_wall)}
    w1, w2 = out["workers_1"], out["workers_2"]
    out["speedup_2_over_1"] = w2["cases_per_s"] / w1["cases_per_s"]
    out["overhead_share"] = w1["overhead_per_case_s"] / compute
    out["targets"] = {k: {"target": f"{op} {v:g}", "value": out[k.replace("campaign_", "")],
                          "met": (out[k.replace("campaign_", "")] >= v) if op == ">="
                          else (out[k.replace("campaign_", "")] <= v)}
                      for k, (op, v) in TARGETS.items() if k.startswith("campaign_")}
    return out


def summary_records(out: Path) -> list[dict]:
    from space_docking.campaign.results import Store
    return Store(out).records()


def main(argv=None) -> int:
    """This figure alone, as JSON: ``python -c "from space_docking.bench.campaign import
    main; main()"`` (not ``-m``: the spawned workers would import this module as their
    ``__main__`` a second time)."""
    import argparse
    import json
    import os
    p = argparse.ArgumentParser(prog="space_docking.bench.campaign")
    p.add_argument("--quick", action="store_true")
    a = p.parse_args(argv)
    load = os.getloadavg()
    res = bench_campaign(a.quick)
    res["load_average_before_after"] = [list(load), list(os.getloadavg())]
    print(json.dumps(res, indent=1))
    return 0

