"""Figures of a 3-D docking run (a URDF model): the planar report's figures in SE(3).

Signed distance of the docking point to the wall plane against time, speed against the
remaining distance with the desired schedule, the attitude error against time, and the
motion in 3-D (the arm's joint origins every 3 s, the docking point's path, the port and a
patch of the wall plane).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from space_docking.analysis.docking_parts import hand_kinematics
from space_docking.analysis.plotting import _label as label, _plt, _save as save
from space_docking.analysis.plotting import speed_distance_figure, wall_distance_figure
from space_docking.se3 import angle_between


def docking_figures_se3(run, out: Path, figures: list, title: str, schedule) -> None:
    """Figures into ``out`` (appended to ``figures``); ``schedule`` is control 2's speed
    schedule or None. The efforts and W figures are the planar report's (analysis/report.py)."""
    plt = _plt()
    tr, pc, cc = run.trajectory, run.plant, run.controller
    model = pc.model
    pose, twist = hand_kinematics(model, tr.q, tr.v)
    target = np.asarray(cc.values["target.pose"], dtype=float)
    err = np.linalg.norm(pose[:, :3] - target[:3], axis=1)
    speed = np.linalg.norm(twist[:, :3], axis=1)
    wall = pc.wall

    if wall is not None:
        wall_distance_figure(tr.t, wall.signed_distance(pose[:, :3]), "wall plane",
                             f"{title}: docking point to the wall plane",
                             out / "distance.png", figures)
    speed_distance_figure(err, speed, schedule, "docking point",
                          "distance to the port |pd - ph| [m]",
                          f"{title}: speed against distance", out / "speed_vs_distance.png",
                          figures)

    att = np.degrees([angle_between(p, target) for p in pose])
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(tr.t, att, label="attitude error |log(R_d R^T)|")
    ax.set_yscale("symlog", linthresh=0.01)
    label(ax, "time [s]", "attitude error [deg]", f"{title}: attitude error")
    save(fig, out / "attitude_error.png", figures)

    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    step = max(1, int(round(3.0 / max(pc.dt, 1e-12))))
    idx = list(range(0, tr.t.size, step))
    if idx[-1] != tr.t.size - 1:
        idx.append(tr.t.size - 1)
    cmap = plt.get_cmap("viridis")
    for n, k in enumerate(idx):
        pts = model.joint_positions(tr.q[k])
        ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color=cmap(n / max(1, len(idx) - 1)),
                ms=2, lw=1.0)
    ax.plot(pose[:, 0], pose[:, 1], pose[:, 2], "r-", lw=1.0, label="docking point path")
    ax.plot([target[0]], [target[1]], [target[2]], "k*", ms=10, label="port")
    if wall is not None:
        n_ = wall.normal
        a = np.cross(n_, [1.0, 0.0, 0.0] if abs(n_[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(n_, a)
        s = 0.1
        corners = np.array([wall.point + s * (i * a + j * b)
                            for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])
        ax.plot(corners[:, 0], corners[:, 1], corners[:, 2], "k-", lw=1.5, label="wall plane")
    lims = np.array([ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()])
    ax.set_box_aspect(lims[:, 1] - lims[:, 0])  # equal scales: lengths and angles as they are
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{title}: motion every 3 s", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, out / "motion3d.png", figures)
