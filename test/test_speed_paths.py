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
