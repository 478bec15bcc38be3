"""Pose paths of the wind-tunnel model for the six-joint arm: numerical IK inside the
position limits, rates from the Jacobian, the rate policy (pure numpy + scipy, no ROS).

The path (:class:`AttitudeSweep`): the model's centre held at ``center`` [m] (world) while
its attitude turns through one aerodynamic angle::

    R(t) = Rz(beta(t)) Rx(alpha(t)) R_ref,    angle(t) = a0 + (a1 - a0) (1 - cos(2 pi t / T)) / 2

``alpha`` (angle of attack) pitches the model about the world's ``x`` (the horizontal
axis across the tunnel; positive nose up), ``beta`` (sideslip) yaws it about the world's
``z``; the swept angle goes ``a0 -> a1 -> a0`` over the period ``T`` (at rest at both
ends), the other is held. ``R_ref`` is the model's attitude at ``alpha = beta = 0`` (that
of the arm's ``home`` configuration). The task twist in world axes is
``(0, w)``, ``w = beta' z + alpha' Rz(beta) x``, and its derivative
``w' = beta'' z + alpha'' Rz x + alpha' beta' z x (Rz x)``.

:func:`plan_pose` solves it sample by sample (the look-up table's ``dt``):

- IK: the residual ``r(q) = (p(q) - p_d, log(R(q) R_d^T))`` [m, rad], warm-started at the
  previous sample (the first at ``home``): Gauss-Newton steps, and when those leave the
  position limits or do not converge, scipy's bounded least squares with the six
  position limits as hard bounds (``least_squares(..., bounds=(lower, upper))``). A
  residual above 1e-9 at the bounded optimum means the pose is out of reach within the
  limits: refused, naming the time, the residual and the joints at a limit;
- continuity: a sample further than ``JUMP_TOLERANCE`` from the previous one advanced by
  its rate (``q_k - q_{k-1} - dt qdot_{k-1}``) is a branch jump: refused, with its time;
- singularity: ``sigma_min(J) < singular_tolerance`` (``J`` the ``6 x 6`` frame Jacobian,
  world axes; e.g. the elbow roll and wrist roll axes aligned): refused, with its time;
- rates: ``qdot = J^-1 (0, w)``, ``qddot = J^-1 ((0, w') - Jdot qdot)`` (``Jdot qdot`` the
  frame's classical acceleration at zero joint acceleration);
- rate policy as :func:`space_docking.planning.plan`: ``reject`` (one line naming the
  joint, its peak and its limit), ``time_scale`` (the period stretched by the smallest
  factor that fits Table 10's velocity and acceleration limits) or ``ignore``.

The model is passed in (``frame_kinematics``, ``pose``, the limits): this layer imports
no model.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from space_docking.planning.errors import PlanningError
from space_docking.planning.limits import JointLimits
from space_docking.planning.plan import Plan, required_scale, sample_times
from space_docking.planning.table import JointTable
from space_docking.se3 import matrix_to_quat_xyzw, rotation_vector

JUMP_TOLERANCE = math.radians(1.0)
"""[rad] Largest ``|q_k - q_{k-1} - dt qdot_{k-1}|`` of a continuous path (a branch jump
beyond it); a smooth path at 1 kHz stays below 1e-5 rad."""
RESIDUAL_TOLERANCE = 1e-9
"""[m, rad] Largest IK residual of a reached pose."""
ANGLES = ("alpha", "beta")


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class AttitudeSweep:
    """The model's centre held, one angle swept there and back (module docstring).

    ``center`` ``(3,)`` [m], ``reference`` ``(3, 3)`` (``R_ref``), ``angle`` ``alpha`` or
    ``beta``, ``start``/``peak`` [rad] (``a0``, ``a1``), ``period`` [s], ``other`` the held
    angle [rad]."""

    center: tuple
    reference: tuple
    angle: str
    start: float
    peak: float
    period: float
    other: float = 0.0
    space = "pose"
    jumps = ()

    @property
    def frequency(self) -> float:
        return 1.0 / self.period

    def scaled(self, k: float) -> "AttitudeSweep":
        """The same path ``k`` times slower."""
        return replace(self, period=self.period * k)

    def angles(self, t):
        """``(alpha, beta)`` and their first and second derivatives at ``t`` ``(N,)``:
        three ``(N, 2)`` arrays [rad, rad/s, rad/s^2]."""
        t = np.asarray(t, dtype=float)
        w = 2.0 * math.pi / self.period
        d = self.peak - self.start
        x = self.start + 0.5 * d * (1.0 - np.cos(w * t))
        xd = 0.5 * d * w * np.sin(w * t)
        xdd = 0.5 * d * w * w * np.cos(w * t)
        held = np.full_like(t, self.other)
        zero = np.zeros_like(t)
        if self.angle == "alpha":
            return (np.stack([x, held], -1), np.stack([xd, zero], -1),
                    np.stack([xdd, zero], -1))
        return (np.stack([held, x], -1), np.stack([zero, xd], -1), np.stack([zero, xdd], -1))

    def sample(self, times):
        """``(p, R, twist, accel)`` at ``times``: ``(N, 3)``, ``(N, 3, 3)``, ``(N, 6)``,
        ``(N, 6)`` (linear first, world axes; the linear parts zero: the centre is held)."""
        a, ad, add = self.angles(times)
        n = a.shape[0]
        Rref = np.asarray(self.reference, dtype=float)
        R = np.empty((n, 3, 3))
        tw = np.zeros((n, 6))
        ac = np.zeros((n, 6))
        z = np.array([0.0, 0.0, 1.0])
        for k in range(n):
            Rz = _rz(a[k, 1])
            R[k] = Rz @ _rx(a[k, 0]) @ Rref
            x = Rz[:, 0]
            tw[k, 3:] = ad[k, 1] * z + ad[k, 0] * x
            ac[k, 3:] = add[k, 1] * z + add[k, 0] * x + ad[k, 0] * ad[k, 1] * np.cross(z, x)
        p = np.broadcast_to(np.asarray(self.center, dtype=float), (n, 3)).copy()
        return p, R, tw, ac

    def poses(self, times) -> np.ndarray:
        """Target poses ``(N, 7)``: position, quaternion (x, y, z, w)."""
        p, R, _, _ = self.sample(times)
        return np.concatenate([p, np.array([matrix_to_quat_xyzw(r) for r in R])], -1)


# ---------------------------------------------------------------------------- IK
def _left_jacobian_inverse(d: np.ndarray) -> np.ndarray:
    """``J_l^-1(d)`` of SO(3): ``d/dt log(E) = J_l^-1 w`` for ``E' = [w] E``, ``d = log E``."""
    th = float(np.linalg.norm(d))
    K = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
    if th < 1e-6:
        return np.eye(3) - 0.5 * K + (K @ K) / 12.0
    c = 1.0 / (th * th) - (1.0 + math.cos(th)) / (2.0 * th * math.sin(th))
    return np.eye(3) - 0.5 * K + c * (K @ K)


def _residual(model, q, p_d, R_d):
    """``r = (p - p_d, log(R R_d^T))`` and its exact Jacobian ``dr/dq``."""
    p, R, J, _ = model.frame_kinematics(q)
    d = rotation_vector(R @ R_d.T)
    Jr = J.copy()
    Jr[3:] = _left_jacobian_inverse(d) @ J[3:]
    return np.concatenate([p - p_d, d]), Jr


def solve_pose(model, p_d, R_d, seed, lower, upper, t: float) -> np.ndarray:
    """``q`` with the frame at ``(p_d, R_d)``, inside ``[lower, upper]``, near ``seed``;
    PlanningError (one line, with ``t``) when out of reach within the limits."""
    q = np.clip(np.asarray(seed, dtype=float), lower, upper)
    for _ in range(8):  # Gauss-Newton from the warm start
        r, J = _residual(model, q, p_d, R_d)
        if float(np.max(np.abs(r))) < 1e-13:
            break
        q = q - np.linalg.lstsq(J, r, rcond=None)[0]
    r, _ = _residual(model, q, p_d, R_d)
    inside = bool(np.all(q >= lower) and np.all(q <= upper))
    if inside and float(np.max(np.abs(r))) <= RESIDUAL_TOLERANCE:
        return q
    from scipy.optimize import least_squares

    x0 = np.clip(np.asarray(seed, dtype=float), lower, upper)
    res = least_squares(lambda x: _residual(model, x, p_d, R_d)[0], x0,
                        jac=lambda x: _residual(model, x, p_d, R_d)[1],
                        bounds=(lower, upper), method="trf", xtol=1e-15, ftol=1e-15,
                        gtol=1e-15, max_nfev=200)
    r = res.fun
    if float(np.max(np.abs(r))) > RESIDUAL_TOLERANCE:
        at = [i for i in range(len(lower)) if min(res.x[i] - lower[i], upper[i] - res.x[i])
              < 1e-6]
        raise PlanningError(
            f"pose out of reach at t = {t:.4g} s: the nearest configuration inside the "
            f"position limits misses it by {1e3 * np.linalg.norm(r[:3]):.3g} mm and "
            f"{math.degrees(np.linalg.norm(r[3:])):.3g} deg"
            + (f" (at a limit: {', '.join(model.actuated_joints[i] for i in at)})" if at
               else ""))
    return np.array(res.x)


def solve_pose_path(trajectory, model, times, limits: JointLimits, home,
                    singular_tolerance: float = 1e-3):
    """``(q, qdot, qddot)`` ``(N, n)`` along ``trajectory`` at ``times`` [s] (module
    docstring); PlanningError on an unreachable pose, a singular point or a branch jump."""
    p, R, tw, ac = trajectory.sample(times)
    n = len(limits.names)
    N = len(times)
    Q, QD, QDD = np.empty((N, n)), np.empty((N, n)), np.empty((N, n))
    q = np.asarray(home, dtype=float)
    for k in range(N):
        t = float(times[k])
        q = solve_pose(model, p[k], R[k], q, limits.lower, limits.upper, t)
        if k > 0:
            dt = float(times[k] - times[k - 1])
            dev = np.abs(q - Q[k - 1] - dt * QD[k - 1])
            j = int(np.argmax(dev))
            if dev[j] > JUMP_TOLERANCE:
                raise PlanningError(
                    f"IK branch jump at t = {t:.4g} s: {limits.names[j]} moves "
                    f"{math.degrees(q[j] - Q[k - 1, j]):.2f} deg in one sample ({dt:g} s) "
                    "off its rate's prediction; the path is not continuous there")
        _, _, J, _ = model.frame_kinematics(q)
        sv = np.linalg.svd(J, compute_uv=False)
        if sv[-1] < singular_tolerance:
            raise PlanningError(
                f"singular path at t = {t:.4g} s: the Jacobian's smallest singular value is "
                f"{sv[-1]:.3g} < planning.singular_tolerance = {singular_tolerance:g} (e.g. "
                "the arm stretched, elbow pitch at 0, or two roll axes aligned)")
        qd = np.linalg.solve(J, tw[k])
        _, _, _, jdv = model.frame_kinematics(q, qd)
        qdd = np.linalg.solve(J, ac[k] - jdv)
        Q[k], QD[k], QDD[k] = q, qd, qdd
    return Q, QD, QDD


def plan_pose(trajectory: AttitudeSweep, model, *, duration: float, dt: float,
              rate_policy: str, home, singular_tolerance: float = 1e-3,
              start_time: float = 0.0) -> Plan:
    """The look-up table of a pose path (module docstring) and its numbers, as
    :func:`space_docking.planning.plan` returns them (``branch`` is ``numerical``)."""
    limits = JointLimits.from_model(model)
    times = sample_times(duration, dt, start_time)
    q, qd, qdd = solve_pose_path(trajectory, model, times - start_time, limits, home,
                                 singular_tolerance)
    peak_v = np.max(np.abs(qd), axis=0)
    peak_a = np.max(np.abs(qdd), axis=0)
    k, j, kind = required_scale(peak_v, peak_a, limits)
    freq = trajectory.frequency
    if k > 1.0 and rate_policy == "reject":
        unit = "deg/s" if kind == "velocity" else "deg/s^2"
        peak = peak_v[j] if kind == "velocity" else peak_a[j]
        lim = limits.velocity[j] if kind == "velocity" else limits.acceleration[j]
        at = times[np.argmax(np.abs(qd if kind == "velocity" else qdd)[:, j])]
        raise PlanningError(
            f"joint '{limits.names[j]}' {kind} peaks at {math.degrees(peak):.1f} {unit} "
            f"(t = {at:.4g} s), beyond its limit of {math.degrees(lim):.1f} {unit}: the "
            f"longest period that fits is {trajectory.period * k:.4g} s (asked "
            f"{trajectory.period:.4g} s); or choose rate_policy time_scale or ignore")
    scale = k if (rate_policy == "time_scale" and k > 1.0) else 1.0
    if scale > 1.0:
        trajectory = trajectory.scaled(scale)
        times = sample_times(duration * scale, dt, start_time)
        q, qd, qdd = solve_pose_path(trajectory, model, times - start_time, limits, home,
                                     singular_tolerance)
    table = JointTable(times, q, qd, qdd, tuple(limits.names))
    return Plan(table=table, branch="numerical", time_scale=scale, required_scale=k,
                peak_velocity=peak_v, peak_acceleration=peak_a, limits=limits,
                frequency=freq, max_frequency=freq / k, rate_policy=rate_policy)
