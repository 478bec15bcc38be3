"""Reports from a bag alone: ``metrics.json`` and figures (PNG, matplotlib Agg).

Docking runs get the paper's figures: signed distance against time (Fig. 4c),
speed against distance with the desired schedule (Fig. 4a/4b), the motion every
3 s with wall and target (Fig. 3b/3c), the path against the straight line, joint
efforts and the Lyapunov function W. Every bag of the stack also gets each
joint's position, velocity and effort against time.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from space_docking.analysis.from_bag import RecordedRun, load_run
from space_docking.analysis.docking_parts import hand_kinematics, schedule_of
from space_docking.analysis.health import event_line, health_events, health_summary
from space_docking.analysis.metrics import metrics_for
from space_docking.analysis.plotting import (_label, _plt, _save, speed_distance_figure,
                                             wall_distance_figure)
from space_docking.analysis.report_se3 import docking_figures_se3
from space_docking.jsonfile import write_json
from space_docking.tracking_run import reference_from_bag, tracking_errors


@dataclass
class Report:
    out: Path
    metrics: dict[str, Any]
    figures: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def generic_figures(run: RecordedRun, out: Path, figures: list[Path], title: str) -> None:
    """Position, velocity and effort of every joint against time."""
    plt = _plt()
    tr = run.trajectory
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    base = len(tr.joint_names) - len(tr.actuated_joints)
    vnames = getattr(run.plant.model, "velocity_names", tr.joint_names) if run.plant \
        else tr.joint_names  # a free flyer: nv != nq
    # one colour per joint in all three panels (the effort panel has the actuated ones only)
    colour = {name: f"C{i % 10}" for i, name in enumerate(tr.joint_names)}
    for i, name in enumerate(vnames):
        colour.setdefault(name, f"C{(len(tr.joint_names) + i) % 10}")
    for j, name in enumerate(tr.joint_names):
        unit = "m" if name in ("base_x", "base_y", "base_z") or name.startswith("slant") \
            else ("1" if name.startswith("base_q") else "rad")
        axes[0].plot(tr.t, tr.q[:, j], color=colour[name], label=f"{name} [{unit}]")
    for j, name in enumerate(vnames[:tr.v.shape[1]]):
        axes[1].plot(tr.t, tr.v[:, j], color=colour[name], label=name)
    for j, name in enumerate(tr.actuated_joints):
        axes[2].plot(tr.t, tr.tau[:, j], color=colour.get(name), label=name)
    axes[0].set_ylabel("position [m or rad]")
    axes[1].set_ylabel("velocity [m/s or rad/s]")
    axes[2].set_ylabel("effort [N m or N]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title(f"{title}: joints ({base} base coordinates, "
                      f"{len(tr.actuated_joints)} actuated)")
    _save(fig, out / "joints.png", figures)


def docking_figures(run: RecordedRun, out: Path, figures: list[Path], title: str) -> None:
    plt = _plt()
    tr, pc, cc = run.trajectory, run.plant, run.controller
    model = pc.model
    if getattr(model, "task_dim", 3) == 6:  # a 3-D (URDF) model
        docking_figures_se3(run, out, figures, title, schedule_of(cc))
        _effort_and_lyapunov_figures(tr, out, figures, title, "effort [N m]",
                                     "Lyapunov function W")
        return
    pose, twist = hand_kinematics(model, tr.q, tr.v)
    target = np.asarray(cc.values["target.pose"])
    err = np.hypot(pose[:, 0] - target[0], pose[:, 1] - target[1])
    speed = np.hypot(twist[:, 0], twist[:, 1])
    wall = pc.wall
    sched = schedule_of(cc)

    if wall is not None:
        wall_distance_figure(tr.t, wall.signed_distance(pose[:, :2]), "wall",
                             f"{title}: distance of the endpoint to the wall (cf. Fig. 4c)",
                             out / "distance.png", figures)
    speed_distance_figure(err, speed, sched, "endpoint", "distance to the target |pd - ph| [m]",
                          f"{title}: speed against distance (cf. Fig. 4a/4b)",
                          out / "speed_vs_distance.png", figures)

    # stroboscopic motion every 3 s
    fig, ax = plt.subplots(figsize=(8, 6))
    step = max(1, int(round(3.0 / max(pc.dt, 1e-12))))
    idx = list(range(0, tr.t.size, step))
    if idx[-1] != tr.t.size - 1:
        idx.append(tr.t.size - 1)
    segs_fn = getattr(model, "segments", None)
    cmap = plt.get_cmap("viridis")
    for n, k in enumerate(idx):
        color = cmap(n / max(1, len(idx) - 1))
        if segs_fn is not None:
            for seg in segs_fn(tr.q[k]):
                ax.plot(seg[:, 0], seg[:, 1], color=color, lw=1.0)
        else:
            pts = model.joint_positions(tr.q[k])
            ax.plot(pts[:, 0], pts[:, 1], "-o", color=color, ms=2, lw=1.0)
    ax.plot(pose[:, 0], pose[:, 1], "r-", lw=0.8, label="endpoint path")
    ax.plot(*target[:2], "k*", ms=10, label="target")
    if wall is not None:
        tdir = np.array([-wall.normal[1], wall.normal[0]])
        ends = np.array([wall.point - 1.5 * tdir, wall.point + 1.5 * tdir])
        ax.plot(ends[:, 0], ends[:, 1], "k-", lw=3, label="wall")
    ax.set_aspect("equal")
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize
    times = tr.t[idx]
    sm = ScalarMappable(norm=Normalize(float(times[0]), float(max(times[-1], times[0] + 1e-9))),
                        cmap=cmap)
    fig.colorbar(sm, ax=ax, label="time of the drawn configuration [s]", shrink=0.8)
    _label(ax, "x [m]", "y [m]", f"{title}: motion every 3 s (cf. Fig. 3b/3c)", fontsize=8)
    _save(fig, out / "motion.png", figures)

    # path against the straight line
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(pose[:, 0], pose[:, 1], label="endpoint path")
    ax.plot([pose[0, 0], target[0]], [pose[0, 1], target[1]], "k--", label="straight line")
    ax.plot(*target[:2], "k*", ms=10, label="target")
    ax.set_aspect("equal")
    _label(ax, "x [m]", "y [m]", f"{title}: endpoint path")
    _save(fig, out / "path.png", figures)

    _effort_and_lyapunov_figures(tr, out, figures, title, "effort [N m or N]",
                                 "Lyapunov function W (Eq. 11)")


def _effort_and_lyapunov_figures(tr, out: Path, figures: list[Path], title: str,
                                 effort_label: str, lyapunov_title: str) -> None:
    """Joint efforts against time, and the Lyapunov function W (when the law reported it)
    on a log axis: the planar and the 3-D docking figures end with these two."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4))
    for j, name in enumerate(tr.actuated_joints):
        ax.plot(tr.t, tr.tau[:, j], label=name)
    _label(ax, "time [s]", effort_label, f"{title}: joint efforts")
    _save(fig, out / "efforts.png", figures)

    if "W" in tr.info:
        fig, ax = plt.subplots(figsize=(8, 4))
        # a log axis (W = T + V >= 0): symlog's switch to linear below its threshold drew a
        # kink that looked like an event; values <= 0 (W exactly 0 at rest on the target)
        # are left out of the curve instead
        def positive(x):
            x = np.asarray(x, dtype=float)
            return np.where(x > 0, x, np.nan)
        ax.plot(tr.t, positive(tr.info["W"]), label="W = T + V")
        if "V" in tr.info:
            ax.plot(tr.t, positive(tr.info["V"]), "--", label="V (potential)")
        ax.set_yscale("log")
        _label(ax, "time [s]", "energy [J]", f"{title}: {lyapunov_title}")
        _save(fig, out / "lyapunov.png", figures)


def tracking_figures(run: RecordedRun, ref, out: Path, figures: list[Path], title: str) -> None:
    """Desired against actual joint angles, and the tracking error, in degrees."""
    plt = _plt()
    tr = run.trajectory
    n = len(tr.actuated_joints)
    qd = np.array([np.asarray(ref(t)[0], dtype=float) for t in tr.t])
    err = tracking_errors(tr, ref)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for j, name in enumerate(tr.actuated_joints):
        (line,) = a1.plot(tr.t, np.degrees(tr.q[:, -n + j]), label=f"{name}")
        a1.plot(tr.t, np.degrees(qd[:, j]), "--", color=line.get_color(),
                label=f"{name} desired")
        a2.plot(tr.t, np.degrees(err[:, j]), label=name)
    a1.set_ylabel("angle [deg]")
    a1.set_title(f"{title}: joint tracking ({run.controller.name})")
    a2.set_ylabel("error q - qd [deg]")
    a2.set_xlabel("time [s]")
    a2.set_yscale("symlog", linthresh=1e-3)
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    _save(fig, out / "tracking.png", figures)


REPORT_STAGES = ("reading the run", "metrics and figures", "diagnostics", "motion.gif",
                 "time series figures")
"""What :func:`report_bag` does, in order (its ``progress`` callback gets these)."""


def report_bag(bag: str | Path, out: str | Path, draw: bool = True,
               progress: Callable[[int, int, str], None] | None = None) -> Report:
    """Metrics and figures for ``bag`` into folder ``out`` (``draw=False``: metrics.json
    only, as ``launch --no-figures`` and a campaign's DDS cases want).
    ``progress(done, total, stage)`` before each of :data:`REPORT_STAGES` and at the end."""
    def stage(i: int) -> None:
        if progress is not None:
            progress(i, len(REPORT_STAGES), REPORT_STAGES[i] if i < len(REPORT_STAGES) else "")

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stage(0)
    run = load_run(bag)
    stage(1)
    title = run.metadata.get("scenario", Path(bag).name)
    figures: list[Path] = []
    notes: list[str] = []
    tr = run.trajectory
    if not tr.complete:
        notes.append(f"the run is cut short: {tr.note or 'incomplete'}; it covers "
                     f"{run.sim_time:.3f} s of sim time")
    metrics: dict[str, Any] = {}
    if run.plant is not None and run.controller is not None:
        ref = None
        if getattr(run.controller, "name", "") and "target.pose" not in run.controller.values:
            try:
                ref = reference_from_bag(run, bag)
            except (ImportError, AttributeError):
                ref = None
        ok = ~np.isnan(tr.tau).any(axis=1)
        if not ok.all():
            notes.append(f"{int((~ok).sum())} states have no recorded effort_command")
        metrics = metrics_for(run.plant, run.controller, tr, ref)
        if not draw:
            pass
        elif "target.pose" in run.controller.values:
            docking_figures(run, out, figures, title)
        elif ref is not None:
            tracking_figures(run, ref, out, figures, title)
    metrics.update({"bag": str(bag), "complete": tr.complete, "sim_time": run.sim_time,
                    "states": int(tr.t.size), "duplicate_states": run.duplicates,
                    "recovered": run.recovered, "truncated": run.truncated})
    if tr.note:
        metrics["note"] = tr.note
    if run.plant_report is not None:
        metrics["plant_report"] = run.plant_report
    from space_docking.bag import read_bag
    stage(2)
    whole = read_bag(bag)
    events = health_events(whole)  # every WARN and ERROR on /diagnostics, with its time
    metrics["diagnostics"] = {"summary": health_summary(whole), "events": events}
    notes += [event_line(ev) for ev in events]
    stage(3)
    if draw:
        from space_docking.analysis.animation import motion_gif
        gif, how = motion_gif(whole, out / "motion.gif", title)
        if gif is not None:
            figures.append(gif)
            notes.append(f"animation: {gif} ({how})")
        elif "/markers" in " ".join(whole.topics):
            notes.append(f"no motion.gif: {how}")
    stage(4)
    if draw:
        generic_figures(run, out, figures, title)
    write_json(out / "metrics.json", metrics)
    stage(len(REPORT_STAGES))
    return Report(out, metrics, figures, notes)


def comparison_figure(runs: dict[str, RecordedRun], out: Path) -> Path:
    """Control laws side by side: distance against time and speed against distance."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 4.5))
    sched = None
    for label, run in runs.items():
        pc, cc, tr = run.plant, run.controller, run.trajectory
        pose, twist = hand_kinematics(pc.model, tr.q, tr.v)
        target = np.asarray(cc.values["target.pose"])
        err = np.hypot(pose[:, 0] - target[0], pose[:, 1] - target[1])
        speed = np.hypot(twist[:, 0], twist[:, 1])
        (line,) = a1.plot(tr.t, pc.wall.signed_distance(pose[:, :2]) * 1e3, label=label)
        dist = pc.wall.signed_distance(pose[:, :2])
        neg = dist < -1e-6
        if neg.any():
            i0 = int(np.argmax(neg))
            after = np.flatnonzero(~neg[i0:])
            i1 = i0 + (after[0] - 1 if after.size else neg.size - 1 - i0)
            a1.axvspan(tr.t[i0], tr.t[i1], color=line.get_color(), alpha=0.15,
                       label=f"{label}: precontact {tr.t[i0]:.1f}-{tr.t[i1]:.1f} s")
        a2.plot(err, speed, label=label, color=line.get_color())
        sched = sched or schedule_of(cc)
    if sched is not None:
        d = np.linspace(0.0, sched.e_ini * 1.02, 300)
        a2.plot(d, [sched.speed(x) for x in d], "k--", label="schedule vd(d) (Table 3)")
    a1.axhline(0.0, color="k", lw=0.8)
    _label(a1, "time [s]", "signed distance to the wall [mm]",
           "Distance to the wall (cf. Fig. 4c)", fontsize=8)
    a2.invert_xaxis()
    _label(a2, "distance to the target [m]", "endpoint speed [m/s]",
           "Speed against distance (cf. Fig. 4a/4b)", fontsize=8)
    path = out / "comparison.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["Report", "report_bag", "comparison_figure", "load_run"]
