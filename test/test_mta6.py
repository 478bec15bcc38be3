"""The six-joint wind-tunnel arm (``mta6``, config/mta6.urdf): its reduction to the 2-DOF
``elbow_2dof`` (the central check of issue 16), its time-varying payload and its dynamics
against independent formulations."""
import math

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from space_docking.models import build_model  # noqa: E402
from space_docking.scenario import config_dir  # noqa: E402

LOCKED = {"vertical": [0.0, 0.0, 0.0, 0.0], "horizontal": [0.0, 0.0, -90.0, 0.0]}
CONTROLLERS = ("pd_controller", "pd_feedforward_controller",
               "feedback_linearization_controller", "sliding_mode_controller")


def reduced(orientation, **extra):
    return build_model("mta6", {"actuated_joints": ["elbow_pitch", "wrist_pitch"],
                                "locked_positions": LOCKED[orientation], **extra})


@pytest.mark.parametrize("com_reference", ["tip", "joint2"])
@pytest.mark.parametrize("orientation", ["vertical", "horizontal"])
def test_locked_six_joint_arm_is_the_elbow_to_1e9(orientation, com_reference):
    """With torso yaw, shoulder pitch and wrist roll locked at 0 and elbow roll at 0 deg
    (vertical) or -90 deg (horizontal), the URDF arm through Pinocchio gives elbow_2dof's
    hand-coded H, C, G, bias and forward dynamics to 1e-9, at random states and times (the
    payload varying). Catches: the payload written into the wrong body or frame, lce from
    the wrong origin, de turned the wrong way, the payload not updated with t, the gravity
    direction, an axis or a zero angle of the URDF differing from Eq. (88)."""
    e = build_model("elbow_2dof", {"orientation": orientation,
                                   "payload.com_reference": com_reference})
    a = reduced(orientation, **{"payload.com_reference": com_reference})
    assert a.planar and a.orientation == orientation and a.has_gravity
    assert (a.l1, a.l2) == (1.354, 0.808)
    np.testing.assert_array_equal(a.position_limits, e.position_limits)
    np.testing.assert_array_equal(a.velocity_limits, e.velocity_limits)
    np.testing.assert_array_equal(a.acceleration_limits, e.acceleration_limits)
    rng = np.random.default_rng(16)
    for _ in range(40):
        q, v = rng.uniform(-3.0, 3.0, 2), rng.uniform(-4.0, 4.0, 2)
        tau, t = rng.uniform(-300.0, 300.0, 2), rng.uniform(0.0, 20.0)
        np.testing.assert_allclose(a.mass_matrix(q, t), e.mass_matrix(q, t), rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.bias(q, v, t), e.bias(q, v, t), rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.coriolis(q, v, t), e.coriolis(q, v, t), rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.coriolis_matrix(q, v, t), e.coriolis_matrix(q, v, t),
                                   rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.gravity(q, t), e.gravity(q, t), rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.forward_dynamics(q, v, tau, t),
                                   e.forward_dynamics(q, v, tau, t), rtol=0, atol=1e-9)
        np.testing.assert_allclose(a.end_effector(q), e.end_effector(q), rtol=0, atol=1e-12)
    # the batch form (what limit_violations and the SMC design call) agrees with the rows
    Q, V, T = rng.uniform(-2, 2, (5, 2)), rng.uniform(-2, 2, (5, 2)), rng.uniform(0, 9, 5)
    np.testing.assert_allclose(a.forward_dynamics(Q, V, np.zeros((5, 2)), T),
                               e.forward_dynamics(Q, V, np.zeros((5, 2)), T), atol=1e-9)
    # the payload does vary: H at two times differs by far more than the tolerance
    q = np.array([0.3, -1.2])
    assert np.abs(a.mass_matrix(q, 0.0) - a.mass_matrix(q, math.pi / 2)).max() > 0.5


def test_nominal_and_frozen_variants_are_the_elbows():
    """``nominal()`` (the controller's default model) and ``frozen(t)`` match elbow_2dof's.
    Catches a nominal model that keeps the amplitudes, or one that shares the plant's
    working inertias (evaluating one would change the other)."""
    e, a = build_model("elbow_2dof", {}), reduced("vertical")
    q, v = np.array([0.4, -1.0]), np.array([0.7, -0.3])
    for t in (0.0, 1.3, 4.0):
        np.testing.assert_allclose(a.nominal().mass_matrix(q, t), e.nominal().mass_matrix(q, t),
                                   atol=1e-9)
        np.testing.assert_allclose(a.frozen(1.3).bias(q, v, t), e.frozen(1.3).bias(q, v, t),
                                   atol=1e-9)
    n = a.nominal()
    H0 = n.mass_matrix(q, 0.0)
    a.mass_matrix(q, 1.7)  # the plant's model evaluated at another time
    np.testing.assert_array_equal(n.mass_matrix(q, 0.0), H0)


def test_six_joint_dynamics_agree_with_pinocchio_on_an_independently_built_model():
    """The full arm with the payload at time t: M, bias and forward dynamics equal those
    of a Pinocchio model built here from the URDF with the payload added by hand as a
    body fixed to the sting (appendBodyToJoint). Catches a payload inertia written in the
    wrong frame or not rotated with the wrist roll."""
    a = build_model("mta6", {})
    assert a.actuated_joints == ("torso_yaw", "shoulder_pitch", "elbow_roll", "elbow_pitch",
                                 "wrist_pitch", "wrist_roll")
    assert a.task_dim == 6 and not a.planar
    rng = np.random.default_rng(3)
    path = str(config_dir() / "mta6.urdf")
    for _ in range(5):
        t = rng.uniform(0.0, 10.0)
        me, lce, ie, de = (float(x) for x in a.payload.at(t))
        ref = pin.buildModelFromUrdf(path)
        ref.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0, 0, 0]))
        # the sting tip is 0.808 m along the sting's y; de turns towards its z
        c = np.array([0.0, 0.808 + lce * math.cos(de), lce * math.sin(de)])
        ref.appendBodyToJoint(6, pin.Inertia(me, c, ie * np.eye(3)), pin.SE3.Identity())
        d = ref.createData()
        q = rng.uniform(a.position_limits[:, 0], a.position_limits[:, 1])
        v, tau = rng.uniform(-1, 1, 6), rng.uniform(-100, 100, 6)
        M = pin.crba(ref, d, q)
        M = np.triu(M) + np.triu(M, 1).T
        np.testing.assert_allclose(a.mass_matrix(q, t), M, atol=1e-10)
        np.testing.assert_allclose(a.bias(q, v, t), pin.nonLinearEffects(ref, d, q, v),
                                   atol=1e-9)
        np.testing.assert_allclose(a.forward_dynamics(q, v, tau, t), pin.aba(ref, d, q, v, tau),
                                   atol=1e-9)
        # C v = coriolis, and dM/dt = C + C^T (numerical derivative along v)
        C = a.coriolis_matrix(q, v, t)
        np.testing.assert_allclose(C @ v, a.coriolis(q, v, t), atol=1e-9)
        h = 1e-6
        Md = (a.mass_matrix(q + h * v, t) - a.mass_matrix(q - h * v, t)) / (2 * h)
        np.testing.assert_allclose(Md, C + C.T, atol=1e-6)


@pytest.mark.parametrize("com_reference", ["tip", "joint2"])
def test_payload_body_from_dynamic_parameters_is_the_inertia_sum(com_reference):
    """The body the arm writes per evaluation (built from dynamic parameters) equals the
    sting body plus ``payload_inertia(t)`` (a ``pinocchio.Inertia`` built from mass, centre
    and rotational inertia) to 1e-12, for the URDF's payload frame and for frames with
    offsets and axes in every direction (the URDF's lies in the y-z plane, where the xy
    and xz products vanish). Catches a sign or an index of the inertia's products."""
    a = build_model("mta6", {"payload.com_reference": com_reference})
    rng = np.random.default_rng(11)
    for trial in range(4):
        if trial:  # another payload frame: random origins and a random rotation
            R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
            a._tip_origin, a._link_origin = rng.normal(size=3), rng.normal(size=3)
            a._tip_y, a._tip_z = R[:, 1].copy(), R[:, 2].copy()
            a._geometry()
        for t in rng.uniform(0.0, 10.0, 5):
            ref = (a._Y0 + a.payload_inertia(t)).toDynamicParameters()
            np.testing.assert_allclose(a._body_at(t).toDynamicParameters(), ref, rtol=0,
                                       atol=1e-12)


def test_plant_step_over_a_run_is_classical_rk4_with_the_payload_at_each_stage_time():
    """20 steps of 1 ms as a run takes them (each from the last one's end), with the arm
    evaluated at another time between steps (as a second user of the model would: the
    next step's first body then comes from the cache of recent bodies), against the
    classical RK4 formula (``sim.integrate``'s) with every stage's forward dynamics on a
    fresh copy of the arm (nothing cached): equal bit for bit. Catches a cached body not
    written back into the working model, a body kept for the wrong time and a stage at
    the wrong time."""
    a = build_model("mta6", {})
    rng = np.random.default_rng(7)
    q = rng.uniform(a.position_limits[:, 0], a.position_limits[:, 1]) * 0.5
    v, tau = rng.uniform(-0.5, 0.5, 6), rng.uniform(-100.0, 100.0, 6)

    def fd(q, v, t):  # a new arm each time: its first body is built for t alone
        return a.with_payload(a.payload).forward_dynamics(q, v, tau, t)

    h, t, x = 1e-3, 1.3, (q, v)
    for k in range(20):
        q0, v0 = x
        a1 = fd(q0, v0, t)
        q2, v2 = q0 + 0.5 * h * v0, v0 + 0.5 * h * a1
        a2 = fd(q2, v2, t + 0.5 * h)
        q3, v3 = q0 + 0.5 * h * v2, v0 + 0.5 * h * a2
        a3 = fd(q3, v3, t + 0.5 * h)
        q4, v4 = q0 + h * v3, v0 + h * a3
        a4 = fd(q4, v4, t + h)
        ref = (q0 + (h / 6.0) * (v0 + 2.0 * v2 + 2.0 * v3 + v4),
               v0 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4))
        x = a.rk4_step(t, q0, v0, tau, h)
        np.testing.assert_array_equal(x[0], ref[0], err_msg=f"q, step {k}")
        np.testing.assert_array_equal(x[1], ref[1], err_msg=f"v, step {k}")
        a.mass_matrix(q0, 0.0)  # another time in between
        t = t + h


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_elbow_sine_on_the_locked_arm_gives_the_elbow_runs_metrics(controller):
    """``mta6_elbow_sine`` (the URDF arm locked to the elbow plane, Pinocchio everywhere:
    plant, the controller's nominal model, the planner's limits) reproduces elbow_sine's
    tracking metrics to 1e-9 (1 s of the 3 s run, to keep the test short). Catches any
    difference between the two models that the controllers or the planner would see,
    e.g. a nominal model that is not the nominal payload."""
    from space_docking.run import simulate_scenario

    over = {"plant_simulator": {"duration": 1.0}}
    ref = simulate_scenario("elbow_sine", over, controller=controller).metrics
    got = simulate_scenario("mta6_elbow_sine", over, controller=controller).metrics
    for key in ("max_error_deg", "rms_error_deg", "final_error_deg", "peak_effort",
                "peak_velocity_deg_s"):
        np.testing.assert_allclose(got[key], ref[key], rtol=0, atol=1e-9, err_msg=key)
    assert got["limit_violations"] == ref["limit_violations"]
    assert got["joints"] == ref["joints"]


@pytest.mark.parametrize("scenario", ["mta6_alpha_sweep", "mta6_beta_sweep"])
def test_thesis_ranking_on_the_six_joint_arm(scenario):
    """The thesis' ranking on the 3-D arm (nominal model, the payload varying; the first
    2 s of the 4 s sweep, errors after 0.5 s): over the joints, the RMS error norm of PD
    is the largest, PD + FF's smaller, FL's and SMC's far smaller (below 5 % of PD's),
    and FL and SMC hold the model's attitude within 0.2 deg. Catches a controller model
    that ignores the payload or the gravity of the locked-free joints, or SMC gains sized
    for the wrong joint."""
    from space_docking.run import simulate_scenario

    over = {"plant_simulator": {"duration": 2.0}}
    norm, att = {}, {}
    for c in CONTROLLERS:
        m = simulate_scenario(scenario, over, controller=c).metrics
        norm[c] = float(np.linalg.norm(m["rms_error_deg"]))
        att[c] = m["attitude_error_deg"][0]
        assert m["limit_violations"]["acceleration"] == [0] * 6, c
    pd, ff, fl, smc = (norm[c] for c in CONTROLLERS)
    assert pd > ff > max(fl, smc)
    assert max(fl, smc) < 0.05 * pd
    assert max(att["feedback_linearization_controller"],
               att["sliding_mode_controller"]) < 0.2


def test_gains_for_six_joints_and_the_sliding_mode_sizing():
    """On the six-joint arm the elbow's default gains apply to every joint, a gain of the
    wrong length is refused naming it, and SMC's K and phi are sized from the model: K
    above the largest payload-mismatch torque found over the samples (re-evaluated here
    independently at that sample), the coupled layer rate max eig(H^-1 K/phi) at most
    beta = 500 /s at every sample. Catches a layer sized from H_ii alone (measured:
    eigenvalues far above beta, chattering) or a bound taken without the payload range."""
    from space_docking.control.tracking import (build_law, mismatch_torque,
                                                sliding_mode_gains_from_model)
    from space_docking.errors import ConfigError

    plant = build_model("mta6", {})
    nominal = plant.nominal()
    law = build_law("pd", {}, nominal)
    assert law.keywords["kp"].tolist() == [2000.0] * 6
    with pytest.raises(ConfigError, match=r"parameter 'gains.kd' = \[1.0, 2.0, 3.0\] of control "
                       r"law pd: expected a list of 6 doubles, one per joint, or 1 for all"):
        build_law("pd", {"gains.kd": [1.0, 2.0, 3.0]}, nominal)
    d = sliding_mode_gains_from_model(nominal)
    smc = build_law("sliding_mode", {}, nominal)
    np.testing.assert_array_equal(smc.keywords["k"], d["k"])
    np.testing.assert_array_equal(smc.keywords["phi"], d["phi"])
    assert np.all(d["k"] >= 1.2 * d["bound"]) and np.all(d["bound"] > 0.0)
    # the same samples as the sizing (seed 0): the bound is attained, the layer rate <= beta
    rng = np.random.default_rng(0)
    lim = nominal.position_limits
    q = rng.uniform(lim[:, 0], lim[:, 1], (200, 6))
    v = rng.uniform(-1.0, 1.0, (200, 6)) * nominal.velocity_limits
    a = rng.uniform(-1.0, 1.0, (200, 6)) * nominal.acceleration_limits
    worst = np.zeros(6)
    for t in np.arange(24) * (2.0 * np.pi / 24):
        worst = np.maximum(worst, np.abs(mismatch_torque(plant, nominal, q, v, a, t)).max(axis=0))
    np.testing.assert_allclose(worst, d["bound"], rtol=1e-12)
    D = d["k"] / d["phi"]
    H = nominal.mass_matrix(q, 0.0)
    rates = [np.max(np.real(np.linalg.eigvals(np.linalg.solve(Hk, np.diag(D))))) for Hk in H]
    assert max(rates) <= 500.0 * (1 + 1e-9)
    # the matched model has no mismatch: K at its floor (1 N m)
    assert np.all(sliding_mode_gains_from_model(plant)["k"] == 1.0)


@pytest.mark.slow
@pytest.mark.parametrize("controller,label", [
    ("pd_controller", "PD (Eq. 92)"), ("pd_feedforward_controller", "PD + FF (Eq. 98)"),
    ("feedback_linearization_controller", "FL"), ("sliding_mode_controller", "SMC")])
def test_the_alpha_sweep_table_as_published(controller, label):
    """docs/six-joint-arm.md "Results", `mta6_alpha_sweep`, nominal model (README quotes its
    RMS column): joint error max / RMS (norm over the joints) [deg], attitude error max / RMS
    [deg], centre error max / RMS [mm] of ``simulate mta6_alpha_sweep --controller NAME``,
    each to the digits printed."""
    from pathlib import Path

    from published import as_printed
    from space_docking.run import simulate_scenario
    page = (Path(__file__).resolve().parents[1] / "docs" / "six-joint-arm.md").read_text()
    row = next(ln for ln in page.split("`mta6_alpha_sweep`, nominal model:")[1].splitlines()
               if ln.startswith(f"| {label} |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    m = simulate_scenario("mta6_alpha_sweep", {}, controller=controller).metrics
    got = {1: (np.linalg.norm(m["max_error_deg"]), np.linalg.norm(m["rms_error_deg"])),
           3: m["attitude_error_deg"], 4: m["position_error_mm"]}
    for col, values in got.items():
        for text, x in zip(cells[col].split(" / "), values):
            assert as_printed(x, text), (label, cells[col], x)
