"""APM controls 0, 1 and 2 for a 6-D task in SE(3) (a URDF model's end-effector pose).

The planar laws of :mod:`space_docking.control.apm` with the task extended to a pose in
3-D: the hand pose ``(p, R)`` against a port pose ``(p_d, R_d)``, the errors

    e_p = p_d - p                       [m], world axes
    e_theta = log(R_d R^T)              [rad], the rotation vector (axis x angle), world axes

(conventions in :mod:`space_docking.se3`). The GJM ``J = [J_p; J_omega]`` (6 x n,
:meth:`~space_docking.models.urdf.UrdfModel.task_jacobian`) maps joint rates to the hand
twist ``(v_h, omega_h)`` (world axes) at zero momentum. Only ``J^T`` is used, so a 7-DOF arm
works unchanged; its self-motion is damped by ``gains.kn_null``.

Why the rotation vector: with ``R_e = R_d R^T``, ``d|e_theta|/dt = -(e_theta/|e_theta|) .
omega_h`` exactly (the Jacobian of SO(3)'s log leaves ``e_theta`` itself unchanged), so a
torque ``k(|e_theta|) e_theta/|e_theta|`` is the exact negative gradient of the potential
``int k``: the attitude terms keep ``dW/dt <= 0`` at any error size, as the position terms do.

- control 0 (Eq. 15)::

      Q = J_p^T kp sat(e_p) + J_omega^T ktheta sat(e_theta) - Kd qdot

- control 1 (Eq. 16-18), ``Kd = diag(k_x, k_y, k_z, k_wx, k_wy, k_wz)``::

      Q = J_p^T kp sat(e_p) + J_omega^T ktheta sat(e_theta) - J^T Kd J qdot

- control 2 (Eq. 21-25), the speed schedule along the straight line to the port and an
  attitude schedule (``vd(d)/d e`` is smooth at ``d = 0``)::

      Q = -k1 J_p^T v_h - k3 J_omega^T omega_h
          + kp J_p^T (vd(|e_p|)/|e_p|) e_p + ktheta J_omega^T (wd(|e_theta|)/|e_theta|) e_theta

``sat`` clips a vector's norm at ``ep_max`` / ``etheta_max``. Each law returns ``V``, the
kinetic energy ``T`` of the controller's model and ``W = T + V``; with a fixed port and
zero momentum ``dW/dt = -qdot^T K qdot <= 0`` (tests check W over a run).
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from scipy.linalg.lapack import dposv, dpotrf, dpotrs

from space_docking.control.apm_parts import (NULL_SPACE_RCOND, LazyInfo, SpeedSchedule,
                                             _joint_damping, _sat_potential, null_space_damping)
from space_docking.se3 import quat_xyzw_to_matrix, rotation_vector


def _task(model, q: np.ndarray, p_d: np.ndarray, R_d: np.ndarray, symmetric: bool = True):
    """``(e_p, e_theta, J*, M* or None)`` in one pass when the model offers ``task_terms``
    (``symmetric=False``: only M*'s upper triangle valid)."""
    terms = getattr(model, "task_terms", None)
    if terms is not None:
        p, R, J, Ms = terms(q, symmetric)
    else:
        pose = model.end_effector(q)
        p, R = pose[:3], quat_xyzw_to_matrix(*pose[3:7])
        J, Ms = model.task_jacobian(q), None
    return p_d - p, rotation_vector(R_d @ R.T), J, Ms


def _norm3(e) -> float:
    x, y, z = e.tolist()
    return math.sqrt(x * x + y * y + z * z)


def _null_damping(model, q, qd: np.ndarray, J: np.ndarray, Jqd: np.ndarray,
                  kn_null: np.ndarray, M: np.ndarray | None, f: np.ndarray | None = None):
    """:func:`~space_docking.control.apm.null_space_damping` (``-N^T Kn N qdot``) with
    ``J qdot`` given, plus ``J^T f`` when ``f`` is given, by Cholesky solves when ``J`` has
    full row rank (issue 15: the SVD and numpy's solvers cost most of control 2 for a
    7-DOF arm). ``M``: its upper triangle is read (LAPACK's convention).

    ``N = I - P J`` with ``P = X G^-1``, ``X = M^-1 J^T`` and ``G = J M^-1 J^T``, the same
    projector as the SVD form when all of ``G``'s eigenvalues exceed ``rcond^2`` times the
    largest (``G = A A^T``, ``A = J L^-T``: they are ``A``'s squared singular values). That
    is checked by the sufficient condition ``det G > rcond^2 trace(G)^m`` (``m`` rows;
    ``lambda_min / lambda_max >= det G / trace(G)^m``); otherwise, and when a factorization
    fails, the SVD form. Then ``N qdot = qdot - P (J qdot)`` and ``-N^T z = J^T (P^T z) - z``
    (``z = Kn N qdot``): one solve for ``P`` serves both."""
    if M is not None and J.shape[0] < J.shape[1]:
        _, X, info = dposv(M, J.T)  # M's upper triangle
        if not info:
            G = J @ X
            Lg, info = dpotrf(G)
            if not info:
                det = math.prod(Lg.diagonal().tolist()) ** 2
                if det > NULL_SPACE_RCOND ** 2 * sum(G.diagonal().tolist()) ** G.shape[0]:
                    Pt = dpotrs(Lg, X.T)[0]  # P^T = G^-1 X^T (G symmetric)
                    z = kn_null * (qd - Jqd @ Pt)  # Kn N qdot
                    w = Pt @ z
                    return (w if f is None else w + f) @ J - z
    if M is not None:
        M = np.triu(M) + np.triu(M, 1).T  # the SVD form reads the whole matrix
    tau = null_space_damping(model, q, qd, J, kn_null, M)
    return tau if f is None else tau + f @ J


def _null_damping_inv(model, q, qd: np.ndarray, J: np.ndarray, Jqd: np.ndarray,
                      kn_null: np.ndarray, Xt: np.ndarray, f: np.ndarray):
    """:func:`_null_damping` from ``X^T = J M^-1`` given (``UrdfModel.task_terms_inverse``:
    no solve with ``M``): ``G = X^T J^T``, then the same Cholesky form and rank check; the
    SVD form otherwise (``M`` from the model). Returns ``-N^T Kn N qdot + J^T f``."""
    G = Xt @ J.T
    Lg, info = dpotrf(G)  # G's upper triangle
    if not info:
        det = math.prod(Lg.diagonal().tolist()) ** 2
        if det > NULL_SPACE_RCOND ** 2 * sum(G.diagonal().tolist()) ** G.shape[0]:
            Pt = dpotrs(Lg, Xt)[0]  # P^T = G^-1 X^T
            z = kn_null * (qd - Jqd @ Pt)  # Kn N qdot
            return (Pt @ z + f) @ J - z
    return null_space_damping(model, q, qd, J, kn_null) + f @ J


def pose_errors(model, q: np.ndarray, p_d: np.ndarray, R_d: np.ndarray):
    """The hand's pose ``(7,)`` and the errors ``e_p`` (3) [m], ``e_theta`` (3) [rad]."""
    pose = model.end_effector(q)
    R = quat_xyzw_to_matrix(*pose[3:7])  # unit quaternion: the frame's rotation to round-off
    return pose, p_d - pose[:3], rotation_vector(R_d @ R.T)


def _saturated_gain(k: float, d: float, limit: float) -> float:
    """``s`` with ``k sat(e) = s e`` for ``|e| = d``."""
    return k if d <= limit else k * limit / d


def _info(model, q, v, ep, eth, V, extra: Mapping[str, float]) -> dict[str, float]:
    """The internals every SE(3) law publishes (errors, V, T, W), on Python floats."""
    T = float(model.kinetic_energy(q, v))
    ex, ey, ez = ep.tolist()
    ax, ay, az = eth.tolist()
    out = {"ep_x": ex, "ep_y": ey, "ep_z": ez, "e_theta_x": ax, "e_theta_y": ay,
           "e_theta_z": az, "e_theta": _norm3(eth), "distance": _norm3(ep),
           "V": float(V), "T": T, "W": T + float(V)}
    out.update(extra)
    return out


def _target(target) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(target, dtype=float)
    return t[:3].copy(), quat_xyzw_to_matrix(*t[3:7])


def _efforts(model, q, v, J, f, nj, kn, kn_null, Ms=None) -> np.ndarray:
    qd = v[-nj:]
    tau = J.T @ f
    if kn is not None:
        tau = tau - kn * qd
    if kn_null is not None:
        tau = tau + null_space_damping(model, q, qd, J, kn_null, Ms)
    return tau


def make_control0(model, target, kp, ktheta, joint_damping, ep_max, etheta_max):
    """Control 0 in SE(3): potential force through the GJM, diagonal joint damping."""
    p_d, R_d = _target(target)
    Kd = np.asarray(joint_damping, dtype=float)

    def law(t: float, q: np.ndarray, v: np.ndarray, ref=None):
        _, ep, eth = pose_errors(model, q, p_d, R_d)
        d, a = _norm3(ep), _norm3(eth)
        J = model.task_jacobian(q)
        f = np.concatenate([_saturated_gain(kp, d, ep_max) * ep,
                            _saturated_gain(ktheta, a, etheta_max) * eth])
        tau = J.T @ f - Kd * v[-Kd.size:]
        V = _sat_potential(d, kp, ep_max) + _sat_potential(a, ktheta, etheta_max)
        return tau, _info(model, q, v, ep, eth, V, {})

    return law


def make_control1(model, target, kp, ktheta, kd, ep_max, etheta_max, kn=None, kn_null=None):
    """Control 1 in SE(3) (Eq. 16-18): ``kd`` six task dampings (3 linear, 3 angular)."""
    p_d, R_d = _target(target)
    Kd = np.asarray(kd, dtype=float)
    nj = len(model.actuated_joints)
    Kn, Knn = _joint_damping(kn), _joint_damping(kn_null)

    def law(t: float, q: np.ndarray, v: np.ndarray, ref=None):
        ep, eth, J, Ms = _task(model, q, p_d, R_d)
        d, a = _norm3(ep), _norm3(eth)
        twist = J @ v[-nj:]
        f = np.concatenate([_saturated_gain(kp, d, ep_max) * ep,
                            _saturated_gain(ktheta, a, etheta_max) * eth]) - Kd * twist
        tau = _efforts(model, q, v, J, f, nj, Kn, Knn, Ms)

        def internals():
            V = _sat_potential(d, kp, ep_max) + _sat_potential(a, ktheta, etheta_max)
            return _info(model, q, v, ep, eth, V,
                         {"speed": _norm3(twist[:3]), "angular_speed": _norm3(twist[3:])})
        return tau, LazyInfo(internals)

    return law


def make_control2(model, target, kp, ktheta, k1, k3, schedule: SpeedSchedule,
                  angular: SpeedSchedule, kn=None, kn_null=None):
    """Control 2 in SE(3) (Eq. 21-25): damping plus a potential carrying the speed
    schedule ``schedule`` (distance to the port) and ``angular`` (attitude error)."""
    p_d, R_d = _target(target)
    nj = len(model.actuated_joints)
    Kn, Knn = _joint_damping(kn), _joint_damping(kn_null)
    # with null-space damping, from M^-1 when the model offers it (issue 15: fewer solves)
    inverse = getattr(model, "task_terms_inverse", None) if Knn is not None else None
    # and both steps compiled when the model has them (models/native.cpp; issue 15, speed)
    compiled = inverse is not None and getattr(model, "has_native", False)
    native = model.task_errors_native if compiled else None
    effort = model.null_space_effort_native if compiled else None

    def law(t: float, q: np.ndarray, v: np.ndarray, ref=None):
        qd = v[-nj:]
        terms = native(q, qd, p_d, R_d) if native is not None else None
        if terms is not None:
            ep, eth, J, Xt, twist = terms
        elif inverse is not None:
            p, R, J, Xt = inverse(q)
            ep, eth = p_d - p, rotation_vector(R_d @ R.T)
        else:
            ep, eth, J, Ms = _task(model, q, p_d, R_d, symmetric=False)  # _null_damping's M
        ex, ey, ez = ep.tolist()
        ax, ay, az = eth.tolist()
        d = math.sqrt(ex * ex + ey * ey + ez * ez)  # _norm3's, on the floats at hand
        a = math.sqrt(ax * ax + ay * ay + az * az)
        if terms is None:
            twist = J @ qd
        gp = kp * schedule.gain(d)
        ga = 0.0 if angular.zero else ktheta * angular.gain(a)
        w0, w1, w2, w3, w4, w5 = twist.tolist()
        f = np.array((gp * ex - k1 * w0, gp * ey - k1 * w1, gp * ez - k1 * w2,
                      ga * ax - k3 * w3, ga * ay - k3 * w4, ga * az - k3 * w5))
        # the Cholesky form compiled; None (G fails its check, or no module): the forms below
        tau = effort(J, Xt, qd, twist, Knn, f, NULL_SPACE_RCOND) if terms is not None else None
        if tau is None:
            if inverse is not None:  # J^T f and the null-space damping, one product by J^T
                tau = _null_damping_inv(model, q, qd, J, twist, Knn, Xt, f)
            elif Knn is not None:
                tau = _null_damping(model, q, qd, J, twist, Knn, Ms, f)
            else:
                tau = f @ J  # J^T f
        if Kn is not None:
            tau = tau - Kn * qd

        def internals():
            V = kp * schedule.integral(d) + (0.0 if angular.zero
                                             else ktheta * angular.integral(a))
            return _info(model, q, v, ep, eth, V,
                         {"speed": _norm3(twist[:3]), "angular_speed": _norm3(twist[3:]),
                          "vd": schedule.speed(d), "omega_d": angular.speed(a)})
        return tau, LazyInfo(internals)

    return law

