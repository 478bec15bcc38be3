"""Docking metrics of a 3-D run (a URDF model: the hand's pose in SE(3)).

The planar metrics of :mod:`space_docking.analysis.metrics` in 3-D, with the same names and
tolerances, plus:

- ``attitude_error_deg``: the angle between the hand's and the port's attitudes at the
  docking time (at the end when not docked) [deg];
- ``base_attitude_change_deg``: the largest angle the base (the spacecraft body) turns away
  from its initial attitude over the run [deg], the reaction the spacecraft feels;
- ``limit_violations``: samples where a joint is outside the URDF's position limits plus
  samples where an effort exceeds the URDF's effort limit (both 0 for a clean run).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from space_docking.analysis.docking_parts import (docking_index, hand_kinematics,
                                                  momentum_drift, schedule_error, wall_metrics)
from space_docking.se3 import angle_between


def docking_metrics_se3(model, t, q, v, tau, target, wall=None, schedule=None) -> dict[str, Any]:
    """Metrics of a 3-D docking run; arguments as :func:`~space_docking.analysis.metrics.
    docking_metrics` with ``target`` a pose ``(7,)`` and ``wall`` a plane."""
    t = np.asarray(t, dtype=float)
    pose, twist = hand_kinematics(model, q, v)
    target = np.asarray(target, dtype=float)
    err = np.linalg.norm(pose[:, :3] - target[:3], axis=1)
    speed = np.linalg.norm(twist[:, :3], axis=1)
    out: dict[str, Any] = {"duration": float(t[-1] - t[0]), "samples": int(t.size)}
    if wall is not None:
        out.update(wall_metrics(wall.signed_distance(pose[:, :3]), t, speed))
    i_dock = docking_index(err)
    out["docking_time"] = None if i_dock is None else float(t[i_dock])
    out["docked"] = i_dock is not None
    out["final_distance"] = float(err[-1])
    out["final_attitude_error"] = angle_between(pose[-1], target)
    at = i_dock if i_dock is not None else t.size - 1
    out["attitude_error_deg"] = math.degrees(angle_between(pose[at], target))
    out["initial_attitude_error_deg"] = math.degrees(angle_between(pose[0], target))
    # deviation from the straight line start -> port
    p0 = pose[0, :3]
    line = target[:3] - p0
    L = float(np.linalg.norm(line))
    rel = pose[:, :3] - p0
    if L > 0:
        u = line / L
        out["max_path_deviation"] = float(np.linalg.norm(rel - np.outer(rel @ u, u),
                                                         axis=1).max())
    else:
        out["max_path_deviation"] = float(np.linalg.norm(rel, axis=1).max())
    out["peak_speed"] = float(speed.max())
    out["peak_angular_speed"] = float(np.linalg.norm(twist[:, 3:], axis=1).max())
    out["peak_effort"] = np.abs(tau).max(axis=0).tolist()
    out["momentum_drift"] = momentum_drift(model, q, v)
    R0 = model.base_rotation(q[0])
    worst = 0.0
    for qk in q:
        c = (np.trace(R0.T @ model.base_rotation(qk)) - 1.0) / 2.0
        worst = max(worst, math.acos(max(-1.0, min(1.0, c))))
    out["base_attitude_change_deg"] = math.degrees(worst)
    nj = model.n_joints
    jq = q[:, -nj:]
    pos_bad = np.any((jq < model.lower_limits) | (jq > model.upper_limits), axis=1)
    eff_bad = np.any(np.abs(tau) > model.effort_limits, axis=1)
    out["limit_violations"] = int(pos_bad.sum() + eff_bad.sum())
    out["position_limit_violations"] = int(pos_bad.sum())
    out["effort_limit_violations"] = int(eff_bad.sum())
    if schedule is not None:
        out["schedule_error"] = schedule_error(schedule, err, speed)
    return out
