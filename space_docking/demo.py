"""The demo: the docking study of Matsuzaki et al. reproduced over DDS, control 1 vs control 2.

Runs the reference scenario with each law as separate plant, controller and
recorder processes (lockstep, loopback only, a domain of its own), records a bag
of each, writes both reports and a side-by-side comparison figure, and prints a
table of the metrics.
"""
from __future__ import annotations

import os
from pathlib import Path

from space_docking.analysis.from_bag import load_run
from space_docking.analysis.report import comparison_figure, report_bag
from space_docking.errors import SpaceDockingError
from space_docking.run import launch_scenario, write_json

RUNS = (("control 1", "space_robot_control1"), ("control 2", "space_robot_control2"))


def _fmt(value, unit="", scale=1.0, digits=3) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v, "", scale, digits) for v in value) + "]" + unit
    return f"{value * scale:.{digits}g}{unit}"


def table(rows: dict[str, dict]) -> str:
    """The metrics of each law side by side, as text."""
    lines = [
        ("precontact", lambda m: _fmt(m.get("precontact"))),
        ("precontact interval [s]", lambda m: _fmt(m.get("precontact_interval"), digits=4)),
        ("min signed distance [mm]", lambda m: _fmt(m.get("min_signed_distance"), scale=1e3)),
        ("contact speed [m/s]", lambda m: _fmt(m.get("contact_speed"))),
        ("docking time [s]", lambda m: _fmt(m.get("docking_time"), digits=4)),
        ("final distance [mm]", lambda m: _fmt(m.get("final_distance"), scale=1e3)),
        ("max path deviation [mm]", lambda m: _fmt(m.get("max_path_deviation"), scale=1e3)),
        ("peak effort [N m]", lambda m: _fmt(m.get("peak_effort"))),
        ("momentum drift [rel]", lambda m: _fmt(m.get("momentum_drift"), digits=2)),
        ("schedule error [rel]", lambda m: _fmt(m.get("schedule_error"), digits=2)),
    ]
    names = list(rows)
    w0 = max(len(k) for k, _ in lines)
    cols = {n: [f(rows[n]) for _, f in lines] for n in names}
    widths = {n: max(len(n), *(len(c) for c in cols[n])) for n in names}
    out = [f"{'':{w0}}  " + "  ".join(f"{n:>{widths[n]}}" for n in names)]
    for i, (label, _) in enumerate(lines):
        out.append(f"{label:{w0}}  " + "  ".join(f"{cols[n][i]:>{widths[n]}}" for n in names))
    return "\n".join(out)


def run_demo(out: Path, short: bool = False, domain_id: int | None = None) -> int:
    """``make demo``: both reference runs over DDS, bags, reports, comparison, table."""
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    overrides = {"plant_simulator": {"duration": 5.0}} if short else None
    metrics, runs = {}, {}
    for i, (label, scenario) in enumerate(RUNS):
        run_dir = out / scenario
        print(f"[{i + 1}/{len(RUNS)}] {label}: {scenario} over DDS (plant, controller, recorder "
              "as processes; loopback only)", flush=True)
        res = launch_scenario(scenario, run_dir, overrides, domain_id=domain_id,
                              progress=lambda line: print(f"    sim {line}", flush=True))
        if not res.ok:
            from space_docking.run import last_line
            raise SpaceDockingError(f"{scenario}: plant_simulator exited with code "
                                    f"{res.returncodes.get('plant_simulator')}: "
                                    f"{last_line(res.logs['plant_simulator'])}")
        rep = report_bag(res.bag, run_dir)
        metrics[label] = rep.metrics
        runs[label] = load_run(res.bag)
        print(f"    done in {res.wall_time:.1f} s wall: bag {res.bag}, {len(rep.figures)} "
              "figures", flush=True)
        for note in rep.notes:
            print(f"    note: {note}", flush=True)
    fig = comparison_figure(runs, out)
    write_json(out / "summary.json", metrics)
    text = table(metrics)
    (out / "summary.txt").write_text(text + "\n")
    print()
    print("Soft docking of the space robot (Matsuzaki et al., Fig. 4), over DDS:")
    print(text)
    print()
    print(f"comparison figure: {fig}")
    print(f"everything is in {out}")
    return 0
