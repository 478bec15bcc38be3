"""The parts the planar (:mod:`~space_docking.analysis.metrics`) and the 3-D
(:mod:`~space_docking.analysis.metrics_se3`) docking metrics share: tolerances, the hand's
kinematics along a run, the wall, docking-time and schedule figures, the momentum drift."""
from __future__ import annotations

from typing import Any

import numpy as np

from space_docking.control.apm import SpeedSchedule

PRECONTACT_TOLERANCE = 1e-6
"""[m] A signed distance below ``-PRECONTACT_TOLERANCE`` is precontact (1 um: round-off
of a docked endpoint is not contact)."""
CONTACT_TOLERANCE = 1e-4
"""[m] The endpoint "reaches the wall plane" when its distance first falls to 0.1 mm."""
DOCKED_TOLERANCE = 1e-3
"""[m] Docked: within 1 mm of the target and staying there to the end of the run."""


def _first_interval(mask: np.ndarray, t: np.ndarray):
    """``[t0, t1]`` of the first run of True in ``mask`` (t1 = last True sample of it)."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return None
    i0 = idx[0]
    after = np.flatnonzero(~mask[i0:])
    i1 = i0 + (after[0] - 1 if after.size else mask.size - 1 - i0)
    return [float(t[i0]), float(t[i1])]


def hand_kinematics(model, q: np.ndarray, v: np.ndarray):
    """Hand poses ``(K, 3)`` and twists ``(K, 3)`` of the plant's model along a run."""
    pose = np.array([model.end_effector(qk) for qk in q])
    twist = np.array([model.end_effector_velocity(qk, vk) for qk, vk in zip(q, v)])
    return pose, twist


def momentum_drift(model, q: np.ndarray, v: np.ndarray) -> float:
    """Largest change of (linear, angular) momentum over the run, relative to its scale.

    The scale of each part is the largest momentum any single body carries in the
    run (sum of |m_i v_i|, resp. |m_i r_i x v_i| + |I_i w_i|), so a run that starts
    at rest, where the total is zero, still gets a meaningful relative figure.
    """
    if not hasattr(model, "momentum"):
        return float("nan")
    P = np.array([model.momentum(qk, vk) for qk, vk in zip(q, v)])
    three_d = P.shape[1] == 6  # (linear x, y, z, angular x, y, z)
    dP = np.abs(P - P[0]).max(axis=0)
    lin_scale, ang_scale = 0.0, 0.0
    for qk, vk in zip(q[:: max(1, len(q) // 200)], v[:: max(1, len(q) // 200)]):
        ls, as_ = model.momentum_scale(qk, vk)
        lin_scale, ang_scale = max(lin_scale, ls), max(ang_scale, as_)
    n_lin = 3 if three_d else 2
    rel = [dP[i] / (lin_scale if i < n_lin else ang_scale) if (lin_scale if i < n_lin
                                                              else ang_scale) else dP[i]
           for i in range(P.shape[1])]
    return float(max(rel))


def wall_metrics(dist: np.ndarray, t: np.ndarray, speed: np.ndarray) -> dict[str, Any]:
    """Wall figures from the hand's signed distance ``dist`` ``(K,)`` [m] to the wall plane
    and its speed ``speed`` ``(K,)`` [m/s] at the times ``t``."""
    out: dict[str, Any] = {"min_signed_distance": float(dist.min()),
                           "time_of_min_signed_distance": float(t[int(np.argmin(dist))])}
    interval = _first_interval(dist < -PRECONTACT_TOLERANCE, t)
    out["precontact"] = interval is not None
    out["precontact_interval"] = interval
    reach = np.flatnonzero(dist <= CONTACT_TOLERANCE)
    out["contact_time"] = float(t[reach[0]]) if reach.size else None
    out["contact_speed"] = float(speed[reach[0]]) if reach.size else None
    return out


def docking_index(err: np.ndarray) -> int | None:
    """First sample from which the distance ``err`` [m] stays within
    :data:`DOCKED_TOLERANCE` to the end of the run; None when the last sample is outside."""
    outside = np.flatnonzero(err > DOCKED_TOLERANCE)
    if outside.size == 0:
        return 0
    if outside[-1] + 1 < err.size:
        return int(outside[-1] + 1)
    return None


def schedule_error(schedule, err: np.ndarray, speed: np.ndarray) -> float | None:
    """Largest relative gap between the hand's speed and control 2's scheduled speed on the
    schedule's plateau ``e1 < err <= e2``; None when the run never was on it."""
    plateau = (err > schedule.e1) & (err <= schedule.e2)
    if not plateau.any():
        return None
    vd = np.array([schedule.speed(x) for x in err[plateau]])
    return float(np.max(np.abs(speed[plateau] - vd) / vd))


def schedule_of(cc):
    """Control 2's speed schedule from its configuration (None for other laws)."""
    if cc is None or cc.name != "apm_control2":
        return None
    v = cc.values
    return SpeedSchedule(*v["schedule.breakpoints"], v["schedule.v_max"], v["schedule.v_min"])
