"""Conventions of 3-D poses, twists and free-flyer states, stated once (STYLE.md 14).

Everything in this package that handles a 3-D plant uses these and nothing else needs to
know Pinocchio's layout:

- **Pose** ``(7,)``: position ``[x, y, z]`` [m] in the inertial (world) frame, then the
  unit quaternion ``[qx, qy, qz, qw]`` (vector part first, as ROS messages and Pinocchio's
  configuration store it) of the rotation ``R`` from the frame to the world.
- **Twist** ``(6,)``: ``[vx, vy, vz, wx, wy, wz]``, linear first: the velocity of the
  frame's origin and the angular velocity, both in world axes (Pinocchio's
  ``LOCAL_WORLD_ALIGNED``). A task Jacobian maps joint rates to this twist.
- **Free-flyer configuration** (Pinocchio's ``JointModelFreeFlyer``):
  ``q = [position (world), quaternion (x, y, z, w), joints]``, ``nq = 7 + n``.
  **Free-flyer velocity**: ``v = [linear, angular, joint rates]`` with the base's linear
  velocity *and* angular velocity in the base (LOCAL) frame, ``nv = 6 + n``. ``nq != nv``:
  a configuration advances by ``integrate(q, dv)`` (the exponential map), never ``q + dv``.
  Note: Eigen's ``Quaternion(w, x, y, z)`` constructor takes w first; the stored order is
  x, y, z, w.
- **Momentum** ``(6,)``: total linear momentum [kg m/s] then angular momentum about the
  world origin [kg m^2/s], world axes.
- **Attitude error** of a pose with rotation ``R`` against a desired ``R_d``: the rotation
  vector (axis times angle, ``log`` of SO(3)) of ``R_d R^T``, world axes, angle in
  ``[0, pi]`` [rad]. For a small error it is the angular displacement that takes ``R`` to
  ``R_d``, so ``d e_theta / dt = -omega`` (to first order): the attitude half of a task
  potential's gradient is then ``-J_omega^T`` times a torque, as for the position.

Converters to other engines' conventions (MuJoCo: quaternion w first, free-joint linear
velocity in world axes, angular in the body frame) live in the test that uses them.
"""
from __future__ import annotations

import math

import numpy as np

from space_docking.params import fail

POSE_SIZE = 7
TWIST_SIZE = 6


def cross(a, b) -> np.ndarray:
    """``a x b`` of two 3-vectors (``np.cross`` costs ~20x more at this size)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


def quat_xyzw_to_matrix(qx: float, qy: float, qz: float, qw: float) -> np.ndarray:
    """Rotation matrix of a unit quaternion given vector part first (the stored order)."""
    n = qx * qx + qy * qy + qz * qz + qw * qw
    s = 2.0 / n if n > 0.0 else 0.0
    xx, yy, zz = qx * qx * s, qy * qy * s, qz * qz * s
    xy, xz, yz = qx * qy * s, qx * qz * s, qy * qz * s
    wx, wy, wz = qw * qx * s, qw * qy * s, qw * qz * s
    return np.array([[1.0 - yy - zz, xy - wz, xz + wy],
                     [xy + wz, 1.0 - xx - zz, yz - wx],
                     [xz - wy, yz + wx, 1.0 - xx - yy]])


def matrix_to_quat_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[qx, qy, qz, qw]`` (``qw >= 0``) of a rotation matrix (Shepperd)."""
    return np.array(quat_xyzw_floats(R))


def quat_xyzw_floats(R) -> tuple[float, float, float, float]:
    """:func:`matrix_to_quat_xyzw` as a tuple of Python floats, computed on them (numpy's
    element access and small reductions cost most of it otherwise: a plant publishes its
    hand's pose with every state)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(R, dtype=float).tolist()
    tr = r00 + r11 + r22
    if tr > max(r00, r11, r22):
        w = math.sqrt(1.0 + tr) * 0.5
        f = 0.25 / w
        q = [(r21 - r12) * f, (r02 - r20) * f, (r10 - r01) * f, w]
    else:
        M = ((r00, r01, r02), (r10, r11, r12), (r20, r21, r22))
        d = (r00, r11, r22)
        i = d.index(max(d))  # the first largest, as np.argmax
        j, k = (i + 1) % 3, (i + 2) % 3
        r = math.sqrt(max(1.0 + M[i][i] - M[j][j] - M[k][k], 0.0)) * 0.5
        f = 0.25 / r
        q = [0.0, 0.0, 0.0, (M[k][j] - M[j][k]) * f]
        q[i] = r
        q[j] = (M[j][i] + M[i][j]) * f
        q[k] = (M[k][i] + M[i][k]) * f
    x, y, z, w = q if q[3] >= 0.0 else [-c for c in q]
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return x / n, y / n, z / n, w / n


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """``log`` of SO(3): the rotation vector (axis times angle in ``[0, pi]``) of ``R``
    (Pinocchio's ``log3``; :func:`rotation_vector_py` is the same in Python, for checks)."""
    import pinocchio as pin
    return pin.log3(np.asarray(R, dtype=float))  # a new array (Eigen's by value)


def rotation_vector_py(R: np.ndarray) -> np.ndarray:
    """:func:`rotation_vector` through the quaternion, in Python."""
    q = matrix_to_quat_xyzw(R)  # qw >= 0: angle in [0, pi]
    s = float(np.linalg.norm(q[:3]))
    if s < 1e-12:
        return 2.0 * q[:3]  # first order; exact to round-off at this size
    angle = 2.0 * math.atan2(s, q[3])
    return q[:3] * (angle / s)


def exp_rotation(w: np.ndarray) -> np.ndarray:
    """``exp`` of so(3): the rotation matrix of rotation vector ``w`` (Rodrigues)."""
    w = np.asarray(w, dtype=float)
    th = float(np.linalg.norm(w))
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + (math.sin(th) / th) * K + ((1.0 - math.cos(th)) / (th * th)) * (K @ K)


def attitude_error(pose: np.ndarray, target: np.ndarray) -> np.ndarray:
    """The attitude error of ``pose`` against ``target`` (poses, module docstring): the
    rotation vector of ``R_d R^T`` in world axes [rad]."""
    R = quat_xyzw_to_matrix(*pose[3:7])
    Rd = quat_xyzw_to_matrix(*target[3:7])
    return rotation_vector(Rd @ R.T)


def angle_between(pose: np.ndarray, target: np.ndarray) -> float:
    """The rotation angle between the two poses' attitudes [rad], in ``[0, pi]``."""
    ax, ay, az, aw = (float(x) for x in pose[3:7])
    bx, by, bz, bw = (float(x) for x in target[3:7])
    # conj(a) (x) b: its vector part's norm and |w| give the angle by atan2 (accurate near 0,
    # where acos of the dot product loses half the digits)
    w = aw * bw + ax * bx + ay * by + az * bz
    x = aw * bx - ax * bw - ay * bz + az * by
    y = aw * by + ax * bz - ay * bw - az * bx
    z = aw * bz - ax * by + ay * bx - az * bw
    return 2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w))  # scale-free: no norms


def check_pose(name: str, pose) -> np.ndarray:
    """A pose from a parameter: 7 values with a unit quaternion (normalized when within
    1e-6 of unit length); ConfigError naming ``name`` otherwise."""
    p = np.asarray(pose, dtype=float)
    if p.shape != (POSE_SIZE,):
        raise fail(name, list(pose), "7 values (x, y, z [m], qx, qy, qz, qw)")
    n = float(np.linalg.norm(p[3:]))
    if not abs(n - 1.0) <= 1e-6:
        raise fail(name, list(pose), f"a unit quaternion (qx, qy, qz, qw) in its last four "
                   f"values, norm {n:.9g}")
    p[3:] /= n
    return p
