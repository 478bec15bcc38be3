"""Planar equivalence of whole docking runs (issue 15, point 1).

The seed's space robot read from its URDF (config/space_robot_planar.urdf) on a free-flyer
base, driven by the SE(3) laws, started in the plane (``space_robot_urdf_control1`` and
``_control2``), against today's hand-written planar model and planar laws
(``space_robot_control1`` and ``_control2``): the in-plane states along the run agree to
1e-9, the out-of-plane ones stay at 0, and every docking metric agrees within 1e-9
relative, or 1e-12 absolute for the metrics that are themselves round-off (momentum drift,
W's largest rise, a lowest point or final distance near zero).

Two implementations share nothing here but the parameters: the closed-form chain against
Pinocchio, the planar laws (angle wrap) against the SE(3) laws (rotation vectors of
quaternions), the vector-space RK4 against the free flyer's mixed-coordinate step.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from space_docking.run import simulate_scenario

PAIRS = [("space_robot_control1", "space_robot_urdf_control1"),
         ("space_robot_control2", "space_robot_urdf_control2")]
ROUND_OFF = {"momentum_drift", "lyapunov_max_increase", "min_signed_distance",
             "final_distance", "final_attitude_error"}


@pytest.fixture(scope="module", params=PAIRS, ids=["control1", "control2"])
def runs(request):
    planar, urdf = request.param
    return simulate_scenario(planar), simulate_scenario(urdf)


def planar_of(q, v):
    """Free-flyer states ``(K, 10)``, ``(K, 9)`` -> planar ``(x, y, yaw, joints)`` and
    velocities (base linear velocity from the base frame to world axes), and the
    out-of-plane parts (z, qx, qy, vz, wx, wy)."""
    yaw = 2.0 * np.arctan2(q[:, 5], q[:, 6])
    c, s = np.cos(yaw), np.sin(yaw)
    vx = c * v[:, 0] - s * v[:, 1]
    vy = s * v[:, 0] + c * v[:, 1]
    qp = np.column_stack([q[:, 0], q[:, 1], yaw, q[:, 7:]])
    vp = np.column_stack([vx, vy, v[:, 5], v[:, 6:]])
    out = np.column_stack([q[:, [2, 3, 4]], v[:, [2, 3, 4]]])
    return qp, vp, out


def test_states_agree_along_the_run(runs):
    """In-plane states to 1e-9 (relative to each coordinate's range over the run),
    out-of-plane ones exactly 0. Catches a URDF with a wrong length or mass, a free-flyer
    velocity in the wrong frame, an SE(3) law whose attitude error or damping differs from
    the planar law's in the plane."""
    a, b = runs
    qp, vp, out = planar_of(b.trajectory.q, b.trajectory.v)
    np.testing.assert_array_equal(a.trajectory.t, b.trajectory.t)
    for ref, got in ((a.trajectory.q, qp), (a.trajectory.v, vp), (a.trajectory.tau,
                                                                  b.trajectory.tau)):
        scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
        assert np.max(np.abs(got - ref) / scale) < 1e-9
    assert np.max(np.abs(out)) == 0.0


def test_metrics_agree(runs):
    """Every planar docking metric within 1e-9 relative (1e-12 absolute for round-off
    metrics); the booleans and sample times equal."""
    a, b = runs
    for key, va in a.metrics.items():
        vb = b.metrics[key]
        if isinstance(va, (bool, str)) or va is None:
            assert vb == va, key
        elif isinstance(va, list):
            np.testing.assert_allclose(vb, va, rtol=1e-9, atol=1e-12, err_msg=key)
        elif key in ROUND_OFF:
            assert abs(vb - va) <= max(1e-12, 1e-9 * abs(va)), (key, va, vb)
        else:
            assert math.isclose(vb, va, rel_tol=1e-9), (key, va, vb)
