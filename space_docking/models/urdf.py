"""Any robot from a URDF, dynamics by Pinocchio: fixed, planar or free-flyer base.

Parameters (under ``model.`` in a params file), declared once in :data:`SPECS`:
``urdf`` (a path, or ``package://space_docking/...``), ``base`` (``free_flyer``,
``fixed`` or ``planar``), ``end_effector_frame``, ``actuated_joints`` (default: every
movable joint; the others are locked at ``locked_positions``) and an optional spacecraft
body ``base_body.{mass, inertia, com}`` added to the URDF's root link.

Coordinates (conventions in :mod:`space_docking.se3`, the only place that states
them):

- ``free_flyer``: ``q = [x, y, z, qx, qy, qz, qw, joints]`` (``nq = 7 + n``),
  ``v = [vx, vy, vz, wx, wy, wz, joint rates]`` with the base's linear and angular
  velocity in the base frame (``nv = 6 + n``). :attr:`joint_names` names the ``nq``
  configuration coordinates, :attr:`velocity_names` the ``nv`` velocity coordinates.
- ``planar``: virtual joints ``base_x`` (PX), ``base_y`` (PY), ``base_yaw`` (RZ), then the
  joints, as :class:`~space_docking.models.planar_chain.PlanarChain`; ``nq = nv``.
- ``fixed``: the joints only.

The base gets no force (no gravity in orbit): for a floating base the total momentum is
conserved, which the tests check. The equations of motion over the whole configuration::

    M(q) vdot + bias(q, v) = B tau,   B = [0_{nb x n}; I_n]

Model and data apart (STYLE.md 13): a :class:`UrdfModel` holds the constant
``pinocchio.Model``; every method fills a ``pinocchio.Data`` from its arguments before it
reads it, so no result depends on an earlier call (the Data is scratch, not state).
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.linalg.lapack import dposv as _posv

from space_docking import se3
from space_docking.models import native
from space_docking.models.urdf_files import (  # noqa: F401 - also importable from here
    PACKAGE, movable_joints as _movable_joints, package_share_dirs, parse_urdf as _parse,
    resolve_urdf_path)
from space_docking.params import ParamSpec, fail

BASES = ("free_flyer", "fixed", "planar")
PLANAR_BASE_JOINTS = ("base_x", "base_y", "base_yaw")
FREE_FLYER_Q_NAMES = ("base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw")
FREE_FLYER_V_NAMES = ("base_vx", "base_vy", "base_vz", "base_wx", "base_wy", "base_wz")

SPECS = (
    ParamSpec("urdf", "string", description="the robot's URDF: a file path, or "
              "package://space_docking/PATH (the installed share/space_docking, else the "
              "source tree, as the editable install has no data files); a mesh-only "
              "geometry is not needed (inertials, joints and limits are read)"),
    ParamSpec("base", "string", "free_flyer", "how the URDF's root link moves: free_flyer "
              "(6-DOF floating, unit quaternion), planar (virtual PX-PY-RZ joints base_x, "
              "base_y, base_yaw) or fixed (welded to the world)", choices=BASES),
    ParamSpec("end_effector_frame", "string", description="the URDF link or frame whose pose "
              "is the task (the hand's docking point)"),
    ParamSpec("actuated_joints", "string_array", (), "the movable URDF joints that take "
              "effort (empty: every movable joint); the others are locked"),
    ParamSpec("locked_positions", "double_array", (), "positions of the locked joints (the "
              "movable joints not in actuated_joints, in URDF order; empty: 0 each), inside "
              "the joints' limits", "m or rad"),
    ParamSpec("base_body.mass", "double", 0.0, "mass of a spacecraft body added to the "
              "URDF's root link (0: none)", "kg", min=0.0),
    ParamSpec("base_body.inertia", "double_array", (), "its inertia about its mass centre "
              "in the root link's axes: ixx, iyy, izz, or ixx, ixy, ixz, iyy, iyz, izz (URDF "
              "order); positive definite", "kg m^2"),
    ParamSpec("base_body.com", "double_array", (0.0, 0.0, 0.0), "its mass centre in the root "
              "link's frame", "m", length=3),
)


# ---------------------------------------------------------------------------- the file
# ---------------------------------------------------------------------------- building
def _inertia_matrix(values: Sequence[float]) -> np.ndarray:
    v = [float(x) for x in values]
    if len(v) == 3:
        return np.diag(v)
    if len(v) == 6:
        ixx, ixy, ixz, iyy, iyz, izz = v
        return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    raise fail("model.base_body.inertia", list(values), "3 values (ixx, iyy, izz) or 6 "
               "(ixx, ixy, ixz, iyy, iyz, izz) [kg m^2]")


def build(values: Mapping[str, Any]) -> "UrdfModel":
    """A :class:`UrdfModel` from validated values of :data:`SPECS`; cross-field checks here."""
    import pinocchio as pin

    uri = values["urdf"]
    path = resolve_urdf_path(uri)
    root = _parse(path, uri)
    movable = _movable_joints(root, uri)
    base = values["base"]
    if base == "free_flyer":
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer(), "base")
    elif base == "planar":
        comp = pin.JointModelComposite()
        for jm in (pin.JointModelPX(), pin.JointModelPY(), pin.JointModelRZ()):
            comp.addJoint(jm)
        model = pin.buildModelFromUrdf(str(path), comp, "base")
    else:
        model = pin.buildModelFromUrdf(str(path))
    model.gravity = pin.Motion.Zero()  # in orbit
    # actuated and locked joints
    actuated = tuple(values["actuated_joints"]) or tuple(movable)
    unknown = [j for j in actuated if j not in movable]
    if unknown:
        raise fail("model.actuated_joints", list(actuated), "movable joints of the URDF "
                   f"({', '.join(movable)}); unknown: {', '.join(unknown)}")
    if len(set(actuated)) != len(actuated):
        raise fail("model.actuated_joints", list(actuated), "each joint at most once")
    locked = [j for j in movable if j not in actuated]
    lp = values["locked_positions"]
    if lp and len(lp) != len(locked):
        raise fail("model.locked_positions", list(lp), f"{len(locked)} values, one per locked "
                   f"joint ({', '.join(locked) or 'none'}), or none")
    given = list(lp)
    lp = given or [0.0] * len(locked)
    q_ref = pin.neutral(model)
    for name, x in zip(locked, lp):
        jid = model.getJointId(name)
        iq = model.joints[jid].idx_q
        lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
        if not lo <= x <= hi:
            raise fail("model.locked_positions", given, f"joint {name!r} at {x:g} inside "
                       f"its limits [{lo:g}, {hi:g}]" + ("" if given else " (empty: 0 each)"))
        q_ref[iq] = x
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(n) for n in locked], q_ref)
        model.gravity = pin.Motion.Zero()
    # the end effector
    frame = values["end_effector_frame"]
    if not model.existFrame(frame):
        kinds = (pin.FrameType.BODY, pin.FrameType.OP_FRAME)  # links and frames, not joints
        names = [f.name for f in model.frames if f.type in kinds and f.name != "universe"]
        raise fail("model.end_effector_frame", frame, "a link or frame of the URDF (one of "
                   + ", ".join(names[:12]) + (", ..." if len(names) > 12 else "") + ")")
    fid = model.getFrameId(frame)
    first_arm_joint = 1 if base == "fixed" else 2  # 0: the universe, 1: a floating base
    if model.frames[fid].parentJoint < first_arm_joint:
        raise fail("model.end_effector_frame", frame, "a frame that an actuated joint moves "
                   f"(it is on the {'world' if base == 'fixed' else 'base body'}; actuated: "
                   f"{', '.join(actuated)})")
    # the spacecraft body
    mass = values["base_body.mass"]
    inertia = values["base_body.inertia"]
    if (mass > 0.0 or inertia) and base == "fixed":
        raise fail("model.base_body.mass", mass, "0 with model.base: fixed (a welded root "
                   "link's inertia does not enter the dynamics)")
    if inertia and mass == 0.0:
        raise fail("model.base_body.mass", mass, "> 0 [kg] when model.base_body.inertia is "
                   "given")
    if mass > 0.0:
        I = _inertia_matrix(inertia) if inertia else None
        if I is None:
            raise fail("model.base_body.inertia", [], "3 or 6 values [kg m^2] when "
                       "model.base_body.mass is given")
        if np.linalg.eigvalsh(I).min() <= 0.0:
            raise fail("model.base_body.inertia", list(inertia), "a positive-definite "
                       f"inertia (eigenvalues {np.round(np.linalg.eigvalsh(I), 6).tolist()})")
        model.inertias[1] = model.inertias[1] + pin.Inertia(mass, np.array(
            values["base_body.com"], dtype=float), I)
    return UrdfModel(model, base, fid, uri)


def _mixed_model(pin, model):
    """The free flyer ``model`` with its base joint (joint 1) replaced by a translation in
    world axes followed by a spherical joint (one composite joint): the same bodies,
    inertias, joint placements and ``q`` layout (``[p, quaternion x y z w, joints]``), and as
    velocity the mixed coordinates of :meth:`UrdfModel.rk4_step` (base linear velocity in
    world axes, angular velocity in the base frame, joint rates). Frames are not copied
    (only ``aba`` and ``integrate`` use it)."""
    out = pin.Model()
    out.gravity = model.gravity
    base = pin.JointModelComposite()
    base.addJoint(pin.JointModelTranslation())
    base.addJoint(pin.JointModelSpherical())
    for i in range(1, model.njoints):
        jid = out.addJoint(model.parents[i], base if i == 1 else model.joints[i],
                           model.jointPlacements[i], model.names[i])
        out.inertias[jid] = model.inertias[i]
    out.armature = np.array(model.armature)
    return out


def _rk4_weights(h: float) -> np.ndarray:
    """``W`` with ``W @ [u; a1; a2; a3; a4]`` = the RK4 step's configuration increment
    ``h u + h^2/6 (a1 + a2 + a3)`` and its velocity ``u + h/6 (a1 + 2 a2 + 2 a3 + a4)``."""
    c = h * h / 6.0
    return np.array([[h, c, c, c, 0.0], [1.0, h / 6.0, h / 3.0, h / 3.0, h / 6.0]])


def _rotate(quat, vec, sign: float) -> tuple[float, float, float]:
    """``R vec`` (``sign`` 1) or ``R^T vec`` (-1) for the unit quaternion ``quat`` (x, y, z,
    w), on Python floats: ``vec + 2 w (r x vec) + 2 r x (r x vec)``, ``r`` the vector part
    (negated for ``R^T``)."""
    x, y, z, w = quat
    x, y, z = sign * x, sign * y, sign * z
    vx, vy, vz = vec
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + y * tz - z * ty, vy + w * ty + z * tx - x * tz,
            vz + w * tz + x * ty - y * tx)


class UrdfModel:
    """A URDF robot with Pinocchio's dynamics (module docstring).

    Args:
        model: the ``pinocchio.Model`` (locked joints removed, base body added, no gravity).
        base: ``free_flyer``, ``planar`` or ``fixed``.
        frame_id: the end-effector frame's index in ``model.frames``.
        source: the URDF's name as given (for messages).
    """

    has_gravity = False
    # what sim.integrate looks for, found here at once (a missing attribute's getattr costs
    # an exception, ~0.5 us, three times a step)
    forward_dynamics_list = None
    check_state = None

    def __init__(self, model, base: str, frame_id: int, source: str = ""):
        import pinocchio as pin
        self._pin = pin
        self.model = model
        self.data = model.createData()  # scratch: every method fills what it reads
        self.base = base
        self.source = source
        self.frame_id = int(frame_id)
        self.end_effector_frame = model.frames[frame_id].name
        self.free_floating = base != "fixed"
        self.nb = {"free_flyer": 6, "planar": 3, "fixed": 0}[base]
        self.nq, self.nv = model.nq, model.nv
        first = 2 if base != "fixed" else 1  # joint 0 is the universe, 1 the base
        self.actuated_joints = tuple(model.names[first:])
        self.n_joints = len(self.actuated_joints)
        self.n = self.nv
        if base == "free_flyer":
            self.joint_names = FREE_FLYER_Q_NAMES + self.actuated_joints
            self.velocity_names = FREE_FLYER_V_NAMES + self.actuated_joints
        elif base == "planar":
            self.joint_names = self.velocity_names = PLANAR_BASE_JOINTS + self.actuated_joints
        else:
            self.joint_names = self.velocity_names = self.actuated_joints
        self.task_space = "se3"
        self.task_dim = 6
        nb = self.nb
        self._B = np.vstack([np.zeros((nb, self.n_joints)), np.eye(self.n_joints)])
        self._tau = np.zeros(self.nv)
        self.lower_limits = np.array(model.lowerPositionLimit[model.nq - self.n_joints:])
        self.upper_limits = np.array(model.upperPositionLimit[model.nq - self.n_joints:])
        self.velocity_limits = np.array(model.velocityLimit[nb:])
        self.effort_limits = np.array(model.effortLimit[nb:])
        self.total_mass = float(sum(Y.mass for Y in model.inertias))
        if base == "free_flyer":
            self._mixed = _mixed_model(pin, model)
            self._mixed_data = self._mixed.createData()
        self._native = native.module()  # the compiled step, or None: the Python one
        self._rk4_weights: dict[float, tuple[float, np.ndarray]] = {}  # h -> (h/2, W)
        # upper-triangle masks: np.where(mask, U, U.T) is triu(U) + triu(U, 1).T, exactly, at
        # a tenth of np.triu's cost (which builds its mask on every call)
        self._upper = {k: np.triu(np.ones((k, k), dtype=bool)) for k in (self.nv, self.n_joints)}
        self._task_rows = np.empty((6 + self.n_joints, self.nv))  # task_terms' scratch
        Mi = pin.computeMinverse(model, self.data, pin.neutral(model))
        self._minv_full = bool(np.array_equal(Mi, Mi.T))  # Pinocchio 4's binding: both halves
        self._check_inertia()

    def __reduce__(self):  # pickle by the model (Pinocchio's Model pickles)
        return type(self), (self.model, self.base, self.frame_id, self.source)

    def _check_inertia(self) -> None:
        """Every coordinate must carry inertia: ``M`` positive definite at the neutral
        configuration (a massless body where one is needed fails here, by name)."""
        M = self.mass_matrix(self._pin.neutral(self.model))
        scale = max(float(np.max(np.abs(np.diag(M)))), 1e-300)
        bad = [i for i in range(self.nv) if M[i, i] <= 1e-12 * scale]
        if not bad:
            try:
                np.linalg.cholesky(M)
                return
            except np.linalg.LinAlgError:
                w, V = np.linalg.eigh(M)
                bad = [int(np.argmax(np.abs(V[:, 0])))]
        names = [self.velocity_names[i] for i in bad]
        raise fail("model.urdf", self.source, "a mass and inertia on every body that a "
                   f"coordinate moves (none on what {', '.join(names)} moves): M must be "
                   "positive definite")

    # ------------------------------------------------------------------ configuration space
    def neutral(self) -> np.ndarray:
        """The neutral configuration (identity base, joints at 0)."""
        return np.array(self._pin.neutral(self.model))

    def check_configuration(self, name: str, q: np.ndarray) -> np.ndarray:
        """``q`` from parameter ``name`` checked: the free flyer's quaternion unit (within
        1e-6, then normalized) and every joint inside its URDF limits; ConfigError otherwise."""
        q = np.array(q, dtype=float)
        if self.base == "free_flyer":
            n = float(np.linalg.norm(q[3:7]))
            if not abs(n - 1.0) <= 1e-6:
                raise fail(name, q.tolist(), "a unit base quaternion (base_qx, base_qy, "
                           f"base_qz, base_qw: values 4-7), norm {n:.9g}")
            q[3:7] /= n
        j = q[self.nq - self.n_joints:]
        out = np.flatnonzero((j < self.lower_limits) | (j > self.upper_limits))
        if out.size:
            i = int(out[0])
            raise fail(name, q.tolist(), f"joint {self.actuated_joints[i]!r} at {j[i]:g} inside "
                       f"its limits [{self.lower_limits[i]:g}, {self.upper_limits[i]:g}]")
        return q

    def integrate(self, q: np.ndarray, dv: np.ndarray) -> np.ndarray:
        """``q (+) dv``: move ``q`` along the tangent vector ``dv`` (``nv``) by the exponential
        map of each joint (the base quaternion stays unit); ``q + dv`` when ``nq == nv``."""
        return self._pin.integrate(self.model, q, dv)

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """``q1 (-) q0``: the tangent vector ``dv`` with ``integrate(q0, dv) = q1``."""
        return self._pin.difference(self.model, q0, q1)

    # ------------------------------------------------------------------ on the wire
    @property
    def state_joint_names(self) -> tuple[str, ...]:
        """The names ``joint_states`` carries: the arm joints for a free flyer (its base
        travels in ``base/odom``), every coordinate otherwise (``joint_names``)."""
        return self.actuated_joints if self.base == "free_flyer" else self.joint_names

    def split_state(self, q, v):
        """``(joint positions, joint velocities, base pose, base twist)`` of a state, as the
        messages carry them: the base pose ``[x, y, z, qx, qy, qz, qw]`` (world) and twist
        ``[vx, vy, vz, wx, wy, wz]`` in the base frame (nav_msgs/Odometry's child frame),
        lists of floats; for a planar or fixed base ``(q, v, None, None)``."""
        q, v = list(q), list(v)
        if self.base != "free_flyer":
            return q, v, None, None
        return q[7:], v[6:], q[:7], v[:6]

    def join_state(self, joint_q, joint_v, base_pose=None, base_twist=None):
        """The inverse of :meth:`split_state`: ``(q, v)`` as numpy arrays."""
        if self.base != "free_flyer":
            return np.asarray(joint_q, dtype=float), np.asarray(joint_v, dtype=float)
        return (np.array([*base_pose, *joint_q], dtype=float),
                np.array([*base_twist, *joint_v], dtype=float))

    # ------------------------------------------------------------------ the plant's step
    def rk4_step(self, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                 h: float) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step (``sim.integrate.rk4_step`` calls it), ``tau`` held; for a planar or
        fixed base the classical one. For a free flyer:

        Integrated in mixed coordinates: the base's linear velocity in world axes
        ``u = R v_lin`` (so ``p' = u`` is a vector-space ODE, as MuJoCo's free joint has it),
        its angular velocity in the base frame with the quaternion advanced by
        ``q_quat (x) exp(h/6 (w1 + 2 w2 + 2 w3 + w4))`` (tangent-space RK4 with
        ``pin.integrate``, which renormalizes it), the joints as vectors. The stages are classical
        RK4's, as :func:`~space_docking.sim.integrate.rk4_step` takes them for a vector space,
        so a motion in the plane (a rotation about a fixed axis, where quaternion products add
        the angle) reproduces the planar chain's integration to round-off. Pure drift is
        integrated exactly. Converted back to Pinocchio's LOCAL velocity at the end (``se3``).

        How (issue 15, speed): the mixed coordinates are the velocity of a second Pinocchio
        model of the same robot whose base joint is a translation (world axes) then a
        spherical joint (:func:`_mixed_model`; same ``q`` layout), so ``pin.aba`` and
        ``pin.integrate`` on it work in them directly: the stages are four ``aba`` and four
        ``integrate`` calls and a few vector sums, the last ones one matrix product
        (``h u + h^2/6 (a1 + a2 + a3)`` and ``u + h/6 (a1 + 2 a2 + 2 a3 + a4)``, the classical
        sums rewritten with ``u_i = u + c_i a_(i-1)``; the same numbers to round-off).
        """
        nat = self._native
        if self.base != "free_flyer":
            if nat is None:
                return self._rk4_vector(q, v, tau, h)
            full = self._tau
            full[self.nb:] = tau
            return nat.rk4_vector(self.model, self.data, q, v, full, h)
        if nat is not None:  # native.cpp: these stages with no Python between them
            full = self._tau
            full[6:] = tau
            return nat.rk4_free_flyer(self._mixed, self._mixed_data, q, v, full, h)
        pin = self._pin
        aba, integrate, mm, dm = pin.aba, pin.integrate, self._mixed, self._mixed_data
        full = self._tau
        full[6:] = tau
        c = self._rk4_weights.get(h)
        if c is None:
            c = self._rk4_weights[h] = (0.5 * h, _rk4_weights(h))
        hh, W = c
        u = v.copy()
        u[:3] = _rotate(q[3:7].tolist(), v[:3].tolist(), 1.0)
        a1 = aba(mm, dm, q, u, full)
        u2 = u + hh * a1
        a2 = aba(mm, dm, integrate(mm, q, hh * u), u2, full)
        u3 = u + hh * a2
        a3 = aba(mm, dm, integrate(mm, q, hh * u2), u3, full)
        u4 = u + h * a3
        a4 = aba(mm, dm, integrate(mm, q, h * u3), u4, full)
        C = W @ np.array((u, a1, a2, a3, a4))  # rows: the configuration's increment, u_next
        q_next = integrate(mm, q, C[0])  # the quaternion renormalized (to first order)
        v_next = C[1]
        v_next[:3] = _rotate(q_next[3:7].tolist(), v_next[:3].tolist(), -1.0)
        return q_next, v_next

    def _rk4_vector(self, q, v, tau, h):
        """The classical step (``nq == nv``), :func:`~space_docking.sim.integrate.rk4_step`'s
        stages."""
        fd = self.forward_dynamics
        hh = 0.5 * h
        a1 = fd(q, v, tau)
        v2 = v + hh * a1
        a2 = fd(q + hh * v, v2, tau)
        v3 = v + hh * a2
        a3 = fd(q + hh * v2, v3, tau)
        v4 = v + h * a3
        a4 = fd(q + h * v3, v4, tau)
        h6 = h / 6.0
        return (q + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4),
                v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))

    # ------------------------------------------------------------------ dynamics
    def mass_matrix(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``M(q)``, ``nv x nv`` (CRBA; symmetric)."""
        M = self._pin.crba(self.model, self.data, q)  # the upper triangle
        return np.where(self._upper[self.nv], M, M.T)

    def bias(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Coriolis and centrifugal terms ``C(q, v) v`` (no gravity), ``(nv,)``."""
        return np.array(self._pin.nonLinearEffects(self.model, self.data, q, v))

    @property
    def input_matrix(self) -> np.ndarray:
        """``B`` (``nv x n``): joint efforts into the velocity coordinates, none on the base."""
        return self._B

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                         t: float = 0.0) -> np.ndarray:
        """``vdot`` (``nv``) from ``M vdot + bias = B tau`` (articulated-body algorithm),
        ``tau`` the actuated joints' efforts [N m or N]."""
        full = self._tau
        full[self.nb:] = tau
        return np.array(self._pin.aba(self.model, self.data, q, v, full))

    def kinetic_energy(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> float:
        """``T = v^T M v / 2`` [J]."""
        return float(self._pin.computeKineticEnergy(self.model, self.data, q, v))

    def momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Total momentum ``(6,)``: linear [kg m/s], then angular about the world origin
        [kg m^2/s], world axes (``se3``)."""
        pin = self._pin
        hg = pin.computeCentroidalMomentum(self.model, self.data, q, v)  # about the CoM
        c = self.data.com[0]
        lin = np.array(hg.linear)
        return np.concatenate([lin, np.array(hg.angular) + se3.cross(c, lin)])

    def momentum_scale(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """Sums of the bodies' momentum magnitudes: linear ``sum |m_i v_i|`` [kg m/s] and
        angular ``sum |c_i x m_i v_i| + |I_i w_i|`` [kg m^2/s] (scales for drift figures)."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q, v)
        lin = ang = 0.0
        for i in range(1, self.model.njoints):
            Y, M, vi = self.model.inertias[i], self.data.oMi[i], self.data.v[i]
            vc = vi.linear + se3.cross(vi.angular, Y.lever)  # mass centre, local axes
            p = M.rotation @ (Y.mass * vc)
            c = M.act(Y.lever)
            lin += float(np.linalg.norm(p))
            ang += float(np.linalg.norm(se3.cross(c, p))
                         + np.linalg.norm(Y.inertia @ vi.angular))
        return lin, ang

    # ------------------------------------------------------------------ the task
    def end_effector(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """The end-effector frame's pose ``(7,)``: position [m], unit quaternion (x, y, z, w)."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q)
        M = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        return np.array((*M.translation.tolist(), *se3.quat_xyzw_floats(M.rotation)))

    def end_effector_rotation(self, q: np.ndarray) -> np.ndarray:
        """The end-effector frame's rotation matrix (to the world)."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q)
        return np.array(pin.updateFramePlacement(self.model, self.data, self.frame_id).rotation)

    def end_effector_jacobian(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``6 x nv`` Jacobian of the end-effector twist (``se3``: world axes, at the frame's
        origin) over the whole velocity, base included."""
        pin = self._pin
        return np.array(pin.computeFrameJacobian(self.model, self.data, q, self.frame_id,
                                                 pin.LOCAL_WORLD_ALIGNED))

    def end_effector_velocity(self, q: np.ndarray, v: np.ndarray, t: float = 0.0) -> np.ndarray:
        """End-effector twist ``(6,)`` of the full model (``se3``): ``J(q) v``, by one
        forward-kinematics pass with the velocity (no Jacobian: a plant publishes the twist
        with every state)."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q, v)
        return np.array(pin.getFrameVelocity(self.model, self.data, self.frame_id,
                                             pin.LOCAL_WORLD_ALIGNED).vector)

    def generalized_jacobian(self, q: np.ndarray, base_momentum: np.ndarray | None = None):
        """``(J*, c)``: the end-effector twist is ``J* qdot + c`` under momentum conservation.

        ``J* = J_m - J_b H_b^-1 H_bm`` (Eq. 4-6), ``6 x n``; ``c = J_b H_b^-1 h_b`` with
        ``h_b`` the base rows of ``M v`` (the generalized momentum of the base coordinates,
        conserved: for a free flyer the total spatial momentum in the base frame about the
        base origin; :meth:`base_momentum`), zero when ``base_momentum`` is None. A fixed
        base gives ``J* = J_m``, ``c = 0``.
        """
        J = self.end_effector_jacobian(q)
        nb = self.nb
        if nb == 0:
            return J, np.zeros(6)
        M = self.mass_matrix(q)
        Hb = M[:nb, :nb]
        X = np.linalg.solve(Hb, M[:nb, nb:])
        Jb = J[:, :nb]
        Js = J[:, nb:] - Jb @ X
        c = np.zeros(6) if base_momentum is None else Jb @ np.linalg.solve(Hb, base_momentum)
        return Js, c

    def task_terms(self, q: np.ndarray, symmetric: bool = True):
        """What a task-space law needs, in one pass over the model: the end-effector's
        position ``(3,)`` and rotation matrix, the GJM ``J*`` (``6 x n``, zero momentum) and
        ``M*`` (``n x n``, Eq. 7); the same numbers as :meth:`end_effector`,
        :meth:`task_jacobian` and :meth:`generalized_inertia` (to round-off). With
        ``symmetric=False`` only ``M*``'s upper triangle is valid (what LAPACK's Cholesky
        routines read: the law saves the symmetrization)."""
        pin = self._pin
        model, data, nb, nj = self.model, self.data, self.nb, self.n_joints
        pin.computeJointJacobians(model, data, q)  # forward kinematics included
        oMf = pin.updateFramePlacement(model, data, self.frame_id)
        J = pin.getFrameJacobian(model, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        Mu = pin.crba(model, data, q)  # the upper triangle (CRBA fills no more)
        if nb == 0:
            return oMf.translation, oMf.rotation, J, np.where(self._upper[self.nv], Mu, Mu.T)
        # H_b^-1 H_bm by LAPACK's Cholesky solve on H_b's upper triangle (numpy's solve
        # costs four times more at this size); H_b is positive definite (a base body)
        _, X, info = _posv(Mu[:nb, :nb], Mu[:nb, nb:])
        if info:
            M = np.where(self._upper[self.nv], Mu, Mu.T)
            X = np.linalg.solve(M[:nb, :nb], M[:nb, nb:])
        # J* = J_m - J_b X and M* = H_m - H_bm^T X as one product: the rows [J; H_bm^T H_m]
        # (scratch, every entry written here) minus their base columns times X
        E = self._task_rows
        E[:6] = J
        E[6:, :nb] = Mu[:nb, nb:].T
        E[6:, nb:] = Mu[nb:, nb:]
        S = E[:, nb:] - E[:, :nb] @ X
        Js, Ms = S[:6], S[6:]  # Ms valid in the upper triangle
        if symmetric:
            Ms = np.where(self._upper[nj], Ms, Ms.T)
        return oMf.translation, oMf.rotation, Js, Ms

    def task_terms_inverse(self, q: np.ndarray):
        """``(p, R, J*, J* M*^-1)``: the end-effector's position and rotation, the GJM and
        ``J* M*^-1`` (``6 x n``, what a dynamically consistent null-space projector needs),
        from the inverse inertia ``M^-1`` (Pinocchio's ``computeMinverse``, no CRBA and no
        Schur complement): its joint block is ``M*^-1`` and ``J M^-1 B = J* M*^-1`` (block
        inversion of ``M``, Eq. 7), so ``J*`` is that times ``M*``, one solve with the
        block. The same numbers as :meth:`task_terms` to round-off."""
        pin = self._pin
        model, data, nb = self.model, self.data, self.nb
        Mi = pin.computeMinverse(model, data, q)
        if not self._minv_full:  # a binding that fills the upper triangle only
            Mi = np.where(self._upper[self.nv], Mi, Mi.T)
        pin.computeJointJacobians(model, data, q)  # forward kinematics included
        oMf = pin.updateFramePlacement(model, data, self.frame_id)
        J = pin.getFrameJacobian(model, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        Xt = J @ Mi[:, nb:]  # J* M*^-1
        if nb == 0:
            return oMf.translation, oMf.rotation, J, Xt
        _, JsT, info = _posv(Mi[nb:, nb:], Xt.T)  # M*^-1 J*^T = (J* M*^-1)^T
        if info:  # M*^-1 not positive definite to working precision: the Schur form
            _, _, Js, _ = self.task_terms(q)
            return oMf.translation, oMf.rotation, Js, Xt
        return oMf.translation, oMf.rotation, JsT.T, Xt

    def task_errors_native(self, q: np.ndarray, qd: np.ndarray, p_d: np.ndarray,
                           R_d: np.ndarray):
        """What control law 2 needs of the model in one compiled call (``native.cpp``):
        ``(e_p, e_theta, J*, J* M*^-1, J* qd)``, the errors ``p_d - p`` and
        ``log3(R_d R^T)``; :meth:`task_terms_inverse`'s numbers to round-off. None when
        the compiled module is not there or ``M*^-1`` is not positive definite (the caller
        takes :meth:`task_terms_inverse`)."""
        nat = self._native
        if nat is None:
            return None
        Mi = self._pin.computeMinverse(self.model, self.data, q)
        return nat.task_errors_inverse(self.model, self.data, Mi, q, qd, self.frame_id,
                                       self.nb, p_d, R_d)

    def null_space_effort_native(self, J, Xt, qd, twist, kn, f, rcond: float):
        """``control.apm_se3._null_damping_inv``'s Cholesky form compiled: ``-N^T Kn N qd
        + J*^T f``; None when the module is not there or ``G = X J*^T`` fails its check
        (the caller takes the Python form)."""
        nat = self._native
        return None if nat is None else nat.null_space_effort(J, Xt, qd, twist, kn, f, rcond)

    @property
    def has_native(self) -> bool:
        """Whether the compiled module serves this model (``models/native.py``)."""
        return self._native is not None

    def task_jacobian(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """The generalized Jacobian matrix ``J*`` (``6 x n``) at zero momentum."""
        return self.generalized_jacobian(q)[0]

    def base_momentum(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``h_b``: the base rows of ``M v`` (``nb``), conserved with no force on the base."""
        return self.mass_matrix(q)[:self.nb] @ v

    def base_velocity(self, q: np.ndarray, qdot: np.ndarray,
                      base_momentum: np.ndarray | None = None) -> np.ndarray:
        """The base velocity ``H_b^-1 (h_b - H_bm qdot)`` (``nb``) that momentum conservation
        gives the joint rates ``qdot`` (``h_b = 0`` by default)."""
        nb = self.nb
        M = self.mass_matrix(q)
        rhs = -M[:nb, nb:] @ qdot
        if base_momentum is not None:
            rhs = rhs + base_momentum
        return np.linalg.solve(M[:nb, :nb], rhs)

    def generalized_inertia(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """``M* = H_m - H_bm^T H_b^-1 H_bm`` (Eq. 7), ``n x n`` (``H_m`` for a fixed base)."""
        M = self.mass_matrix(q)
        nb = self.nb
        if nb == 0:
            return M
        return M[nb:, nb:] - M[:nb, nb:].T @ np.linalg.solve(M[:nb, :nb], M[:nb, nb:])

    def joint_positions(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """World positions of every joint origin and the end-effector frame, ``(k, 3)`` [m]."""
        pin = self._pin
        pin.forwardKinematics(self.model, self.data, q)
        pts = [np.array(self.data.oMi[i].translation) for i in range(1, self.model.njoints)]
        pts.append(np.array(pin.updateFramePlacement(self.model, self.data,
                                                     self.frame_id).translation))
        return np.array(pts)

    def base_rotation(self, q: np.ndarray) -> np.ndarray:
        """The base's rotation matrix (to the world); identity for a fixed base."""
        if self.base == "free_flyer":
            return se3.quat_xyzw_to_matrix(*q[3:7])
        if self.base == "planar":
            c, s = math.cos(q[2]), math.sin(q[2])
            return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        return np.eye(3)
