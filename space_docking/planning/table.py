"""A sampled joint trajectory (the look-up table) and its quintic Hermite interpolation.

The thesis replaced per-step inverse kinematics by "a look-up table for the
specified desired trajectory ... to interpolate the desired joint positions,
velocities, and accelerations at each time step"; :func:`interpolate` is that look-up:
on each interval it uses the quintic that matches position, velocity and
acceleration at both samples, so the reference is C2 and a quintic path is
reproduced exactly.

Times must not decrease; a repeated time is a jump (a step): at that time and after
it, the later sample holds. Before the first sample and after the last the
reference rests at that sample's position (zero velocity and acceleration), as a
``trajectory_msgs/JointTrajectory`` controller holds its last point.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class JointTable:
    """Samples of a joint trajectory: ``times`` ``(N,)`` [s]; ``positions``, ``velocities``,
    ``accelerations`` ``(N, n)`` [rad, rad/s, rad/s^2]; ``joint_names`` ``n`` names."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    joint_names: tuple = ("elbow_pitch", "wrist_pitch")

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float).reshape(-1)
        n = len(self.joint_names)
        arrays = {}
        for name in ("positions", "velocities", "accelerations"):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.ndim == 1 and n == 1:
                a = a[:, None]
            if a.shape != (t.size, n):
                raise ValueError(f"JointTable.{name}: shape {a.shape}, expected {(t.size, n)}")
            arrays[name] = a
        if t.size < 1 or np.any(np.diff(t) < 0.0):
            raise ValueError("JointTable.times: need >= 1 sample, not decreasing")
        object.__setattr__(self, "times", t)
        for name, a in arrays.items():
            object.__setattr__(self, name, a)
        object.__setattr__(self, "joint_names", tuple(self.joint_names))

    @property
    def start_time(self) -> float:
        return float(self.times[0])

    @property
    def end_time(self) -> float:
        return float(self.times[-1])

    def __len__(self) -> int:
        return self.times.size


def _quintics(table: JointTable):
    """Each interval's ``h`` (1 for a zero-length one, never selected) and its quintic's
    coefficients ``c0..c5`` ``(N - 1, 6, n)`` (formulas in :func:`interpolate`), computed
    once per table; with the times and the ``h`` as Python floats for the scalar look-up."""
    cached = table.__dict__.get("_quintic_cache")
    if cached is not None:
        return cached
    times, P, V, A = table.times, table.positions, table.velocities, table.accelerations
    h = times[1:] - times[:-1]
    safe_h = np.where(h > 0.0, h, 1.0)[:, None]
    p0, v0, a0 = P[:-1], V[:-1], A[:-1]
    p1, v1, a1 = P[1:], V[1:], A[1:]
    dp = p1 - p0
    hv0, hv1 = safe_h * v0, safe_h * v1
    h2a0, h2a1 = safe_h ** 2 * a0, safe_h ** 2 * a1
    c3 = 10.0 * dp - 6.0 * hv0 - 4.0 * hv1 - 1.5 * h2a0 + 0.5 * h2a1
    c4 = -15.0 * dp + 8.0 * hv0 + 7.0 * hv1 + 1.5 * h2a0 - h2a1
    c5 = 6.0 * dp - 3.0 * (hv0 + hv1) - 0.5 * (h2a0 - h2a1)
    coeffs = np.stack([p0, hv0, 0.5 * h2a0, c3, c4, c5], axis=1)
    cached = (safe_h, coeffs, times.tolist(), safe_h[:, 0].tolist())
    object.__setattr__(table, "_quintic_cache", cached)  # frozen: a cache, not a field
    return cached


def interpolate(table: JointTable, t):
    """Reference ``(qd, qd_dot, qd_ddot)`` at time(s) ``t`` [s].

    Scalar ``t`` gives ``(n,)`` arrays; an array of shape ``S`` gives ``S + (n,)``.
    On ``[t_k, t_k+1]``, with ``h = t_k+1 - t_k`` and ``u = (t - t_k) / h``, the quintic
    ``p(u) = sum c_i u^i`` with ``c0 = p0``, ``c1 = h v0``, ``c2 = h^2 a0 / 2`` and

        c3 =  10 dp - (6 v0 + 4 v1) h - (3 a0 - a1) h^2 / 2
        c4 = -15 dp + (8 v0 + 7 v1) h + (3 a0 - 2 a1) h^2 / 2
        c5 =   6 dp - 3 (v0 + v1) h   - (a0 - a1) h^2 / 2,     dp = p1 - p0

    matches ``p, v, a`` at both ends. The coefficients are computed once per table; a
    scalar ``t`` (a controller's every period) is evaluated on Python floats, the same
    operations in the same order as the array form, so both give the same bits.
    """
    if np.ndim(t) == 0 and table.times.size > 1:
        return _interpolate_scalar(table, float(t))
    t_arr = np.asarray(t, dtype=float)
    shape = t_arr.shape
    tt = t_arr.reshape(-1)
    times = table.times
    P, V, A = table.positions, table.velocities, table.accelerations
    n = P.shape[1]
    if times.size == 1:
        q = np.broadcast_to(P[0], (tt.size, n)).copy()
        z = np.zeros_like(q)
        return q.reshape(shape + (n,)), z.reshape(shape + (n,)), z.reshape(shape + (n,))
    safe_hs, coeffs, _, _ = _quintics(table)
    k = np.searchsorted(times, tt, side="right") - 1
    before, after = k < 0, k >= times.size - 1
    k = np.clip(k, 0, times.size - 2)
    # a zero-length interval is never selected inside the range (side="right")
    safe_h = safe_hs[k]
    u = np.clip((tt - times[k]) / safe_h[:, 0], 0.0, 1.0)[:, None]
    c = coeffs[k]
    c0, c1, c2, c3, c4, c5 = (c[:, i] for i in range(6))
    q = c0 + u * (c1 + u * (c2 + u * (c3 + u * (c4 + u * c5))))
    qd = (c1 + u * (2.0 * c2 + u * (3.0 * c3 + u * (4.0 * c4 + u * 5.0 * c5)))) / safe_h
    qdd = (2.0 * c2 + u * (6.0 * c3 + u * (12.0 * c4 + u * 20.0 * c5))) / safe_h ** 2
    # outside the table: rest at the first / last sample
    if np.any(before):
        q[before], qd[before], qdd[before] = P[0], 0.0, 0.0
    if np.any(after):
        q[after], qd[after], qdd[after] = P[-1], 0.0, 0.0
        at_end = after & (tt == times[-1])  # exactly the last sample: its own rates
        q[at_end], qd[at_end], qdd[at_end] = P[-1], V[-1], A[-1]
    out = shape + (n,)
    return q.reshape(out), qd.reshape(out), qdd.reshape(out)


def _interpolate_scalar(table: JointTable, t: float):
    """:func:`interpolate` at one time: a tenth of the array form's cost (a 1 kHz
    controller's every period), the same bits."""
    _, coeffs, times, hs = _quintics(table)
    P = table.positions
    k = bisect_right(times, t) - 1
    if k < 0 or k >= len(times) - 1:  # outside: rest at the first / last sample
        if k >= 0 and t == times[-1]:
            return P[-1].copy(), table.velocities[-1].copy(), table.accelerations[-1].copy()
        z = np.zeros(P.shape[1])
        return (P[0] if k < 0 else P[-1]).copy(), z, z.copy()
    h = hs[k]
    u = (t - times[k]) / h
    u = 0.0 if u < 0.0 else 1.0 if u > 1.0 else u
    h2 = h * h
    q, qd, qdd = [], [], []
    for a0, a1, a2, a3, a4, a5 in zip(*coeffs[k].tolist()):
        q.append(a0 + u * (a1 + u * (a2 + u * (a3 + u * (a4 + u * a5)))))
        qd.append((a1 + u * (2.0 * a2 + u * (3.0 * a3 + u * (4.0 * a4 + u * 5.0 * a5)))) / h)
        qdd.append((2.0 * a2 + u * (6.0 * a3 + u * (12.0 * a4 + u * 20.0 * a5))) / h2)
    return np.array(q), np.array(qd), np.array(qdd)
