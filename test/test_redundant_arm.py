"""The redundant space robot (five arms and a hand, n = 6) docking with APM control 2.

The APM needs only transposes of the 3 x 6 GJM, so the laws run unchanged. Checked
here: the GJM against momentum conservation; the docking scenario
``space_robot6_control2_paper`` (the law unchanged: Table 2 manipulator gains,
Table 3 schedule): no precontact, docked, the schedule followed, momentum
conserved, and the undamped 3-D null space drifting after docking; the null-space
damping ``gains.kn_null`` (-N^T Kn N qdot, dynamically consistent projector) against
the plant's own forward dynamics (no hand acceleration, power <= 0); and
``space_robot6_control2`` (with it): the hand's docking unchanged, the drift gone.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from space_docking.control.apm import (SPECS_BY_LAW, build_apm_law, null_space_damping,
                                       null_space_projector)
from space_docking.errors import ConfigError
from space_docking.models import build_model
from space_docking.params import resolve
from space_docking.run import simulate_scenario
from fakes import FakeArm

# Five arms as Table 1's arms and the hand (the model of config/space_robot6.yaml)
SIX = {"masses": [1500.0] + [50.0] * 5 + [15.0],  # [kg]
       "inertias": [1500.0] + [30.0] * 5 + [10.0],  # [kg m^2]
       "lengths": [3.0] * 6 + [1.0]}  # [m]
SEED = 6
# Zigzag start of the scenario: joints (45, -90, 90, -90, 90, -90) deg
Q0 = np.radians([0.0, 0.0, 0.0, 45.0, -90.0, 90.0, -90.0, 90.0, -90.0])
Q0[:2] = 0.0


def test_six_joint_start_by_hand():
    # arms at +45, -45, +45, -45, +45 deg, hand at -45 deg, joint 1 at (1.5, 0):
    # x = 1.5 + 5 * 3 cos 45 + cos 45 = 1.5 + 16 / sqrt 2 = 12.8137; y = 3 sin 45 - 1 sin 45
    # = 2 / sqrt 2 = 1.4142 (the zigzag's three +45 and two -45 arms, the hand -45)
    m = build_model("space_robot", SIX)
    np.testing.assert_allclose(m.end_effector(Q0), [1.5 + 16 / math.sqrt(2), math.sqrt(2),
                                                    -math.pi / 4], atol=1e-12)


def test_gjm_is_3x6_and_maps_joint_rates_under_zero_momentum():
    m = build_model("space_robot", SIX)
    rng = np.random.default_rng(SEED)
    for _ in range(10):
        q = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi, 7)])
        qdot = rng.normal(0.0, 0.1, 6)
        J = m.task_jacobian(q)
        assert J.shape == (3, 6)
        M = m.mass_matrix(q)
        vb = -np.linalg.solve(M[:3, :3], M[:3, 3:] @ qdot)
        v = np.concatenate([vb, qdot])
        assert np.abs(m.momentum(q, v)).max() < 1e-10  # zero momentum, independently summed
        np.testing.assert_allclose(J @ qdot, m.end_effector_velocity(q, v), atol=1e-12)
        assert np.linalg.matrix_rank(J) == 3  # a 3-D null space


# ---------------------------------------------------------------- null-space damping
KN_NULL = [100.0] * 6  # [N m s/rad] per joint, as config/space_robot6_control2.yaml
TARGET6 = [13.813708498984761, 0.4142135623730949, -math.pi / 4]  # the scenario's target


def random_states(m, rng, count):
    """Random configurations and velocities with zero momentum (base rates from the joints')."""
    for _ in range(count):
        q = np.concatenate([rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi, 7)])
        qdot = rng.normal(0.0, 0.05, 6)  # [rad/s]
        M = m.mass_matrix(q)
        v = np.concatenate([-np.linalg.solve(M[:3, :3], M[:3, 3:] @ qdot), qdot])
        yield q, v


@pytest.mark.parametrize("law_name", ["apm_control1", "apm_control2"])
def test_null_space_damping_gives_the_hand_no_acceleration(law_name):
    # Independent check through the plant's full forward dynamics (base included; neither
    # M* nor the GJM): the hand acceleration is J_full qdd + Jdot_full v and Jdot_full v
    # does not depend on the effort, so the share of the null-space term is
    # J_full (fd(q, v, tau + tau_n) - fd(q, v, tau)): zero to round-off. For scale, plain
    # joint damping -Kn qdot with the same Kn moves the hand by ~1e-3 m/s^2 here.
    m = build_model("space_robot", SIX)
    base = {"target.pose": TARGET6}
    plain = build_apm_law(law_name, resolve(SPECS_BY_LAW[law_name], base), m)
    damped = build_apm_law(law_name, resolve(SPECS_BY_LAW[law_name],
                                             {**base, "gains.kn_null": KN_NULL}), m)
    rng = np.random.default_rng(SEED)
    for q, v in random_states(m, rng, 10):
        tau, _ = plain(0.0, q, v)
        tau_d, _ = damped(0.0, q, v)
        tau_n = tau_d - tau
        qdot = v[3:]
        assert np.abs(tau_n).max() > 1e-3  # the term is there
        a0 = m.forward_dynamics(q, v, tau)
        Jf = m.end_effector_jacobian(q)
        hand = Jf @ (m.forward_dynamics(q, v, tau_d) - a0)  # [m/s^2, m/s^2, rad/s^2]
        scale = np.abs(Jf @ (m.forward_dynamics(q, v, tau - np.asarray(KN_NULL) * qdot)
                             - a0)).max()
        assert scale > 1e-5
        assert np.abs(hand).max() <= 5e-13 * scale  # measured worst 5.5e-14 (10 states)
        # power -(N qdot)^T Kn (N qdot) <= 0, with N from its definition
        # I - M*^-1 J^T (J M*^-1 J^T)^-1 J (J has full rank 3 here)
        Ms, J = m.generalized_inertia(q), m.task_jacobian(q)
        MiJt = np.linalg.solve(Ms, J.T)
        N = np.eye(6) - MiJt @ np.linalg.solve(J @ MiJt, J)
        np.testing.assert_allclose(null_space_projector(Ms, J), N, atol=1e-10)
        Nq = N @ qdot
        # measured worst 3.1e-15 relative
        assert qdot @ tau_n == pytest.approx(-Nq @ (np.asarray(KN_NULL) * Nq), rel=5e-14)
        assert qdot @ tau_n < 0.0
        # it damps only the self-motion: zero for a pure hand motion qdot = Jbar w
        w = rng.normal(0.0, 0.01, 3)
        Jbar = MiJt @ np.linalg.inv(J @ MiJt)
        assert np.abs(null_space_damping(m, q, Jbar @ w, J, np.asarray(KN_NULL))).max() < 1e-12


def test_kn_null_bad_values_fail_with_one_line():
    m = build_model("space_robot", SIX)
    base = {"target.pose": TARGET6}
    with pytest.raises(ConfigError, match=r"'gains\.kn_null' = \[1\.0, 2\.0\]: expected 6 values"):
        build_apm_law("apm_control2", resolve(SPECS_BY_LAW["apm_control2"],
                                              {**base, "gains.kn_null": [1.0, 2.0]}), m)
    with pytest.raises(ConfigError, match=r"'gains\.kn_null'\[1\] = -1\.0: expected >= 0"):
        resolve(SPECS_BY_LAW["apm_control1"], {**base, "gains.kn_null": [1.0, -1.0, 0.0]})
    # a model without a joint-space inertia cannot build the projector
    arm = FakeArm([1.0, 1.0, 0.0], np.eye(3))
    with pytest.raises(ConfigError, match=r"'gains\.kn_null'.*joint-space inertia"):
        build_apm_law("apm_control1", resolve(SPECS_BY_LAW["apm_control1"],
                                              {**base, "gains.kn_null": [1.0] * 3}), arm)
    # all zero is the published law, bit for bit
    q, v = next(random_states(m, np.random.default_rng(SEED), 1))
    plain = build_apm_law("apm_control2", resolve(SPECS_BY_LAW["apm_control2"], base), m)
    zero = build_apm_law("apm_control2", resolve(SPECS_BY_LAW["apm_control2"],
                                                 {**base, "gains.kn_null": [0.0] * 6}), m)
    assert np.array_equal(plain(0.0, q, v)[0], zero(0.0, q, v)[0])


# ---------------------------------------------------------------- docking runs
def after_docking(run):
    """Index of the docking time in the run's samples."""
    return int(np.searchsorted(run.trajectory.t, run.metrics["docking_time"]))


def null_space_speed(run, k):
    """``max |N qdot|`` [deg/s] at sample k, with the controller's model."""
    model, traj = run.controller.model, run.trajectory
    q = traj.q[k]
    N = null_space_projector(model.generalized_inertia(q), model.task_jacobian(q))
    return float(np.degrees(np.abs(N @ traj.v[k, 3:]).max()))


@pytest.fixture(scope="module")
def run6_paper():
    return simulate_scenario("space_robot6_control2_paper")


@pytest.fixture(scope="module")
def run6():
    return simulate_scenario("space_robot6_control2")


@pytest.mark.slow
def test_redundant_arm_docks_with_control2(run6_paper):
    # The law unchanged. Measured (120 s): min signed distance +0.049 mm (+0.0007 mm by
    # 200 s), docked at 99.61 s, plateau speed 0.97-1.00 vd, path deviation 3.0 mm.
    m = run6_paper.metrics
    assert m["min_signed_distance"] > -1e-4 and not m["precontact"]
    assert m["docked"] and m["docking_time"] < 105.0
    assert m["schedule_error"] < 0.05
    assert m["max_path_deviation"] < 0.01
    assert m["final_attitude_error"] < 2e-3
    assert m["momentum_drift"] < 1e-10
    W = run6_paper.trajectory.info["W"]
    assert np.max(np.diff(W)) <= 1e-9 * W[0]


@pytest.mark.slow
def test_null_space_keeps_drifting_after_docking(run6_paper):
    # J^T K J does not damp the 3-D null space: after docking the joints keep moving
    # (measured: up to 0.05 deg/s, arm 5, nearly constant: 0.96 deg from 99.6 s to 120 s,
    # 4.7 deg by 200 s; |N qdot| 0.045 deg/s at docking) while the hand keeps converging
    # (0.05 mm at 120 s, 1.5 um at 200 s). Harmless for the docking itself, unbounded over
    # a long hold.
    traj = run6_paper.trajectory
    k0 = after_docking(run6_paper)
    last = traj.t >= traj.t[-1] - 10.0
    assert 0.01 < np.degrees(np.abs(traj.v[last, 3:])).max() < 0.2  # [deg/s]
    assert null_space_speed(run6_paper, k0) > 0.01
    assert run6_paper.metrics["final_distance"] < 1e-4


@pytest.mark.slow
def test_null_space_damping_stops_the_drift_and_leaves_the_hand_alone(run6, run6_paper):
    # gains.kn_null = 100 N m s/rad per joint. Measured: the hand as without it (min signed
    # distance +0.049 mm, docked at 99.62 s against 99.61 s, schedule error 0.0268 both,
    # path deviation 3.00 mm both); |N qdot| at docking 4e-5 deg/s (0.045 without), joint
    # rates over the last 10 s 1.4e-3 deg/s (0.047 without: what is left is the hand's own
    # final approach); W never rises.
    m, m0 = run6.metrics, run6_paper.metrics
    assert m["min_signed_distance"] > -1e-4 and not m["precontact"]
    assert m["docked"] and abs(m["docking_time"] - m0["docking_time"]) < 0.5
    from published import as_printed, number_in, readme_row  # the README's row, as printed
    _, lowest, docked = readme_row("`space_robot6_control2` ")
    assert as_printed(m["min_signed_distance"] * 1e3, number_in(lowest)), lowest  # [mm]
    assert as_printed(m["docking_time"], number_in(docked)), docked
    assert abs(m["schedule_error"] - m0["schedule_error"]) < 2e-3
    assert abs(m["max_path_deviation"] - m0["max_path_deviation"]) < 2e-4
    assert abs(m["final_distance"] - m0["final_distance"]) < 5e-6
    assert m["momentum_drift"] < 1e-10
    traj = run6.trajectory
    assert null_space_speed(run6, after_docking(run6)) < 1e-3  # [deg/s]
    last = traj.t >= traj.t[-1] - 10.0
    assert np.degrees(np.abs(traj.v[last, 3:])).max() < 5e-3  # [deg/s]
    W = traj.info["W"]
    assert np.max(np.diff(W)) <= 1e-9 * W[0]  # dW/dt = -k1 |vh|^2 - ... - |N qdot|^2_Kn <= 0
