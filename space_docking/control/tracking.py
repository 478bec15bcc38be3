"""Joint-space tracking laws for the elbow arm (the thesis' Section 4.1): pure functions.

Every law is ``law(model, t, q, v, ref, **gains) -> (tau, info)``:

- ``model`` is the controller's OWN model (``mass_matrix``, ``coriolis``,
  ``coriolis_matrix``, ``gravity``), which may differ from the plant's; by default a
  controller uses the nominal payload (its constant part, :meth:`ElbowArm.nominal`).
  Friction and disturbances of a model are plant effects; no law compensates them;
- ``t`` [s], ``q`` [rad], ``v`` [rad/s] the state, arrays ``(..., 2)`` (batches welcome);
- ``ref = (qd, qd_dot, qd_ddot)``, e.g. from :func:`space_docking.planning.interpolate`;
- gains are per joint (diagonal matrices as ``(2,)`` arrays, or scalars);
- ``info`` holds what the law computed inside: ``error`` ``q~ = q - qd``,
  ``error_rate`` ``q~dot``, and law-specific terms. Nothing is remembered between calls.

A model with ``fused_inverse_dynamics`` (the URDF arms through Pinocchio) computes the
sums ``H a + C v + G`` of FL and PD + FF in one RNEA pass, ``inverse_dynamics(q, v, a, t)``
(equal to round-off; the elbow's closed forms keep the three terms).

Laws (gains of the thesis: ``Kd = Kv = 100 I``, ``Kp = 20 Kd``, ``lambda = 100``):

- :func:`pd` (Eq. 92): ``tau = -Kp q~ - Kd qdot + G(q)``, gravity compensation switchable;
- :func:`pd_feedforward` (Eq. 98):
  ``tau = -Kp q~ - Kv q~dot + H(qd) qdd_d + C(qd, qd_dot) qd_dot + G(qd)``;
- :func:`feedback_linearization`: ``tau = H(q) a + C(q, qdot) qdot + G(q)``,
  ``a = qdd_d - 2 lambda q~dot - lambda^2 q~``;
- :func:`sliding_mode`: ``s = q~dot + Lambda q~``, ``qr_dot = qd_dot - Lambda q~``,
  ``tau = H(q) qr_ddot + C(q, qdot) qr_dot + G(q) - K sat(s / phi)``.

Sliding-mode design (:func:`sliding_mode_design`). With ``s = qdot - qr_dot`` the
closed loop is ``H sdot + C s = Delta - K sat(s/phi)``, ``Delta = (H^ - H) qr_ddot +
(C^ - C) qr_dot + (G^ - G) - tau_f + tau_d`` (``^``: the controller's model). Outside
the boundary layer ``s^T H s / 2`` decreases when ``K_i > |Delta_i|``, so ``K`` is set
from the largest ``|Delta_i|`` along the path (on the surface, ``qr = qd``), over every
phase of the payload's variation, times a margin (1.2). Inside the layer ``|s_i| <
phi_i`` the law is linear, ``H sdot ~ -(K/phi) s + Delta``: ``s`` settles at a rate
``beta_i = K_i / (phi_i H^_ii)`` and the tracking error stays within ``phi_i / Lambda_i``.
``Lambda = 100 /s`` as the thesis' lambda. With ``beta = Lambda`` (Slotine's balance
condition) the law inside the layer is exactly feedback linearization with ``lambda =
Lambda`` and gains nothing on the payload mismatch; ``beta`` is therefore set as high
as the control period allows, ``beta dt = 0.5``: ``beta = 500 /s`` at 1 kHz, and
``phi_i = K_i / (beta H^_ii)`` with the smallest ``H^_ii`` along the path.

For the defaults (Table 9 plant, nominal model, Eq. 89 at 1 Hz) the bound is
``|Delta| <= (134.4, 97.6) N m``: ``K = (165, 120) N m`` (margins 1.23, 1.23);
``H^_11`` ranges over 17.4 .. 24.0 kg m^2 along the path and ``H^_22 = 2.60``, so
``phi = (0.019, 0.092) rad/s`` and the error bound ``phi / Lambda`` is
(0.011, 0.053) deg.

:func:`build_law` ``(name, values, model)`` returns ``law(t, q, v, ref)`` with the
gains of :data:`LAW_SPECS` bound (validated and defaults filled in).
"""
from __future__ import annotations

from functools import partial
from typing import Any, Callable, Mapping

import numpy as np

from space_docking.errors import ConfigError
from space_docking.params import ParamSpec, resolve

# ------------------------------------------------------------------ parameter specs
_KP = ParamSpec("gains.kp", "double_array", (2000.0, 2000.0),
                "position gain Kp per joint (thesis: Kp = 20 Kd)", "N m/rad", min=0.0)
LAW_SPECS: dict[str, tuple[ParamSpec, ...]] = {
    "pd": (
        _KP,
        ParamSpec("gains.kd", "double_array", (100.0, 100.0),
                  "damping gain Kd per joint (thesis: 100)", "N m s/rad", min=0.0),
        ParamSpec("gravity_compensation", "bool", True, "add G(q) of the controller's model"),
        ParamSpec("derivative_on_error", "bool", False,
                  "damp the error rate q~dot instead of qdot (Eq. 92 damps qdot)"),
    ),
    "pd_feedforward": (
        _KP,
        ParamSpec("gains.kv", "double_array", (100.0, 100.0),
                  "error-rate gain Kv per joint (thesis: 100)", "N m s/rad", min=0.0),
    ),
    "feedback_linearization": (
        ParamSpec("gains.lambda", "double_array", (100.0, 100.0),
                  "closed-loop pole lambda per joint (double pole, thesis: 100)", "1/s",
                  min=0.0, min_exclusive=True),
    ),
    "sliding_mode": (
        ParamSpec("gains.lambda", "double_array", (100.0, 100.0),
                  "sliding-surface slope Lambda per joint", "1/s", min=0.0, min_exclusive=True),
        ParamSpec("gains.k", "double_array", (165.0, 120.0),
                  "switching gain K per joint, above the torque error of the payload mismatch "
                  "(134.4, 97.6 N m on Eq. 89 at 1 Hz; another arm: sized from its model)", "N m",
                  min=0.0),
        ParamSpec("gains.phi", "double_array", (0.019, 0.092),
                  "boundary-layer thickness per joint (phi = K / (beta H_ii), beta = 500 /s)",
                  "rad/s",
                  min=0.0, min_exclusive=True),
    ),
}
LAWS = tuple(LAW_SPECS)
SPECS_BY_LAW = LAW_SPECS  # the name space_docking.control looks up


# ------------------------------------------------------------------ helpers
def _matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.einsum("...ij,...j->...i", A, x)


def _errors(q, v, ref):
    qd, qd_dot, qd_ddot = (np.asarray(r, dtype=float) for r in ref)
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    return q, v, qd, qd_dot, qd_ddot, q - qd, v - qd_dot


def _gain(g) -> np.ndarray:
    return np.asarray(g, dtype=float)


def sat(x: np.ndarray) -> np.ndarray:
    """``clip(x, -1, 1)``: the boundary-layer saturation."""
    return np.clip(x, -1.0, 1.0)


# ------------------------------------------------------------------ the laws
def pd(model, t, q, v, ref, *, kp, kd, gravity_compensation: bool = True,
       derivative_on_error: bool = False):
    """PD + gravity, Eq. (92): ``tau = -Kp q~ - Kd qdot + G(q)`` [N m].

    ``derivative_on_error`` damps ``q~dot`` instead of ``qdot``; without
    ``gravity_compensation`` the ``G(q)`` term is left out.
    """
    q, v, qd, qd_dot, _, e, edot = _errors(q, v, ref)
    damped = edot if derivative_on_error else v
    tau = -_gain(kp) * e - _gain(kd) * damped
    info = {"error": e, "error_rate": edot}
    if gravity_compensation:
        g = model.gravity(q, t)
        tau = tau + g
        info["gravity"] = g
    return tau, info


def pd_feedforward(model, t, q, v, ref, *, kp, kv):
    """PD + feedforward, Eq. (98):
    ``tau = -Kp q~ - Kv q~dot + H(qd) qdd_d + C(qd, qd_dot) qd_dot + G(qd)`` [N m]."""
    q, v, qd, qd_dot, qd_ddot, e, edot = _errors(q, v, ref)
    if getattr(model, "fused_inverse_dynamics", False):  # the same sum, one RNEA pass
        ff = model.inverse_dynamics(qd, qd_dot, qd_ddot, t)
    else:
        ff = (_matvec(model.mass_matrix(qd, t), qd_ddot) + model.coriolis(qd, qd_dot, t)
              + model.gravity(qd, t))
    tau = -_gain(kp) * e - _gain(kv) * edot + ff
    return tau, {"error": e, "error_rate": edot, "feedforward": ff}


def feedback_linearization(model, t, q, v, ref, *, lam):
    """Computed torque: ``tau = H(q) a + C(q, qdot) qdot + G(q)``,
    ``a = qdd_d - 2 lambda q~dot - lambda^2 q~`` (closed loop ``q~dd + 2 lambda q~dot +
    lambda^2 q~ = 0`` when the model is exact)."""
    q, v, qd, qd_dot, qd_ddot, e, edot = _errors(q, v, ref)
    lam = _gain(lam)
    a = qd_ddot - 2.0 * lam * edot - lam * lam * e
    if getattr(model, "fused_inverse_dynamics", False):  # the same sum, one RNEA pass
        tau = model.inverse_dynamics(q, v, a, t)
    else:
        tau = (_matvec(model.mass_matrix(q, t), a) + model.coriolis(q, v, t)
               + model.gravity(q, t))
    return tau, {"error": e, "error_rate": edot, "acceleration": a}


def sliding_mode(model, t, q, v, ref, *, lam, k, phi):
    """Sliding mode with a boundary layer (module docstring):
    ``tau = H qr_ddot + C(q, qdot) qr_dot + G - K sat(s / phi)``; info has ``s`` and
    ``saturated`` (``|s| >= phi``)."""
    q, v, qd, qd_dot, qd_ddot, e, edot = _errors(q, v, ref)
    lam, k, phi = _gain(lam), _gain(k), _gain(phi)
    s = edot + lam * e
    qr_dot = qd_dot - lam * e
    qr_ddot = qd_ddot - lam * edot
    tau = (_matvec(model.mass_matrix(q, t), qr_ddot) + _matvec(model.coriolis_matrix(q, v, t),
                                                               qr_dot)
           + model.gravity(q, t) - k * sat(s / phi))
    return tau, {"error": e, "error_rate": edot, "s": s, "saturated": np.abs(s) >= phi}


_FUNCS = {"pd": pd, "pd_feedforward": pd_feedforward,
          "feedback_linearization": feedback_linearization, "sliding_mode": sliding_mode}

# parameter name -> keyword of the law function
_KEYWORDS = {"gains.kp": "kp", "gains.kd": "kd", "gains.kv": "kv", "gains.lambda": "lam",
             "gains.k": "k", "gains.phi": "phi", "gravity_compensation": "gravity_compensation",
             "derivative_on_error": "derivative_on_error"}


def law_specs(name: str) -> tuple[ParamSpec, ...]:
    """The gain specs of law ``name``; ConfigError naming the choices when unknown."""
    if name not in LAW_SPECS:
        raise ConfigError(f"control law {name!r}: expected one of " + ", ".join(LAWS))
    return LAW_SPECS[name]


def _n_joints(model) -> int:
    return len(getattr(model, "actuated_joints", ())) or 2


def _per_joint(spec: ParamSpec, value, n: int, where: str) -> np.ndarray:
    """A gain as ``(n,)``: ``n`` values, or one for every joint; the elbow's 2-joint
    default on an ``n``-joint arm becomes its first value for every joint."""
    arr = np.asarray(value, dtype=float).reshape(-1)
    if arr.size == n:
        return arr
    if arr.size == 1:
        return np.full(n, arr[0])
    if tuple(value) == tuple(spec.default):
        return np.full(n, float(arr[0]))
    raise ConfigError(f"parameter '{spec.name}' = {list(value)!r} of {where}: expected a list "
                      f"of {n} doubles, one per joint, or 1 for all")


def build_law(name: str, values: Mapping[str, Any] | None, model) -> Callable:
    """``law(t, q, v, ref) -> (tau, info)`` for ``name`` with its gains from ``values``
    (dotted names of :data:`LAW_SPECS`; defaults filled in, unknown names rejected)
    and the controller's ``model``.

    Any serial arm: the gains are per joint, ``n = len(model.actuated_joints)`` values (or
    one for all). The defaults are the thesis' elbow gains; on an arm of ``n != 2`` joints
    ``Kp, Kd, Kv, lambda`` take their first value for every joint and the sliding-mode
    ``K`` and ``phi`` (left at the elbow's defaults) are sized from the model by
    :func:`sliding_mode_gains_from_model`."""
    specs = law_specs(name)
    resolved = resolve(specs, dict(values or {}), where=f"control law {name}")
    n = _n_joints(model)
    by_name = {s.name: s for s in specs}
    kwargs = {}
    as_given = dict(resolved)
    for key, val in as_given.items():
        if isinstance(val, tuple):
            val = _per_joint(by_name[key], val, n, f"control law {name}")
            resolved[key] = tuple(float(x) for x in val)
        kwargs[_KEYWORDS[key]] = val
    if name == "sliding_mode" and n != 2:
        sized = None
        for key in ("gains.k", "gains.phi"):
            if tuple(as_given[key]) == tuple(by_name[key].default):
                if sized is None:
                    sized = sliding_mode_gains_from_model(model, lam=kwargs["lam"])
                kwargs[_KEYWORDS[key]] = sized[key.split(".")[1]]
                resolved[key] = tuple(float(x) for x in sized[key.split(".")[1]])
    law = partial(_FUNCS[name], model, **kwargs)
    law.__doc__ = f"{name} with {resolved}"
    return law


# ------------------------------------------------------------------ sliding-mode design
def mismatch_torque(plant, model, qd, qd_dot, qd_ddot, t) -> np.ndarray:
    """``Delta = tau_model - tau_plant`` needed to follow ``(qd, qd_dot, qd_ddot)`` at
    ``t`` (``H qdd + bias`` of each; the plant's friction and disturbance included),
    ``(..., 2)`` [N m]; broadcasts over the shapes of its arguments."""
    return (model.inverse_dynamics(qd, qd_dot, qd_ddot, t)
            - plant.inverse_dynamics(qd, qd_dot, qd_ddot, t))


def sliding_mode_design(plant, model, positions, velocities, accelerations, *, lam=100.0,
                        margin: float = 1.2, layer_bandwidth: float = 500.0,
                        payload_phases: int = 360) -> dict:
    """Gains ``K`` and ``phi`` for :func:`sliding_mode` from the model numbers.

    The bound is ``max |Delta_i|`` over the path samples ``(N, 2)`` and, because the
    path and the payload run at unrelated frequencies, over ``payload_phases``
    phases of the payload's sinusoid (the times ``theta / w`` for theta in [0, 2 pi)).
    Returns ``bound`` [N m], ``k = margin * bound`` [N m], ``phi = k / (beta H^_ii)``
    [rad/s] with ``beta = layer_bandwidth`` [1/s] and the smallest ``H^_ii`` along the
    path (the fastest layer), and ``error_bound = phi / lam`` [rad].
    """
    q = np.asarray(positions, dtype=float)[:, None, :]
    qd = np.asarray(velocities, dtype=float)[:, None, :]
    qdd = np.asarray(accelerations, dtype=float)[:, None, :]
    w = getattr(getattr(plant, "payload", None), "angular_frequency", 0.0) or 1.0
    te = (np.arange(payload_phases) * (2.0 * np.pi / payload_phases) / w)[None, :]
    bound = np.max(np.abs(mismatch_torque(plant, model, q, qd, qdd, te)), axis=(0, 1))
    k = margin * bound
    H = model.mass_matrix(q[:, 0, :], 0.0)
    hdiag = np.min(np.diagonal(H, axis1=-2, axis2=-1), axis=0)
    phi = k / (layer_bandwidth * hdiag)
    lam = np.asarray(lam, dtype=float) * np.ones(bound.shape[-1])
    return {"bound": bound, "k": k, "phi": phi, "h_diag_min": hdiag, "lambda": lam,
            "error_bound": phi / lam}


def sliding_mode_gains_from_model(model, *, lam=100.0, margin: float = 1.2,
                                  layer_bandwidth: float = 500.0, samples: int = 200,
                                  payload_phases: int = 24, floor: float = 1.0,
                                  seed: int = 0) -> dict:
    """``K`` and ``phi`` per joint for an arm known by its model only (no path yet).

    The torque error ``Delta_i = tau^_i - tau_i`` (:func:`mismatch_torque`) is bounded over
    ``samples`` states drawn uniformly (fixed ``seed``) inside the joints' position limits,
    with rates and accelerations up to their velocity and acceleration limits (Table 10:
    every path the planner accepts lies inside that box), and over ``payload_phases``
    phases of the payload's variation. The plant is the model with the payload range it
    carries (``model.payload_range``: a nominal model keeps the plant's amplitudes for this;
    without it the model itself, ``Delta = 0``). ``K = max(margin * bound, floor)`` [N m].

    ``phi = K / D`` [rad/s]: inside the layer ``H sdot ~ -D s``. For the elbow's two joints
    :func:`sliding_mode_design` takes ``D_i = beta H^_ii,min``; on six coupled joints (a
    wrist roll of 0.14 kg m^2 beside a shoulder of 8) ``H^-1 D`` then has eigenvalues far
    above ``beta`` and the sampled layer chatters (measured: 989-995 of the first 1000
    samples of mta6_alpha_sweep beyond Table 10's accelerations). So ``D_i = beta / max
    (H^-1)_ii`` (the joint's smallest effective inertia, the others free), scaled down
    until the largest eigenvalue
    of ``H^-1 D`` over the samples is ``beta`` (``beta = layer_bandwidth`` = 500 /s,
    ``beta dt = 0.5`` at 1 kHz). Over the box the bound is conservative (larger than on one
    path), which widens the layer in proportion, not the gain inside it.
    """
    n = _n_joints(model)
    rng = np.random.default_rng(seed)
    lim = np.asarray(model.position_limits, dtype=float)
    vmax = np.asarray(model.velocity_limits, dtype=float)
    amax = np.asarray(model.acceleration_limits, dtype=float)
    q = rng.uniform(lim[:, 0], lim[:, 1], (samples, n))
    v = rng.uniform(-1.0, 1.0, (samples, n)) * vmax
    a = rng.uniform(-1.0, 1.0, (samples, n)) * amax
    rng_payload = getattr(model, "payload_range", None)
    plant = model.with_payload(rng_payload) if rng_payload is not None else model
    w = getattr(getattr(plant, "payload", None), "angular_frequency", 0.0) or 1.0
    phases = np.arange(payload_phases) * (2.0 * np.pi / payload_phases) / w
    bound = np.zeros(n)
    for t in phases:
        bound = np.maximum(bound, np.max(np.abs(mismatch_torque(plant, model, q, v, a, t)),
                                         axis=0))
    k = np.maximum(margin * bound, floor)
    # the layer's gains D = K / phi: joint i alone would settle at beta with D_i = beta m_i,
    # m_i = 1 / max (H^-1)_ii its smallest effective inertia (the other joints free); the
    # coupled rate, the largest eigenvalue of H^-1 D over the samples, is then scaled
    # down to beta if above it (beta dt <= 0.5 keeps the sampled layer stable)
    H = model.mass_matrix(q, 0.0)
    Hinv = np.linalg.inv(H)
    m = 1.0 / np.max(np.diagonal(Hinv, axis1=-2, axis2=-1), axis=0)
    D = layer_bandwidth * m
    rate = float(np.max(np.real(np.linalg.eigvals(Hinv * D[None, None, :]))))
    if rate > layer_bandwidth:
        D = D * (layer_bandwidth / rate)
    phi = k / D
    lam = np.asarray(lam, dtype=float) * np.ones(n)
    return {"bound": bound, "k": k, "phi": phi, "effective_inertia_min": m,
            "layer_gain": D, "lambda": lam, "error_bound": phi / lam}
