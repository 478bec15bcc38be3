"""The 3-D reference study: APM controls in SE(3) on the Panda mounted on a spacecraft.

- the laws' stiffness is the exact negative gradient of their potential (a numerical
  derivative along a zero-momentum motion, the attitude error large), so W = T + V can only
  fall under the damping;
- the shipped scenarios ``space_robot3d_control1`` and ``_control2`` (issue 15, point 3):
  start and port inside the workspace (an inverse kinematics reaches the port within the
  joint limits), control 2 docks with no precontact (lowest point > -0.1 mm), attitude error
  at docking < 0.1 deg, momentum drift < 1e-9, no limit violated, W never rising.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from space_docking.control.apm import SpeedSchedule
from space_docking.control.apm_se3 import (make_control0, make_control1, make_control2,
                                           pose_errors)
from space_docking import se3
from space_docking.run import simulate_scenario
from space_docking.scenario import load_scenario
from space_docking.sim.config import plant_config

C1, C2 = "space_robot3d_control1", "space_robot3d_control2"


@pytest.fixture(scope="module")
def plant():
    return plant_config(load_scenario(C2).node_params("plant_simulator"))


@pytest.fixture(scope="module")
def run2():
    return simulate_scenario(C2)


@pytest.fixture(scope="module")
def run1():
    return simulate_scenario(C1)


def target_of(name: str) -> np.ndarray:
    law = name.replace("space_robot3d_", "apm_")
    return np.array(load_scenario(name).node_params(law)["target.pose"])


# ---------------------------------------------------------------- the laws
def zero_momentum_motion(model, q, qdot, eps):
    """``q`` moved by ``eps`` along the joint rates ``qdot`` with the base velocity that
    zero momentum gives them."""
    v = np.concatenate([model.base_velocity(q, qdot), qdot])
    return model.integrate(q, eps * v), v


@pytest.mark.parametrize("law_name", ["control0", "control1", "control2"])
def test_stiffness_is_minus_gradient_of_potential(plant, law_name):
    """At rest the law's effort is the stiffness only; its power along any zero-momentum
    motion equals ``-dV/dt`` (central difference, 1e-6 relative), with a 25 deg attitude error
    and the position in the saturated (control 1) or scheduled (control 2) range. Catches an
    attitude error taken as the quaternion's vector part against a potential in the angle
    (their gradients differ by cos(angle/2) terms), a sign slip, a saturation whose potential
    does not match its force."""
    model, q0 = plant.model, plant.q0
    target = target_of(C2)
    sched = SpeedSchedule(0.04, 0.13, 0.18, 0.01, 0.0005)
    ang = SpeedSchedule(0.11, 0.33, 0.44, 0.04, 0.004)
    if law_name == "control0":
        law = make_control0(model, target, 20.0, 0.5, [1.0] * 7, 0.05, 0.1)
    elif law_name == "control1":
        law = make_control1(model, target, 20.0, 0.5, [10.0] * 3 + [0.5] * 3, 0.05, 0.1)
    else:
        law = make_control2(model, target, 20.0, 0.5, 20.0, 0.5, sched, ang)
    rng = np.random.default_rng(7)
    for _ in range(5):
        qdot = rng.normal(0.0, 1.0, model.n_joints)
        zero = np.zeros(model.nv)
        tau, _ = law(0.0, q0, zero)
        h = 1e-6
        qp, v = zero_momentum_motion(model, q0, qdot, h)
        qm, _ = zero_momentum_motion(model, q0, qdot, -h)
        dV = (law(0.0, qp, zero)[1]["V"] - law(0.0, qm, zero)[1]["V"]) / (2 * h)
        assert float(qdot @ tau) == pytest.approx(-dV, rel=1e-6, abs=1e-12)


def test_attitude_error_is_the_rotation_vector():
    """``e_theta`` is ``log(R_d R^T)``: turning the pose by ``exp(e_theta)`` (world axes)
    gives the target's attitude. Checked for a 170 deg error too, beyond where the
    quaternion's vector part stops growing."""
    rng = np.random.default_rng(3)
    for angle in (0.3, 1.0, math.radians(170.0)):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = se3.exp_rotation(rng.normal(size=3))
        Rd = se3.exp_rotation(angle * axis) @ R
        e = se3.rotation_vector(Rd @ R.T)
        assert np.linalg.norm(e) == pytest.approx(angle, rel=1e-12)
        np.testing.assert_allclose(se3.rotation_vector_py(Rd @ R.T), e, atol=1e-12)
        np.testing.assert_allclose(se3.exp_rotation(e) @ R, Rd, atol=1e-12)


# ---------------------------------------------------------------- the scenarios
def test_start_and_port_inside_the_workspace(plant):
    """The start is inside the joint limits, and a damped least-squares inverse kinematics
    (fixed base) from the start reaches the port to 1e-9 with every joint at least 0.5 rad
    inside its limits: the port is reachable, not at the workspace's edge."""
    model, q = plant.model, plant.q0.copy()
    target = target_of(C2)
    assert np.all(q[7:] > model.lower_limits) and np.all(q[7:] < model.upper_limits)
    for _ in range(100):
        pose = model.end_effector(q)
        e = np.concatenate([target[:3] - pose[:3], se3.attitude_error(pose, target)])
        J = model.end_effector_jacobian(q)[:, 6:]
        q[7:] += J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(6), e)
    assert np.linalg.norm(e) < 1e-9
    assert np.min(q[7:] - model.lower_limits) > 0.5 and np.min(model.upper_limits - q[7:]) > 0.5
    # the study's numbers: an offset in all three axes, a skew attitude error >= 20 deg
    start = model.end_effector(plant.q0)
    assert np.all(np.abs(target[:3] - start[:3]) > 0.05)
    assert math.degrees(se3.angle_between(start, target)) >= 20.0
    axis = se3.attitude_error(start, target)
    assert np.sort(np.abs(axis / np.linalg.norm(axis)))[0] > 0.3  # skew: no axis-aligned turn


def test_control2_docks_softly(run2):
    """Control 2 (issue 15's criteria): docked, lowest point > -0.1 mm (no precontact),
    attitude error at docking < 0.1 deg, momentum drift < 1e-9, no position or effort limit
    of the URDF violated, W never rising, the base quaternion unit to 1e-12."""
    m = run2.metrics
    assert m["docked"] and m["complete"]
    assert m["min_signed_distance"] > -1e-4 and not m["precontact"]
    assert m["attitude_error_deg"] < 0.1
    assert m["initial_attitude_error_deg"] == pytest.approx(25.0, abs=1e-4)
    assert m["momentum_drift"] < 1e-9
    assert m["limit_violations"] == 0
    W = run2.trajectory.info["W"]
    assert np.max(np.diff(W)) <= 0.0
    norms = np.linalg.norm(run2.trajectory.q[:, 3:7], axis=1)
    assert np.max(np.abs(norms - 1.0)) < 1e-12
    assert 0.0 < m["base_attitude_change_deg"] < 1.0  # the spacecraft feels it, a little
    # README "Results" and docs/your-own-robot.md, as printed
    from published import as_printed
    assert as_printed(m["min_signed_distance"] * 1e3, "0.009")  # [mm]
    assert as_printed(m["attitude_error_deg"], "0.062")
    assert as_printed(m["docking_time"], "40.87")
    assert m["momentum_drift"] < 1e-13  # 1.1e-14 printed; round-off, not pinned


def test_control1_docks_and_reports_crossing(run1):
    """Control 1 docks too but overshoots: the metrics report it crossing the wall plane
    (measured -10.3 mm). W rises only over the first hold (3.1e-8 of W0: the effort at
    rest held for dt while the potential's gradient turns, second order in dt), never after."""
    m = run1.metrics
    assert m["docked"]
    assert m["precontact"] and m["min_signed_distance"] < -1e-3
    from published import as_printed
    assert as_printed(m["min_signed_distance"] * 1e3, "-10.3")  # README, as printed [mm]
    assert m["momentum_drift"] < 1e-9 and m["limit_violations"] == 0
    W = run1.trajectory.info["W"]
    dW = np.diff(W)
    assert dW[0] < 1e-7 * W[0]
    assert np.max(dW[1:]) <= 1e-12 * W[0]


def test_errors_of_the_port_itself(plant):
    """At the port the errors are zero (the pose parsing and the error's frames agree)."""
    model = plant.model
    q = plant.q0
    pose = model.end_effector(q)
    _, ep, eth = pose_errors(model, q, pose[:3], se3.quat_xyzw_to_matrix(*pose[3:7]))
    assert np.max(np.abs(ep)) < 1e-15 and np.max(np.abs(eth)) < 1e-12


def test_null_space_damping_leaves_the_hand_alone(plant):
    """The 7-DOF arm on a 6-D task: ``gains.kn_null``'s projector N (with M*, the GJM) has
    ``J N = 0`` and ``J M*^-1 N^T = 0``: the damping acts on the one self-motion only and
    gives the hand no acceleration. Catches the projector built with the full M or the
    fixed-base Jacobian (both break J M*^-1 N^T = 0 on a floating base)."""
    from space_docking.control.apm import null_space_projector
    model, q = plant.model, plant.q0
    J = model.task_jacobian(q)
    Ms = model.generalized_inertia(q)
    N = null_space_projector(Ms, J)
    assert np.max(np.abs(J @ N)) < 1e-12
    assert np.max(np.abs(J @ np.linalg.solve(Ms, N.T))) < 1e-10
    assert np.linalg.matrix_rank(N, tol=1e-9) == 1  # one self-motion direction


def test_null_damping_by_cholesky_matches_the_svd_form(plant):
    """Control 2's null-space damping for the 7-DOF arm by two Cholesky solves (issue 15,
    speed) against the SVD form (``control.apm.null_space_damping``) at random
    configurations: equal to 1e-12 of its size, ``J^T f`` added once; and with a
    rank-deficient ``J`` (two equal rows) the SVD form's rank-5 projector, through the
    fallback. Catches a projector that is not the dynamically consistent one (``M`` left
    out, the un-weighted pseudo-inverse), a sign error, or a full-rank formula applied to a
    singular ``J``."""
    from space_docking.control.apm import null_space_damping
    from space_docking.control.apm_se3 import _null_damping
    m = plant.model
    rng = np.random.default_rng(5)
    kn = np.array([1.0, 2.0, 0.5, 1.0, 3.0, 1.0, 0.2])
    for k in range(10):
        q = m.neutral()
        q[7:] = 0.5 * (m.lower_limits + m.upper_limits) + 0.3 * rng.normal(size=7)
        _, _, J, Ms = m.task_terms(q)
        qd, f = rng.normal(size=7), rng.normal(size=6)
        if k == 9:
            J = J.copy()
            J[5] = J[4]  # rank 5
        ref = null_space_damping(m, q, qd, J, kn, Ms) + J.T @ f
        ours = _null_damping(m, q, qd, J, J @ qd, kn, Ms, f)
        assert np.max(np.abs(ours - ref)) <= 1e-12 * np.max(np.abs(ref))
    assert np.max(np.abs(null_space_damping(m, q, qd, J, kn, Ms))) > 1e-3  # not trivial
