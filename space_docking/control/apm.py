"""Artificial potential method (APM) laws for free-floating structures (Matsuzaki et al.).

All laws are pure: ``law(t, q, v) -> (tau, info)`` with ``q, v`` the full
configuration and velocity (base first) as published in ``joint_states``, the
controller's *own* model (it may differ from the plant's) and fixed gains. They
need only transposes of the generalized Jacobian matrix (GJM) ``J = [Jp; Jtheta]``
(3 x n), never its inverse, so redundant arms work unchanged.

- control 0, Takegaki-Arimoto with joint damping (Eq. 15)::

      Q = Jp^T kp sat(ep) + Jtheta^T ktheta sat(etheta) - Kd qdot

- control 1, damping through the GJM (Eq. 16-18)::

      Q = Jp^T kp sat(ep) + Jtheta^T ktheta sat(etheta) - J^T Kd J qdot

- control 2, a desired speed schedule inside the potential (Eq. 21-25)::

      Q = -k1 Jp^T vh - k3 Jtheta^T wh
          + kp Jp^T vd(|ep|) ep/|ep| + ktheta Jtheta^T wd(|etheta|) sign(etheta)

  With ``kp = k1`` the equilibrium speed along the path is ``vd`` (Eq. 23).

``ep = pd - ph`` [m], ``etheta = theta_d - theta_h`` [rad]; ``sat`` clips the
norm at ``ep_max`` / ``etheta_max``. Each law also returns its potential ``V``
(whose negative gradient is the stiffness part of ``Q``), the kinetic energy
``T`` of the controller's model and the Lyapunov function ``W = T + V`` (Eq. 11);
for a fixed target the damping makes ``dW/dt = -qdot^T K qdot <= 0``.

Controls 1 and 2 take two optional damping terms for structures whose task
damping leaves internal motion free (issue #5), both default none, both keeping
``dW/dt <= 0``:

- ``gains.kn``: joint damping ``Q += -Kn qdot`` (power ``-qdot^T Kn qdot``); it
  also brakes the hand;
- ``gains.kn_null``: null-space damping ``Q += -N^T Kn_null N qdot`` with the
  dynamically consistent projector ``N = I - M^-1 J^T (J M^-1 J^T)^+ J``
  (:func:`null_space_projector`; ``M`` the joint-space inertia, M* when
  free-floating): it acts on the self-motion ``J qdot = 0`` only and gives the hand
  no acceleration (``J M^-1 N^T = 0``); power ``-(N qdot)^T Kn_null (N qdot)``.
  It is zero when ``J`` is square and non-singular (no self-motion).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from operator import mul
from typing import Any

import numpy as np

from space_docking.control import apm_se3
from space_docking.control.apm_parts import (  # noqa: F401 - also importable from here
    NULL_SPACE_RCOND, LazyInfo, SpeedSchedule, _joint_damping, _sat_potential,
    null_space_damping, null_space_projector)
from space_docking.errors import ConfigError
from space_docking.params import ParamSpec, fail
from space_docking.se3 import check_pose


# ---------------------------------------------------------------------------- schedule
def _saturate(e: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(e))
    return e if n <= limit else e * (limit / n)


def _wrap(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# ---------------------------------------------------------------------------- parameters
COMMON_SPECS = (
    ParamSpec("target.pose", "double_array", description="desired hand pose in the inertial "
              "frame: (x, y, yaw) for a planar model; (x, y, z, qx, qy, qz, qw), a unit "
              "quaternion, for a 3-D (URDF) model", unit="m, m, rad or m, 1"),
)

# --- internal-motion damping (issue #5): optional, default none -------------------------
KN_SPEC = ParamSpec(
    "gains.kn", "double_array", (),
    "extra joint damping Kn, one per actuated joint (empty: none): Q += -Kn qdot. "
    "J^T Kd J leaves the internal (null-space) motion of a redundant structure undamped; "
    "Kn >= 0 damps it and keeps dW/dt = -qdot^T (J^T Kd J + Kn) qdot <= 0",
    "N s/m or N m s/rad", min=0.0)
KN_NULL_SPEC = ParamSpec(
    "gains.kn_null", "double_array", (),
    "null-space damping Kn_null, one per actuated joint (empty: none): "
    "Q += -N^T Kn_null N qdot with the dynamically consistent projector "
    "N = I - M^-1 J^T (J M^-1 J^T)^+ J (M: the controller model's joint-space inertia, "
    "M* when free-floating; J: the GJM). It damps only the self-motion (J N = 0), gives "
    "the hand no acceleration (J M^-1 N^T = 0) and adds -(N qdot)^T Kn_null (N qdot) <= 0 "
    "to dW/dt; with a square, non-singular J it is zero",
    "N s/m or N m s/rad", min=0.0)
# --- end internal-motion damping ----------------------------------------------------------

SPECS_BY_LAW: dict[str, tuple[ParamSpec, ...]] = {
    "apm_control0": COMMON_SPECS + (
        ParamSpec("gains.kp", "double", 180.0, "position stiffness", "N/m", min=0.0),
        ParamSpec("gains.ktheta", "double", 180.0, "attitude stiffness", "N m/rad", min=0.0),
        ParamSpec("gains.joint_damping", "double_array", (200.0, 200.0, 200.0),
                  "diagonal joint damping Kd, one per actuated joint (Eq. 15)", "N m s/rad",
                  min=0.0),
        ParamSpec("gains.ep_max", "double", 0.1, "saturation of the position error norm", "m",
                  min=0.0, min_exclusive=True),
        ParamSpec("gains.etheta_max", "double", 0.1, "saturation of the attitude error", "rad",
                  min=0.0, min_exclusive=True),
    ),
    "apm_control1": COMMON_SPECS + (
        ParamSpec("gains.kp", "double", 180.0, "position stiffness kp (Table 2)", "N/m",
                  min=0.0),
        ParamSpec("gains.ktheta", "double", 180.0, "attitude stiffness ktheta (Table 2)",
                  "N m/rad", min=0.0),
        ParamSpec("gains.kd", "double_array", (200.0, 200.0, 200.0),
                  "task-space damping in K = J^T Kd J (Eq. 18, Table 2): diag(k1, k2, k3) for "
                  "a planar model; six values (3 linear, 3 angular) for a 3-D model",
                  "N s/m, N s/m, N m s/rad", min=0.0),
        ParamSpec("gains.ep_max", "double", 0.1, "saturation of |ep| (Table 2)", "m",
                  min=0.0, min_exclusive=True),
        ParamSpec("gains.etheta_max", "double", 0.1, "saturation of |etheta| (Table 2)", "rad",
                  min=0.0, min_exclusive=True),
        KN_SPEC,
        KN_NULL_SPEC,
    ),
    "apm_control2": COMMON_SPECS + (
        ParamSpec("gains.kp", "double", 180.0, "schedule gain kp (Eq. 23)", "N s/m", min=0.0),
        ParamSpec("gains.ktheta", "double", 180.0, "angular schedule gain ktheta", "N m s/rad",
                  min=0.0),
        ParamSpec("gains.k1", "double", 180.0, "translational damping k1 (= kp, Eq. 23)",
                  "N s/m", min=0.0),
        ParamSpec("gains.k3", "double", 180.0, "rotational damping k3 (= ktheta, Eq. 23)",
                  "N m s/rad", min=0.0),
        ParamSpec("schedule.breakpoints", "double_array", (0.3536, 1.0607, 1.4142),
                  "distances ep1, ep2, ep_ini of the speed schedule (Eq. 35, Table 3)", "m",
                  length=3, min=0.0, min_exclusive=True),
        ParamSpec("schedule.v_max", "double", 0.05, "plateau speed vd_max (Table 3)", "m/s",
                  min=0.0),
        ParamSpec("schedule.v_min", "double", 0.0001, "speed beyond ep_ini, vd_min (Table 3)",
                  "m/s", min=0.0),
        ParamSpec("schedule.angular_breakpoints", "double_array",
                  (math.radians(11.25), math.radians(33.75), math.radians(45.0)),
                  "attitude errors of the angular schedule (11.25, 33.75, 45 deg)", "rad",
                  length=3, min=0.0, min_exclusive=True),
        ParamSpec("schedule.omega_max", "double", math.radians(2.0),
                  "angular plateau speed (2.0 deg/s; the published case uses 0)", "rad/s",
                  min=0.0),
        ParamSpec("schedule.omega_min", "double", math.radians(0.01),
                  "angular speed beyond the last breakpoint (0.01 deg/s)", "rad/s", min=0.0),
        KN_SPEC,
        KN_NULL_SPEC,
    ),
}


# ---------------------------------------------------------------------------- laws
def _errors(model, q: np.ndarray, target: np.ndarray):
    pose = model.end_effector(q)
    ep = target[:2] - pose[:2]
    eth = _wrap(target[2] - pose[2])
    return pose, ep, eth


def _info(model, q, v, pose, ep, eth, V, extra: Mapping[str, float] | None = None):
    T = model.kinetic_energy(q, v)
    info = {"ep_x": float(ep[0]), "ep_y": float(ep[1]), "e_theta": float(eth),
            "distance": float(np.hypot(ep[0], ep[1])), "V": float(V), "T": float(T),
            "W": float(T + V)}
    if extra:
        info.update(extra)
    return info


def _dot(a: list[float], b: list[float]) -> float:
    return sum(map(mul, a, b))


def _task_terms(model, target: tuple[float, float, float], q: np.ndarray, v: np.ndarray,
                nj: int):
    """Hand pose, position and attitude errors, the GJM (array and rows), joint rates
    and the hand twist ``J qdot`` (lists)."""
    x, y, yaw = model.end_effector(q).tolist()
    J = model.task_jacobian(q)
    rows = J.tolist()
    qd = v[-nj:].tolist()
    w = [_dot(r, qd) for r in rows]
    return (x, y, yaw), (target[0] - x, target[1] - y), _wrap(target[2] - yaw), J, rows, qd, w


def _joint_efforts(model, q: np.ndarray, v: np.ndarray, J: np.ndarray, rows, qd,
                   f: tuple[float, float, float], kn: list[float] | None,
                   kn_null: np.ndarray | None) -> np.ndarray:
    """``J^T f``, minus the joint damping ``Kn qdot`` and plus the null-space damping
    when given (issue #5)."""
    fx, fy, ft = f
    tau = [fx * a + fy * b + ft * c for a, b, c in zip(*rows)]
    if kn is not None:
        tau = [u - k * r for u, k, r in zip(tau, kn, qd)]
    tau = np.array(tau)
    if kn_null is not None:
        tau = tau + null_space_damping(model, q, v[-len(qd):], J, kn_null)
    return tau


def make_control0(model, target, kp, ktheta, joint_damping, ep_max, etheta_max):
    """Control 0 (Eq. 15): potential force through the GJM, diagonal joint damping."""
    target = np.asarray(target, dtype=float)
    Kd = np.asarray(joint_damping, dtype=float)

    def law(t: float, q: np.ndarray, v: np.ndarray, ref=None):
        pose, ep, eth = _errors(model, q, target)
        J = model.task_jacobian(q)
        f = np.concatenate([kp * _saturate(ep, ep_max), [ktheta * np.clip(eth, -etheta_max,
                                                                          etheta_max)]])
        tau = J.T @ f - Kd * v[-Kd.size:]
        V = _sat_potential(float(np.hypot(*ep)), kp, ep_max) + _sat_potential(abs(eth), ktheta,
                                                                               etheta_max)
        return tau, _info(model, q, v, pose, ep, eth, V)

    return law


def make_control1(model, target, kp, ktheta, kd, ep_max, etheta_max, kn=None, kn_null=None):
    """Control 1 (Eq. 16-18): potential force and task-space damping through the GJM.

    ``kn`` (optional, one per actuated joint): extra joint damping ``-Kn qdot``;
    ``kn_null`` (optional, likewise): null-space damping ``-N^T Kn_null N qdot``
    (:func:`null_space_damping`).
    """
    target = np.asarray(target, dtype=float)
    Kd = np.asarray(kd, dtype=float)
    nj = len(model.actuated_joints)
    Kn = _joint_damping(kn)
    Knn = _joint_damping(kn_null)

    goal = tuple(float(x) for x in target)
    kdx, kdy, kdt = (float(x) for x in Kd)
    kn_list = None if Kn is None else Kn.tolist()

    def law(t: float, q: np.ndarray, v: np.ndarray, ref=None):
        pose, (ex, ey), eth, J, rows, qd, (wx, wy, wt) = _task_terms(model, goal, q, v, nj)
        d = math.hypot(ex, ey)
        s = kp if d <= ep_max else kp * ep_max / d  # kp sat(ep) = s ep
        f = (s * ex - kdx * wx, s * ey - kdy * wy,
             ktheta * min(max(eth, -etheta_max), etheta_max) - kdt * wt)
        tau = _joint_efforts(model, q, v, J, rows, qd, f, kn_list, Knn)

        def internals():
            V = _sat_potential(d, kp, ep_max) + _sat_potential(abs(eth), ktheta, etheta_max)
            return _info(model, q, v, pose, (ex, ey), eth, V, {"speed": math.hypot(wx, wy)})
        return tau, LazyInfo(internals)

    return law


def make_control2(model, target, kp, ktheta, k1, k3, schedule: SpeedSchedule,
                  angular: SpeedSchedule, kn=None, kn_null=None):
    """Control 2 (Eq. 21-25): damping plus a potential that carries the speed schedule.

    ``kn`` (optional, one per actuated joint): extra joint damping ``-Kn qdot``;
    ``kn_null`` (optional, likewise): null-space damping ``-N^T Kn_null N qdot``
    (:func:`null_space_damping`).
    """
    target = np.asarray(target, dtype=float)
    nj = len(model.actuated_joints)
    Kn = _joint_damping(kn)
    Knn = _joint_damping(kn_null)

    goal = tuple(float(x) for x in target)
    kn_list = None if Kn is None else Kn.tolist()

    def law(t: float, q: np.ndarray, v: np.ndarray, ref=None):
        pose, (ex, ey), eth, J, rows, qd, (wx, wy, wt) = _task_terms(model, goal, q, v, nj)
        d = math.hypot(ex, ey)
        # kp vd(d) ep/|ep| = kp (vd(d)/d) ep: finite at d -> 0 (Eq. 35 is linear there).
        g = kp * schedule.gain(d)
        dth = abs(eth)
        m = 0.0 if angular.zero else ktheta * angular.gain(dth) * eth
        f = (g * ex - k1 * wx, g * ey - k1 * wy, m - k3 * wt)
        tau = _joint_efforts(model, q, v, J, rows, qd, f, kn_list, Knn)

        def internals():
            V = kp * schedule.integral(d) + (0.0 if angular.zero
                                             else ktheta * angular.integral(dth))
            return _info(model, q, v, pose, (ex, ey), eth, V,
                         {"speed": math.hypot(wx, wy), "vd": schedule.speed(d)})
        return tau, LazyInfo(internals)

    return law


LawFn = Callable[..., Any]


def build_apm_law(name: str, values: Mapping[str, Any], model) -> LawFn:
    """Law ``name`` (apm_control0/1/2) from validated values of ``SPECS_BY_LAW[name]``."""
    if not getattr(model, "free_floating", False) and not hasattr(model, "task_jacobian"):
        raise ConfigError(f"controller {name}: model has no task Jacobian")
    nj = len(model.actuated_joints)
    target = values["target.pose"]
    se3 = getattr(model, "task_dim", 3) == 6
    if se3:
        values = {**values, "target.pose": check_pose("target.pose", target)}
    elif len(target) != 3:
        raise fail("target.pose", list(target), f"a list of 3 doubles, got {len(target)} "
                   "(x, y, yaw [m, m, rad]) for a planar model")
    if name == "apm_control1":
        kd = values["gains.kd"]
        if len(kd) != (6 if se3 else 3):
            raise fail("gains.kd", list(kd), (
                f"a list of 6 doubles, got {len(kd)} (3 linear [N s/m], 3 angular "
                "[N m s/rad]) for a 3-D model") if se3 else
                f"a list of 3 doubles, got {len(kd)} (k1, k2, k3) for a planar model")
    kn = values.get("gains.kn", ())
    if kn and len(kn) != nj:
        raise fail("gains.kn", list(kn), f"{nj} values, one per actuated joint "
                   f"{list(model.actuated_joints)}, or none")
    kn_null = values.get("gains.kn_null", ())
    if kn_null and len(kn_null) != nj:
        raise fail("gains.kn_null", list(kn_null), f"{nj} values, one per actuated joint "
                   f"{list(model.actuated_joints)}, or none")
    if _joint_damping(kn_null) is not None and not hasattr(model, "generalized_inertia"):
        raise fail("gains.kn_null", list(kn_null), "none: the controller's model "
                   f"{type(model).__name__} gives no joint-space inertia for the projector")
    make0, make1, make2 = make_control0, make_control1, make_control2
    if se3:  # the same laws in SE(3), same arguments
        make0, make1, make2 = apm_se3.make_control0, apm_se3.make_control1, apm_se3.make_control2
        target = values["target.pose"]
    if name == "apm_control0":
        if len(values["gains.joint_damping"]) != nj:
            raise fail("gains.joint_damping", list(values["gains.joint_damping"]),
                       f"{nj} values, one per actuated joint {list(model.actuated_joints)}")
        return make0(model, target, values["gains.kp"], values["gains.ktheta"],
                     values["gains.joint_damping"], values["gains.ep_max"],
                     values["gains.etheta_max"])
    if name == "apm_control1":
        return make1(model, target, values["gains.kp"], values["gains.ktheta"], values["gains.kd"],
                     values["gains.ep_max"], values["gains.etheta_max"], kn, kn_null)
    if name == "apm_control2":
        try:
            sched = SpeedSchedule(*values["schedule.breakpoints"], values["schedule.v_max"],
                                  values["schedule.v_min"])
        except ConfigError as err:
            raise ConfigError(f"parameter 'schedule.*': {err}") from None
        try:
            ang = SpeedSchedule(*values["schedule.angular_breakpoints"],
                                values["schedule.omega_max"], values["schedule.omega_min"])
        except ConfigError as err:
            raise ConfigError(f"parameter 'schedule.angular_*': {err}") from None
        return make2(model, target, values["gains.kp"], values["gains.ktheta"], values["gains.k1"],
                     values["gains.k3"], sched, ang, kn, kn_null)
    raise ConfigError(f"unknown APM law {name!r}: expected one of {', '.join(SPECS_BY_LAW)}")
