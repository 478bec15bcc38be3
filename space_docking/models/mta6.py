"""The six-joint wind-tunnel arm (MTA, the thesis' Table 10) from a URDF, with the
time-varying wind-tunnel model of Table 9 on its sting; dynamics by Pinocchio.

``model.name: mta6``. The arm is ``config/mta6.urdf`` (its header states every number
the thesis does not give); the joints in kinematic order: torso_yaw, shoulder_pitch,
elbow_roll, elbow_pitch, wrist_pitch, wrist_roll. A fixed base, gravity ``g`` along the
world's ``-z``. Joints named in ``actuated_joints`` take effort; the others are locked at
``locked_positions`` [deg] (the model is Pinocchio's reduced model).

The payload (the wind-tunnel model, Table 9, the same ``model.payload.*`` parameters as
``elbow_2dof``, see :mod:`space_docking.models.elbow`) is a rigid body on the sting::

    me(t), lce(t), Ie(t), de(t) = c + a sin(w t + phase)     (each property)

with its mass centre at ``lce`` from the sting tip (``payload.frame``, or from the sting
link's origin, the wrist pitch axis, with ``payload.com_reference: joint2``) turned by
``de`` from the sting's axis (the frame's ``y``) towards its ``z``, and its inertia ``Ie``
about every axis through its mass centre (assumed isotropic: only the pitch-axis value is
in the thesis).

Model and data apart (STYLE.md 13): the URDF's ``pinocchio.Model`` (payload-free) is
never changed. Each evaluation at time ``t`` writes the body that carries the payload,
``Y_body + X Y_payload(t)`` (``X`` the payload frame's placement in that joint), into a
working copy of the model's inertias, then runs Pinocchio on that copy and a Data; so
every result depends on the arguments ``(q, v, tau, t)`` only, as for
:class:`~space_docking.models.elbow.ElbowArm`. The payload is frozen at ``t`` within an
evaluation (no ``dH/dt`` term), as in ``elbow_2dof``.

The interface is the elbow model's (the tracking laws call it): ``mass_matrix(q, t)``
(CRBA), ``coriolis(q, v, t)`` (``C(q, v) v``), ``coriolis_matrix(q, v, t)`` (Pinocchio's
``C`` with ``dM/dt = C + C^T``), ``gravity(q, t)``, ``bias``, ``forward_dynamics`` (ABA),
``inverse_dynamics`` (RNEA), ``nominal()``, ``frozen(t)``; every one takes a single state
``(n,)`` or a batch ``(..., n)`` (``t`` broadcasting against the batch). The task is the
``end_effector_frame``'s pose (``task_dim = 6``, world axes, position and quaternion x, y,
z, w as :mod:`space_docking.se3` states).

Reduction to ``elbow_2dof``: actuated ``elbow_pitch, wrist_pitch`` with torso yaw,
shoulder pitch and wrist roll locked at 0 and elbow roll at 0 deg (the vertical plane) or
-90 deg (horizontal, gravity along the joint axes) gives the 2-DOF model's numbers (the
tests check it to 1e-9); the model then has ``l1``, ``l2`` (the forearm and sting lengths
from the URDF) and a planar ``end_effector`` ``(y, z, angle)`` like the elbow's, so the
elbow's planner and scenarios run on it unchanged.

Limits: the URDF's position and velocity limits (Table 10), ``limits.max_acceleration``
[deg/s^2] (Table 10; a URDF has none), no effort limits (the thesis gives none).
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from space_docking import se3
from space_docking.models import elbow, native
from space_docking.models.elbow import Payload
from space_docking.params import ParamSpec, fail

ALL_JOINTS = ("torso_yaw", "shoulder_pitch", "elbow_roll", "elbow_pitch", "wrist_pitch",
              "wrist_roll")
# Table 10 [deg/s^2], in ALL_JOINTS order
TABLE10_ACCELERATION_DEG = (359.5, 279.6, 799.0, 253.5, 479.4, 2929.6)
PLANAR_JOINTS = ("elbow_pitch", "wrist_pitch")

SPECS = (
    ParamSpec("urdf", "string", "package://space_docking/config/mta6.urdf",
              "the arm's URDF (a path or package://space_docking/PATH): six revolute joints "
              "in kinematic order, inertials and Table 10's position and velocity limits"),
    ParamSpec("gravity", "double", 9.81, "gravitational acceleration, along the world's -z",
              "m/s^2", min=0.0),
    ParamSpec("actuated_joints", "string_array", (),
              "the joints that take effort (empty: all six); the others are locked"),
    ParamSpec("locked_positions", "double_array", (),
              "positions of the locked joints (URDF order; empty: 0 each), inside their "
              "limits", "deg"),
    ParamSpec("end_effector_frame", "string", "wind_tunnel_model",
              "the URDF frame whose pose is the task (the wind-tunnel model's centre)"),
    ParamSpec("payload.link", "string", "sting",
              "the URDF link that carries the payload (its origin is joint 2 for "
              "payload.com_reference: joint2)"),
    ParamSpec("payload.frame", "string", "sting_tip",
              "the URDF frame the payload hangs from: lce from its origin, de from its y axis "
              "towards its z axis"),
) + tuple(s for s in elbow.SPECS if s.name.startswith("payload.")) + (
    ParamSpec("limits.max_acceleration", "double_array", TABLE10_ACCELERATION_DEG,
              "acceleration limit of each of the six joints, kinematic order (Table 10)",
              "deg/s^2", length=6, min=0.0, min_exclusive=True),
    ParamSpec("limits.position_min", "double_array", (),
              "lower position limits of the six joints (empty: the URDF's)", "deg"),
    ParamSpec("limits.position_max", "double_array", (),
              "upper position limits of the six joints (empty: the URDF's)", "deg"),
)


def build(values: Mapping[str, Any]) -> "Mta6Arm":
    """The arm from validated values of :data:`SPECS`; cross-field checks here."""
    import pinocchio as pin
    from space_docking.models.urdf_files import movable_joints as _movable_joints, \
        parse_urdf as _parse, resolve_urdf_path

    v = values
    uri = v["urdf"]
    path = resolve_urdf_path(uri)
    root = _parse(path, uri)
    movable = _movable_joints(root, uri)
    if len(movable) != 6:
        raise fail("model.urdf", uri, f"six movable joints (found {len(movable)}: "
                   + ", ".join(movable) + ")")
    full = pin.buildModelFromUrdf(str(path))
    names = tuple(full.names[1:])
    # position limits: the URDF's, or the parameters' (degrees), each lower < upper
    lo = np.array(full.lowerPositionLimit, dtype=float)
    hi = np.array(full.upperPositionLimit, dtype=float)
    for key, arr in (("limits.position_min", lo), ("limits.position_max", hi)):
        if v[key]:
            if len(v[key]) != 6:
                raise fail(f"model.{key}", list(v[key]), "6 values [deg], one per joint ("
                           + ", ".join(names) + "), or none (the URDF's)")
            arr[:] = np.radians(v[key])
    for i, name in enumerate(names):
        if not lo[i] < hi[i]:
            key = next((k for k in ("limits.position_min", "limits.position_max") if v[k]),
                       None)
            raise fail(f"model.{key}" if key else "model.urdf",
                       list(v[key]) if key else uri,
                       f"joint {name!r}: a lower limit below the upper one (got lower "
                       f"{math.degrees(lo[i]):g}, upper {math.degrees(hi[i]):g} deg)")
    full.lowerPositionLimit = lo
    full.upperPositionLimit = hi
    # actuated and locked joints
    actuated = tuple(v["actuated_joints"]) or names
    unknown = [j for j in actuated if j not in names]
    if unknown:
        raise fail("model.actuated_joints", list(actuated), "joints of the arm ("
                   + ", ".join(names) + "); unknown: " + ", ".join(unknown))
    if len(set(actuated)) != len(actuated):
        raise fail("model.actuated_joints", list(actuated), "each joint at most once")
    order = [j for j in names if j in actuated]
    if list(actuated) != order:
        raise fail("model.actuated_joints", list(actuated), "kinematic order ("
                   + ", ".join(order) + ")")
    locked = [j for j in names if j not in actuated]
    given = list(v["locked_positions"])
    if given and len(given) != len(locked):
        raise fail("model.locked_positions", given, f"{len(locked)} values [deg], one per "
                   f"locked joint ({', '.join(locked) or 'none'}), or none")
    lp = given or [0.0] * len(locked)
    q_ref = pin.neutral(full)
    for name, x in zip(locked, lp):
        i = names.index(name)
        xr = math.radians(x)
        if not lo[i] <= xr <= hi[i]:
            raise fail("model.locked_positions", given or lp, f"joint {name!r} at {x:g} deg "
                       f"inside its limits [{math.degrees(lo[i]):g}, "
                       f"{math.degrees(hi[i]):g}] deg" + ("" if given else " (empty: 0 each)"))
        q_ref[i] = xr
    model = full
    if locked:
        model = pin.buildReducedModel(full, [full.getJointId(n) for n in locked], q_ref)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -v["gravity"], 0.0, 0.0, 0.0]))
    for key in ("end_effector_frame", "payload.link", "payload.frame"):
        if not model.existFrame(v[key]):
            raise fail(f"model.{key}", v[key], "a link or frame of the URDF")
    if model.frames[model.getFrameId(v["end_effector_frame"])].parentJoint == 0:
        raise fail("model.end_effector_frame", v["end_effector_frame"], "a frame that an "
                   "actuated joint moves")
    acc = np.radians(np.array(v["limits.max_acceleration"], dtype=float))
    keep = [names.index(j) for j in actuated]
    payload = elbow.payload_from(v)
    return Mta6Arm(model, payload, frame=v["end_effector_frame"], payload_link=v["payload.link"],
                   payload_frame=v["payload.frame"], acceleration_limits=acc[keep],
                   locked=dict(zip(locked, lp)), source=uri)


_UNSET = object()


class Mta6Arm:
    """The six-joint arm (module docstring); immutable, evaluations share no state.

    Args:
        model: the ``pinocchio.Model`` (locked joints removed, gravity set, no payload).
        payload: the time-varying wind-tunnel model.
        frame: the task frame's name; ``payload_link``, ``payload_frame``: where the payload
            hangs (module docstring).
        acceleration_limits: ``(n,)`` [rad/s^2] of the actuated joints.
        locked: the locked joints and their positions [deg] (for messages).
    """

    free_floating = False
    task_space = "se3"
    task_dim = 6
    fused_inverse_dynamics = True
    """``inverse_dynamics(q, v, a, t)`` is ``H a + C v + G`` in one RNEA pass: the laws
    whose torque is that sum (FL, PD + FF) call it (:mod:`space_docking.control.tracking`)."""

    def __init__(self, model, payload: Payload, *, frame: str, payload_link: str,
                 payload_frame: str, acceleration_limits, locked=None, source: str = ""):
        import pinocchio as pin
        self._pin = pin
        self.model = model
        self.payload = payload
        self.source = source
        self.locked = dict(locked or {})
        self._args = dict(frame=frame, payload_link=payload_link, payload_frame=payload_frame,
                          acceleration_limits=acceleration_limits, locked=self.locked,
                          source=source)
        self.frame_id = model.getFrameId(frame)
        self.end_effector_frame = frame
        self.joint_names = self.actuated_joints = tuple(model.names[1:])
        self.n = model.nv
        self.g = float(-model.gravity.linear[2])
        self.has_gravity = self.g != 0.0
        self.position_limits = np.stack([np.array(model.lowerPositionLimit),
                                         np.array(model.upperPositionLimit)], -1)
        self.velocity_limits = np.array(model.velocityLimit, dtype=float)
        self.acceleration_limits = np.asarray(acceleration_limits, dtype=float)
        self.effort_limits = np.full(self.n, np.inf)
        # where the payload sits: the joint that carries it and its frames in that joint
        fl = model.frames[model.getFrameId(payload_link)]
        ff = model.frames[model.getFrameId(payload_frame)]
        if fl.parentJoint != ff.parentJoint or fl.parentJoint == 0:
            raise fail("model.payload.frame", payload_frame, f"a frame on the same moving "
                       f"body as model.payload.link ({payload_link!r})")
        self._pj = int(fl.parentJoint)
        self._tip = ff.placement  # joint -> payload frame
        self._link_origin = np.array(fl.placement.translation)  # joint 2, in joint axes
        R_tip = np.array(self._tip.rotation)
        self._tip_origin = np.array(self._tip.translation)
        self._tip_y, self._tip_z = R_tip[:, 1].copy(), R_tip[:, 2].copy()
        self._eye3 = np.eye(3)
        self._lower = np.tril_indices(self.n, -1)
        self._bodies: dict = {}
        self._Y0 = model.inertias[self._pj].copy()
        # for _body_at: the sting body's dynamic parameters and the payload's geometry as
        # Python floats (a few float operations instead of numpy calls on 3-vectors)
        self._pi0 = [float(x) for x in self._Y0.toDynamicParameters()]
        self._geometry()
        self._work = model.copy()  # scratch model: the payload body written per evaluation
        self._data = self._work.createData()
        self._inertias = self._work.inertias  # a reference into the working model
        self._constant = payload.is_constant  # (Payload is frozen)
        self._t_set = _UNSET  # no body written yet (None is the constant payload's key)
        self._check_body()
        self._native = native.module()  # the compiled step, or None: the Python one
        if self._native is not None and not self._constant:  # rk4_payload's arguments
            pl = payload
            self._pi0_vec = np.array(self._pi0)
            self._law = np.array([pl.mass, pl.mass_amplitude, pl.com, pl.com_amplitude,
                                  pl.inertia, pl.inertia_amplitude, pl.offset_angle,
                                  pl.offset_angle_amplitude, pl.angular_frequency, pl.phase],
                                 dtype=float)
            g = self._geo
            self._geo_vec = np.array((g[0:3] if pl.com_from_tip else g[3:6]) + g[6:12])
        self.planar = self.actuated_joints == PLANAR_JOINTS and self._is_planar()
        if self.planar:
            # [m] joint 1 to joint 2, joint 2 to the sting tip (the URDF's placements)
            self.l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
            self.l2 = float(np.linalg.norm(np.array(self._tip.translation)
                                           - self._link_origin))
        self.orientation = self._orientation() if self.planar else None
        if self.planar:  # the elbow's planar task: (y, z, angle) in the plane, Eq. (88)
            self.task_space, self.task_dim = "planar", 3
            self._kin = elbow.ElbowArm(l1=self.l1, l2=self.l2)

    def __reduce__(self):  # pickle by the model (Pinocchio's Model pickles)
        return _rebuild, (self.model, self.payload, self._args)

    # ------------------------------------------------------------------ variants
    def with_payload(self, payload: Payload) -> "Mta6Arm":
        return Mta6Arm(self.model, payload, **self._args)

    def nominal(self) -> "Mta6Arm":
        """The controller's default model: the payload frozen at its constant part. It keeps
        the payload's range (``payload_range``: the plant's amplitudes), which the
        sliding-mode sizing bounds the model error with
        (:func:`~space_docking.control.tracking.sliding_mode_gains_from_model`)."""
        out = self.with_payload(self.payload.nominal())
        out.payload_range = self.payload
        return out

    def frozen(self, t: float) -> "Mta6Arm":
        """The payload frozen at its value at ``t``."""
        from dataclasses import replace
        me, lce, ie, de = (float(x) for x in self.payload.at(t))
        return self.with_payload(replace(self.payload, mass=me, com=lce, inertia=ie,
                                         offset_angle=de).nominal())

    # ------------------------------------------------------------------ the payload body
    def payload_inertia(self, t: float):
        """The payload as a ``pinocchio.Inertia`` in the carrying joint's frame at ``t``."""
        pl = self.payload
        me, lce, ie, de = self._payload_at(t)
        origin = self._tip_origin if pl.com_from_tip else self._link_origin
        c = origin + lce * (math.cos(de) * self._tip_y + math.sin(de) * self._tip_z)
        return self._pin.Inertia(me, c, ie * self._eye3)

    def _payload_at(self, t: float) -> tuple[float, float, float, float]:
        """Table 9's payload at ``t``: mass me [kg], centre distance lce [m], inertia Ie
        [kg m^2] and offset angle delta_e [rad], each ``value + amplitude sin(w t + phase)``."""
        pl = self.payload
        sn = math.sin(pl.angular_frequency * t + pl.phase)
        return (pl.mass + pl.mass_amplitude * sn, pl.com + pl.com_amplitude * sn,
                pl.inertia + pl.inertia_amplitude * sn,
                pl.offset_angle + pl.offset_angle_amplitude * sn)

    def _geometry(self) -> None:
        """The payload's frame (origins, the tip's y and z axes) as floats for _body_at."""
        self._geo = tuple(float(x) for x in np.concatenate([self._tip_origin,
                                                            self._link_origin,
                                                            self._tip_y, self._tip_z]))

    def _body_at(self, t: float):
        """The carrying body at ``t``, ``Y_body + X Y_payload(t)`` (the same body as
        ``self._Y0 + self.payload_inertia(t)``, to round-off), built from dynamic
        parameters ``[m, m c, I_o]`` (Pinocchio's order: ``I_o`` about the joint's origin,
        xx, xy, yy, xz, yz, zz): the payload's are
        ``[me, me c, Ie 1 + me (|c|^2 1 - c c^T)]``, added to the body's. About a third of
        the cost of building the ``Inertia`` and adding it (measured with
        ``python -m space_docking.bench.mta6``)."""
        me, lce, ie, de = self._payload_at(t)
        pl = self.payload
        ox, oy, oz, lx, ly, lz, yx, yy, yz, zx, zy, zz = self._geo
        if not pl.com_from_tip:
            ox, oy, oz = lx, ly, lz
        cd, sd = lce * math.cos(de), lce * math.sin(de)
        cx, cy, cz = ox + (cd * yx + sd * zx), oy + (cd * yy + sd * zy), oz + (cd * yz + sd * zz)
        mx, my, mz = me * cx, me * cy, me * cz
        p = self._pi0
        pi = np.array([p[0] + me, p[1] + mx, p[2] + my, p[3] + mz,
                       p[4] + ie + (my * cy + mz * cz), p[5] - mx * cy,
                       p[6] + ie + (mx * cx + mz * cz), p[7] - mx * cz, p[8] - my * cz,
                       p[9] + ie + (mx * cx + my * cy)])
        return self._pin.Inertia.FromDynamicParameters(pi)

    def _set(self, t: float) -> None:
        """Write the carrying body at ``t`` into the working model (what it holds is a pure
        function of ``t``; a constant payload is written once; the last few bodies are
        kept, as an RK4 step's last time is the next step's first)."""
        key = None if self._constant else float(t)
        if key == self._t_set:
            return
        bodies = self._bodies
        Y = bodies.get(key)
        if Y is None:
            Y = self._body_at(key) if key is not None else self._Y0 + self.payload_inertia(0.0)
            if len(bodies) >= 4:
                bodies.pop(next(iter(bodies)))
            bodies[key] = Y
        self._inertias[self._pj] = Y
        self._t_set = key

    def _check_body(self) -> None:
        """The carrying body's mass > 0 and inertia positive definite over a period."""
        w = self.payload.angular_frequency or 1.0
        for th in np.linspace(0.0, 2.0 * math.pi, 73):
            t = (th - self.payload.phase) / w
            Y = self._Y0 + self.payload_inertia(t)
            ev = np.linalg.eigvalsh(np.array(Y.inertia))
            if not (Y.mass > 0.0 and ev.min() > 0.0):
                raise fail("model.payload.mass", self.payload.mass, "a payload that keeps "
                           f"the sting body's mass > 0 and inertia positive definite (at "
                           f"t = {t:.4g} s: mass {Y.mass:.4g} kg, smallest inertia "
                           f"{ev.min():.4g} kg m^2)")

    def _world_axes(self, q) -> np.ndarray:
        """The joints' axes in world axes, ``(3, n)``."""
        pin = self._pin
        d = self.model.createData()
        pin.computeJointJacobians(self.model, d, np.asarray(q, dtype=float))
        return np.array(d.J[3:6, :])

    def _is_planar(self) -> bool:
        """Both joint axes parallel (the elbow-wrist plane)."""
        a = self._world_axes(np.zeros(2))
        return bool(np.linalg.norm(np.cross(a[:, 0], a[:, 1])) < 1e-12)

    def _orientation(self) -> str:
        """``horizontal`` when the joint axes are vertical (along gravity), else vertical."""
        return "horizontal" if abs(self._world_axes(np.zeros(2))[2, 0]) > 1.0 - 1e-12 \
            else "vertical"

    # ------------------------------------------------------------------ batches
    def _each(self, fn, t, *arrays):
        """``fn(t, *rows)`` over a batch ``(..., n)``; ``t`` broadcasts over the batch."""
        if isinstance(t, float) and all(type(a) is np.ndarray and a.ndim == 1
                                        and a.dtype == np.float64 for a in arrays):
            return fn(t, *arrays)  # one state (the loop's case): no conversions
        arrays = [np.asarray(a, dtype=float) for a in arrays]
        t = np.asarray(t, dtype=float)
        if all(a.ndim == 1 for a in arrays) and t.ndim == 0:
            return fn(float(t), *arrays)
        shape = np.broadcast_shapes(t.shape, *(a.shape[:-1] for a in arrays))
        tb = np.broadcast_to(t, shape).reshape(-1)
        rows = [np.broadcast_to(a, shape + a.shape[-1:]).reshape(-1, a.shape[-1])
                for a in arrays]
        out = [fn(float(tb[k]), *(r[k] for r in rows)) for k in range(tb.size)]
        first = np.asarray(out[0])
        return np.array(out).reshape(shape + first.shape)

    # ------------------------------------------------------------------ dynamics
    def _crba(self, t, q):
        self._set(t)
        M = self._pin.crba(self._work, self._data, q)  # upper triangle filled
        M[self._lower] = M.T[self._lower]
        return M

    def mass_matrix(self, q, t=0.0) -> np.ndarray:
        """``M(q, t)``, ``(..., n, n)`` [kg m^2] (CRBA)."""
        return self._each(self._crba, t, q)

    def _grav(self, t, q):
        self._set(t)
        return np.array(self._pin.computeGeneralizedGravity(self._work, self._data, q))

    def gravity(self, q, t=0.0) -> np.ndarray:
        """``G(q, t)``, ``(..., n)`` [N m]."""
        return self._each(self._grav, t, q)

    def _nle(self, t, q, v):
        self._set(t)
        return np.array(self._pin.nonLinearEffects(self._work, self._data, q, v))

    def bias(self, q, v, t=0.0) -> np.ndarray:
        """``C(q, v) v + G(q)``, ``(..., n)`` [N m]: ``M qdd + bias = tau``."""
        return self._each(self._nle, t, q, v)

    def _cor(self, t, q, v):
        self._set(t)
        pin = self._pin
        g = self._work.gravity.copy()  # (the attribute is a reference)
        self._work.gravity = pin.Motion.Zero()
        try:
            return np.array(pin.rnea(self._work, self._data, q, v, np.zeros(self.n)))
        finally:
            self._work.gravity = g

    def coriolis(self, q, v, t=0.0) -> np.ndarray:
        """``C(q, v) v``, ``(..., n)`` [N m] (Coriolis and centrifugal only)."""
        return self._each(self._cor, t, q, v)

    def _corm(self, t, q, v):
        self._set(t)
        return np.array(self._pin.computeCoriolisMatrix(self._work, self._data, q, v))

    def coriolis_matrix(self, q, v, t=0.0) -> np.ndarray:
        """Pinocchio's ``C(q, v)``, ``(..., n, n)``: ``C v`` = :meth:`coriolis`,
        ``dM/dt - 2 C`` skew."""
        return self._each(self._corm, t, q, v)

    def rk4_step(self, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
                 h: float) -> tuple[np.ndarray, np.ndarray]:
        """One classical RK4 step, ``tau`` held: the stages, their order and their times as
        :func:`space_docking.sim.integrate.rk4_step`'s (the same numbers), with ABA called
        directly and the payload body written once per stage time."""
        aba, wm, d = self._pin.aba, self._work, self._data
        t = float(t)
        nat = self._native
        if nat is not None:  # native.cpp: the same stages, bit for bit
            if self._constant:
                self._set(t)
                return nat.rk4_vector(wm, d, q, v, tau, h)
            out = nat.rk4_payload(wm, d, q, v, tau, t, h, self._pj, self._pi0_vec,
                                  self._law, self._geo_vec)
            self._t_set = _UNSET  # the working model holds the body at t + h now
            return out
        self._set(t)
        a1 = aba(wm, d, q, v, tau)
        hh = 0.5 * h
        q2, v2 = q + hh * v, v + hh * a1
        self._set(t + hh)
        a2 = aba(wm, d, q2, v2, tau)
        q3, v3 = q + hh * v2, v + hh * a2
        a3 = aba(wm, d, q3, v3, tau)
        q4, v4 = q + h * v3, v + h * a3
        self._set(t + h)
        a4 = aba(wm, d, q4, v4, tau)
        h6 = h / 6.0
        return (q + h6 * (v + 2.0 * v2 + 2.0 * v3 + v4),
                v + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))

    @property
    def has_native(self) -> bool:
        """Whether the compiled step serves this model (``models/native.py``)."""
        return self._native is not None

    def _aba(self, t, q, v, tau):
        self._set(t)
        return np.array(self._pin.aba(self._work, self._data, q, v, tau))

    def forward_dynamics(self, q, v, tau, t=0.0) -> np.ndarray:
        """``qdd = M^-1 (tau - bias)``, ``(..., n)`` [rad/s^2] (ABA)."""
        return self._each(self._aba, t, q, v, tau)

    def _rnea(self, t, q, v, a):
        self._set(t)
        return np.array(self._pin.rnea(self._work, self._data, q, v, a))

    def inverse_dynamics(self, q, v, a, t=0.0) -> np.ndarray:
        """``tau = M a + bias``, ``(..., n)`` [N m] (RNEA)."""
        return self._each(self._rnea, t, q, v, a)

    def kinetic_energy(self, q, v, t=0.0):
        v = np.asarray(v, dtype=float)
        return 0.5 * np.einsum("...i,...i->...", v,
                               np.einsum("...ij,...j->...i", self.mass_matrix(q, t), v))

    # ------------------------------------------------------------------ kinematics
    def _placement(self, q):
        pin = self._pin
        d = self._data
        pin.forwardKinematics(self.model, d, np.asarray(q, dtype=float))
        return pin.updateFramePlacement(self.model, d, self.frame_id)

    def _tip_position(self, q):
        pin = self._pin
        d = self._data
        pin.forwardKinematics(self.model, d, np.asarray(q, dtype=float))
        fid = self.model.getFrameId(self._args["payload_frame"])
        return np.array(pin.updateFramePlacement(self.model, d, fid).translation)

    def task_point(self, q) -> np.ndarray:
        """The world position ``(3,)`` [m] of the planar task's point (the sting tip, where
        :meth:`end_effector` of the planar reduction is taken)."""
        return self._tip_position(q)

    def pose(self, q, t=0.0) -> np.ndarray:
        """The task frame's pose ``(7,)``: position [m], quaternion (x, y, z, w)."""
        M = self._placement(q)
        return np.concatenate([M.translation, se3.matrix_to_quat_xyzw(M.rotation)])

    def end_effector(self, q, t=0.0) -> np.ndarray:
        """The task frame's pose (7,) (:meth:`pose`); for the planar reduction the elbow's
        ``(y, z, angle)`` of the sting tip in the plane (Eq. 88)."""
        if self.planar:
            return self._kin.end_effector(q)
        return self._each(lambda _t, qq: self.pose(qq), t, q)

    def frame_kinematics(self, q, v=None):
        """``(p, R, J, Jdot v)`` of the task frame in one pass: position ``(3,)`` [m],
        rotation ``(3, 3)``, the ``6 x n`` Jacobian (world axes, at the frame's origin,
        linear rows first) and ``Jdot v`` ``(6,)`` (the frame origin's classical
        acceleration at zero joint acceleration; zero when ``v`` is None)."""
        pin = self._pin
        d = self._data
        q = np.asarray(q, dtype=float)
        vv = np.zeros(self.n) if v is None else np.asarray(v, dtype=float)
        pin.forwardKinematics(self.model, d, q, vv, np.zeros(self.n))
        pin.computeJointJacobians(self.model, d, q)
        M = pin.updateFramePlacement(self.model, d, self.frame_id)
        J = pin.getFrameJacobian(self.model, d, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        a = pin.getFrameClassicalAcceleration(self.model, d, self.frame_id,
                                              pin.LOCAL_WORLD_ALIGNED)
        return (np.array(M.translation), np.array(M.rotation), np.array(J),
                np.concatenate([a.linear, a.angular]))

    def end_effector_rotation(self, q) -> np.ndarray:
        return np.array(self._placement(q).rotation)

    def end_effector_jacobian(self, q, t=0.0) -> np.ndarray:
        """``6 x n`` Jacobian of the task frame's twist (world axes, at its origin)."""
        pin = self._pin
        return np.array(pin.computeFrameJacobian(self.model, self._data,
                                                 np.asarray(q, dtype=float), self.frame_id,
                                                 pin.LOCAL_WORLD_ALIGNED))

    def task_jacobian(self, q, t=0.0) -> np.ndarray:
        """:meth:`end_effector_jacobian`; the elbow's ``3 x 2`` for the planar reduction."""
        if self.planar:
            return self._kin.task_jacobian(q)
        return self.end_effector_jacobian(q)

    def position_jacobian(self, q, t=0.0) -> np.ndarray:
        """The planar reduction's ``d(y, z)/dq`` (the elbow's)."""
        return self._kin.position_jacobian(q)

    def end_effector_velocity(self, q, v, t=0.0) -> np.ndarray:
        if self.planar:
            return self._kin.end_effector_velocity(q, v)
        return self.end_effector_jacobian(q) @ np.asarray(v, dtype=float)

    def joint_positions(self, q, t=0.0) -> np.ndarray:
        """World positions of the joint origins and the task frame, ``(n + 1, 3)`` [m]."""
        pin = self._pin
        d = self._data
        pin.forwardKinematics(self.model, d, np.asarray(q, dtype=float))
        pts = [np.array(d.oMi[i].translation) for i in range(1, self.model.njoints)]
        pts.append(np.array(pin.updateFramePlacement(self.model, d, self.frame_id).translation))
        return np.array(pts)

    def __repr__(self) -> str:
        lk = ", ".join(f"{k}={v:g}" for k, v in self.locked.items())
        return (f"Mta6Arm(actuated={list(self.actuated_joints)}, locked: {lk or 'none'}, "
                f"payload={'constant' if self.payload.is_constant else 'time-varying'})")


def _rebuild(model, payload, args) -> Mta6Arm:
    return Mta6Arm(model, payload, **args)
