"""The sampled control loop in process: the same plant step and law as the nodes use.

A step ``k`` runs at ``t_k = k * dt`` with time kept in integer nanoseconds, as
the ROS stamps carry it, so a lockstep run over DDS reproduces these numbers
exactly: the law sees ``(t_k, q_k, v_k)``, its effort is held over
``[t_k, t_k+1)`` and the plant advances with :func:`plant_step`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from space_docking.sim.integrate import plant_step


def step_time(k: int, dt_ns: int) -> float:
    """``t_k`` [s] from the step index and the period in nanoseconds (as in ROS stamps)."""
    t_ns = k * dt_ns
    return (t_ns // 1_000_000_000) + (t_ns % 1_000_000_000) * 1e-9


@dataclass
class Trajectory:
    """A run sampled at the control instants ``t_k``.

    ``q``: ``(K, nq)``, ``v``: ``(K, nv)`` states at ``t_k`` (``nq != nv`` for a free-flyer
    base: a quaternion in ``q``, an angular velocity in ``v``); ``tau``: ``(K, n_act)`` effort
    applied over ``[t_k, t_k+1)`` (the last row is the command answering the final
    state, not applied); ``info``: what the law computed inside, name -> ``(K,)``.
    """

    joint_names: tuple[str, ...]
    actuated_joints: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    info: dict[str, np.ndarray] = field(default_factory=dict)
    complete: bool = True
    note: str = ""


def simulate(model, law: Callable, q0, v0, dt: float, duration: float, substeps: int = 1,
             ref: Callable | None = None, effort_limits=None,
             progress: Callable[[float], None] | None = None) -> Trajectory:
    """Run ``law`` against ``model`` for ``duration`` seconds at period ``dt``.

    ``law(t, q, v, ref) -> (tau, info)``; ``ref(t)`` (optional) gives the law its
    setpoint. ``effort_limits`` (per actuated joint) are checked, not clamped: the
    plant node applies the same rule.
    """
    dt_ns = int(round(dt * 1e9))
    steps = int(round(duration * 1e9)) // dt_ns
    q = np.array(q0, dtype=float)
    v = np.array(v0, dtype=float)
    n_act = len(model.actuated_joints)
    Q = np.empty((steps + 1, q.size))
    V = np.empty((steps + 1, v.size))
    TAU = np.empty((steps + 1, n_act))
    T = np.empty(steps + 1)
    infos: dict[str, list[float]] = {}
    h = dt_ns * 1e-9
    for k in range(steps + 1):
        t = step_time(k, dt_ns)
        tau, info = law(t, q, v, ref(t) if ref is not None else None)
        tau = np.asarray(tau, dtype=float)
        T[k], Q[k], V[k], TAU[k] = t, q, v, tau
        for key, val in info.items():
            infos.setdefault(key, []).append(val)
        if k == steps:
            break
        q, v = plant_step(model, t, q, v, apply_limits(tau, effort_limits), h, substeps)
        if progress is not None and k % 500 == 0:
            progress(t)
    return Trajectory(tuple(model.joint_names), tuple(model.actuated_joints), T, Q, V, TAU,
                      {k: np.asarray(val) for k, val in infos.items()})


def apply_limits(tau: np.ndarray, limits) -> np.ndarray:
    """Saturate ``tau`` at symmetric ``limits`` (None or empty: none)."""
    if limits is None or len(limits) == 0:
        return tau
    lim = np.asarray(limits, dtype=float)
    return np.clip(tau, -lim, lim)
