"""Tracking laws: hand-derived numbers, batches, parameters, and closed loops in process.

The closed loops use a zero-order hold: the law is evaluated at the sample time
t_k on the sampled state, its torque held while the plant (Table 9, time-varying
payload) is integrated with RK4 over the control period (1 ms substeps).
"""
import math

import numpy as np
import pytest

from space_docking.errors import ConfigError
from space_docking.models import build_model
from space_docking.control.tracking import (LAW_SPECS, LAWS, build_law, feedback_linearization,
                                            mismatch_torque, pd, pd_feedforward, sliding_mode,
                                            sliding_mode_design)
from space_docking.planning import Sinusoid, interpolate, plan


class StubModel:
    """A model with numbers easy by hand: H = [[4, 1], [1, 2]], C(q, v) = [[0, -v2], [v1, 0]],
    G = (10, 5), whatever q and t."""

    H = np.array([[4.0, 1.0], [1.0, 2.0]])

    def mass_matrix(self, q, t=0.0):
        return np.broadcast_to(self.H, np.shape(q)[:-1] + (2, 2))

    def coriolis_matrix(self, q, v, t=0.0):
        v = np.asarray(v, dtype=float)
        z = np.zeros_like(v[..., 0])
        return np.stack([np.stack([z, -v[..., 1]], -1), np.stack([v[..., 0], z], -1)], -2)

    def coriolis(self, q, v, t=0.0):
        return np.einsum("...ij,...j->...i", self.coriolis_matrix(q, v, t), v)

    def gravity(self, q, t=0.0):
        return np.broadcast_to([10.0, 5.0], np.shape(q))


# One state for every hand derivation:
#   q = (0.1, -0.2), v = (0.5, -1.0); qd = (0, 0), qd_dot = (1, 0), qd_ddot = (2, -1)
#   error e = q - qd = (0.1, -0.2), error rate edot = v - qd_dot = (-0.5, -1.0)
Q, V = np.array([0.1, -0.2]), np.array([0.5, -1.0])
REF = (np.zeros(2), np.array([1.0, 0.0]), np.array([2.0, -1.0]))


def test_pd_by_hand():
    # Eq. (92), Kp = 2000, Kd = 100: -Kp e = (-200, 400); -Kd v = (-50, 100); G = (10, 5)
    # tau = (-240, 505); without G: (-250, 500)
    # damping the error rate instead: -Kd edot = (50, 100) -> (-140, 505)
    m = StubModel()
    tau, info = pd(m, 0.0, Q, V, REF, kp=2000.0, kd=100.0)
    np.testing.assert_allclose(tau, [-240.0, 505.0])
    np.testing.assert_allclose(info["error"], [0.1, -0.2])
    tau, _ = pd(m, 0.0, Q, V, REF, kp=2000.0, kd=100.0, gravity_compensation=False)
    np.testing.assert_allclose(tau, [-250.0, 500.0])
    tau, _ = pd(m, 0.0, Q, V, REF, kp=2000.0, kd=100.0, derivative_on_error=True)
    np.testing.assert_allclose(tau, [-140.0, 505.0])


def test_pd_feedforward_by_hand():
    # Eq. (98), Kp = 2000, Kv = 100: -Kp e = (-200, 400); -Kv edot = (50, 100)
    # H(qd) qd_ddot = [[4, 1], [1, 2]] (2, -1) = (7, 0)
    # C(qd, qd_dot) qd_dot = [[0, -0], [1, 0]] (1, 0) = (0, 1); G(qd) = (10, 5)
    # tau = (-200 + 50 + 7 + 0 + 10, 400 + 100 + 0 + 1 + 5) = (-133, 506)
    tau, info = pd_feedforward(StubModel(), 0.0, Q, V, REF, kp=2000.0, kv=100.0)
    np.testing.assert_allclose(tau, [-133.0, 506.0])
    np.testing.assert_allclose(info["feedforward"], [17.0, 6.0])


def test_feedback_linearization_by_hand():
    # lambda = 10: a = qd_ddot - 2 lambda edot - lambda^2 e
    #   = (2, -1) - 20 (-0.5, -1) - 100 (0.1, -0.2) = (2 + 10 - 10, -1 + 20 + 20) = (2, 39)
    # H a = (4*2 + 39, 2 + 2*39) = (47, 80); C(q, v) = [[0, 1], [0.5, 0]], C v = (-1, 0.25)
    # tau = (47 - 1 + 10, 80 + 0.25 + 5) = (56, 85.25)
    tau, info = feedback_linearization(StubModel(), 0.0, Q, V, REF, lam=10.0)
    np.testing.assert_allclose(tau, [56.0, 85.25])
    np.testing.assert_allclose(info["acceleration"], [2.0, 39.0])


def test_sliding_mode_by_hand():
    # Lambda = 10, K = 20: s = edot + Lambda e = (-0.5 + 1, -1 - 2) = (0.5, -3)
    # qr_dot = qd_dot - Lambda e = (0, 2); qr_ddot = qd_ddot - Lambda edot = (7, 9)
    # H qr_ddot = (28 + 9, 7 + 18) = (37, 25); C(q, v) qr_dot = [[0, 1], [0.5, 0]] (0, 2) = (2, 0)
    # phi = (1, 10): sat(s / phi) = (0.5, -0.3), K sat = (10, -6)
    #   tau = (37 + 2 + 10 - 10, 25 + 0 + 5 + 6) = (39, 36), inside the layer
    # phi = (0.25, 1): sat = (1, -1), K sat = (20, -20): tau = (29, 50), both saturated
    m = StubModel()
    tau, info = sliding_mode(m, 0.0, Q, V, REF, lam=10.0, k=20.0, phi=np.array([1.0, 10.0]))
    np.testing.assert_allclose(tau, [39.0, 36.0])
    np.testing.assert_allclose(info["s"], [0.5, -3.0])
    assert not info["saturated"].any()
    tau, info = sliding_mode(m, 0.0, Q, V, REF, lam=10.0, k=20.0, phi=np.array([0.25, 1.0]))
    np.testing.assert_allclose(tau, [29.0, 50.0])
    assert info["saturated"].all()


@pytest.mark.parametrize("name", LAWS)
def test_laws_take_batches(name):
    model = build_model("elbow_2dof").nominal()
    law = build_law(name, {}, model)
    rng = np.random.default_rng(2)
    q, v = rng.normal(size=(7, 2)), rng.normal(size=(7, 2))
    ref = tuple(rng.normal(size=(7, 2)) for _ in range(3))
    tau, info = law(0.3, q, v, ref)
    assert tau.shape == (7, 2)
    for i in range(7):
        one, _ = law(0.3, q[i], v[i], tuple(r[i] for r in ref))
        np.testing.assert_allclose(tau[i], one, rtol=1e-13, atol=1e-10)


def test_build_law_defaults_are_the_thesis_gains():
    defaults = {name: {s.name: s.default for s in specs} for name, specs in LAW_SPECS.items()}
    assert defaults["pd"]["gains.kd"] == (100.0, 100.0)
    assert defaults["pd"]["gains.kp"] == (2000.0, 2000.0)  # Kp = 20 Kd
    assert defaults["pd_feedforward"]["gains.kv"] == (100.0, 100.0)
    assert defaults["feedback_linearization"]["gains.lambda"] == (100.0, 100.0)
    assert set(LAWS) == {"pd", "pd_feedforward", "feedback_linearization", "sliding_mode"}


def test_build_law_rejects_bad_names_and_values():
    model = build_model("elbow_2dof").nominal()
    with pytest.raises(ConfigError, match="control law 'pid': expected one of pd, "):
        build_law("pid", {}, model)
    with pytest.raises(ConfigError, match=r"parameter 'gains.kd' of control law "
                       r"feedback_linearization is not a known parameter"):
        build_law("feedback_linearization", {"gains.kd": [1.0, 1.0]}, model)
    with pytest.raises(ConfigError, match=r"'gains.lambda'\[1\] = -1.0: expected > 0"):
        build_law("sliding_mode", {"gains.lambda": [1.0, -1.0]}, model)


def test_sliding_mode_gain_exceeds_the_payload_mismatch_bound(path_table):
    plant = build_model("elbow_2dof")
    nominal = plant.nominal()
    tab = path_table
    d = sliding_mode_design(plant, nominal, tab.positions, tab.velocities, tab.accelerations)
    # measured on Eq. (89) at 1 Hz, all payload phases: |Delta| <= (134.4, 97.6) N m
    np.testing.assert_allclose(d["bound"], [134.4, 97.6], atol=0.05)
    defaults = {s.name: np.array(s.default) for s in LAW_SPECS["sliding_mode"]}
    assert np.all(defaults["gains.k"] > 1.2 * d["bound"])
    # phi = K / (500 H_ii,min): (165 / (500 * 17.39), 120 / (500 * 2.60)) = (0.019, 0.092)
    np.testing.assert_allclose(defaults["gains.k"] / (500.0 * d["h_diag_min"]),
                               defaults["gains.phi"], rtol=0.01)
    # the bound is a real one: the mismatch at the path's worst sample reaches it
    te = np.linspace(0.0, 2 * math.pi, 721)[None, :]
    worst = np.abs(mismatch_torque(plant, nominal, tab.positions[:, None], tab.velocities[:, None],
                                   tab.accelerations[:, None], te)).max(axis=(0, 1))
    np.testing.assert_allclose(worst, d["bound"], rtol=1e-3)


# ---------------------------------------------------------------- closed loops
def rk4(f, x, t, dt):
    k1 = f(t, x)
    k2 = f(t + dt / 2, x + dt / 2 * k1)
    k3 = f(t + dt / 2, x + dt / 2 * k2)
    k4 = f(t + dt, x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def closed_loop(plant, law, table, duration, control_dt, plant_dt=1e-3):
    """ZOH loop from rest at the path's first point; returns (times, errors [deg])."""
    sub = int(round(control_dt / plant_dt))
    x = np.concatenate([table.positions[0], np.zeros(2)])
    times, errors = [], []
    for k in range(int(round(duration / control_dt))):
        t = k * control_dt
        tau, info = law(t, x[:2], x[2:], interpolate(table, t))
        times.append(t)
        errors.append(np.degrees(info["error"]))

        def f(tt, xx, tau=tau):
            return np.concatenate([xx[2:], plant.forward_dynamics(xx[:2], xx[2:], tau, tt)])

        for i in range(sub):
            x = rk4(f, x, t + i * plant_dt, plant_dt)
        if not np.all(np.abs(x) < 1e6):
            break
    return np.array(times), np.abs(np.array(errors))


def window(times, errors, a, b):
    m = (times >= a) & (times < b)
    return errors[m].max(axis=0)


@pytest.fixture(scope="module")
def path_table():
    # Eq. (89) at 1 Hz: beyond Table 10's rates, so the rate policy is ignore here.
    return plan(Sinusoid(), build_model("elbow_2dof"), duration=3.0,
                rate_policy="ignore").table


@pytest.fixture(scope="module")
def runs(path_table):
    """Closed-loop runs, measured once (numbers in the report and the tests below)."""
    plant = build_model("elbow_2dof")
    nominal = plant.nominal()
    cases = {
        "fl_matched_1khz": ("feedback_linearization", plant, 1e-3, 1.0),
        "fl_nominal_1khz": ("feedback_linearization", nominal, 1e-3, 3.0),
        "fl_nominal_500hz": ("feedback_linearization", nominal, 2e-3, 3.0),
        "pd_1khz": ("pd", plant, 1e-3, 3.0),
        "pdff_1khz": ("pd_feedforward", plant, 1e-3, 3.0),
        "smc_nominal_1khz": ("sliding_mode", nominal, 1e-3, 3.0),
    }
    out = {}
    for key, (name, model, dt, duration) in cases.items():
        out[key] = closed_loop(plant, build_law(name, {}, model), path_table, duration, dt)
    return out


def test_feedback_linearization_with_the_matched_model_tracks_within_001_deg(runs):
    t, e = runs["fl_matched_1khz"]
    # measured: (0.0011, 0.0011) deg over [0.1, 1) s, from rest (qd_dot(0) != 0)
    assert np.all(window(t, e, 0.1, 1.0) < 0.01)
    assert np.all(window(t, e, 0.0, 0.01) > 0.01)  # it did start off the path


def test_pd_does_not_converge_on_the_1hz_sinusoid(runs):
    t, e = runs["pd_1khz"]
    # measured: (32.5, 19.3) deg over [2, 3) s, as large as over [1, 2)
    late, mid = window(t, e, 2.0, 3.0), window(t, e, 1.0, 2.0)
    assert np.all(late > 10.0)
    assert np.all(late > 0.8 * mid)


def test_pd_feedforward_tracks_much_better_than_pd(runs):
    t, e_ff = runs["pdff_1khz"]
    _, e_pd = runs["pd_1khz"]
    # measured over [2, 3) s: PD+FF (0.44, 0.060) deg against PD (32.5, 19.3) deg
    assert np.all(window(t, e_ff, 2.0, 3.0) < window(t, e_pd, 2.0, 3.0) / 20.0)


def test_feedback_linearization_with_the_nominal_model_at_500hz_is_much_worse(runs):
    t, e = runs["fl_nominal_500hz"]
    _, e_ok = runs["fl_matched_1khz"]
    # measured over [0.1, 3) s: (0.044, 0.22) deg, against (0.0011, 0.0011) matched at
    # 1 kHz. A ZOH loop with this law is stable while g lambda dt < 1, g the model-to-true
    # wrist inertia ratio: lambda dt = 0.2 here, and g (0.88 at 3 s) passes 5 only from
    # t = 4.22 s, as the payload lightens (see the 5 s runs below)
    bad, good = window(t, e, 0.1, 3.0), window(*runs["fl_matched_1khz"], 0.1, 1.0)
    assert bad.max() > 20.0 * good.max()
    assert np.all(np.isfinite(e)) and bad.max() < 1.0


def test_sliding_mode_with_the_nominal_model_stays_in_its_error_bound(runs):
    t, e = runs["smc_nominal_1khz"]
    # error bound phi / Lambda = (0.019, 0.092) / 100 rad = (0.011, 0.053) deg;
    # measured over [2, 3) s: (0.0068, 0.033) deg, after a reaching phase from rest;
    # feedback linearization with the same nominal model at 1 kHz: (0.019, 0.18) deg
    phi = np.array([0.019, 0.092])
    late = window(t, e, 2.0, 3.0)
    assert np.all(late < np.degrees(phi / 100.0))
    assert np.all(late < window(*runs["fl_nominal_1khz"], 2.0, 3.0) / 2.0)


def test_sliding_mode_is_5_times_better_than_feedback_linearization_nominal(runs):
    # The README's table: max error after 0.5 s, nominal model, 1 kHz. Measured over
    # [0.5, 3) s: SMC (0.0085, 0.041) deg, FL (0.044, 0.223) deg: 5.19x and 5.49x.
    smc = window(*runs["smc_nominal_1khz"], 0.5, 3.0)
    fl = window(*runs["fl_nominal_1khz"], 0.5, 3.0)
    assert np.all(fl / smc > 5.0) and np.all(fl / smc < 6.0)


@pytest.fixture(scope="module")
def path_table_5s():
    return plan(Sinusoid(), build_model("elbow_2dof"), duration=5.0,
                rate_policy="ignore").table


def test_feedback_linearization_nominal_diverges_at_500hz_not_at_1khz(path_table_5s):
    """g lambda dt < 1 (above): at 500 Hz g must stay below 5, which it passes from 4.22 s;
    at 1 kHz below 10, passed only over 4.59-4.83 s (peak 10.7 at 4.71 s), too briefly to
    diverge. Measured with this loop: 500 Hz blows up (|x| > 1e6) by 4.412 s, bounded
    before 4 s; 1 kHz survives 5 s with (0.044, 0.223) deg after 0.5 s. Catches a loop
    that holds the torque differently (or not at all), a law or model that changes the
    inertia ratio g."""
    plant = build_model("elbow_2dof")
    law = build_law("feedback_linearization", {}, plant.nominal())
    t, e = closed_loop(plant, law, path_table_5s, 5.0, 2e-3)
    assert 4.3 < t[-1] < 4.45  # it stopped: the state passed 1e6
    assert np.all(window(t, e, 0.5, 4.0) < 1.0)
    t, e = closed_loop(plant, law, path_table_5s, 5.0, 1e-3)
    assert t[-1] == pytest.approx(4.999) and np.all(np.isfinite(e))
    assert np.all(window(t, e, 0.5, 5.0) < [0.05, 0.25])


def test_feedback_linearization_nominal_at_500hz_stops_with_the_divergence_error():
    # The README's command (elbow_sine, dt = 0.002 s), on a 5 s run: t = 4.418 s on the
    # Intel VM, 4.416 s on an AMD one: where a growing oscillation overflows is round-off
    # sensitive by a step (the same code at the same commit); the growth itself is not.
    from space_docking.errors import SimulationError
    from space_docking.run import simulate_scenario
    with pytest.raises(SimulationError, match=r"non-finite at t = 4\.41\d s.*dt = 0\.002 s"):
        simulate_scenario("elbow_sine", {"plant_simulator": {"dt": 0.002, "duration": 5.0},
                                         "ik_trajectory": {"planning.duration": 5.0}},
                          controller="feedback_linearization_controller")


def test_sliding_mode_bound_against_pinocchio_inverse_dynamics(path_table):
    """The mismatch Delta = tau_nominal - tau_plant along the path, from Pinocchio's rnea
    on two independently built models (test_elbow.pinocchio_arm: the plant's payload frozen
    at t, and the nominal one), every 5th path sample at 36 payload phases. Measured: equal
    to mismatch_torque to 4.5e-13 N m; the largest |Delta| (on this grid) equal to the
    design's bound to 9e-16 relative. Catches a wrong inverse dynamics of either model
    (a term dropped, the payload at the wrong time) or a bound taken over too few phases."""
    pin = pytest.importorskip("pinocchio")
    from test_elbow import pinocchio_arm

    plant = build_model("elbow_2dof")
    nominal = plant.nominal()
    tab = path_table
    d = sliding_mode_design(plant, nominal, tab.positions, tab.velocities, tab.accelerations)
    _, mn, dn = pinocchio_arm(nominal, 0.0)
    idx = np.arange(0, len(tab.positions), 5)
    Q, V, A = tab.positions[idx], tab.velocities[idx], tab.accelerations[idx]
    w = plant.payload.angular_frequency
    worst, diff = np.zeros(2), 0.0
    for te in np.arange(36) * (2 * np.pi / 36) / w:
        _, mp, dp = pinocchio_arm(plant, te)
        D = np.array([pin.rnea(mn, dn, q, v, a) - pin.rnea(mp, dp, q, v, a)
                      for q, v, a in zip(Q, V, A)])
        worst = np.maximum(worst, np.abs(D).max(axis=0))
        diff = max(diff, np.abs(mismatch_torque(plant, nominal, Q, V, A, te) - D).max())
    assert diff < 5e-12
    np.testing.assert_allclose(d["bound"], worst, rtol=1e-12)
