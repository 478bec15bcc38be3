"""The run of every figure in order and the ``space-docking bench`` command."""
from __future__ import annotations

import json
import os
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any, Callable

from space_docking.bench.common import _json_default, machine_info, NotAvailable, SCHEMA, SETTINGS
from space_docking.bench.processes import _bench_domain, Workers
from space_docking.bench.transport import bench_transport
from space_docking.bench.lockstep import (SCENARIO_3D, bench_lockstep, format_profile,
                                          profile_loop)
from space_docking.bench.numerics import bench_inprocess, bench_ode
from space_docking.bench.mta6 import bench_mta6
from space_docking.bench.realtime import bench_realtime_bare, bench_realtime_stack
from space_docking.bench.recorder import bench_recorder
from space_docking.bench.sweep import bench_sweep
from space_docking.bench.campaign import bench_campaign
from space_docking.bench.table import figures, format_table, _jsonable


def _section(results: dict[str, Any], key: str, fn: Callable[[], dict[str, Any]],
             log: Callable[[str], None]) -> None:
    log(f"[bench] {key} ...")
    t0 = time.monotonic()
    try:
        res = fn()
        res["available"] = True
    except NotAvailable as err:
        res = {"available": False, "reason": str(err)}
    except Exception as err:  # noqa: BLE001 - one broken figure must not hide the others
        res = {"available": False, "failure": f"{type(err).__name__}: {err}",
               "traceback": traceback.format_exc().splitlines()[-6:]}
    res["section_wall_s"] = time.monotonic() - t0
    results[key] = res
    state = "ok" if res.get("available") else res.get("reason") or res.get("failure")
    log(f"[bench] {key}: {state} ({res['section_wall_s']:.1f} s)")


def run_bench(quick: bool = False, log: Callable[[str], None] = print,
              workdir: Path | None = None, domain_id: int | None = None,
              progress: Callable[[int, int, str], None] | None = None) -> dict[str, Any]:
    """Every figure (module docstring); the JSON document that ``cmd_bench`` writes.
    ``progress(done, total, section)`` before each section and at the end."""
    s = SETTINGS["quick" if quick else "full"]
    t_start = time.monotonic()
    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    machine = machine_info()
    own = workdir is None
    work = Path(tempfile.mkdtemp(prefix="space_docking_bench_")) if own else Path(workdir)
    work.mkdir(parents=True, exist_ok=True)
    w = Workers(work, domain_id if domain_id is not None else _bench_domain())
    r: dict[str, Any] = {}
    always = lambda: True  # noqa: E731
    plan: list[tuple[str, Callable[[], dict[str, Any]], Callable[[], bool]]] = [
        ("transport", lambda: bench_transport(w, s, "before"), always),
        ("lockstep", lambda: bench_lockstep(w, s, record=False), always),
        ("lockstep_recorded", lambda: bench_lockstep(w, s, record=True), always),
        ("lockstep_js_only", lambda: bench_lockstep(w, s, False, aux_every=0), always),
        ("lockstep3d", lambda: bench_lockstep(w, s, False, scenario=SCENARIO_3D,
                                              controller="apm_control2"), always),
        ("transport_after", lambda: bench_transport(w, s, "after"), always),
        ("transport_raw", lambda: bench_transport(w, s, "raw", raw=True), always),
        ("inprocess", lambda: bench_inprocess(s), always),
        ("mta6", lambda: bench_mta6(s), always),
        ("ode", lambda: bench_ode(s), always),
        ("realtime", lambda: bench_realtime_stack(w, s), always),
        ("realtime_awake", lambda: bench_realtime_stack(w, s, awake=True), always),
        ("realtime_bare", lambda: bench_realtime_bare(w, s["bare_duration"]
                                                      or s["realtime_duration"]),
         lambda: s["bare_duration"] > 0 or not r["realtime"].get("available")),
        ("recorder", lambda: bench_recorder(w, s), always),
        ("sweep", lambda: bench_sweep(s), always),
        ("campaign", lambda: bench_campaign(quick), always),
    ]
    if quick:
        plan = [p for p in plan if p[0] != "transport_after"]
    try:
        for i, (key, fn, wanted) in enumerate(plan):
            if progress is not None:
                progress(i, len(plan), key)
            if wanted():
                _section(r, key, fn, log)
        if progress is not None:
            progress(len(plan), len(plan), "")
    finally:
        w.close()
    failed = [k for k, v in r.items() if "failure" in v]
    if own and not failed:
        shutil.rmtree(work, ignore_errors=True)
    machine["load_average_after"] = list(os.getloadavg())
    doc = {"schema": SCHEMA, "quick": quick, "settings": _jsonable(s),
           "command": "space-docking bench" + (" --quick" if quick else ""),
           "started": started, "machine": machine,
           "domain_id": w.domain_id, "results": r,
           "workdir": str(work) if (failed or not own) else None}
    doc["figures"] = figures(r)
    doc["wall_time_s"] = time.monotonic() - t_start
    return doc



def cmd_bench(args) -> int:
    """``space-docking bench [--quick] [--out FILE]``: print the table, write the JSON."""
    quick = bool(getattr(args, "quick", False))
    out = Path(getattr(args, "out", None) or "bench.json")
    if getattr(args, "profile_loop", False):
        work = Path(tempfile.mkdtemp(prefix="space_docking_profile_"))
        rows = profile_loop(work, getattr(args, "domain_id", None) or _bench_domain())
        print(format_profile(rows))
        shutil.rmtree(work, ignore_errors=True)
        return 0
    from space_docking.progress import Progress
    bar = Progress(0, "bench", "sections", integer=True)  # stderr: a bar on a terminal

    def progress(done: int, total: int, key: str) -> None:
        bar.total = float(total)
        bar.update(done, key)

    doc = run_bench(quick, log=bar.write, domain_id=getattr(args, "domain_id", None),
                    progress=progress)
    bar.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=2, default=_json_default, allow_nan=True) + "\n")
    tmp.replace(out)
    print(format_table(doc))
    print(f"wrote {out}")
    failed = [k for k, v in doc["results"].items() if "failure" in v]
    if failed:
        print(f"space-docking bench: error in {', '.join(failed)} (logs in {doc['workdir']})",
              file=sys.stderr)
        return 1
    return 0
