"""The VGT truss (``space_docking.models.truss``) and its docking runs.

The Phi-based dynamics (Eq. 29-34) are checked against an independent
formulation built here from scratch: every rod's (x, y, theta) as coordinates,
node positions found by circle intersection, the pins and the sliding devices
as constraints with Lagrange multipliers, the accelerations solved from the
DAE's KKT system. Plus invariants (momentum, work-energy against the all-rods
model, its constraints along a run), the fixed-base rank
deficiency and the stroke error.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from space_docking.errors import ConfigError, SimulationError
from space_docking.models import build_model
from space_docking.models.truss import BODY_NAMES, shear_angle, slant_length
from space_docking.sim import plant_step
from fakes import FakeArm as _FakeArm

# ---------------------------------------------------------------- parameter blocks
# The paper's truss: 10 members and 2 rods per slant, each 50 kg, 30 kg m^2, 3 m
# (the defaults), stroke 3.5-5.0 m.
FREE = {"base.mode": "free_floating"}
FREE_WITH_BODY = {"base.mode": "free_floating", "base.mass": 400.0, "base.inertia": 900.0}
FIXED = {"base.mode": "fixed", "base.pose": [1.0, -2.0, 0.3]}
L = 3.0  # [m]
ROD_M, ROD_I = 50.0, 30.0  # [kg], [kg m^2]
SEED = 20240917
N_STATES = 12
# relative to the largest acceleration entry; measured worst 1.0e-14 free, 4.4e-15 free with
# a body, 8.1e-14 fixed base (12 states each)
DAE_TOL = 1e-12


def rel_err(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def e(th):
    return np.array([math.cos(th), math.sin(th)])


def ep(th):
    return np.array([-math.sin(th), math.cos(th)])


# ---------------------------------------------------------------- independent reference
def circle_intersections(c1, r1, c2, r2):
    """The two intersection points of two circles (plane geometry, no truss knowledge)."""
    d = np.linalg.norm(c2 - c1)
    a = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
    h = math.sqrt(max(r1 * r1 - a * a, 0.0))
    u = (c2 - c1) / d
    m = c1 + a * u
    n = np.array([-u[1], u[0]])
    return m + h * n, m - h * n


def reference_nodes(base_xy, psi, s):
    """Nodes from the base and the slants by circle intersections: T_i at L from T_{i-1}
    and s_i from B_{i-1} on the bays' side; B_i at L from B_{i-1} and T_i, not T_{i-1}."""
    u = e(psi + math.pi / 2)
    B = [np.asarray(base_xy, float) - 0.5 * L * u]
    T = [np.asarray(base_xy, float) + 0.5 * L * u]
    for si in s:
        p1, p2 = circle_intersections(T[-1], L, B[-1], si)
        Ti = p1 if (p1 - T[-1]) @ e(psi) > (p2 - T[-1]) @ e(psi) else p2
        p1, p2 = circle_intersections(B[-1], L, Ti, L)
        Bi = p1 if np.linalg.norm(p1 - T[-1]) > np.linalg.norm(p2 - T[-1]) else p2
        B.append(Bi)
        T.append(Ti)
    return np.array(B + T)  # B0..B3, T0..T3


# rod -> (node at its -L/2 end, node at its +L/2 end); slant rods: pinned end only
ROD_NODES = {"V0": (0, 4), "V1": (1, 5), "V2": (2, 6), "V3": (3, 7),
             "HB1": (0, 1), "HB2": (1, 2), "HB3": (2, 3),
             "HT1": (4, 5), "HT2": (5, 6), "HT3": (6, 7)}
SLANTS = {1: (0, 5), 2: (1, 6), 3: (2, 7)}  # bay -> (node of rod a, node of rod b)


def reference_rods(nodes):
    """(16, 3) rod centres and angles from node positions, BODY_NAMES order."""
    z = {}
    for name, (a, b) in ROD_NODES.items():
        d = nodes[b] - nodes[a]
        z[name] = [*(0.5 * (nodes[a] + nodes[b])), math.atan2(d[1], d[0])]
    for i, (a, b) in SLANTS.items():
        d = nodes[b] - nodes[a]
        th = math.atan2(d[1], d[0])
        z[f"S{i}a"] = [*(nodes[a] + 0.5 * L * e(th)), th]
        z[f"S{i}b"] = [*(nodes[b] - 0.5 * L * e(th)), th]
    return np.array([z[n] for n in BODY_NAMES])


def pins():
    """(rod A, end A, rod B, end B): every pair of rod ends sharing a node."""
    at = {k: [] for k in range(8)}
    for name, (a, b) in ROD_NODES.items():
        at[a].append((name, -1))
        at[b].append((name, +1))
    for i, (a, b) in SLANTS.items():
        at[a].append((f"S{i}a", -1))
        at[b].append((f"S{i}b", +1))
    out = []
    for ends in at.values():
        for other in ends[1:]:
            out.append(ends[0] + other)
    return out


class ConstrainedRods:
    """All rods as free bodies (x, y, theta each) with pin, sliding and base constraints."""

    def __init__(self, fixed: bool, base_body=None):
        self.names = list(BODY_NAMES) + (["base"] if base_body else [])
        self.idx = {n: i for i, n in enumerate(self.names)}
        nb = len(self.names)
        m = np.full(nb, ROD_M)
        inertia = np.full(nb, ROD_I)
        if base_body:
            m[-1], inertia[-1] = base_body
        self.M = np.diag(np.column_stack([m, m, inertia]).ravel())
        self.fixed = fixed
        self.base_body = bool(base_body)
        self.nz = 3 * nb

    def sl(self, name):
        i = 3 * self.idx[name]
        return slice(i, i + 3)

    def constraints(self, z, zd):
        """Constraint Jacobian G (rows) and the convective term c with G zdd + c = 0."""
        rows, conv = [], []
        Z, Zd = z.reshape(-1, 3), zd.reshape(-1, 3)

        def row(entries):
            r = np.zeros(self.nz)
            for name, vec in entries:
                r[self.sl(name)] += vec
            return r

        for ra, ea, rb, eb in pins():
            tha, thb = Z[self.idx[ra], 2], Z[self.idx[rb], 2]
            wa, wb = Zd[self.idx[ra], 2], Zd[self.idx[rb], 2]
            for k in range(2):
                ga = np.zeros(3)
                ga[k] = 1.0
                ga[2] = ea * 0.5 * L * ep(tha)[k]
                gb = np.zeros(3)
                gb[k] = -1.0
                gb[2] = -eb * 0.5 * L * ep(thb)[k]
                rows.append(row([(ra, ga), (rb, gb)]))
                conv.append(-ea * 0.5 * L * wa * wa * e(tha)[k]
                            + eb * 0.5 * L * wb * wb * e(thb)[k])
        for i in SLANTS:  # rod b slides along rod a: same angle, no offset normal to it
            a, b = f"S{i}a", f"S{i}b"
            rows.append(row([(a, [0, 0, 1.0]), (b, [0, 0, -1.0])]))
            conv.append(0.0)
            th, w = Z[self.idx[a], 2], Zd[self.idx[a], 2]
            dr = Z[self.idx[b], :2] - Z[self.idx[a], :2]
            drd = Zd[self.idx[b], :2] - Zd[self.idx[a], :2]
            n, d = ep(th), e(th)
            rows.append(row([(a, [*(-n), -(dr @ d)]), (b, [*n, 0.0])]))
            conv.append(-2.0 * w * (drd @ d) - w * w * (dr @ n))
        if self.fixed:
            for k in range(3):
                r = np.zeros(3)
                r[k] = 1.0
                rows.append(row([("V0", r)]))
                conv.append(0.0)
        if self.base_body:  # welded at V0's centre, turning with it
            for k in range(3):
                r = np.zeros(3)
                r[k] = 1.0
                rows.append(row([("base", r), ("V0", -r)]))
                conv.append(0.0)
        return np.array(rows), np.array(conv)

    def slant_rate_rows(self, z):
        """Rows giving sdot_i = (v_b - v_a) . d_i (valid on the constraint manifold)."""
        Z = z.reshape(-1, 3)
        out = []
        for i in SLANTS:
            d = e(Z[self.idx[f"S{i}a"], 2])
            r = np.zeros(self.nz)
            r[self.sl(f"S{i}b")][:2] = d
            r[self.sl(f"S{i}a")][:2] = -d
            out.append(r)
        return np.array(out)

    def velocities(self, z, qbar_dot):
        """Rod velocities from the independent rates: G zd = 0 and the chosen rates."""
        G, _ = self.constraints(z, np.zeros(self.nz))
        S = self.slant_rate_rows(z)
        if not self.fixed:
            base = np.zeros((3, self.nz))
            base[:, self.sl("V0")] = np.eye(3)
            S = np.vstack([base, S])
        A = np.vstack([G, S])
        rhs = np.concatenate([np.zeros(G.shape[0]), qbar_dot])
        zd, *_ = np.linalg.lstsq(A, rhs, rcond=None)
        assert np.linalg.matrix_rank(A) == self.nz
        return zd

    def accelerations(self, z, zd, forces):
        """zdd from [M G^T; G 0] [zdd; mu] = [f; -c]; ``forces`` the slant forces [N]."""
        G, c = self.constraints(z, zd)
        f = np.zeros(self.nz)
        Z = z.reshape(-1, 3)
        for i, F in zip(SLANTS, forces):
            d = e(Z[self.idx[f"S{i}a"], 2])
            f[self.sl(f"S{i}b")][:2] += F * d
            f[self.sl(f"S{i}a")][:2] -= F * d
        K = np.block([[self.M, G.T], [G, np.zeros((G.shape[0], G.shape[0]))]])
        sol = np.linalg.solve(K, np.concatenate([f, -c]))
        return sol[:self.nz]


def random_state(model, rng):
    s = rng.uniform(3.6, 4.9, 3)  # [m], inside the stroke
    sd = rng.normal(0.0, 0.1, 3)  # [m/s]
    if model.free_floating:
        q = np.concatenate([rng.uniform(-3, 3, 2), rng.uniform(-math.pi, math.pi, 1), s])
        v = np.concatenate([rng.normal(0.0, 0.2, 2), rng.normal(0.0, 0.05, 1), sd])
        return q, v
    return s, sd


def model_rod_accelerations(model, q, v, qdd):
    """Phi qdd + Phidot qdot from the model, per rod (x, y, theta)."""
    _, J, Jth, _, acc, thdd = model._kinematics(q, v)
    lin = J @ qdd + acc
    ang = (Jth @ qdd + thdd)[model._body_angle]
    return np.column_stack([lin, ang]).ravel()


# ---------------------------------------------------------------- geometry
def test_square_bay_by_hand():
    # s = sqrt(2) L = 4.2426 m: square bays, nodes on a 3 m grid; shear angle 0;
    # the docking point is V3's centre at (9, 0) with attitude 90 deg (V3 along +y).
    m = build_model("vgt_truss", FREE)
    q = np.array([0.0, 0.0, 0.0] + [math.sqrt(2.0) * L] * 3)
    grid = np.array([[0, -1.5], [3, -1.5], [6, -1.5], [9, -1.5],
                     [0, 1.5], [3, 1.5], [6, 1.5], [9, 1.5]])
    np.testing.assert_allclose(m.nodes(q), grid, atol=1e-12)
    np.testing.assert_allclose(m.end_effector(q), [9.0, 0.0, math.pi / 2], atol=1e-12)
    # s = L: shear -30 deg; s = 2 L: +90 deg
    assert shear_angle(L, L) == pytest.approx(-math.pi / 6)
    assert shear_angle(2 * L, L) == pytest.approx(math.pi / 2)
    assert slant_length(shear_angle(4.1, L), L) == pytest.approx(4.1)
    seg = m.segments(q)
    assert seg.shape == (13, 2, 2)
    lengths = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
    np.testing.assert_allclose(lengths, [L] * 10 + [math.sqrt(2) * L] * 3, atol=1e-12)


@pytest.mark.parametrize("params", [FREE, FIXED], ids=["free", "fixed"])
def test_nodes_match_circle_intersections(params):
    m = build_model("vgt_truss", params)
    rng = np.random.default_rng(SEED)
    for _ in range(N_STATES):
        q, _ = random_state(m, rng)
        base = q[:3] if m.free_floating else np.asarray(params["base.pose"])
        s = m.slant_lengths(q)
        ref = reference_nodes(base[:2], base[2], s)
        np.testing.assert_allclose(m.nodes(q), ref, atol=1e-12)
        z, zr = m.member_coordinates(q), reference_rods(ref)
        np.testing.assert_allclose(z[:, :2], zr[:, :2], atol=1e-12)
        np.testing.assert_allclose(np.remainder(z[:, 2] - zr[:, 2] + math.pi, 2 * math.pi),
                                   math.pi, atol=1e-12)  # angles modulo a turn
        # every member keeps its length, the slant its commanded one
        seg = m.segments(q)
        lengths = np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1)
        np.testing.assert_allclose(lengths, [L] * 10 + list(s), atol=1e-12)


def test_phi_matches_finite_differences():
    m = build_model("vgt_truss", FREE)
    rng = np.random.default_rng(SEED + 1)
    q, _ = random_state(m, rng)
    h = 1e-6
    fd = np.column_stack([(m.member_coordinates(q + h * ei).ravel()
                           - m.member_coordinates(q - h * ei).ravel()) / (2 * h)
                          for ei in np.eye(m.n)])
    assert rel_err(m.phi(q), fd) < 3e-9  # central difference, h = 1e-6: measured 2.7e-10


# ---------------------------------------------------------------- dynamics vs the DAE
@pytest.mark.parametrize("params", [FREE, FREE_WITH_BODY, FIXED],
                         ids=["free", "free+body", "fixed"])
def test_phi_dynamics_match_lagrange_multiplier_dae(params):
    m = build_model("vgt_truss", params)
    ref = ConstrainedRods(fixed=not m.free_floating,
                          base_body=(400.0, 900.0) if "base.mass" in params else None)
    rng = np.random.default_rng(SEED + 2)
    worst = 0.0
    for _ in range(N_STATES):
        q, v = random_state(m, rng)
        F = rng.normal(0.0, 200.0, 3)  # [N]
        base = q[:3] if m.free_floating else np.asarray(params["base.pose"])
        z = reference_rods(reference_nodes(base[:2], base[2], m.slant_lengths(q)))
        if ref.base_body:
            z = np.vstack([z, [base[0], base[1], base[2]]])
        z[:, 2] = m.member_coordinates(q)[:, 2]  # the same angle branch (mod 2 pi) as the model
        z = z.ravel()
        zd = ref.velocities(z, v)
        # measured worst 9.8e-15 m/s
        np.testing.assert_allclose(m.member_velocities(q, v).ravel(), zd, atol=1e-13)
        zdd_ref = ref.accelerations(z, zd, F)
        qdd = m.forward_dynamics(q, v, F)
        worst = max(worst, rel_err(model_rod_accelerations(m, q, v, qdd), zdd_ref))
    assert worst < DAE_TOL


def test_reduced_matrices_are_phi_products():
    # Mbar = Phi^T M Phi (Eq. 34), Jbar = J Phi (Eq. 31) with J of V3's centre and angle.
    m = build_model("vgt_truss", FREE)
    rng = np.random.default_rng(SEED + 3)
    q, _ = random_state(m, rng)
    Phi = m.phi(q)
    M = np.diag(np.column_stack([m.masses, m.masses, m.inertias]).ravel())
    assert rel_err(m.mass_matrix(q), Phi.T @ M @ Phi) < 1e-15  # measured 2e-17
    J = np.zeros((3, Phi.shape[0]))
    J[:, 9:12] = np.eye(3)  # V3 is body 3: rows 9..11
    assert rel_err(m.end_effector_jacobian(q), J @ Phi) < 1e-15  # measured 0


# ---------------------------------------------------------------- invariants over a run
def run_open_loop(model, q, v, force_fn, duration, dt=0.02):
    """RK4 with the effort held over each step (the plant's own stepper)."""
    Q, V = [q], [v]
    t = 0.0
    for _ in range(int(round(duration / dt))):
        q, v = plant_step(model, t, q, v, force_fn(t), dt)
        t += dt
        Q.append(q)
        V.append(v)
    return np.array(Q), np.array(V)


def wobble(t):
    # slant forces [N]: small enough to stay inside the stroke over 20 s
    return np.array([1.0 * math.sin(0.7 * t), -0.8 * math.cos(0.5 * t), 0.6 * math.sin(1.1 * t)])


@pytest.mark.parametrize("params", [FREE, FREE_WITH_BODY], ids=["free", "free+body"])
def test_momentum_conserved_free_floating(params):
    m = build_model("vgt_truss", params)
    q0 = np.array([0.5, -0.3, 0.2, 3.9, 4.2, 4.5])
    v0 = np.array([0.01, -0.02, 0.003, 0.003, -0.002, 0.002])  # nonzero momentum
    Q, V = run_open_loop(m, q0, v0, wobble, 20.0)
    P = np.array([m.momentum(q, v) for q, v in zip(Q, V)])
    lin, ang = m.momentum_scale(Q[0], V[0])
    # measured 1.1e-13 (linear) and 2.7e-13 (angular) relative, free; 4e-14 with a body
    assert np.abs(P[:, :2] - P[0, :2]).max() < 3e-12 * lin
    assert np.abs(P[:, 2] - P[0, 2]).max() < 3e-12 * ang
    assert np.ptp(Q[:, 3:], axis=0).min() > 0.01  # the slants really moved


def _reference_z(model, q):
    """Rod coordinates of the independent reference (circle intersections) at ``q``."""
    z = reference_rods(reference_nodes(q[:2], q[2], model.slant_lengths(q)))
    z[:, 2] = model.member_coordinates(q)[:, 2]  # the same angle branch (mod 2 pi)
    return z.ravel()


def test_work_energy_and_constraints_over_a_run():
    """20 s of the free structure under varying slant forces, checked with the all-rods model.

    Node positions are a closed form of the independent coordinates, so loops close for any
    trajectory; what can fail is the motion. (1) Work-energy: the kinetic energy of the rods,
    from the reference's own velocities (constraints solved for the rates, rod masses), must
    equal the work of the slant forces, held over each step: sum F_k . (s_k+1 - s_k) (the pins
    and sliders do none). A wrong acceleration (doubled, a missing bias term) breaks it.
    (2) The model's rod velocities Phi qdot and accelerations Phi qdd + Phidot qdot satisfy the
    reference's constraints, G zd = 0 and G zdd + c = 0 (a wrong Phi or Phidot breaks them).
    Measured: energy balance 3.2e-13 of the peak energy (0.074 J), residuals 1.5e-17 m/s
    and 8.6e-18 m/s^2."""
    m = build_model("vgt_truss", FREE)
    ref = ConstrainedRods(fixed=False)
    dt = 0.02
    Q, V = run_open_loop(m, np.array([0.0, 0.0, 0.0, 3.65, 4.05, 4.6]), np.zeros(6), wobble,
                         20.0, dt=dt)
    F = np.array([wobble(k * dt) for k in range(len(Q) - 1)])
    work = np.concatenate([[0.0], np.cumsum(np.sum(F * np.diff(Q[:, 3:], axis=0), axis=1))])
    T, vel_res, acc_res = [], 0.0, 0.0
    for k in range(0, len(Q), 10):
        q, v = Q[k], V[k]
        z = _reference_z(m, q)
        zd = ref.velocities(z, v)
        T.append(0.5 * zd @ ref.M @ zd)
        qdd = m.forward_dynamics(q, v, wobble(k * dt))
        zd_m = m.member_velocities(q, v).ravel()
        G, c = ref.constraints(z, zd_m)
        vel_res = max(vel_res, np.abs(G @ zd_m).max())
        acc_res = max(acc_res, np.abs(G @ model_rod_accelerations(m, q, v, qdd) + c).max())
    T = np.array(T)
    assert T.max() > 1e-4  # [J] the structure really moved
    assert np.abs(T - work[::10]).max() < 3e-12 * T.max()
    assert vel_res < 1.5e-16 and acc_res < 1e-16


# ---------------------------------------------------------------- fixed base
def test_fixed_base_parallelogram_rank_deficiency():
    # With V0 clamped each bay is a parallelogram: V3 keeps the base's attitude, the
    # attitude row of Jbar vanishes, Jbar has rank 2 (one null-space direction).
    m = build_model("vgt_truss", FIXED)
    psi = FIXED["base.pose"][2]
    rng = np.random.default_rng(SEED + 4)
    for _ in range(N_STATES):
        s, _ = random_state(m, rng)
        assert m.joint_names == ("slant_1", "slant_2", "slant_3")
        assert m.end_effector(s)[2] == pytest.approx(psi + math.pi / 2, abs=1e-15)
        seg = m.segments(s)
        d0, d3 = seg[0, 1] - seg[0, 0], seg[3, 1] - seg[3, 0]
        assert abs(d0[0] * d3[1] - d0[1] * d3[0]) < 1e-12  # V3 parallel to V0
        J = m.task_jacobian(s)
        assert np.all(J[2] == 0.0)
        assert np.linalg.matrix_rank(J, tol=1e-9) == 2
    assert not hasattr(m, "momentum")  # the clamp's reaction is not modelled


def test_equal_shears_are_singular():
    # equal slants: all horizontals parallel, the three Jacobian columns parallel
    m = build_model("vgt_truss", {"base.mode": "fixed"})
    J = m.task_jacobian(np.full(3, 4.0))
    assert np.linalg.svd(J[:2], compute_uv=False)[-1] < 1e-12


# ---------------------------------------------------------------- stroke
def test_leaving_the_stroke_stops_with_one_clear_line():
    m = build_model("vgt_truss", {"base.mode": "fixed"})
    q, v = np.array([4.95, 4.2, 4.2]), np.array([0.05, 0.0, 0.0])
    with pytest.raises(SimulationError,
                       match=r"^slant_1 length 5\.00\d\d m left its stroke \[3\.5, 5\] m "
                             r"\(model\.slant\.stroke\) at t = \d"):
        for k in range(200):
            q, v = plant_step(m, 0.02 * k, q, v, np.zeros(3), 0.02)


def test_end_stop_holds_the_slant_at_the_stroke():
    # 100 N outwards against a 1e5 N/m stop: it settles 100 / 1e5 = 1 mm beyond 5.0 m.
    m = build_model("vgt_truss", {"base.mode": "fixed", "slant.limit": "end_stop"})
    Q, V = run_open_loop(m, np.array([4.9, 4.2, 4.2]), np.zeros(3),
                         lambda t: np.array([100.0, 0.0, 0.0]), 30.0)
    assert Q[:, 0].max() < 5.0 + 0.02  # the impact (~0.1 m/s) overshoots by ~12 mm
    assert Q[-1, 0] == pytest.approx(5.001, abs=2e-4)
    assert abs(V[-1, 0]) < 1e-3


@pytest.mark.parametrize("bad,match", [
    ({"slant.stroke": [2.8, 5.0]}, r"'model\.slant\.stroke' = \[2\.8, 5\.0\]: expected .*\(3, 6\)"),
    ({"slant.stroke": [4.5, 4.0]}, r"'model\.slant\.stroke'"),
    ({"base.mode": "fixed", "base.mass": 100.0}, r"fixed base"),
    ({"base.mode": "floating"}, r"'model\.base\.mode' = 'floating': expected one of"),
])
def test_bad_parameters_fail_with_one_line(bad, match):
    with pytest.raises(ConfigError, match=match):
        build_model("vgt_truss", bad)


# ---------------------------------------------------------------- internal-motion damping Kn
def FakeArm(pose, J):
    """Fixed hand pose and GJM, no base coordinates, to check the Kn term by hand."""
    return _FakeArm(pose, J, free_floating=False)


@pytest.mark.parametrize("law", ["apm_control1", "apm_control2"])
def test_kn_adds_minus_kn_qdot_and_is_absent_by_default(law):
    from space_docking.control.apm import SPECS_BY_LAW, build_apm_law
    from space_docking.params import resolve
    # J = [[1, 0, 0], [0, 1, 0], [0, 0, 0]] (a fixed-base truss: attitude row zero),
    # qdot = (0, 0, 0.2) is pure null-space motion: J qdot = 0, so the published law
    # gives no damping force at all; Kn = (10, 20, 30) gives -(0, 0, 6) on top.
    arm = FakeArm([1.0, 1.0, 0.0], [[1, 0, 0], [0, 1, 0], [0, 0, 0]])
    v = np.array([0.0, 0.0, 0.2])
    base = {"target.pose": [1.3, 1.4, 0.0]}
    plain = build_apm_law(law, resolve(SPECS_BY_LAW[law], base), arm)
    damped = build_apm_law(law, resolve(SPECS_BY_LAW[law], {**base, "gains.kn": [10.0, 20.0,
                                                                                 30.0]}), arm)
    zero = build_apm_law(law, resolve(SPECS_BY_LAW[law], {**base, "gains.kn": [0.0] * 3}), arm)
    t0, _ = plain(0.0, np.zeros(3), v)
    t1, _ = damped(0.0, np.zeros(3), v)
    t2, _ = zero(0.0, np.zeros(3), v)
    np.testing.assert_allclose(t1 - t0, [0.0, 0.0, -6.0], atol=1e-12)
    assert np.array_equal(t2, t0)  # Kn = 0 is the published law, bit for bit
    with pytest.raises(ConfigError, match=r"'gains\.kn' = \[1\.0, 2\.0\]: expected 3 values"):
        build_apm_law(law, resolve(SPECS_BY_LAW[law], {**base, "gains.kn": [1.0, 2.0]}), arm)


# ---------------------------------------------------------------- null-space damping Kn_null
def test_null_space_projector_fixed_base_has_one_self_motion():
    # With the base fixed the attitude row of Jbar is zero (rank 2): one self-motion
    # direction. N = I - M^-1 J^T (J M^-1 J^T)^+ J must then have rank 1, J N = 0, and
    # the damping torque -N^T Kn N qdot must give the docking point no acceleration,
    # checked through the plant's own forward dynamics: Jbar (fd(tau + tau_n) - fd(tau)).
    from space_docking.control.apm import null_space_damping, null_space_projector
    m = build_model("vgt_truss", FIXED)
    rng = np.random.default_rng(SEED)
    kn = np.array([50.0, 50.0, 50.0])  # [N s/m]
    for _ in range(N_STATES):
        q = rng.uniform(3.6, 4.9, 3)
        v = rng.normal(0.0, 0.02, 3)
        J = m.task_jacobian(q)
        N = null_space_projector(m.generalized_inertia(q), J)
        assert np.linalg.matrix_rank(N, tol=1e-8) == 1
        assert np.abs(J @ N).max() < 1e-12
        tau_n = null_space_damping(m, q, v, J, kn)
        assert v @ tau_n <= 0.0
        tau = rng.normal(0.0, 5.0, 3)
        a0 = m.forward_dynamics(q, v, tau)
        dp = J @ (m.forward_dynamics(q, v, tau + tau_n) - a0)  # [m/s^2]
        scale = np.abs(J @ (m.forward_dynamics(q, v, tau - kn * v) - a0)).max()
        assert np.abs(dp).max() <= 1e-12 * scale


def test_null_space_projector_free_floating_is_zero():
    # Free-floating, the GJM is 3 x 3 (slants -> x, y, attitude) and full rank: no
    # self-motion, so gains.kn_null is exactly no term (the free-floating remedy cannot
    # be null-space damping; see config/truss_ff_control2.yaml).
    from space_docking.control.apm import null_space_projector
    m = build_model("vgt_truss", FREE)
    rng = np.random.default_rng(SEED)
    for _ in range(N_STATES):
        q = np.concatenate([rng.normal(0.0, 1.0, 3), rng.uniform(3.6, 4.9, 3)])
        N = null_space_projector(m.generalized_inertia(q), m.task_jacobian(q))
        assert np.abs(N).max() < 1e-9


# ---------------------------------------------------------------- docking runs
def plateau_speed_ratio(run):
    """(min, median) of |v| / vd over the plateau ep1 < |ep| <= ep2."""
    info = run.trajectory.info
    e1, e2, _ = run.controller.values["schedule.breakpoints"]
    on = (info["distance"] > e1) & (info["distance"] <= e2)
    r = info["speed"][on] / info["vd"][on]
    return float(r.min()), float(np.median(r))


@pytest.fixture(scope="module")
def control2_run():
    from space_docking.run import simulate_scenario
    return simulate_scenario("truss_control2")


@pytest.mark.slow
def test_control2_with_kn_docks_without_precontact(control2_run):
    # The remedy (Kn = 50 N s/m per slant, kp = k1 = 450): measured min signed distance
    # +0.03 mm, docked at 131.9 s, plateau speed 0.93-0.97 vd, slants at rest afterwards.
    m = control2_run.metrics
    assert m["min_signed_distance"] > -1e-4  # never below -0.1 mm
    assert not m["precontact"]
    assert m["docked"] and m["docking_time"] < 140.0
    # and the README's table row, to its printed digits
    from published import as_printed, number_in, readme_row
    _, lowest, docked = readme_row("`truss_control2` ")
    assert as_printed(m["min_signed_distance"] * 1e3, number_in(lowest)), lowest  # [mm]
    assert as_printed(m["docking_time"], number_in(docked)), docked
    lo, med = plateau_speed_ratio(control2_run)
    assert lo > 0.9 and med > 0.95
    assert m["max_path_deviation"] < 0.04
    traj = control2_run.trajectory
    assert np.abs(traj.v[-1]).max() < 1e-4  # no internal motion left [m/s]
    assert 3.6 < traj.q.min() and traj.q.max() < 4.9  # well inside the stroke
    W = traj.info["W"]
    assert np.max(np.diff(W)) <= 1e-9 * W[0]  # dW/dt = -k1 |vh|^2 - qdot^T Kn qdot <= 0


@pytest.mark.slow
def test_published_control2_crosses_the_wall():
    # Table 2 gains unchanged, same start: the docking point crosses the wall from
    # 124.5 s (min -8.9 mm at 161.8 s, not docked at 200 s); run to 135 s only.
    from space_docking.run import simulate_scenario
    run = simulate_scenario("truss_control2_paper", {"plant_simulator": {"duration": 135.0}})
    m = run.metrics
    assert m["precontact"] and 123.0 < m["precontact_interval"][0] < 126.0
    assert m["min_signed_distance"] < -1e-3
    # the internal motion is undamped: slants still moving > 5 mm/s
    assert np.abs(run.trajectory.v[-1]).max() > 5e-3


@pytest.mark.slow
def test_published_control2_free_floating_leaves_the_stroke():
    from space_docking.run import simulate_scenario
    with pytest.raises(SimulationError, match=r"slant_3 length 5\.000\d m left its stroke"):
        simulate_scenario("truss_ff_control2_paper")


# The free-floating reference down the member axis (config/truss_ff_control2.yaml):
# the target 0.5 m along -y from the same start.
FF_DOWN = {"target.pose": [8.838508384726618, -1.019166666666667, 1.5707963267948966]}
FF_DOWN_WALL = {"wall.point": [8.838508384726618, -1.019166666666667],
                "wall.normal": [0.0, 1.0]}


@pytest.fixture(scope="module")
def ff_control2_run():
    from space_docking.run import simulate_scenario
    return simulate_scenario("truss_ff_control2")


@pytest.mark.slow
def test_free_floating_control2_docks_without_precontact(ff_control2_run):
    # -y, kp = k1 = 8000, ktheta = k3 = 2000 with Table 3's angular schedule. Measured:
    # the signed distance never negative (+5.7e-9 m at 80 s), contact speed 3.2e-5 m/s,
    # docked at 41.88 s, plateau speed 0.95-1.02 vd (median 0.995), sideways deviation
    # 34.6 mm, slants 3.650-4.696 m, final attitude error 9e-6 deg, momentum 2e-12.
    m = ff_control2_run.metrics
    assert m["min_signed_distance"] >= -1e-4  # never below -0.1 mm
    assert not m["precontact"]  # not even below -1 um
    assert m["docked"] and m["docking_time"] < 45.0
    from published import as_printed, number_in, readme_row  # the README's row, as printed
    _, lowest, docked = readme_row("`truss_ff_control2` ")
    assert lowest.endswith(" nm") and as_printed(m["min_signed_distance"] * 1e9,
                                                 number_in(lowest)), lowest
    assert as_printed(m["docking_time"], number_in(docked)), docked
    assert m["contact_speed"] < 1e-4  # [m/s]
    lo, med = plateau_speed_ratio(ff_control2_run)
    assert lo > 0.9 and med > 0.97
    assert m["max_path_deviation"] < 0.05
    assert m["final_attitude_error"] < 1e-4  # the attitude potential brought it back [rad]
    assert m["momentum_drift"] < 1e-10
    s = ff_control2_run.trajectory.q[:, 3:]
    assert 3.6 < s.min() and s.max() < 4.8  # inside the stroke (3.5, 5.0) with margin
    W = ff_control2_run.trajectory.info["W"]
    assert np.max(np.diff(W)) <= 1e-9 * W[0]  # dW/dt = -k1 |vh|^2 - k3 w^2 <= 0


@pytest.mark.slow
def test_free_floating_control2_needs_the_gains():
    # Same path and attitude potential with kp = k1 = 2000: the heavy sideways mode is
    # underdamped in the final region (zeta ~ 0.55) and the point crosses the wall
    # (measured -0.11 mm at 47-55 s).
    from space_docking.run import simulate_scenario
    run = simulate_scenario("truss_ff_control2", {"apm_control2": {"gains.kp": 2000.0,
                                                                    "gains.k1": 2000.0}})
    assert run.metrics["precontact"] and run.metrics["min_signed_distance"] < -5e-5


@pytest.mark.slow
def test_published_control2_free_floating_down_the_axis_leaves_the_stroke():
    # The published law on the -y path of truss_ff_control2: slant_1 reaches 3.5 m at 58.5 s.
    from space_docking.run import simulate_scenario
    with pytest.raises(SimulationError, match=r"slant_1 length 3\.4\d+ m left its stroke"):
        simulate_scenario("truss_ff_control2_paper", {"plant_simulator": FF_DOWN_WALL,
                                                      "apm_control2": FF_DOWN})


# ---------------------------------------------------------------- the nodes
def test_truss_runs_over_dds_as_in_process(ros_context):
    """The plant and controller nodes host the truss model (nested model.* parameters,
    gains.kn) and reproduce the in-process loop in lockstep."""
    import time

    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState

    from space_docking.nodes.apm_controller import ApmControl2
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    from space_docking.run import simulate_scenario
    from space_docking.scenario import load_scenario

    import rclpy

    duration = 1.0  # [s] 50 steps of 0.02 s
    sc = load_scenario("truss_control2")
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[Parameter("duration", value=duration)])
    ctrl = ApmControl2(context=ros_context, namespace=sc.namespace, cli_args=args)
    probe = rclpy.create_node("probe", namespace=sc.namespace, context=ros_context)
    states = {}
    probe.create_subscription(
        JointState, "joint_states",
        lambda m: states.setdefault(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec,
                                    list(m.position)), 1000)
    ex = make_executor(ros_context)
    for n in (plant, ctrl, probe):
        ex.add_node(n)
    try:
        ex.spin_until_future_complete(plant.done, timeout_sec=60.0)
        end = time.monotonic() + 1.0
        while time.monotonic() < end and len(states) < plant.cfg.steps + 1:
            ex.spin_once(timeout_sec=0.05)
        assert plant.done.done() and plant.done.result() == 0
        ref = simulate_scenario(sc, {"plant_simulator": {"duration": duration}}).trajectory
        keys = [k * plant.cfg.dt_ns for k in range(ref.t.size)]
        got = [i for i, k in enumerate(keys) if k in states]
        assert len(got) >= ref.t.size - 2
        q = np.array([states[keys[i]] for i in got])
        assert np.array_equal(q, ref.q[got])  # bit for bit
    finally:
        for n in (plant, ctrl, probe):
            n.destroy_node()
