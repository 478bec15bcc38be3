"""APM laws: hand-derived numbers, the potential's consistency, and the published result."""

import numpy as np
import pytest
from scipy.integrate import quad

from space_docking.control.apm import (SpeedSchedule, build_apm_law, make_control1,
                                       make_control2, SPECS_BY_LAW)
from space_docking.errors import ConfigError, SimulationError
from space_docking.models import build_model
from space_docking.params import resolve
from space_docking.run import simulate_scenario
from fakes import FakeArm

# Table 3 schedule
TABLE3 = SpeedSchedule(0.3536, 1.0607, 1.4142, 0.05, 0.0001)


def test_schedule_values_by_hand():
    s = TABLE3
    # d <= ep1: linear, vd(0.1768) = 0.05 * 0.1768 / 0.3536 = 0.025
    assert s.speed(0.1768) == pytest.approx(0.025)
    assert s.speed(0.7) == 0.05  # plateau
    # halfway between ep2 and ep_ini: (0.05 + 0.0001) / 2 = 0.02505
    assert s.speed((1.0607 + 1.4142) / 2) == pytest.approx(0.02505)
    assert s.speed(2.0) == 0.0001
    # the gain vd/d is finite at d -> 0
    assert s.gain(0.0) == pytest.approx(0.05 / 0.3536)


@pytest.mark.parametrize("d", [0.0, 0.1, 0.3536, 0.5, 1.0607, 1.2, 1.4142, 2.5])
def test_schedule_integral_matches_quadrature(d):
    ref, _ = quad(TABLE3.speed, 0.0, d, points=[0.3536, 1.0607, 1.4142], limit=200)
    assert TABLE3.integral(d) == pytest.approx(ref, rel=1e-10, abs=1e-15)


def test_schedule_rejects_unordered_breakpoints():
    with pytest.raises(ConfigError, match="e1 <= e2 <= e_ini"):
        SpeedSchedule(1.0, 0.5, 2.0, 0.05, 0.0)


def test_control1_by_hand_saturated():
    # ep = (0.3, 0.4), |ep| = 0.5 > ep_max = 0.1 -> sat = (0.06, 0.08);
    # etheta = 0.05 < 0.1 unsaturated. With J = I (3x3) and v = 0:
    # tau = (180*0.06, 180*0.08, 180*0.05) = (10.8, 14.4, 9.0).
    arm = FakeArm([1.0, 2.0, 0.25], np.eye(3))
    law = make_control1(arm, [1.3, 2.4, 0.30], 180.0, 180.0, [200.0, 200.0, 200.0], 0.1, 0.1)
    tau, info = law(0.0, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(tau, [10.8, 14.4, 9.0], rtol=1e-12)
    # V = kp (ep_max |ep| - ep_max^2 / 2) + ktheta etheta^2 / 2
    #   = 180 (0.05 - 0.005) + 90 * 0.0025 = 8.1 + 0.225
    assert info["V"] == pytest.approx(8.325)
    assert info["W"] == pytest.approx(8.325)  # at rest, T = 0


def test_control1_damping_through_gjm():
    # J = diag(2, 1, 1), joint rates (0.1, 0, 0): hand twist w = (0.2, 0, 0);
    # on target the stiffness is zero, so tau = -J^T Kd w = -(2 * 200 * 0.2, 0, 0) = (-80, 0, 0).
    arm = FakeArm([1.0, 1.0, 0.0], np.diag([2.0, 1.0, 1.0]))
    law = make_control1(arm, [1.0, 1.0, 0.0], 180.0, 180.0, [200.0, 200.0, 200.0], 0.1, 0.1)
    v = np.array([0, 0, 0, 0.1, 0, 0], float)
    tau, _ = law(0.0, np.zeros(6), v)
    np.testing.assert_allclose(tau, [-80.0, 0.0, 0.0], atol=1e-12)


def test_control2_equilibrium_speed_is_the_schedule():
    # Eq. 23: with kp = k1, the force vanishes when the hand moves towards the
    # target at vd(d). d = 0.6 (plateau): vd = 0.05, direction (0.6, 0.8).
    arm = FakeArm([0.0, 0.0, 0.0], np.eye(3))
    law = make_control2(arm, [0.36, 0.48, 0.0], 180.0, 180.0, 180.0, 180.0, TABLE3,
                        SpeedSchedule(0.1, 0.2, 0.3, 0.0, 0.0))
    v = np.array([0, 0, 0, 0.05 * 0.6, 0.05 * 0.8, 0.0])
    tau, info = law(0.0, np.zeros(6), v)
    np.testing.assert_allclose(tau, 0.0, atol=1e-12)
    assert info["vd"] == 0.05
    # V = kp * int_0^0.6 vd = 180 (0.5*0.05*0.3536 + 0.05*(0.6-0.3536))
    assert info["V"] == pytest.approx(180 * (0.5 * 0.05 * 0.3536 + 0.05 * 0.2464))


@pytest.mark.parametrize("law_name", ["apm_control0", "apm_control1", "apm_control2"])
def test_stiffness_is_minus_gradient_of_potential(law_name):
    """At rest, tau = J^T f with f = -dV/dw (w = hand pose): check f numerically."""
    pose = np.array([0.2, -0.1, 0.35])  # etheta = -0.15: away from the kink at 0.1
    arm = FakeArm(pose, np.eye(3))
    target = [0.9, -0.5, 0.2]
    extra = {"schedule.omega_max": 0.05} if law_name == "apm_control2" else {}
    vals = resolve(SPECS_BY_LAW[law_name], {"target.pose": target, **extra})
    law = build_apm_law(law_name, vals, arm)
    tau, info = law(0.0, np.zeros(6), np.zeros(6))
    grad = np.zeros(3)
    for i in range(3):
        h = np.zeros(3)
        h[i] = 1e-6
        arm.pose = pose + h
        vp = law(0.0, np.zeros(6), np.zeros(6))[1]["V"]
        arm.pose = pose - h
        vm = law(0.0, np.zeros(6), np.zeros(6))[1]["V"]
        grad[i] = (vp - vm) / 2e-6
    arm.pose = pose
    np.testing.assert_allclose(tau, -grad, rtol=1e-6, atol=1e-8)


def test_gain_list_of_wrong_length_is_rejected():
    model = build_model("space_robot", {})
    vals = resolve(SPECS_BY_LAW["apm_control0"],
                   {"target.pose": [7.0, -1.0, 0.0], "gains.joint_damping": [1.0, 2.0]})
    with pytest.raises(ConfigError, match="gains.joint_damping.*3 values"):
        build_apm_law("apm_control0", vals, model)
    # the length of gains.kd follows the task (3 planar, 6 in 3-D): checked with the model
    vals = resolve(SPECS_BY_LAW["apm_control1"], {"target.pose": [7.0, -1.0, 0.0],
                                                  "gains.kd": [1.0, 2.0]})
    with pytest.raises(ConfigError, match="gains.kd.*a list of 3 doubles"):
        build_apm_law("apm_control1", vals, model)


def test_missing_target_is_rejected():
    with pytest.raises(ConfigError, match="'target.pose'.*missing"):
        resolve(SPECS_BY_LAW["apm_control1"], {})


# --------------------------------------------------------------------------- published case
@pytest.fixture(scope="module")
def control1_run():
    return simulate_scenario("space_robot_control1")


@pytest.fixture(scope="module")
def control2_run():
    return simulate_scenario("space_robot_control2")


def test_control1_precontact_as_published(control1_run):
    """Fig. 4: control 1 crosses the wall from about 17 s to about 23 s at ~0.035 m/s."""
    m = control1_run.metrics
    assert m["precontact"]
    t0, t1 = m["precontact_interval"]
    assert 15.0 <= t0 <= 20.0
    assert 19.0 <= t1 <= 25.0
    assert 0.02 < m["contact_speed"] < 0.06
    assert m["min_signed_distance"] < -0.01
    assert m["docked"]
    assert m["max_path_deviation"] < 0.02  # a straight path


def test_control1_lyapunov_non_increasing(control1_run):
    # dW/dt = -qdot^T J^T Kd J qdot <= 0 for a fixed target; sampled with a 0.01 s
    # hold, W may rise by round-off only.
    W = control1_run.trajectory.info["W"]
    assert np.max(np.diff(W)) <= 1e-9 * W[0]
    assert W[-1] < 1e-6 * W[0]


def test_control2_no_precontact_and_docks(control2_run):
    m = control2_run.metrics
    assert m["min_signed_distance"] > -1e-4  # never below -0.1 mm
    assert not m["precontact"]
    assert m["docked"]
    assert m["max_path_deviation"] < 0.02
    assert m["schedule_error"] < 0.15  # follows vd on the plateau


def test_momentum_conserved_over_docking(control2_run):
    # measured 1.4e-14 (control 2, 120 s); a base force of 1e-9 N gives ~1e-10
    assert control2_run.metrics["momentum_drift"] < 1.5e-13


def test_zoh_of_0p1_s_diverges_with_a_clear_error():
    # the README: the 0.1 s hold diverges at t = 2.1 s
    with pytest.raises(SimulationError, match=r"non-finite at t = 2\.1 s.*dt = 0\.1 s"):
        simulate_scenario("space_robot_control1_zoh01")


def _sat(e, limit):
    n = np.linalg.norm(e)
    return e if n <= limit else e * (limit / n)


@pytest.mark.parametrize("seed", range(4))
def test_laws_equal_their_matrix_form(seed):
    """Controls 1 and 2 (written on floats) against Eq. 16-18 and 21-25 in matrix form,
    tau = J^T (F - K J qdot) [- Kn qdot], with the GJM and pose of the model, on random
    states of the space robot (saturated and linear regions alike)."""
    rng = np.random.default_rng(seed)
    model = build_model("space_robot")
    q = np.concatenate([rng.normal(0, 0.3, 3), rng.uniform(-1.5, 1.5, 3)])
    v = rng.normal(0, 0.05, 6)
    pose = model.end_effector(q)
    target = pose + np.array([rng.normal(0, 0.4), rng.normal(0, 0.4), rng.normal(0, 0.3)])
    J = model.task_jacobian(q)
    w = J @ v[3:]
    ep = target[:2] - pose[:2]
    eth = (target[2] - pose[2] + np.pi) % (2 * np.pi) - np.pi
    kn = np.array([3.0, 2.0, 1.0])

    law1 = make_control1(model, target, 180.0, 150.0, (200.0, 210.0, 190.0), 0.1, 0.1, kn=kn)
    F = np.concatenate([180.0 * _sat(ep, 0.1), [150.0 * np.clip(eth, -0.1, 0.1)]])
    ref1 = J.T @ (F - np.array([200.0, 210.0, 190.0]) * w) - kn * v[3:]
    tau1, info1 = law1(0.0, q, v)
    np.testing.assert_allclose(tau1, ref1, rtol=1e-12, atol=1e-12)

    law2 = make_control2(model, target, 180.0, 170.0, 180.0, 160.0, TABLE3, TABLE3)
    d = np.hypot(*ep)
    F = np.concatenate([180.0 * TABLE3.gain(d) * ep - 180.0 * w[:2],
                        [170.0 * TABLE3.gain(abs(eth)) * eth - 160.0 * w[2]]])
    tau2, info2 = law2(0.0, q, v)
    np.testing.assert_allclose(tau2, J.T @ F, rtol=1e-12, atol=1e-12)
    # internals: W = T + V with T from the model, the errors as defined
    T = model.kinetic_energy(q, v)
    for info, V in ((info1, 180.0 * (0.5 * min(d, 0.1) ** 2 + max(0.0, d - 0.1) * 0.1)
                     + (0.5 * 150.0 * eth ** 2 if abs(eth) <= 0.1
                        else 150.0 * (0.1 * abs(eth) - 0.005))),
                    (info2, 180.0 * TABLE3.integral(d) + 170.0 * TABLE3.integral(abs(eth)))):
        assert info["V"] == pytest.approx(V, rel=1e-12)
        assert info["W"] == pytest.approx(T + V, rel=1e-12)
        assert (info["ep_x"], info["ep_y"], info["e_theta"]) == pytest.approx((*ep, eth))
        assert info["distance"] == pytest.approx(d)


def test_internals_are_computed_only_when_read():
    """LazyInfo: the effort comes first; the internals (the kinetic energy needs the
    inertia) cost nothing until read, then stay."""
    from space_docking.control.apm import LazyInfo
    calls = []
    info = LazyInfo(lambda: calls.append(1) or {"V": 1.0, "W": 2.0})
    assert calls == []
    assert dict(info) == {"V": 1.0, "W": 2.0} and info["W"] == 2.0 and len(info) == 2
    assert calls == [1]
