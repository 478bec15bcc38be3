"""The fast paths of issue 15's speed work against plain formulations (STYLE.md 9):
each was rewritten for the lockstep loop (Python floats instead of small numpy calls,
one kinematics pass instead of a Jacobian); these check they give the same numbers."""
from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from space_docking import se3
from space_docking.control.apm_parts import LazyInfo


def _random_rotations(rng, n):
    """Rotations of every kind Shepperd's method branches on: generic, near the identity,
    near half turns about each axis (trace ~ -1: the largest diagonal picks the branch)."""
    out = []
    for k in range(n):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        angle = [rng.uniform(0.0, math.pi), 1e-9 * rng.random(),
                 math.pi - 1e-7 * rng.random()][k % 3]
        if k % 7 == 0:  # exactly about a coordinate axis
            axis = np.eye(3)[k % 3]
        out.append(pin.AngleAxis(angle, axis).matrix())
    return out


def test_matrix_to_quat_matches_pinocchio():
    """``se3.matrix_to_quat_xyzw`` (on Python floats) against Eigen's quaternion from the
    same matrix (Pinocchio), sign fixed to ``qw >= 0``, to 1e-15 and unit. Catches a wrong
    branch index (a half turn about y given as about x), a lost sign or a transposed
    off-diagonal pair (the quaternion of R^T)."""
    rng = np.random.default_rng(15)
    for R in _random_rotations(rng, 300):
        ours = se3.matrix_to_quat_xyzw(R)
        ref = pin.Quaternion(R).coeffs().copy()  # x, y, z, w
        if ref[3] < 0.0:
            ref = -ref
        if abs(ref[3]) < 1e-12:  # a half turn: q and -q both have qw = 0
            ref = ref if np.dot(ref, ours) >= 0.0 else -ref
        assert np.max(np.abs(ours - ref)) < 1e-15 * 4
        assert abs(float(np.linalg.norm(ours)) - 1.0) < 1e-15 * 4
        assert ours[3] >= 0.0
        assert se3.quat_xyzw_floats(R) == tuple(ours.tolist())


def test_lazy_info_views_are_the_dicts():
    """``LazyInfo.keys/values/items`` (the dict's own views, for speed) give what the
    mapping gives key by key, in order, and compute the internals once. Catches views of
    a stale or re-computed dict."""
    calls = []

    def compute():
        calls.append(1)
        return {"a": 1.0, "b": 2.0, "c": 3.0}

    info = LazyInfo(compute)
    assert not calls
    assert list(info.keys()) == ["a", "b", "c"] == list(info)
    assert list(info.values()) == [info[k] for k in info] == [1.0, 2.0, 3.0]
    assert list(info.items()) == [("a", 1.0), ("b", 2.0), ("c", 3.0)]
    assert dict(info) == {"a": 1.0, "b": 2.0, "c": 3.0}
    assert len(calls) == 1
    with pytest.raises(KeyError):
        info["d"]


@pytest.fixture(scope="module")
def panda3d():
    from space_docking.run import configs
    from space_docking.scenario import load_scenario
    return configs(load_scenario("space_robot3d_control2"))[0].model


def test_task_terms_upper_triangle_and_null_damping_from_it(panda3d):
    """Control 2 asks ``task_terms`` for M*'s upper triangle only (the symmetrization
    skipped) and the null-space damping solves with it: against the plain formulation
    (``generalized_inertia``'s M* and the GJM by ``np.linalg.solve``; the SVD projector of
    ``null_space_damping``) at random configurations, also through the SVD fallback with a
    rank-deficient ``J``. Catches a lower triangle read as if it were filled (the damping
    off at O(1)), a scratch buffer left stale between calls, or a fallback fed the half
    matrix."""
    from space_docking.control.apm import null_space_damping
    from space_docking.control.apm_se3 import _null_damping
    m = panda3d
    rng = np.random.default_rng(51)
    kn = np.array([1.0, 2.0, 0.5, 1.0, 3.0, 1.0, 0.2])
    for k in range(8):
        q = m.neutral()
        q[7:] = 0.5 * (m.lower_limits + m.upper_limits) + 0.3 * rng.normal(size=7)
        p, R, J, Mu = m.task_terms(q, symmetric=False)
        _, _, J2, Ms = m.task_terms(q)
        Mref = m.generalized_inertia(q)
        Jref = m.task_jacobian(q)
        assert np.max(np.abs(J - Jref)) <= 1e-12 * np.max(np.abs(Jref))
        assert np.array_equal(J, J2) and np.array_equal(np.triu(Mu), np.triu(Ms))
        assert np.max(np.abs(Ms - Mref)) <= 1e-12 * np.max(np.abs(Mref))
        assert np.max(np.abs(Ms - Ms.T)) == 0.0
        pose = m.end_effector(q)
        assert np.max(np.abs(p - pose[:3])) < 1e-14
        assert np.max(np.abs(se3.matrix_to_quat_xyzw(R) - pose[3:])) < 1e-14
        qd, f = rng.normal(size=7), rng.normal(size=6)
        if k == 7:
            J = J.copy()
            J[5] = J[4]  # rank 5: the SVD fallback
        ref = null_space_damping(m, q, qd, J, kn, Mref) + J.T @ f
        # only the upper triangle, as CRBA fills it (Pinocchio 4's binding also copies it
        # below; an older one does not): what the Cholesky path and the fallback must read
        ours = _null_damping(m, q, qd, J, J @ qd, kn, np.triu(Mu), f)
        assert np.max(np.abs(ours - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_task_terms_from_the_inverse_inertia(panda3d):
    """Control 2's terms from ``M^-1`` (``task_terms_inverse``: Pinocchio's
    ``computeMinverse``, its joint block ``M*^-1``, ``J M^-1 B = J* M*^-1``) against the
    Schur-complement formulation (``task_jacobian``, ``generalized_inertia`` and a plain
    inverse) at random configurations to 1e-12, and the null-space damping built on them
    against the SVD form, also through its fallback with a rank-deficient ``J``. Catches
    the base block of ``M^-1`` taken for the joints', a missing ``M*`` in ``J*``, or a
    transposed ``X``."""
    from space_docking.control.apm import null_space_damping
    from space_docking.control.apm_se3 import _null_damping_inv
    m = panda3d
    rng = np.random.default_rng(52)
    kn = np.array([1.0, 2.0, 0.5, 1.0, 3.0, 1.0, 0.2])
    for k in range(8):
        q = m.neutral()
        q[3:7] = rng.normal(size=4)
        q[3:7] /= np.linalg.norm(q[3:7])
        q[7:] = 0.5 * (m.lower_limits + m.upper_limits) + 0.3 * rng.normal(size=7)
        p, R, J, Xt = m.task_terms_inverse(q)
        Jref, Mref = m.task_jacobian(q), m.generalized_inertia(q)
        Xref = Jref @ np.linalg.inv(Mref)
        assert np.max(np.abs(J - Jref)) <= 1e-12 * np.max(np.abs(Jref))
        assert np.max(np.abs(Xt - Xref)) <= 1e-12 * np.max(np.abs(Xref))
        pose = m.end_effector(q)
        assert np.max(np.abs(p - pose[:3])) < 1e-14
        assert np.max(np.abs(se3.matrix_to_quat_xyzw(R) - pose[3:])) < 1e-14
        qd, f = rng.normal(size=7), rng.normal(size=6)
        if k == 7:
            J = J.copy()
            J[5] = J[4]  # rank 5: the SVD fallback
            Xt = J @ np.linalg.inv(Mref)
        ref = null_space_damping(m, q, qd, J, kn, Mref) + J.T @ f
        ours = _null_damping_inv(m, q, qd, J, J @ qd, kn, Xt, f)
        assert np.max(np.abs(ours - ref)) <= 1e-12 * np.max(np.abs(ref))
