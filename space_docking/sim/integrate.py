"""Fixed-step RK4 with the effort held constant over the step (zero-order hold).

A model whose configuration is not a vector space (a free-flyer base: a unit quaternion,
``nq != nv``) provides ``integrate(q, dv)``; RK4 then runs in the tangent space: the
stages' configurations are ``integrate(q, c h v_i)`` and the step is
``integrate(q, h/6 (v1 + 2 v2 + 2 v3 + v4))``, the velocities summed as vectors (the
Runge-Kutta-Munthe-Kaas step without its commutator correction; with Pinocchio's
exponential map the quaternion stays unit to round-off). For a vector space it is the
classical step. A model may instead bring its own ``rk4_step(t, q, v, tau, h)`` (the URDF
free flyer does: the base's linear velocity in world axes, see
:meth:`space_docking.models.urdf.UrdfModel.rk4_step`).
"""
from __future__ import annotations

import math

import numpy as np

from space_docking.errors import SimulationError


def rk4_step(model, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
             h: float) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge-Kutta step of ``qdd = forward_dynamics(q, v, tau, t)``.

    ``tau`` is held over ``[t, t + h]``; time-varying plants see ``t`` at the stages.
    A model with ``forward_dynamics_list`` (lists in and out) is stepped on Python floats:
    for a handful of coordinates that is about twice as fast as numpy, same numbers.
    """
    fdl = getattr(model, "forward_dynamics_list", None)
    if fdl is not None:
        return _rk4_lists(fdl, t, q, v, tau, h)
    own = getattr(model, "rk4_step", None)  # e.g. a free flyer's mixed coordinates
    if own is not None:
        return own(t, q, v, tau, h)
    integrate = getattr(model, "integrate", None)
    if integrate is not None:
        return _rk4_manifold(model.forward_dynamics, integrate, t, q, v, tau, h)
    fd = model.forward_dynamics
    a1 = fd(q, v, tau, t)
    q2, v2 = q + 0.5 * h * v, v + 0.5 * h * a1
    a2 = fd(q2, v2, tau, t + 0.5 * h)
    q3, v3 = q + 0.5 * h * v2, v + 0.5 * h * a2
    a3 = fd(q3, v3, tau, t + 0.5 * h)
    q4, v4 = q + h * v3, v + h * a3
    a4 = fd(q4, v4, tau, t + h)
    q_next = q + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
    v_next = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_next, v_next


def _rk4_manifold(fd, integrate, t, q, v, tau, h):
    """:func:`rk4_step` in the tangent space (module docstring): ``integrate(q, dv)``."""
    hh = 0.5 * h
    a1 = fd(q, v, tau, t)
    v2 = v + hh * a1
    a2 = fd(integrate(q, hh * v), v2, tau, t + hh)
    v3 = v + hh * a2
    a3 = fd(integrate(q, hh * v2), v3, tau, t + hh)
    v4 = v + h * a3
    a4 = fd(integrate(q, h * v3), v4, tau, t + h)
    h6 = h / 6.0
    q_next = integrate(q, h6 * (v + 2.0 * v2 + 2.0 * v3 + v4))
    v_next = v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return q_next, v_next


def _rk4_lists(fd, t, q, v, tau, h):
    """:func:`rk4_step` on Python floats with ``fd`` taking and giving lists."""
    q, v, tau = _floats(q), _floats(v), _floats(tau)
    q, v = _rk4_floats(fd, t, q, v, tau, h)
    return np.array(q), np.array(v)


def _floats(x) -> list[float]:
    if type(x) is list:
        return x
    return np.asarray(x, dtype=float).tolist()


def _rk4_floats(fd, t: float, q: list[float], v: list[float], tau: list[float],
                h: float) -> tuple[list[float], list[float]]:
    hh, h6 = 0.5 * h, h / 6.0
    a1 = fd(q, v, tau, t)
    q2 = [x + hh * y for x, y in zip(q, v)]
    v2 = [x + hh * y for x, y in zip(v, a1)]
    a2 = fd(q2, v2, tau, t + hh)
    q3 = [x + hh * y for x, y in zip(q, v2)]
    v3 = [x + hh * y for x, y in zip(v, a2)]
    a3 = fd(q3, v3, tau, t + hh)
    q4 = [x + h * y for x, y in zip(q, v3)]
    v4 = [x + h * y for x, y in zip(v, a3)]
    a4 = fd(q4, v4, tau, t + h)
    # the same sums in the same order as the numpy branch
    q_next = [x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
              for x, k1, k2, k3, k4 in zip(q, v, v2, v3, v4)]
    v_next = [x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
              for x, k1, k2, k3, k4 in zip(v, a1, a2, a3, a4)]
    return q_next, v_next


def _diverged(t: float, dt: float) -> SimulationError:
    return SimulationError(
        f"the state became non-finite at t = {t + dt:.6g} s: the loop diverged; likely "
        f"cause: the control period dt = {dt:g} s (zero-order hold) is too long for the "
        "stiffest closed-loop mode, or the effort is unbounded; try a smaller dt")


def plant_step_lists(model, t: float, q: list[float], v: list[float], tau: list[float],
                     dt: float, substeps: int = 1) -> tuple[list[float], list[float]]:
    """:func:`plant_step` on lists of Python floats, for models with
    ``forward_dynamics_list``: the same numbers, bit for bit, with no numpy between the
    stages (a node that keeps its state as lists saves the conversions)."""
    fd = model.forward_dynamics_list
    h = dt / substeps
    for i in range(substeps):
        q, v = _rk4_floats(fd, t + i * h, q, v, tau, h)
    isfinite = math.isfinite
    if not (all(map(isfinite, q)) and all(map(isfinite, v))):
        raise _diverged(t, dt)
    check = getattr(model, "check_state", None)
    if check is not None:
        check(np.array(q), np.array(v), t + dt)
    return q, v


@np.errstate(over="ignore", invalid="ignore")  # a blow-up is reported by plant_step
def _steps(model, t, q, v, tau, h, substeps):
    """``substeps`` RK4 steps of ``h`` (as a decorator errstate costs half the context's
    overhead)."""
    for i in range(substeps):
        q, v = rk4_step(model, t + i * h, q, v, tau, h)
    return q, v


def plant_step(model, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float,
               substeps: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Advance the plant from ``t`` to ``t + dt`` with ``tau`` held (``substeps`` RK4 steps).

    Raises :class:`SimulationError` when the state stops being finite, naming the
    likely cause (a control period too long for the loop's stiffest mode), or when
    the model's optional ``check_state(q, v, t)`` finds the state outside its range.
    """
    if getattr(model, "forward_dynamics_list", None) is not None:
        q, v = plant_step_lists(model, t, _floats(q), _floats(v), _floats(tau), dt, substeps)
        return np.array(q), np.array(v)
    q, v = _steps(model, t, q, v, np.asarray(tau, dtype=float), dt / substeps, substeps)
    # finite iff the sum is (a sum of finite values overflows only near 1e308); on Python
    # floats: a third of np.isfinite's cost at this size, which a 3-D plant's step feels
    isfinite = math.isfinite
    if not (isfinite(sum(q.tolist())) and isfinite(sum(v.tolist()))):
        raise _diverged(t, dt)
    check = getattr(model, "check_state", None)
    if check is not None:  # e.g. a slant member leaving its stroke
        check(q, v, t + dt)
    return q, v
