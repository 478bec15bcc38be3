"""The 2-DOF elbow manipulator of the MTA (the thesis' Section 4.1, Tables 9 and 10).

Planar two-link arm: elbow pitch ``q1`` (link 1 from the plane's ``y`` axis) and
wrist pitch ``q2`` (link 2 relative to link 1), both revolute about the axis
normal to the plane (the inertial ``x`` axis in the vertical case). Forward
kinematics of the link-2 tip (the sting tip), Eq. (88)::

    y = l1 cos q1 + l2 cos(q1 + q2),    z = l1 sin q1 + l2 sin(q1 + q2)

Bodies (all angles positive in the sense of ``q``):

- link 1: mass ``m1``, mass centre ``lc1`` along link 1 from joint 1, inertia ``I1``
  about that mass centre;
- link 2 (sting included): ``m2``, mass centre ``lc2`` along link 2 from joint 2, ``I2``;
- the end-effector body ``e`` (the wind-tunnel model), rigidly carried by link 2,
  with time-varying properties (Table 9), ``w = payload.angular_frequency``::

      me(t)  = me0  + me1  sin(w t + phase)          [kg]
      lce(t) = lce0 + lce1 sin(w t + phase)          [m]
      Ie(t)  = Ie0  + Ie1  sin(w t + phase)          [kg m^2]
      de(t)  = de0  + de1  sin(w t + phase)          [deg]

  Its mass centre sits at distance ``lce`` from the tip of link 2 (the physical
  reading of Table 9: the model hangs on the sting's end; ``payload.com_reference:
  joint2`` measures it from joint 2 instead), turned by ``de`` from link 2's axis::

      r_e = (l1 cos q1, l1 sin q1) + a e(q1 + q2) + lce e(q1 + q2 + de),
      a = l2 (tip) or 0 (joint2),  e(phi) = (cos phi, sin phi).

Link 2 and the payload form one rigid body on joint 2, with mass ``M2 = m2 + me``,
first moment ``(sx, sy) = m2 (lc2, 0) + me (a + lce cos de, lce sin de)`` in link
2's frame and inertia ``J2`` about joint 2. The equations of motion are then those
of a two-link arm with an offset mass centre, linear in seven lumped parameters
(:class:`DynParams`)::

    H(q) qdd + C(q, v) v + G(q) + tau_f(v) - tau_d(t) = tau

    H11 = a1 + j2 + 2 (bx cos q2 - by sin q2),  H12 = j2 + bx cos q2 - by sin q2,  H22 = j2
    C   = [[-h v2, -h (v1 + v2)], [h v1, 0]],   h = bx sin q2 + by cos q2   (Christoffel)
    G1  = g1 cos q1 + gx cos(q1 + q2) - gy sin(q1 + q2),  G2 = gx cos(q1+q2) - gy sin(q1+q2)

with ``a1 = I1 + m1 lc1^2 + M2 l1^2``, ``j2 = I2 + m2 lc2^2 + Ie + me |r_e - joint2|^2``,
``(bx, by) = l1 (sx, sy)``, ``g1 = g (m1 lc1 + M2 l1)``, ``(gx, gy) = g (sx, sy)``.

Time-varying payload: ``H``, ``C`` and ``G`` are evaluated with the payload
frozen at its value at ``t`` (as the thesis simulates it); the term
``dH/dt|_q v`` that a Lagrangian with explicitly time-varying parameters would
add is not part of the model. With the amplitudes at zero the system is
autonomous and conserves ``T + V`` (tests check it).

Orientation (``orientation``): ``vertical`` (elbow roll 0 deg) is the y-z plane
with gravity along -z; ``horizontal`` (elbow roll 90 deg) the x-y plane, gravity
parallel to the joint axes, so none acts in the model.

Friction (plant only, off by default), per joint:
``tau_f = b v + fc tanh(v / v_eps)`` (viscous, Coulomb smoothed over ``v_eps``).
External disturbance torque (off by default):
``tau_d(t) = d0 + d1 sin(w_d t)``. Both are in :meth:`ElbowArm.bias`, so
``H qdd + bias = tau`` holds as for every model; :meth:`ElbowArm.coriolis` and
:meth:`ElbowArm.gravity` are the rigid-body terms only.

Every dynamics function takes arrays of shape ``(..., 2)`` for ``q`` and ``v``
(``t`` a float or an array broadcasting against ``q[..., 0]``), returning
``(..., 2)`` vectors and ``(..., 2, 2)`` matrices, so a batch of cases is one
call. The module-level :func:`mass_matrix_of`, :func:`coriolis_of`,
:func:`coriolis_matrix_of` and :func:`gravity_of` take the lumped parameters
directly (each field an array, one per case) for sweeps over parameters.

Limits (Table 10, RE2 user manual), stored in radians: elbow pitch -90.3 .. 184.5
deg, 197 deg/s, 253.5 deg/s^2; wrist pitch -180.4 .. -0.6 deg, 280 deg/s,
479.4 deg/s^2; no effort limits in the thesis (``limits.has_effort_limits``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping, NamedTuple

import numpy as np

from space_docking.params import ParamSpec, fail

JOINT_NAMES = ("elbow_pitch", "wrist_pitch")

# Table 10 for the two joints of this model [deg, deg/s, deg/s^2].
TABLE10_POSITION_MIN_DEG = (-90.3, -180.4)
TABLE10_POSITION_MAX_DEG = (184.5, -0.6)
TABLE10_VELOCITY_DEG = (197.0, 280.0)
TABLE10_ACCELERATION_DEG = (253.5, 479.4)

_POS = dict(min=0.0, min_exclusive=True)

SPECS = (
    ParamSpec("orientation", "string", "vertical",
              "plane of motion: vertical (elbow roll 0 deg, y-z plane, gravity along -z) or "
              "horizontal (elbow roll 90 deg, x-y plane, no gravity in the model)",
              choices=("vertical", "horizontal")),
    ParamSpec("gravity", "double", 9.81, "gravitational acceleration (vertical orientation)",
              "m/s^2", min=0.0),
    # Table 9
    ParamSpec("link1.mass", "double", 10.395, "link 1 mass m1", "kg", **_POS),
    ParamSpec("link1.length", "double", 1.354, "link 1 length l1 (joint 1 to joint 2)", "m", **_POS),
    ParamSpec("link1.com", "double", 0.845, "link 1 mass centre lc1, from joint 1", "m", min=0.0),
    ParamSpec("link1.inertia", "double", 1.598, "link 1 inertia I1 about its mass centre",
              "kg m^2", min=0.0),
    ParamSpec("link2.mass", "double", 2.355, "link 2 mass m2 (sting included)", "kg", **_POS),
    ParamSpec("link2.length", "double", 0.808, "link 2 length l2 (joint 2 to the tip)", "m", **_POS),
    ParamSpec("link2.com", "double", 0.161, "link 2 mass centre lc2, from joint 2", "m", min=0.0),
    ParamSpec("link2.inertia", "double", 0.095, "link 2 inertia I2 about its mass centre",
              "kg m^2", min=0.0),
    ParamSpec("payload.mass", "double", 2.355, "payload mass me, constant part", "kg", min=0.0),
    ParamSpec("payload.mass_amplitude", "double", 2.268,
              "payload mass, amplitude of the sinusoidal part", "kg"),
    ParamSpec("payload.com", "double", 0.186,
              "payload mass-centre distance lce, constant part (from payload.com_reference)",
              "m", min=0.0),
    ParamSpec("payload.com_amplitude", "double", 0.019, "lce, sinusoidal amplitude", "m"),
    ParamSpec("payload.com_reference", "string", "tip",
              "where lce is measured from: the tip of link 2 (physical) or joint 2",
              choices=("tip", "joint2")),
    ParamSpec("payload.inertia", "double", 0.1295,
              "payload inertia Ie about its mass centre, constant part", "kg m^2", min=0.0),
    ParamSpec("payload.inertia_amplitude", "double", 0.1247, "Ie, sinusoidal amplitude", "kg m^2"),
    ParamSpec("payload.offset_angle", "double", -10.0,
              "angle de of the payload mass centre from link 2's axis, constant part", "deg"),
    ParamSpec("payload.offset_angle_amplitude", "double", 5.0, "de, sinusoidal amplitude", "deg"),
    ParamSpec("payload.angular_frequency", "double", 1.0,
              "w in sin(w t + phase) of every payload property (Table 9: sin t)", "rad/s", min=0.0),
    ParamSpec("payload.phase", "double", 0.0, "phase of the payload sinusoid", "rad"),
    # plant-only effects
    ParamSpec("friction.viscous", "double_array", (0.0, 0.0),
              "viscous friction coefficient per joint", "N m s/rad", min=0.0, length=2),
    ParamSpec("friction.coulomb", "double_array", (0.0, 0.0),
              "Coulomb friction torque per joint", "N m", min=0.0, length=2),
    ParamSpec("friction.coulomb_velocity", "double", 1e-3,
              "velocity over which Coulomb friction is smoothed (tanh)", "rad/s", **_POS),
    ParamSpec("disturbance.offset", "double_array", (0.0, 0.0),
              "external disturbance torque per joint, constant part", "N m", length=2),
    ParamSpec("disturbance.amplitude", "double_array", (0.0, 0.0),
              "external disturbance torque, sinusoidal amplitude", "N m", length=2),
    ParamSpec("disturbance.angular_frequency", "double", 0.0,
              "w_d in d0 + d1 sin(w_d t)", "rad/s", min=0.0),
    # Table 10
    ParamSpec("limits.position_min", "double_array", TABLE10_POSITION_MIN_DEG,
              "lower position limit per joint (Table 10)", "deg", length=2),
    ParamSpec("limits.position_max", "double_array", TABLE10_POSITION_MAX_DEG,
              "upper position limit per joint (Table 10)", "deg", length=2),
    ParamSpec("limits.max_velocity", "double_array", TABLE10_VELOCITY_DEG,
              "velocity limit per joint (Table 10)", "deg/s", length=2, **_POS),
    ParamSpec("limits.max_acceleration", "double_array", TABLE10_ACCELERATION_DEG,
              "acceleration limit per joint (Table 10)", "deg/s^2", length=2, **_POS),
    ParamSpec("limits.has_effort_limits", "bool", False,
              "whether limits.max_effort applies (the thesis gives none)"),
    ParamSpec("limits.max_effort", "double_array", (0.0, 0.0),
              "effort limit per joint, used when limits.has_effort_limits", "N m",
              length=2, min=0.0),
)


# ---------------------------------------------------------------------- closed forms
class DynParams(NamedTuple):
    """Lumped dynamic parameters; each field a float or an array (one per case/time).

    ``a1`` [kg m^2], ``j2`` [kg m^2], ``bx``, ``by`` [kg m^2], ``g1``, ``gx``, ``gy`` [N m].
    """

    a1: Any
    j2: Any
    bx: Any
    by: Any
    g1: Any
    gx: Any
    gy: Any


def mass_matrix_of(p: DynParams, q: np.ndarray) -> np.ndarray:
    """``H(q)``, ``(..., 2, 2)`` [kg m^2], from lumped parameters and ``q`` ``(..., 2)`` [rad]."""
    q = np.asarray(q, dtype=float)
    c2, s2 = np.cos(q[..., 1]), np.sin(q[..., 1])
    beta = p.bx * c2 - p.by * s2
    j2 = p.j2 + 0.0 * beta
    h11 = p.a1 + j2 + 2.0 * beta
    h12 = j2 + beta
    return np.stack([np.stack([h11, h12], -1), np.stack([h12, j2], -1)], -2)


def _h(p: DynParams, q: np.ndarray) -> np.ndarray:
    return p.bx * np.sin(q[..., 1]) + p.by * np.cos(q[..., 1])


def coriolis_matrix_of(p: DynParams, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Christoffel-form ``C(q, v)``, ``(..., 2, 2)`` [kg m^2/s]; ``dH/dt - 2C`` is skew."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    h = _h(p, q)
    v1, v2 = v[..., 0], v[..., 1]
    h = h + 0.0 * v1
    return np.stack([np.stack([-h * v2, -h * (v1 + v2)], -1),
                     np.stack([h * v1, 0.0 * h], -1)], -2)


def coriolis_of(p: DynParams, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``C(q, v) v``, ``(..., 2)`` [N m]."""
    q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
    h = _h(p, q)
    v1, v2 = v[..., 0], v[..., 1]
    return np.stack([-h * (2.0 * v1 * v2 + v2 * v2), h * v1 * v1], -1)


def gravity_of(p: DynParams, q: np.ndarray) -> np.ndarray:
    """``G(q)``, ``(..., 2)`` [N m] (zero in the horizontal orientation)."""
    q = np.asarray(q, dtype=float)
    phi = q[..., 0] + q[..., 1]
    g2 = p.gx * np.cos(phi) - p.gy * np.sin(phi)
    g1 = p.g1 * np.cos(q[..., 0]) + g2
    return np.stack([g1, g2 + 0.0 * g1], -1)


def potential_of(p: DynParams, q: np.ndarray) -> np.ndarray:
    """Gravity potential ``V(q)`` [J], zero with every mass centre at z = 0; ``dV/dq = G``."""
    q = np.asarray(q, dtype=float)
    phi = q[..., 0] + q[..., 1]
    return p.g1 * np.sin(q[..., 0]) + p.gx * np.sin(phi) + p.gy * np.cos(phi)


def solve2(H: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``H^-1 b`` for ``(..., 2, 2)`` and ``(..., 2)`` (closed-form 2 x 2 inverse, batch-friendly)."""
    a, bb, c, d = H[..., 0, 0], H[..., 0, 1], H[..., 1, 0], H[..., 1, 1]
    det = a * d - bb * c
    x0 = (d * b[..., 0] - bb * b[..., 1]) / det
    x1 = (a * b[..., 1] - c * b[..., 0]) / det
    return np.stack([x0, x1], -1)


def matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A x`` over leading batch axes: ``(..., n, m) @ (..., m) -> (..., n)``."""
    return np.einsum("...ij,...j->...i", A, x)


# ---------------------------------------------------------------------- payload
@dataclass(frozen=True)
class Payload:
    """Time-varying end-effector body (Table 9); angles in radians internally."""

    mass: float = 2.355
    mass_amplitude: float = 2.268
    com: float = 0.186
    com_amplitude: float = 0.019
    inertia: float = 0.1295
    inertia_amplitude: float = 0.1247
    offset_angle: float = math.radians(-10.0)  # [rad]
    offset_angle_amplitude: float = math.radians(5.0)  # [rad]
    angular_frequency: float = 1.0  # [rad/s]
    phase: float = 0.0  # [rad]
    com_from_tip: bool = True

    def at(self, t) -> tuple:
        """``(me, lce, Ie, de)`` at time(s) ``t`` [kg, m, kg m^2, rad]."""
        s = np.sin(self.angular_frequency * np.asarray(t, dtype=float) + self.phase)
        return (self.mass + self.mass_amplitude * s, self.com + self.com_amplitude * s,
                self.inertia + self.inertia_amplitude * s,
                self.offset_angle + self.offset_angle_amplitude * s)

    @property
    def is_constant(self) -> bool:
        return (self.mass_amplitude == 0.0 and self.com_amplitude == 0.0
                and self.inertia_amplitude == 0.0 and self.offset_angle_amplitude == 0.0)

    def nominal(self) -> "Payload":
        """The constant part only (amplitudes 0): the controller's default model."""
        return replace(self, mass_amplitude=0.0, com_amplitude=0.0, inertia_amplitude=0.0,
                       offset_angle_amplitude=0.0)


# ---------------------------------------------------------------------- the model
class ElbowArm:
    """Planar 2-DOF elbow arm with a time-varying payload (see the module docstring).

    Args:
        m1, l1, lc1, I1: link 1 mass [kg], length [m], mass centre [m], inertia [kg m^2].
        m2, l2, lc2, I2: link 2 likewise (sting included).
        payload: the end-effector body.
        gravity: ``g`` [m/s^2]; 0 for the horizontal orientation.
        viscous, coulomb: ``(2,)`` friction [N m s/rad], [N m]; ``coulomb_velocity`` [rad/s].
        disturbance_offset, disturbance_amplitude: ``(2,)`` [N m]; ``disturbance_frequency`` [rad/s].
        position_limits: ``(2, 2)`` rows ``(min, max)`` per joint [rad];
        velocity_limits, acceleration_limits, effort_limits: ``(2,)`` [rad/s, rad/s^2, N m]
        (``inf`` where there is none).
    """

    free_floating = False
    n = 2
    joint_names = JOINT_NAMES
    actuated_joints = JOINT_NAMES

    def __init__(self, *, m1=10.395, l1=1.354, lc1=0.845, I1=1.598,
                 m2=2.355, l2=0.808, lc2=0.161, I2=0.095,
                 payload: Payload | None = None, gravity=9.81, orientation="vertical",
                 viscous=(0.0, 0.0), coulomb=(0.0, 0.0), coulomb_velocity=1e-3,
                 disturbance_offset=(0.0, 0.0), disturbance_amplitude=(0.0, 0.0),
                 disturbance_frequency=0.0,
                 position_limits=None, velocity_limits=None, acceleration_limits=None,
                 effort_limits=None):
        self.m1, self.l1, self.lc1, self.I1 = float(m1), float(l1), float(lc1), float(I1)
        self.m2, self.l2, self.lc2, self.I2 = float(m2), float(l2), float(lc2), float(I2)
        self.payload = payload if payload is not None else Payload()
        if orientation not in ("vertical", "horizontal"):
            raise ValueError(f"orientation {orientation!r}: expected vertical or horizontal")
        self.orientation = orientation
        self.g = float(gravity) if orientation == "vertical" else 0.0
        self.has_gravity = self.g != 0.0
        self.viscous = np.asarray(viscous, dtype=float)
        self.coulomb = np.asarray(coulomb, dtype=float)
        self.coulomb_velocity = float(coulomb_velocity)
        self.disturbance_offset = np.asarray(disturbance_offset, dtype=float)
        self.disturbance_amplitude = np.asarray(disturbance_amplitude, dtype=float)
        self.disturbance_frequency = float(disturbance_frequency)
        if position_limits is None:
            position_limits = np.radians(np.array([TABLE10_POSITION_MIN_DEG,
                                                   TABLE10_POSITION_MAX_DEG]).T)
        self.position_limits = np.asarray(position_limits, dtype=float).reshape(2, 2)
        self.velocity_limits = np.asarray(
            np.radians(TABLE10_VELOCITY_DEG) if velocity_limits is None else velocity_limits,
            dtype=float)
        self.acceleration_limits = np.asarray(
            np.radians(TABLE10_ACCELERATION_DEG) if acceleration_limits is None
            else acceleration_limits, dtype=float)
        self.effort_limits = np.asarray(
            np.full(2, np.inf) if effort_limits is None else effort_limits, dtype=float)
        self._init_kwargs = dict(
            m1=m1, l1=l1, lc1=lc1, I1=I1, m2=m2, l2=l2, lc2=lc2, I2=I2, payload=self.payload,
            gravity=gravity, orientation=orientation, viscous=viscous, coulomb=coulomb,
            coulomb_velocity=coulomb_velocity, disturbance_offset=disturbance_offset,
            disturbance_amplitude=disturbance_amplitude,
            disturbance_frequency=disturbance_frequency, position_limits=self.position_limits,
            velocity_limits=self.velocity_limits, acceleration_limits=self.acceleration_limits,
            effort_limits=self.effort_limits)

    # ------------------------------------------------------------ variants
    def with_(self, **changes) -> "ElbowArm":
        """A copy with some constructor arguments changed (the model is immutable)."""
        return ElbowArm(**{**self._init_kwargs, **changes})

    def nominal(self) -> "ElbowArm":
        """The controller's default model: payload frozen at its constant part, no friction,
        no disturbance (neither is part of a controller's model)."""
        return self.with_(payload=self.payload.nominal(), viscous=(0.0, 0.0),
                          coulomb=(0.0, 0.0), disturbance_offset=(0.0, 0.0),
                          disturbance_amplitude=(0.0, 0.0))

    def frozen(self, t: float) -> "ElbowArm":
        """The model with the payload frozen at its value at ``t`` (amplitudes 0)."""
        me, lce, ie, de = (float(x) for x in self.payload.at(t))
        return self.with_(payload=replace(self.payload, mass=me, com=lce, inertia=ie,
                                          offset_angle=de).nominal())

    # ------------------------------------------------------------ parameters
    def payload_com_in_link2(self, t=0.0):
        """Payload mass centre in link 2's frame (from joint 2, x along the link) [m]."""
        me, lce, ie, de = self.payload.at(t)
        a = self.l2 if self.payload.com_from_tip else 0.0
        return a + lce * np.cos(de), lce * np.sin(de)

    def dyn_params(self, t=0.0) -> DynParams:
        """Lumped parameters at time(s) ``t`` (payload frozen there)."""
        me, lce, ie, de = self.payload.at(t)
        rx, ry = self.payload_com_in_link2(t)
        big_m2 = self.m2 + me
        sx = self.m2 * self.lc2 + me * rx
        sy = me * ry
        a1 = self.I1 + self.m1 * self.lc1 ** 2 + big_m2 * self.l1 ** 2
        j2 = self.I2 + self.m2 * self.lc2 ** 2 + ie + me * (rx * rx + ry * ry)
        g = self.g
        return DynParams(a1=a1, j2=j2, bx=self.l1 * sx, by=self.l1 * sy,
                         g1=g * (self.m1 * self.lc1 + big_m2 * self.l1), gx=g * sx, gy=g * sy)

    # ------------------------------------------------------------ kinematics
    def end_effector(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Link-2 tip pose ``(y, z, angle)`` [m, m, rad], Eq. (88); angle = ``q1 + q2``
        (link 2's direction in the plane). ``(..., 3)`` for ``q`` ``(..., 2)``."""
        q = np.asarray(q, dtype=float)
        phi = q[..., 0] + q[..., 1]
        y = self.l1 * np.cos(q[..., 0]) + self.l2 * np.cos(phi)
        z = self.l1 * np.sin(q[..., 0]) + self.l2 * np.sin(phi)
        return np.stack([y, z, phi], -1)

    def joint_positions(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Joint 1, joint 2 and the tip in the plane, ``(..., 3, 2)`` [m] (for drawing)."""
        q = np.asarray(q, dtype=float)
        phi = q[..., 0] + q[..., 1]
        j2 = np.stack([self.l1 * np.cos(q[..., 0]), self.l1 * np.sin(q[..., 0])], -1)
        tip = j2 + np.stack([self.l2 * np.cos(phi), self.l2 * np.sin(phi)], -1)
        return np.stack([np.zeros_like(j2), j2, tip], -2)

    def position_jacobian(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``d(y, z)/dq``, ``(..., 2, 2)`` [m/rad]; ``det = l1 l2 sin q2``."""
        q = np.asarray(q, dtype=float)
        phi = q[..., 0] + q[..., 1]
        s1, c1 = np.sin(q[..., 0]), np.cos(q[..., 0])
        s12, c12 = np.sin(phi), np.cos(phi)
        return np.stack([np.stack([-self.l1 * s1 - self.l2 * s12, -self.l2 * s12], -1),
                         np.stack([self.l1 * c1 + self.l2 * c12, self.l2 * c12], -1)], -2)

    def position_jacobian_dot_v(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``Jdot v`` of the tip position, ``(..., 2)`` [m/s^2] (``xdd = J qdd + Jdot v``)."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        phi = q[..., 0] + q[..., 1]
        w1, w12 = v[..., 0], v[..., 0] + v[..., 1]
        return np.stack([-self.l1 * np.cos(q[..., 0]) * w1 ** 2 - self.l2 * np.cos(phi) * w12 ** 2,
                         -self.l1 * np.sin(q[..., 0]) * w1 ** 2 - self.l2 * np.sin(phi) * w12 ** 2],
                        -1)

    def task_jacobian(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``3 x 2`` Jacobian of ``(y, z, angle)`` (``(..., 3, 2)``): rows 0-1 are
        :meth:`position_jacobian`, row 2 is ``(1, 1)``."""
        J = self.position_jacobian(q)
        ones = np.ones(J.shape[:-2] + (1, 2))
        return np.concatenate([J, ones], -2)

    def end_effector_velocity(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Tip twist ``(ydot, zdot, angle rate)`` [m/s, m/s, rad/s], ``(..., 3)``."""
        return matvec(self.task_jacobian(q), np.asarray(v, dtype=float))

    # ------------------------------------------------------------ dynamics
    def mass_matrix(self, q: np.ndarray, t=0.0) -> np.ndarray:
        """``H(q, t)``, ``(..., 2, 2)`` [kg m^2]."""
        return mass_matrix_of(self.dyn_params(t), q)

    def coriolis_matrix(self, q: np.ndarray, v: np.ndarray, t=0.0) -> np.ndarray:
        """Christoffel ``C(q, v, t)``, ``(..., 2, 2)`` [kg m^2/s]."""
        return coriolis_matrix_of(self.dyn_params(t), q, v)

    def coriolis(self, q: np.ndarray, v: np.ndarray, t=0.0) -> np.ndarray:
        """``C(q, v) v``, ``(..., 2)`` [N m] (Coriolis and centrifugal only)."""
        return coriolis_of(self.dyn_params(t), q, v)

    def gravity(self, q: np.ndarray, t=0.0) -> np.ndarray:
        """``G(q, t)``, ``(..., 2)`` [N m]."""
        return gravity_of(self.dyn_params(t), q)

    def friction(self, v: np.ndarray) -> np.ndarray:
        """Joint friction ``b v + fc tanh(v / v_eps)``, ``(..., 2)`` [N m] (plant only)."""
        v = np.asarray(v, dtype=float)
        return self.viscous * v + self.coulomb * np.tanh(v / self.coulomb_velocity)

    def disturbance(self, t=0.0) -> np.ndarray:
        """External disturbance torque ``d0 + d1 sin(w_d t)``, ``(..., 2)`` [N m]."""
        s = np.sin(self.disturbance_frequency * np.asarray(t, dtype=float))
        return self.disturbance_offset + self.disturbance_amplitude * np.asarray(s)[..., None]

    def bias(self, q: np.ndarray, v: np.ndarray, t=0.0) -> np.ndarray:
        """``C(q, v) v + G(q) + tau_f(v) - tau_d(t)``, ``(..., 2)`` [N m]: ``H qdd + bias = tau``."""
        p = self.dyn_params(t)
        out = coriolis_of(p, q, v) + gravity_of(p, q)
        if np.any(self.viscous) or np.any(self.coulomb):
            out = out + self.friction(v)
        if np.any(self.disturbance_offset) or np.any(self.disturbance_amplitude):
            out = out - self.disturbance(t)
        return out

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, t=0.0) -> np.ndarray:
        """``qdd = H^-1 (tau - bias)``, ``(..., 2)`` [rad/s^2]; ``tau`` [N m]."""
        H = self.mass_matrix(q, t)
        return solve2(H, np.asarray(tau, dtype=float) - self.bias(q, v, t))

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray, t=0.0) -> np.ndarray:
        """``tau = H a + bias``, ``(..., 2)`` [N m]."""
        return matvec(self.mass_matrix(q, t), np.asarray(a, dtype=float)) + self.bias(q, v, t)

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray, t=0.0):
        """``T = v^T H v / 2`` [J] (payload frozen at ``t``)."""
        v = np.asarray(v, dtype=float)
        return 0.5 * np.einsum("...i,...i->...", v, matvec(self.mass_matrix(q, t), v))

    def potential_energy(self, q: np.ndarray, t=0.0):
        """Gravity potential ``V`` [J], zero with every mass centre at z = 0."""
        return potential_of(self.dyn_params(t), q)

    def __repr__(self) -> str:
        return (f"ElbowArm(orientation={self.orientation!r}, l1={self.l1}, l2={self.l2}, "
                f"payload={'constant' if self.payload.is_constant else 'time-varying'})")


def payload_from(values: Mapping[str, Any]) -> Payload:
    """The :class:`Payload` from validated ``payload.*`` values of :data:`SPECS` (the six-joint
    arm declares the same ones); an amplitude larger than its constant part fails here."""
    v = values
    for name in ("payload.mass", "payload.com", "payload.inertia"):
        const, amp = v[name], v[f"{name}_amplitude"]
        if abs(amp) > const:
            raise fail(f"model.{name}_amplitude", amp,
                       f"|value| <= model.{name} = {const:g}, so that it stays >= 0 at all "
                       "times (a non-negative payload mass, distance and inertia)")
    return Payload(
        mass=v["payload.mass"], mass_amplitude=v["payload.mass_amplitude"],
        com=v["payload.com"], com_amplitude=v["payload.com_amplitude"],
        inertia=v["payload.inertia"], inertia_amplitude=v["payload.inertia_amplitude"],
        offset_angle=math.radians(v["payload.offset_angle"]),
        offset_angle_amplitude=math.radians(v["payload.offset_angle_amplitude"]),
        angular_frequency=v["payload.angular_frequency"], phase=v["payload.phase"],
        com_from_tip=v["payload.com_reference"] == "tip")


def build(values: Mapping[str, Any]) -> ElbowArm:
    """Elbow arm from validated values of :data:`SPECS`; cross-field checks here."""
    v = values

    payload = payload_from(v)
    for link in ("link1", "link2"):
        if v[f"{link}.com"] > v[f"{link}.length"]:
            raise fail(f"model.{link}.com", v[f"{link}.com"],
                       f"<= model.{link}.length = {v[f'{link}.length']:g} [m]")
    lo, hi = v["limits.position_min"], v["limits.position_max"]
    for i, name in enumerate(JOINT_NAMES):
        if not lo[i] < hi[i]:
            raise fail("model.limits.position_max", list(hi),
                       f"each > model.limits.position_min ({name}: {lo[i]:g} deg)")
    effort = None
    if v["limits.has_effort_limits"]:
        if min(v["limits.max_effort"]) <= 0.0:
            raise fail("model.limits.max_effort", list(v["limits.max_effort"]),
                       "every value > 0 [N m] when model.limits.has_effort_limits is true")
        effort = v["limits.max_effort"]
    return ElbowArm(
        m1=v["link1.mass"], l1=v["link1.length"], lc1=v["link1.com"], I1=v["link1.inertia"],
        m2=v["link2.mass"], l2=v["link2.length"], lc2=v["link2.com"], I2=v["link2.inertia"],
        payload=payload, gravity=v["gravity"], orientation=v["orientation"],
        viscous=v["friction.viscous"], coulomb=v["friction.coulomb"],
        coulomb_velocity=v["friction.coulomb_velocity"],
        disturbance_offset=v["disturbance.offset"],
        disturbance_amplitude=v["disturbance.amplitude"],
        disturbance_frequency=v["disturbance.angular_frequency"],
        position_limits=np.radians(np.array([lo, hi]).T),
        velocity_limits=np.radians(v["limits.max_velocity"]),
        acceleration_limits=np.radians(v["limits.max_acceleration"]),
        effort_limits=effort)
