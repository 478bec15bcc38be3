"""The free-floating space robot model (``space_docking.models.planar_chain``).

Checked several ways (STYLE.md 9): against an independent implementation
(Pinocchio, the same chain built from a PX-PY-RZ base and revolute RZ joints),
against central finite differences, against invariants (momentum, energy) and
against a hand-derived closed form (the reference start of the paper).

Pinocchio is optional: the tests that need it skip when it is not installed.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from space_docking.models import build_model

# ---------------------------------------------------------------- parameter blocks
# Table 1 of the paper: body, arm 1, arm 2, hand. No parameters: the defaults.
TABLE1 = {}
TABLE1_MASSES = [1500.0, 50.0, 50.0, 15.0]  # [kg]
TABLE1_INERTIAS = [1500.0, 30.0, 30.0, 10.0]  # [kg m^2] about the mass centres
TABLE1_LENGTHS = [3.0, 3.0, 3.0, 1.0]  # [m]

# A 6-joint chain: the body, five arms and the hand.
SIX_JOINT = {
    "masses": [1500.0, 50.0, 50.0, 50.0, 50.0, 50.0, 15.0],  # [kg]
    "inertias": [1500.0, 30.0, 30.0, 30.0, 30.0, 30.0, 10.0],  # [kg m^2]
    "lengths": [3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 1.0],  # [m]
}

N_STATES = 20  # random states per cross-check
# Pinocchio cross-check, relative to the reference's largest entry. Measured worst over the
# 20 states of both chains (M, bias, qdd, momentum, hand Jacobian, Schur complement):
# 8.1e-15 (qdd, six joints); an error of 5e-11 in any of them fails.
REL_TOL = 1e-13
SEED = 20240611


def rel_err(actual, expected) -> float:
    """Largest absolute difference over the largest reference magnitude."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    return float(np.max(np.abs(actual - expected)) / max(np.max(np.abs(expected)), 1e-300))


def random_state(model, rng):
    """A random configuration (angles over a full turn) and velocity."""
    q = np.concatenate([rng.uniform(-5.0, 5.0, 2),  # [m]
                        rng.uniform(-math.pi, math.pi, 1 + model.n_joints)])  # [rad]
    v = np.concatenate([rng.normal(0.0, 0.2, 2),  # [m/s]
                        rng.normal(0.0, 0.5, 1 + model.n_joints)])  # [rad/s]
    return q, v


def zero_momentum_velocity(model, q, qdot):
    """Base velocity v_b = -H_b^-1 H_bm qdot (Eq. 3 with zero momentum) stacked with qdot.

    Zero *generalized* momentum of the base coordinates: the base rows of M v vanish.
    Those rows are the linear momentum (x, y) and the angular momentum about the
    base mass centre, so the total momentum is zero too.
    """
    M = model.mass_matrix(q)
    vb = -np.linalg.solve(M[:3, :3], M[:3, 3:] @ qdot)
    return np.concatenate([vb, qdot])


@pytest.fixture(scope="module")
def table1():
    return build_model("space_robot", TABLE1)


@pytest.fixture(scope="module")
def six_joint():
    return build_model("space_robot", SIX_JOINT)


@pytest.fixture(params=["table1", "six_joint"])
def model(request):
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="module")
def pin():
    return pytest.importorskip("pinocchio")


# ---------------------------------------------------------------- Pinocchio twin
class PinChain:
    """The same planar chain in Pinocchio.

    Base: prismatic X, prismatic Y, revolute Z (massless first two bodies), so
    Pinocchio's q and v are ours one to one (the planar root joint would use
    cos/sin and a body-frame velocity instead). Each body is a point mass at
    mid-length plus an inertia tensor whose z entry is the planar inertia; the
    x, y entries are those of a thin plate (I/2, I/2) and never enter planar motion.
    Frame ``hand`` sits at the tip of the last link.
    """

    def __init__(self, pin, model):
        self.pin = pin
        m, inertia, length = model.masses, model.inertias, model.lengths
        pm = pin.Model()
        pm.gravity = pin.Motion.Zero()
        I3 = pin.SE3.Identity()
        jx = pm.addJoint(0, pin.JointModelPX(), I3, "base_x")
        jy = pm.addJoint(jx, pin.JointModelPY(), I3, "base_y")
        parent = pm.addJoint(jy, pin.JointModelRZ(), I3, "base_yaw")
        pm.appendBodyToJoint(parent, self._body(pin, m[0], 0.0, inertia[0]), I3)
        offset = length[0] / 2.0  # joint 1 on the base x axis
        for i in range(1, m.size):
            place = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
            parent = pm.addJoint(parent, pin.JointModelRZ(), place, f"joint_{i}")
            pm.appendBodyToJoint(parent, self._body(pin, m[i], length[i] / 2.0, inertia[i]), I3)
            offset = length[i]  # the next joint (or the hand) at this link's tip
        tip = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        self.hand = pm.addFrame(pin.Frame("hand", parent, tip, pin.FrameType.OP_FRAME))
        self.model = pm
        self.data = pm.createData()
        assert (pm.nq, pm.nv) == (model.n, model.n)

    @staticmethod
    def _body(pin, mass, lever, izz):
        return pin.Inertia(mass, np.array([lever, 0.0, 0.0]), np.diag([izz / 2, izz / 2, izz]))

    def mass_matrix(self, q):
        M = self.pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T  # crba fills the upper triangle

    def bias(self, q, v):
        return self.pin.nonLinearEffects(self.model, self.data, q, v)

    def forward_dynamics(self, q, v, tau_full):
        return self.pin.aba(self.model, self.data, q, v, tau_full)

    def hand_pose(self, q):
        self.pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf[self.hand]
        R = oMf.rotation
        return np.array([oMf.translation[0], oMf.translation[1], math.atan2(R[1, 0], R[0, 0])])

    def hand_jacobian(self, q):
        J = self.pin.computeFrameJacobian(self.model, self.data, q, self.hand,
                                          self.pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[[0, 1, 5]]  # vx, vy, omega_z

    def momentum(self, q, v):
        """Linear (x, y) and angular momentum about the origin, from the centroidal momentum."""
        hg = self.pin.computeCentroidalMomentum(self.model, self.data, q, v)
        c = self.data.com[0]
        p = hg.linear
        return np.array([p[0], p[1], hg.angular[2] + c[0] * p[1] - c[1] * p[0]])


# ---------------------------------------------------------------- 0. construction
def test_defaults_are_table1(table1):
    np.testing.assert_array_equal(table1.masses, TABLE1_MASSES)
    np.testing.assert_array_equal(table1.inertias, TABLE1_INERTIAS)
    np.testing.assert_array_equal(table1.lengths, TABLE1_LENGTHS)
    assert table1.n_joints == 3 and table1.n == 6
    assert table1.joint_names == ("base_x", "base_y", "base_yaw",
                                  "joint_1", "joint_2", "joint_3")
    # B = [0_{3x3}; I_3]: torques act on the joints only, none on the base.
    np.testing.assert_array_equal(table1.input_matrix,
                                  np.vstack([np.zeros((3, 3)), np.eye(3)]))


# ---------------------------------------------------------------- 1. dynamics vs Pinocchio
def test_dynamics_match_pinocchio(pin, model):
    twin = PinChain(pin, model)
    rng = np.random.default_rng(SEED + model.n_joints)
    worst = {"M": 0.0, "bias": 0.0, "qdd": 0.0}
    for _ in range(N_STATES):
        q, v = random_state(model, rng)
        tau = rng.normal(0.0, 10.0, model.n_joints)  # [N m]
        M = model.mass_matrix(q)
        assert rel_err(M, M.T) < 1e-14  # symmetric up to rounding in the sums
        worst["M"] = max(worst["M"], rel_err(M, twin.mass_matrix(q)))
        worst["bias"] = max(worst["bias"], rel_err(model.bias(q, v), twin.bias(q, v)))
        qdd_ref = twin.forward_dynamics(q, v, model.input_matrix @ tau)
        worst["qdd"] = max(worst["qdd"], rel_err(model.forward_dynamics(q, v, tau), qdd_ref))
    assert max(worst.values()) < REL_TOL, worst


def test_momentum_matches_pinocchio(pin, model):
    twin = PinChain(pin, model)
    rng = np.random.default_rng(SEED + 10 + model.n_joints)
    for _ in range(N_STATES):
        q, v = random_state(model, rng)
        assert rel_err(model.momentum(q, v), twin.momentum(q, v)) < REL_TOL


# ---------------------------------------------------------------- 2. end effector
def test_end_effector_matches_pinocchio(pin, model):
    twin = PinChain(pin, model)
    rng = np.random.default_rng(SEED + 20 + model.n_joints)
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        pose, ref = model.end_effector(q), twin.hand_pose(q)
        # measured worst 6.2e-15 m (position), 1.8e-15 rad (attitude), six joints
        np.testing.assert_allclose(pose[:2], ref[:2], rtol=0.0, atol=1e-13)
        # Attitude: ours is yaw + sum(q_j) unwrapped, Pinocchio's in (-pi, pi].
        assert abs(math.remainder(pose[2] - ref[2], 2 * math.pi)) < 2e-14
        assert pose[2] == pytest.approx(q[2] + q[3:].sum(), abs=1e-15)
        assert rel_err(model.end_effector_jacobian(q), twin.hand_jacobian(q)) < REL_TOL


def test_end_effector_jacobian_matches_finite_difference(model):
    # Central difference: error ~ h^2 |d^3 r| / 6 ~ 1e-10 * (chain reach ~ 17 m);
    # measured worst 5.4e-10.
    h = 1e-5
    rng = np.random.default_rng(SEED + 30 + model.n_joints)
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        J_fd = np.empty((3, model.n))
        for j in range(model.n):
            dq = np.zeros(model.n)
            dq[j] = h
            J_fd[:, j] = (model.end_effector(q + dq) - model.end_effector(q - dq)) / (2 * h)
        np.testing.assert_allclose(model.end_effector_jacobian(q), J_fd, rtol=0.0, atol=5e-9)


def test_end_effector_velocity_is_jacobian_times_v(model):
    rng = np.random.default_rng(SEED + 40 + model.n_joints)
    q, v = random_state(model, rng)
    np.testing.assert_allclose(model.end_effector_velocity(q, v),
                               model.end_effector_jacobian(q) @ v, rtol=0.0, atol=1e-14)


# ---------------------------------------------------------------- 3. generalized Jacobian
def test_task_jacobian_maps_joint_rates_at_zero_momentum(model):
    rng = np.random.default_rng(SEED + 50 + model.n_joints)
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        qdot = rng.normal(0.0, 0.5, model.n_joints)  # [rad/s]
        v = zero_momentum_velocity(model, q, qdot)
        # The base reacts: it moves, but the total momentum stays zero.
        assert np.linalg.norm(v[:3]) > 1e-6
        # Zero up to rounding: the momentum sums terms ~ 1e3 kg * 1 m/s each (measured
        # worst 2.2e-12 kg m/s, six joints).
        np.testing.assert_allclose(model.momentum(q, v), 0.0, rtol=0.0, atol=2e-11)
        J_star = model.task_jacobian(q)
        assert J_star.shape == (3, model.n_joints)
        np.testing.assert_allclose(J_star @ qdot, model.end_effector_velocity(q, v),
                                   rtol=0.0, atol=2e-14)  # measured worst 1.8e-15 m/s


# ---------------------------------------------------------------- 4. invariants
def rk4(f, t0, x0, dt, n_steps):
    """Classic fixed-step Runge-Kutta 4; returns the trajectory ``(n_steps+1, len(x0))``."""
    xs = np.empty((n_steps + 1, x0.size))
    xs[0] = x = x0
    t = t0
    for k in range(n_steps):
        k1 = f(t, x)
        k2 = f(t + dt / 2, x + dt / 2 * k1)
        k3 = f(t + dt / 2, x + dt / 2 * k2)
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        xs[k + 1] = x
    return xs


INTEGRATION = {
    "t_end": 20.0,  # [s]
    "dt": 0.01,  # [s]
    "torque_amplitude": [20.0, -15.0, 5.0],  # [N m], joint j gets A_j sin(t + j)
}


def _simulate(model, q0, v0, torque):
    n = model.n

    def f(t, x):
        return np.concatenate([x[n:], model.forward_dynamics(x[:n], x[n:], torque(t))])

    steps = round(INTEGRATION["t_end"] / INTEGRATION["dt"])
    return rk4(f, 0.0, np.concatenate([q0, v0]), INTEGRATION["dt"], steps)


def _start():
    # Nonzero momentum: the base drifts and spins, the joints move.
    q0 = np.array([1.0, -2.0, 0.3, math.radians(45), math.radians(-90), 0.2])
    v0 = np.array([0.05, -0.03, 0.02, 0.1, -0.2, 0.3])
    return q0, v0


def test_momentum_is_conserved_under_joint_torques(table1):
    n = table1.n
    amp = np.array(INTEGRATION["torque_amplitude"])
    phase = np.arange(table1.n_joints)
    q0, v0 = _start()
    xs = _simulate(table1, q0, v0, lambda t: amp * np.sin(t + phase))
    # The torques do move the arm: the joints travel well away from the start.
    assert np.max(np.abs(xs[:, 3:n] - q0[3:])) > 0.1
    h = np.array([table1.momentum(x[:n], x[n:]) for x in xs])
    scale = np.linalg.norm(h[0])
    assert scale > 1.0  # [kg m/s], clearly nonzero
    drift = np.max(np.linalg.norm(h - h[0], axis=1)) / scale
    # RK4 keeps momentum only to its truncation error here (momentum is M(q) v, not
    # linear in the state): measured 1.7e-10 with dt = 0.01 s. A wrong bias term or
    # base force drifts by far more.
    assert drift < 1e-9, drift


def test_kinetic_energy_is_conserved_without_torque(table1):
    n = table1.n
    q0, v0 = _start()
    xs = _simulate(table1, q0, v0, lambda t: np.zeros(table1.n_joints))
    T = np.array([table1.kinetic_energy(x[:n], x[n:]) for x in xs])
    assert np.max(np.abs(T - T[0])) / T[0] < 1e-12  # measured 1.1e-13 over 20 s
    # v^T M v / 2 equals the body sum m_i |v_i|^2 / 2 + I_i omega_i^2 / 2, with the
    # mass-centre velocities v_i by a central difference of the positions along v
    # and omega_i = yaw rate + q_1 rate + ... + q_i rate.
    q, v = xs[-1, :n], xs[-1, n:]
    h = 1e-6  # [s]
    vel = (table1.positions(q + h * v) - table1.positions(q - h * v))[:-1] / (2 * h)
    omega = np.cumsum(v[2:])
    T_bodies = 0.5 * (table1.masses @ np.sum(vel**2, axis=1) + table1.inertias @ omega**2)
    # the central difference (h = 1e-6 s) limits this: measured 3.3e-11
    assert table1.kinetic_energy(q, v) == pytest.approx(T_bodies, rel=3e-10)


# ---------------------------------------------------------------- 5. reference start
def test_reference_start_hand_pose(table1):
    # Base at the origin, yaw 0; joints (45, -90, 0) deg.
    #   joint 1: (L0/2, 0)                          = (1.5, 0)
    #   link 1 at +45 deg, 3 m: joint 2 = (1.5 + 3/sqrt2, 3/sqrt2)
    #   link 2 at 45 - 90 = -45 deg, 3 m: joint 3 = (1.5 + 3 sqrt2, 0)
    #   hand at -45 deg, 1 m:   tip = (1.5 + 3 sqrt2 + sqrt2/2, -sqrt2/2)
    #                               = (6.44975, -0.70711) m, attitude -45 deg.
    q = np.array([0.0, 0.0, 0.0, math.radians(45), math.radians(-90), 0.0])
    s2 = math.sqrt(2.0)
    expected = np.array([1.5 + 3 * s2 + s2 / 2, -s2 / 2, math.radians(-45)])
    np.testing.assert_allclose(table1.end_effector(q), expected, rtol=0.0, atol=1e-12)
    assert expected[:2] == pytest.approx([6.4497, -0.7071], abs=1e-4)
    joints = table1.joint_positions(q)
    np.testing.assert_allclose(joints, [[0.0, 0.0], [1.5, 0.0], [1.5 + 3 / s2, 3 / s2],
                                        [1.5 + 3 * s2, 0.0], expected[:2]], atol=1e-12)


# ---------------------------------------------------------------- 6. generalized inertia
def test_generalized_inertia_is_spd(model):
    rng = np.random.default_rng(SEED + 60 + model.n_joints)
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        Ms = model.generalized_inertia(q)
        assert Ms.shape == (model.n_joints, model.n_joints)
        np.testing.assert_allclose(Ms, Ms.T, rtol=0.0, atol=1e-10 * np.max(np.abs(Ms)))
        assert np.min(np.linalg.eigvalsh((Ms + Ms.T) / 2)) > 0.0


def test_generalized_inertia_matches_pinocchio_schur_complement(pin, model):
    twin = PinChain(pin, model)
    rng = np.random.default_rng(SEED + 70 + model.n_joints)
    for _ in range(N_STATES):
        q, _ = random_state(model, rng)
        H = twin.mass_matrix(q)
        Hb, Hbm, Hm = H[:3, :3], H[:3, 3:], H[3:, 3:]
        ref = Hm - Hbm.T @ np.linalg.solve(Hb, Hbm)
        assert rel_err(model.generalized_inertia(q), ref) < REL_TOL


def test_generalized_inertia_gives_joint_accelerations(model):
    # With zero momentum and zero joint rates, M* qdd_m = tau (Eq. 7): the joint
    # part of the full forward dynamics at v = 0.
    rng = np.random.default_rng(SEED + 80 + model.n_joints)
    q, _ = random_state(model, rng)
    tau = rng.normal(0.0, 10.0, model.n_joints)
    qdd = model.forward_dynamics(q, np.zeros(model.n), tau)
    np.testing.assert_allclose(model.generalized_inertia(q) @ qdd[3:], tau, rtol=1e-10)
