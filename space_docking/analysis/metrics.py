"""Docking metrics: pure functions of a sampled run (a :class:`~space_docking.sim.Trajectory`).

The same functions serve the in-process run and a run read back from a bag, so
the two can be compared number for number. :func:`metrics_for` picks what fits a run:
these docking metrics for a fixed-target law, :func:`space_docking.tracking_run.tracking_metrics`
for a trajectory-following one.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from space_docking.analysis.docking_parts import (  # noqa: F401 (re-exported)
    CONTACT_TOLERANCE, DOCKED_TOLERANCE, PRECONTACT_TOLERANCE, docking_index, hand_kinematics,
    momentum_drift, schedule_error, schedule_of, wall_metrics)
from space_docking.analysis.metrics_se3 import docking_metrics_se3
from space_docking.sim.config import ControllerConfig, PlantConfig
from space_docking.sim.loop import Trajectory
from space_docking.tracking_run import summarize_tracking, tracking_metrics


def docking_metrics(model, t: np.ndarray, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                    target: np.ndarray, wall=None, schedule=None) -> dict[str, Any]:
    """Metrics of a docking run (DESIGN.md; issue "space robot", section 6).

    Args:
        model: the plant's model (end effector, momentum).
        t, q, v: ``(K,)``, ``(K, n)``, ``(K, n)`` states at the control instants.
        tau: ``(K, n_act)`` efforts (rows aligned with ``t``).
        target: desired hand pose ``(x, y, yaw)``.
        wall: a :class:`~space_docking.sim.config.Wall` or None (no wall metrics).
        schedule: control 2's :class:`~space_docking.control.apm.SpeedSchedule` or None.
    """
    if getattr(model, "task_dim", 3) == 6:  # a 3-D (URDF) model: the hand's pose in SE(3)
        return docking_metrics_se3(model, t, q, v, tau, target, wall, schedule)
    t = np.asarray(t, dtype=float)
    pose, twist = hand_kinematics(model, q, v)
    target = np.asarray(target, dtype=float)
    err = np.hypot(pose[:, 0] - target[0], pose[:, 1] - target[1])
    speed = np.hypot(twist[:, 0], twist[:, 1])
    # sim time is integer nanoseconds (ROS stamps): 120.0, not 120.00000000000001
    out: dict[str, Any] = {"duration": round(float(t[-1] - t[0]), 9), "samples": int(t.size)}

    if wall is not None:
        out.update(wall_metrics(wall.signed_distance(pose[:, :2]), t, speed))
    # docked: within 1 mm from some time on, to the end
    i_dock = docking_index(err)
    out["docking_time"] = None if i_dock is None else float(t[i_dock])
    out["docked"] = out["docking_time"] is not None
    out["final_distance"] = float(err[-1])
    out["final_attitude_error"] = float(abs(math.remainder(pose[-1, 2] - target[2], 2 * math.pi)))
    # deviation from the straight line start -> target
    p0 = pose[0, :2]
    line = target[:2] - p0
    L = float(np.linalg.norm(line))
    if L > 0:
        u = line / L
        rel = pose[:, :2] - p0
        out["max_path_deviation"] = float(np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0]).max())
    else:
        out["max_path_deviation"] = 0.0
    out["peak_speed"] = float(speed.max())
    out["peak_effort"] = np.abs(tau).max(axis=0).tolist()
    out["momentum_drift"] = momentum_drift(model, q, v)
    if schedule is not None:
        out["schedule_error"] = schedule_error(schedule, err, speed)
    return out


def lyapunov_increase(W: np.ndarray) -> float:
    """Largest single-step increase of ``W`` relative to ``W[0]`` (<= 0 ideally)."""
    W = np.asarray(W, dtype=float)
    if W.size < 2:
        return 0.0
    return float(np.max(np.diff(W)) / max(abs(W[0]), 1e-300))


def summarize(metrics: Mapping[str, Any]) -> str:
    """One line for a terminal."""
    if "max_error_deg" in metrics:
        return summarize_tracking(metrics)
    if "final_distance" not in metrics:
        return "no metrics (no controller configuration in the run)"
    bits = []
    iv = metrics.get("precontact_interval") if "precontact" in metrics else None
    docked = metrics.get("docking_time")
    if docked is not None and iv and docked <= iv[0]:
        # docked is "within 1 mm of the target from then on"; precontact is "beyond the wall
        # by more than 1 um": the hand can dock first and then cross by less than the 1 mm
        return (f"docked at {docked:.2f} s (within {DOCKED_TOLERANCE * 1e3:g} mm of the "
                f"target from then on), then precontact {iv[0]:.2f}-{iv[1]:.2f} s (beyond "
                f"the wall inside that {DOCKED_TOLERANCE * 1e3:g} mm), min distance "
                f"{metrics['min_signed_distance'] * 1e3:.3f} mm")
    if "precontact" in metrics:
        bits.append("precontact " + (f"{iv[0]:.2f}-{iv[1]:.2f} s" if iv else "none"))
        bits.append(f"min distance {metrics['min_signed_distance'] * 1e3:.3f} mm")
    if docked is not None:
        bits.append(f"docked at {docked:.2f} s")
    else:
        bits.append(f"not docked (final {metrics['final_distance'] * 1e3:.3f} mm)")
    if "attitude_error_deg" in metrics:  # a 3-D run
        bits.append(f"attitude error {metrics['attitude_error_deg']:.3f} deg, base turned "
                    f"{metrics['base_attitude_change_deg']:.3f} deg, "
                    f"{metrics['limit_violations']} limit violations")
    return ", ".join(bits)


def metrics_for(pc: PlantConfig, cc: ControllerConfig, traj: Trajectory,
                ref=None) -> dict[str, Any]:
    """The metrics that fit the run: docking metrics for a fixed-target law,
    tracking metrics for a trajectory-following one."""
    out: dict[str, Any] = {"controller": cc.name, "complete": traj.complete}
    if ref is not None:
        out.update(tracking_metrics(pc, cc, traj, ref))
        return out
    if "target.pose" in cc.values:
        out.update(docking_metrics(pc.model, traj.t, traj.q, traj.v, traj.tau,
                                   np.asarray(cc.values["target.pose"]), pc.wall,
                                   schedule_of(cc)))
        if "W" in traj.info and len(traj.info["W"]):
            out["lyapunov_max_increase"] = lyapunov_increase(traj.info["W"])
    return out
