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
from typing import Any, Callable, Sequence

from space_docking.errors import ConfigError
from space_docking.bench.common import _json_default, machine_info, NotAvailable, SCHEMA, SETTINGS
from space_docking.bench.processes import _bench_domain, Workers
from space_docking.bench.transport import bench_transport
from space_docking.bench.lockstep import (bench_lockstep, bench_lockstep3d, format_profile,
                                          profile_loop)
from space_docking.bench.numerics import bench_inprocess, bench_ode
from space_docking.bench.mta6 import bench_mta6
from space_docking.bench.realtime import (bench_realtime_bare, bench_realtime_mta6,
                                         bench_realtime_stack)
from space_docking.bench.recorder import bench_recorder, bench_recorder_paced
from space_docking.bench.sweep import bench_sweep
from space_docking.bench.campaign import bench_campaign
from space_docking.bench.table import figures, format_table, _jsonable


def _section(results: dict[str, Any], key: str, fn: Callable[[], dict[str, Any]],
             log: Callable[[str], None], only: Sequence[str] | None = None) -> None:
    """Run section ``key`` (one that fails or is not available says so in its result);
    skipped when ``only`` is given and does not name it."""
    if only is not None and key not in only:
        return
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


SECTIONS = ("transport", "lockstep", "lockstep_recorded", "lockstep_js_only", "lockstep3d",
            "transport_3d",
            "transport_after", "transport_raw", "inprocess", "mta6", "ode", "realtime",
            "realtime_awake", "realtime_bare", "mta6_realtime", "recorder", "recorder_1khz",
            "sweep", "campaign")
"""The sections of a run, in order (``--only`` picks some)."""


def parse_only(text: str | None) -> tuple[str, ...] | None:
    """``--only A,B``: the sections named, checked; None for every section."""
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in SECTIONS]
    if bad or not names:
        raise ConfigError(f"--only {text!r}: expected sections separated by commas among "
                          f"{', '.join(SECTIONS)}")
    return names


def run_bench(quick: bool = False, log: Callable[[str], None] = print,
              workdir: Path | None = None, domain_id: int | None = None,
              only: Sequence[str] | None = None,
              progress: Callable[[int, int, str], None] | None = None) -> dict[str, Any]:
    """Every figure (module docstring), or the sections in ``only``; the JSON document
    that ``cmd_bench`` writes. ``progress(done, total, section)`` before each section and
    at the end."""
    s = SETTINGS["quick" if quick else "full"]
    t_start = time.monotonic()
    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    machine = machine_info()
    own = workdir is None
    work = Path(tempfile.mkdtemp(prefix="space_docking_bench_")) if own else Path(workdir)
    work.mkdir(parents=True, exist_ok=True)
    w = Workers(work, domain_id if domain_id is not None else _bench_domain())
    r: dict[str, Any] = {}
    todo = [k for k in SECTIONS if (only is None or k in only)
            and not (quick and k == "transport_after")]
    started_sections: list[str] = []

    def section(results, key, fn, log, only):  # _section, with progress
        if progress is not None and key in todo:
            progress(len(started_sections), len(todo), key)
            started_sections.append(key)
        _section(results, key, fn, log, only)

    try:
        section(r, "transport", lambda: bench_transport(w, s, "before"), log, only)
        section(r, "lockstep", lambda: bench_lockstep(w, s, record=False), log, only)
        section(r, "lockstep_recorded", lambda: bench_lockstep(w, s, record=True), log, only)
        section(r, "lockstep_js_only", lambda: bench_lockstep(w, s, False, aux_every=0), log,
                 only)
        section(r, "lockstep3d", lambda: bench_lockstep3d(w, s), log, only)
        section(r, "transport_3d", lambda: bench_transport(w, s, "3d", raw=True,
                                                            shape="3d"), log, only)
        if not quick:
            section(r, "transport_after", lambda: bench_transport(w, s, "after"), log, only)
        section(r, "transport_raw", lambda: bench_transport(w, s, "raw", raw=True), log, only)
        section(r, "inprocess", lambda: bench_inprocess(s), log, only)
        section(r, "mta6", lambda: bench_mta6(s), log, only)
        section(r, "ode", lambda: bench_ode(s), log, only)
        section(r, "realtime", lambda: bench_realtime_stack(w, s), log, only)
        section(r, "realtime_awake", lambda: bench_realtime_stack(w, s, awake=True), log,
                 only)
        if s["bare_duration"] > 0 or not r.get("realtime", {}).get("available"):
            section(r, "realtime_bare",
                     lambda: bench_realtime_bare(w, s["bare_duration"] or s["realtime_duration"]),
                     log, only)
        section(r, "mta6_realtime", lambda: bench_realtime_mta6(w, s), log, only)
        section(r, "recorder", lambda: bench_recorder(w, s), log, only)
        section(r, "recorder_1khz", lambda: bench_recorder_paced(w, s), log, only)
        section(r, "sweep", lambda: bench_sweep(s), log, only)
        section(r, "campaign", lambda: bench_campaign(quick), log, only)
        if progress is not None:
            progress(len(todo), len(todo), "")
    finally:
        w.close()
    failed = [k for k, v in r.items() if "failure" in v]
    if own and not failed:
        shutil.rmtree(work, ignore_errors=True)
    machine["load_average_after"] = list(os.getloadavg())
    doc = {"schema": SCHEMA, "quick": quick, "settings": _jsonable(s),
           "command": "space-docking bench" + (" --quick" if quick else "")
           + (f" --only {','.join(only)}" if only is not None else ""),
           "only": list(only) if only is not None else None,
           "started": started, "machine": machine,
           "domain_id": w.domain_id, "results": r,
           "workdir": str(work) if (failed or not own) else None}
    doc["figures"] = figures(r)
    if only is not None:  # the sections not run: no row
        doc["figures"] = [f for f in doc["figures"] if not (f["value"] is None
                                                           and f["note"] == "not run")]
    doc["wall_time_s"] = time.monotonic() - t_start
    return doc



def cmd_bench(args) -> int:
    """``space-docking bench [--quick] [--out FILE]``: print the table, write the JSON."""
    quick = bool(getattr(args, "quick", False))
    out = Path(getattr(args, "out", None) or "bench.json")
    if getattr(args, "profile_loop", None):
        work = Path(tempfile.mkdtemp(prefix="space_docking_profile_"))
        rows = profile_loop(work, getattr(args, "domain_id", None) or _bench_domain(),
                            scenario=args.profile_loop)
        print(format_profile(rows))
        shutil.rmtree(work, ignore_errors=True)
        return 0
    only = parse_only(getattr(args, "only", None))
    from space_docking.progress import Progress
    bar = Progress(0, "bench", "sections", integer=True)  # stderr: a bar on a terminal

    def progress(done: int, total: int, key: str) -> None:
        bar.total = float(total)
        bar.update(done, key)

    doc = run_bench(quick, log=bar.write, domain_id=getattr(args, "domain_id", None),
                    only=only, progress=progress)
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
