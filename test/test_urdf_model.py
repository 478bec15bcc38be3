"""The URDF model (``space_docking.models.urdf``): any robot, dynamics by Pinocchio.

Checked against things that are not the code under test (STYLE.md 9):

- the hand-written planar space robot (:mod:`space_docking.models.planar_chain`, itself
  checked in ``test_space_robot_model.py``), reproduced by its URDF on a free-flyer base
  started in the plane and on the planar (PX-PY-RZ) base;
- MuJoCo, an independent rigid-body engine, loading the same vendored Panda URDF with a
  free joint added and the spacecraft body as a welded child body (conventions converted in
  :func:`to_mujoco` only);
- invariants: momentum conservation over a run, the unit quaternion, zero momentum under
  the generalized Jacobian.
"""
from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from space_docking.errors import ConfigError
from space_docking.models import build_model
from space_docking.models.urdf import resolve_urdf_path
from space_docking.sim.integrate import plant_step

ROOT = Path(__file__).resolve().parents[1]
PLANAR_URDF = "package://space_docking/config/space_robot_planar.urdf"
PANDA_URDF = "package://space_docking/config/robots/panda/panda.urdf"
ARM = [f"panda_joint{i}" for i in range(1, 8)]
SEED = 20261215

# ---------------------------------------------------------------- parameter blocks
# The seed's space robot (Table 1) as a URDF; joint names as config/space_robot.yaml.
PLANAR_CHAIN = {"joint_names": ["arm1_joint", "arm2_joint", "hand_joint"]}
PLANAR_FF = {"urdf": PLANAR_URDF, "end_effector_frame": "hand_tip", "base": "free_flyer"}
PLANAR_PX = {**PLANAR_FF, "base": "planar"}
# The 3-D study's robot: the Panda, fingers locked at 0, on a 2,540 kg spacecraft body
# (ETS-VII's chaser mass) with a skew, full inertia and an offset mass centre.
SPACECRAFT_COM = [0.1, -0.2, -1.0]  # [m] in panda_link0's frame
SPACECRAFT_INERTIA = [6000.0, 150.0, -80.0, 7000.0, 60.0, 5000.0]  # ixx ixy ixz iyy iyz izz
PANDA_SPACE = {"urdf": PANDA_URDF, "end_effector_frame": "panda_hand", "base": "free_flyer",
               "actuated_joints": ARM, "base_body.mass": 2540.0,
               "base_body.inertia": SPACECRAFT_INERTIA, "base_body.com": SPACECRAFT_COM}

REL_TOL_PLANAR = 1e-12  # URDF vs hand-written chain (issue 15, point 1)
REL_TOL_MUJOCO = 1e-9  # Pinocchio vs MuJoCo (issue 15, point 2)


def rel_err(actual, expected) -> float:
    """Largest absolute difference over the largest reference magnitude."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    return float(np.max(np.abs(actual - expected)) / max(np.max(np.abs(expected)), 1e-300))


@pytest.fixture(scope="module")
def chain():
    return build_model("space_robot", PLANAR_CHAIN)


@pytest.fixture(scope="module")
def ff():
    return build_model("urdf", PLANAR_FF)


@pytest.fixture(scope="module")
def px():
    return build_model("urdf", PLANAR_PX)


@pytest.fixture(scope="module")
def panda():
    return build_model("urdf", PANDA_SPACE)


def random_planar_state(rng):
    q = np.concatenate([rng.uniform(-3.0, 3.0, 2), rng.uniform(-math.pi, math.pi, 4)])
    v = np.concatenate([rng.normal(0.0, 0.3, 2), rng.normal(0.0, 0.5, 4)])
    return q, v


def in_plane_free_flyer(q, v):
    """The free-flyer state of planar state ``(q, v)``: base at ``z = 0`` turned by yaw about
    z; its linear velocity in the base frame (``R^T (xdot, ydot)``), angular ``(0, 0, yawdot)``.
    Also ``T`` with ``v_ff = T v_planar`` (``9 x 6``)."""
    yaw = q[2]
    c, s = math.cos(yaw), math.sin(yaw)
    qf = np.concatenate([[q[0], q[1], 0.0, 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)],
                         q[3:]])
    T = np.zeros((9, 6))
    T[0, :2] = [c, s]
    T[1, :2] = [-s, c]
    T[5, 2] = 1.0
    T[6:, 3:] = np.eye(3)
    return qf, T @ v, T


# ---------------------------------------------------------------- 1. planar equivalence
def test_free_flyer_in_plane_matches_planar_chain(chain, ff):
    """The URDF space robot on a free-flyer base, in the plane, has the planar chain's mass
    matrix, bias and forward dynamics, mapped through ``v_ff = T(q) v`` (1e-12 relative).

    With ``a_ff = T a + Tdot v`` (``Tdot v = (-w x v_loc, 0)``): ``M = T^T M_ff T``,
    ``bias = T^T (M_ff Tdot v + bias_ff)``. Catches a wrong joint offset or mass-centre
    lever in the URDF, an inertia about the wrong point, a base body added twice, a
    free-flyer velocity taken in world axes instead of the base frame."""
    rng = np.random.default_rng(SEED)
    for _ in range(20):
        q, v = random_planar_state(rng)
        tau = rng.normal(0.0, 20.0, 3)
        qf, vf, T = in_plane_free_flyer(q, v)
        Mf = ff.mass_matrix(qf)
        assert rel_err(T.T @ Mf @ T, chain.mass_matrix(q)) < REL_TOL_PLANAR
        w = v[2]
        tdv = np.zeros(9)
        tdv[:3] = -np.cross([0.0, 0.0, w], vf[:3])
        assert rel_err(T.T @ (Mf @ tdv + ff.bias(qf, vf)), chain.bias(q, v)) < REL_TOL_PLANAR
        af = ff.forward_dynamics(qf, vf, tau)
        a = chain.forward_dynamics(q, v, tau)
        assert rel_err(af, T @ a + tdv) < REL_TOL_PLANAR
        # out-of-plane accelerations are zero
        assert np.all(np.abs(af[[2, 3, 4]]) < 1e-12 * np.max(np.abs(af)))
        pose = ff.end_effector(qf)
        ee = chain.end_effector(q)
        assert np.allclose(pose[:2], ee[:2], atol=1e-12) and abs(pose[2]) < 1e-12
        assert math.isclose(2.0 * math.atan2(pose[5], pose[6]),
                            math.remainder(ee[2], 2 * math.pi), abs_tol=1e-12)
        # momentum: planar (px, py, Lz) against 3-D (p, L)
        P, Pc = ff.momentum(qf, vf), chain.momentum(q, v)
        assert rel_err(P[[0, 1, 5]], Pc) < REL_TOL_PLANAR
        # GJM: the planar rows (vx, vy, wz) of the 6 x 3 one
        Jf = ff.task_jacobian(qf)
        assert rel_err(Jf[[0, 1, 5]], chain.task_jacobian(q)) < REL_TOL_PLANAR
        assert np.max(np.abs(Jf[[2, 3, 4]])) < 1e-12


def test_planar_base_matches_planar_chain(chain, px):
    """On the planar base (PX-PY-RZ virtual joints) the coordinates are the chain's own:
    M, bias, forward dynamics equal to 1e-12 relative. Catches a composite root joint whose
    order (rotation before translation) or axes differ from the chain's base_x, base_y,
    base_yaw."""
    assert px.joint_names == chain.joint_names
    rng = np.random.default_rng(SEED + 1)
    for _ in range(20):
        q, v = random_planar_state(rng)
        tau = rng.normal(0.0, 20.0, 3)
        assert rel_err(px.mass_matrix(q), chain.mass_matrix(q)) < REL_TOL_PLANAR
        assert rel_err(px.bias(q, v), chain.bias(q, v)) < REL_TOL_PLANAR
        assert rel_err(px.forward_dynamics(q, v, tau),
                       chain.forward_dynamics(q, v, tau)) < REL_TOL_PLANAR
        assert rel_err(px.generalized_inertia(q), chain.generalized_inertia(q)) < REL_TOL_PLANAR


# ---------------------------------------------------------------- 2. an independent engine
def mujoco_panda():
    """The same Panda URDF in MuJoCo: fingers welded at 0 (their joints and the mimic
    equality deleted), a free joint on the root link, the spacecraft body as a welded child
    body (MuJoCo's own inertia bookkeeping, not ours), no gravity, no constraints, no joint
    damping or armature, no static-body fusing."""
    mujoco = pytest.importorskip("mujoco")
    spec = mujoco.MjSpec.from_file(str(resolve_urdf_path(PANDA_URDF)))
    spec.compiler.fusestatic = False
    for j in list(spec.joints):
        if "finger" in j.name:
            spec.delete(j)
    for e in list(spec.equalities):
        spec.delete(e)
    root = spec.worldbody.first_body()
    assert root.name == "panda_link0"
    root.add_freejoint()
    ixx, ixy, ixz, iyy, iyz, izz = SPACECRAFT_INERTIA
    root.add_body(name="spacecraft", mass=2540.0, ipos=SPACECRAFT_COM,
                  fullinertia=[ixx, iyy, izz, ixy, ixz, iyz])  # MuJoCo's order
    spec.option.gravity = [0.0, 0.0, 0.0]
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    for j in spec.joints:
        j.damping = np.zeros(3)
        j.armature = 0.0
        j.frictionloss = 0.0
    model = spec.compile()
    return mujoco, model, mujoco.MjData(model)


def to_mujoco(q, v):
    """Pinocchio free-flyer state -> MuJoCo free-joint state (the one conversion):
    quaternion (x, y, z, w) -> (w, x, y, z); base linear velocity base frame -> world axes;
    angular velocity stays in the body frame; joints unchanged. Returns ``(qpos, qvel, R)``."""
    from space_docking.se3 import quat_xyzw_to_matrix
    R = quat_xyzw_to_matrix(*q[3:7])
    qpos = np.concatenate([q[:3], [q[6], q[3], q[4], q[5]], q[7:]])
    qvel = np.concatenate([R @ v[:3], v[3:6], v[6:]])
    return qpos, qvel, R


def random_panda_state(model, rng):
    q = model.neutral()
    q[:3] = rng.uniform(-1.0, 1.0, 3)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(model.lower_limits, model.upper_limits)
    v = np.concatenate([rng.normal(0.0, 0.2, 3), rng.normal(0.0, 0.2, 3),
                        rng.normal(0.0, 1.0, model.n_joints)])
    return q, v


def test_forward_dynamics_matches_mujoco(panda):
    """Forward dynamics of the Panda on the spacecraft body agree with MuJoCo's on random
    states to 1e-9 relative (accelerations converted: world linear ``R (a_loc + w x v_loc)``,
    angular in the body frame as both use). Catches the base body added at the wrong point
    or in the wrong axes, an inertia order slip (ixy vs iyy), locked fingers left movable,
    a frame convention mixed up, joint damping read from the URDF into the dynamics."""
    mujoco, mm, md = mujoco_panda()
    assert mm.nv == panda.nv
    rng = np.random.default_rng(SEED + 2)
    for _ in range(20):
        q, v = random_panda_state(panda, rng)
        tau = rng.normal(0.0, 5.0, panda.n_joints)
        a = panda.forward_dynamics(q, v, tau)
        md.qpos[:], md.qvel[:], R = to_mujoco(q, v)
        md.qfrc_applied[:] = np.concatenate([np.zeros(6), tau])
        mujoco.mj_forward(mm, md)
        expect = np.concatenate([R @ (a[:3] + np.cross(v[3:6], v[:3])), a[3:]])
        assert rel_err(md.qacc, expect) < REL_TOL_MUJOCO
        # and the hand's pose
        pose = panda.end_effector(q)
        bid = mm.body("panda_hand").id
        assert np.allclose(md.xpos[bid], pose[:3], atol=1e-12)
        xq = md.xquat[bid]  # (w, x, y, z)
        assert abs(abs(np.dot(xq, [pose[6], *pose[3:6]])) - 1.0) < 1e-12


def test_gjm_maps_joint_rates_to_hand_twist(panda):
    """At zero momentum the base moves as ``v_b = -H_b^-1 H_bm qdot`` and the GJM times the
    joint rates is the hand twist of the full model (1e-12 relative); with a non-zero
    initial momentum ``J* qdot + c`` is. The zero momentum is checked with the centroidal
    momentum (a different algorithm from the CRBA blocks the GJM uses). Catches a GJM with
    the base blocks from the wrong rows/columns or J_b in a frame other than J_m's."""
    rng = np.random.default_rng(SEED + 3)
    for _ in range(10):
        q, _ = random_panda_state(panda, rng)
        qdot = rng.normal(0.0, 1.0, panda.n_joints)
        v = np.concatenate([panda.base_velocity(q, qdot), qdot])
        P = panda.momentum(q, v)
        lin, ang = panda.momentum_scale(q, v)
        assert np.max(np.abs(P[:3])) < 1e-12 * lin and np.max(np.abs(P[3:])) < 1e-12 * ang
        twist = panda.end_effector_velocity(q, v)
        assert rel_err(panda.task_jacobian(q) @ qdot, twist) < 1e-12
        # with momentum: an arbitrary state
        _, v2 = random_panda_state(panda, rng)
        Js, c = panda.generalized_jacobian(q, panda.base_momentum(q, v2))
        assert rel_err(Js @ v2[6:] + c, panda.end_effector_velocity(q, v2)) < 1e-12


def test_momentum_conserved_over_a_run(panda):
    """20 s at dt = 0.01 s (RK4 in the tangent space) with every arm joint moved 0.5-0.8 rad
    along a smooth reference (peak 0.06 rad/s, docking-like) by a joint PD law, the base
    free: total momentum changes by less than 1e-10 relative to the largest momentum a
    body carries (measured 1.7e-14), the base quaternion stays unit to 1e-12. Catches
    ``q + h v`` on the quaternion (nq != nv: it would not even run), a base force leaking
    into B, a stage configuration built from the wrong velocity.

    (RK4's truncation error grows as (rate x h)^4: the same PD driving the joints 10x
    faster drifted 4e-9 here, a drifting base with 50 kg m/s 1e-6 over 2 s, falling
    ~h^4 with dt; not a leak.)"""
    q = panda.neutral()
    q[7:] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    q_start = q[7:].copy()
    delta = np.array([0.8, 0.5, -0.6, 0.6, 0.8, 0.7, -0.8])  # [rad]
    kp = np.array([4.0, 4.0, 2.0, 2.0, 0.2, 0.2, 0.02])  # [N m/rad], light for the hold
    kd = np.array([12.0, 12.0, 6.0, 6.0, 0.3, 0.3, 0.03])  # [N m s/rad]
    v = np.zeros(panda.nv)
    P0 = panda.momentum(q, v)
    scale_l = scale_a = worst_norm = 0.0
    dt, T = 0.01, 20.0
    dP = np.zeros(6)
    for k in range(2000):
        t = k * dt
        s, sd = 0.5 * (1.0 - math.cos(math.pi * t / T)), 0.5 * math.pi / T * math.sin(
            math.pi * t / T)
        tau = kp * (q_start + delta * s - q[7:]) + kd * (delta * sd - v[6:])
        q, v = plant_step(panda, t, q, v, tau, dt)
        if k % 10 == 0:
            dP = np.maximum(dP, np.abs(panda.momentum(q, v) - P0))
            ls, as_ = panda.momentum_scale(q, v)
            scale_l, scale_a = max(scale_l, ls), max(scale_a, as_)
            worst_norm = max(worst_norm, abs(np.linalg.norm(q[3:7]) - 1.0))
    assert np.max(np.abs(q[7:] - q_start - delta)) < 0.01  # the arm did move
    assert np.linalg.norm(q[:3]) > 1e-4  # and so did the base, in reaction [m]
    drift = max(dP[:3].max() / scale_l, dP[3:].max() / scale_a)
    assert drift < 1e-10, drift
    assert worst_norm < 1e-12


# ---------------------------------------------------------------- resolution of package://
def test_package_uri_resolves_in_editable_and_installed(monkeypatch, tmp_path):
    """``package://space_docking/...`` finds the file in an installed share/space_docking
    (preferred) and, failing that, in the source tree (the editable install has no data
    files). Catches a resolver that only knows one of the two layouts."""
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)
    monkeypatch.setattr(sys, "prefix", str(tmp_path / "empty"))
    assert resolve_urdf_path(PLANAR_URDF) == ROOT / "config" / "space_robot_planar.urdf"
    share = tmp_path / "venv" / "share" / "space_docking" / "config"
    share.mkdir(parents=True)
    shutil.copy(ROOT / "config" / "space_robot_planar.urdf", share)
    monkeypatch.setattr(sys, "prefix", str(tmp_path / "venv"))
    assert resolve_urdf_path(PLANAR_URDF) == share / "space_robot_planar.urdf"
    with pytest.raises(ConfigError, match=r"'model.urdf' = 'package://space_docking/nope.urdf'"
                                          r": expected an existing file"):
        resolve_urdf_path("package://space_docking/nope.urdf")


# ---------------------------------------------------------------- bad input
BAD = [
    ("missing", {"urdf": "/nonexistent/robot.urdf"},
     r"'model.urdf' = '/nonexistent/robot.urdf': expected an existing URDF file"),
    ("unknown_frame", {"end_effector_frame": "gripper"},
     r"'model.end_effector_frame' = 'gripper': expected a link or frame of the URDF"),
    ("unknown_joint", {"actuated_joints": ARM[:6] + ["panda_joint9"]},
     r"'model.actuated_joints' = .*expected movable joints of the URDF.*unknown: panda_joint9"),
    ("locked_outside_limits", {"actuated_joints": ARM[:3] + ARM[4:]},
     r"'model.locked_positions' = \[\]: expected joint 'panda_joint4' at 0 inside its limits"),
    ("locked_count", {"locked_positions": [0.0]},
     r"'model.locked_positions' = \[0.0\]: expected 2 values, one per locked joint"),
    ("inertia_not_pd", {"base_body.inertia": [6000.0, 7000.0, -5000.0]},
     r"'model.base_body.inertia' = \[6000.0, 7000.0, -5000.0\]: expected a positive-definite"),
    ("inertia_not_pd_full", {"base_body.inertia": [1.0, 2.0, 0.0, 1.0, 0.0, 1.0]},
     r"'model.base_body.inertia' = .*expected a positive-definite"),
    ("mass_negative", {"base_body.mass": -1.0}, r"'model.base_body.mass' = -1.0: expected >= 0"),
    ("inertia_without_mass", {"base_body.mass": 0.0},
     r"'model.base_body.mass' = 0.0: expected > 0 \[kg\] when model.base_body.inertia"),
    ("ee_not_reached", {"end_effector_frame": "panda_link0"},
     r"'model.end_effector_frame' = 'panda_link0': expected a frame that an actuated joint"),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_input_names_the_parameter(case):
    """Each bad value fails with one ConfigError line naming the parameter."""
    _, change, pattern = case
    params = {**PANDA_SPACE, **change}
    with pytest.raises(ConfigError, match=pattern) as err:
        build_model("urdf", params)
    assert "\n" not in str(err.value)


def test_bad_urdf_files(tmp_path):
    """A file that is not XML, or XML that is not a URDF, or a body with no mass that a
    joint moves: one line naming model.urdf."""
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x"><link name="a"></robot>')
    with pytest.raises(ConfigError, match=r"'model.urdf' = '.*: expected a URDF that "
                                          "parses"):
        build_model("urdf", {**PLANAR_FF, "urdf": str(bad)})
    bad.write_text('<sdf version="1.7"/>')
    with pytest.raises(ConfigError, match=r"expected a URDF \(<robot> root element, got <sdf>"):
        build_model("urdf", {**PLANAR_FF, "urdf": str(bad)})
    massless = resolve_urdf_path(PLANAR_URDF).read_text().replace(
        '<mass value="15.0"/>', '<mass value="0.0"/>').replace(
        'ixx="10.0" iyy="10.0" izz="10.0"', 'ixx="0" iyy="0" izz="0"')
    bad.write_text(massless)
    with pytest.raises(ConfigError, match=r"'model.urdf' = .*expected a mass and inertia on "
                                          r"every body that a coordinate moves \(none on what "
                                          r"hand_joint moves\)"):
        build_model("urdf", {**PLANAR_FF, "urdf": str(bad)})


def test_load_model_reads_a_scenario():
    """``load_model(file)`` builds the URDF model a scenario gives the plant (the stable
    entry point, as for the other kinds): the Panda, fingers locked, on its 2,540 kg body."""
    from space_docking.models import load_model
    m = load_model("space_robot3d_control2")
    assert (m.nq, m.nv, m.n_joints) == (14, 13, 7)
    assert m.total_mass == pytest.approx(2540.0 + 17.451901, abs=1e-6)  # URDF links: 17.45 kg
    assert m.end_effector_frame == "panda_hand_tcp"


def test_fixed_base_is_the_chain_with_its_base_held(chain):
    """``model.base: fixed`` welds the root link at the world origin: M and bias are the
    joint blocks of the planar chain's at base (0, 0, 0) with the base at rest, the task
    Jacobian is the hand Jacobian's joint columns (no base reaction), M* is M. Catches a
    fixed model that still eliminates a base, or joint columns taken from the wrong
    offset."""
    fixed = build_model("urdf", {**PLANAR_FF, "base": "fixed"})
    assert fixed.joint_names == ("arm1_joint", "arm2_joint", "hand_joint")
    assert fixed.nq == fixed.nv == 3 and not fixed.free_floating
    rng = np.random.default_rng(SEED + 5)
    for _ in range(10):
        qj, vj = rng.uniform(-math.pi, math.pi, 3), rng.normal(0.0, 0.5, 3)
        q, v = np.concatenate([[0.0, 0.0, 0.0], qj]), np.concatenate([[0.0, 0.0, 0.0], vj])
        assert rel_err(fixed.mass_matrix(qj), chain.mass_matrix(q)[3:, 3:]) < REL_TOL_PLANAR
        assert rel_err(fixed.bias(qj, vj), chain.bias(q, v)[3:]) < REL_TOL_PLANAR
        J = fixed.task_jacobian(qj)
        assert rel_err(J[[0, 1, 5]], chain.end_effector_jacobian(q)[:, 3:]) < REL_TOL_PLANAR
        np.testing.assert_array_equal(fixed.generalized_inertia(qj), fixed.mass_matrix(qj))


def test_unsupported_joint_and_base_body_on_a_fixed_base(tmp_path):
    """A continuous joint (nq = 2 in Pinocchio) is refused by name; a spacecraft body on a
    welded base, which would do nothing, is refused too."""
    bad = tmp_path / "continuous.urdf"
    bad.write_text(resolve_urdf_path(PLANAR_URDF).read_text().replace(
        '<joint name="arm2_joint" type="revolute">', '<joint name="arm2_joint" type="continuous">'))
    with pytest.raises(ConfigError, match=r"'model.urdf' = .*expected revolute, prismatic or "
                                          r"fixed joints only \(joint 'arm2_joint' is continuous"):
        build_model("urdf", {**PLANAR_FF, "urdf": str(bad)})
    with pytest.raises(ConfigError, match=r"'model.base_body.mass' = 100.0: expected 0 with "
                                          "model.base: fixed"):
        build_model("urdf", {**PLANAR_FF, "base": "fixed", "base_body.mass": 100.0,
                             "base_body.inertia": [1.0, 1.0, 1.0]})


class _IntegrateOnly:
    """The Panda free flyer seen through ``integrate`` and ``forward_dynamics`` only (no
    ``rk4_step``): what a model with ``nq != nv`` needs for ``sim.integrate``'s generic
    tangent-space RK4 (``pin.integrate`` between the stages)."""

    def __init__(self, model):
        self.m = model
        self.forward_dynamics = model.forward_dynamics
        self.integrate = model.integrate


def test_generic_tangent_space_rk4(panda):
    """``sim.integrate.rk4_step`` on a model that offers only ``integrate(q, dv)``: 2 s of a
    docking-like joint motion stay within 1e-9 of the model's own mixed-coordinate step (both
    RK4: they differ by truncation error only), the quaternion unit to 1e-12. Catches the
    generic path adding ``h v`` to a quaternion, or a stage taken from the wrong velocity."""
    from space_docking.sim.integrate import rk4_step
    generic = _IntegrateOnly(panda)
    q = panda.neutral()
    q[7:] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    qa, va = q.copy(), np.zeros(panda.nv)
    qb, vb = q.copy(), np.zeros(panda.nv)
    for k in range(200):
        tau = 0.5 * np.sin(0.5 * k * 0.01 + np.arange(7)) * np.array([1, 1, 1, 1, .1, .1, .01])
        qa, va = rk4_step(generic, 0.0, qa, va, tau, 0.01)
        qb, vb = rk4_step(panda, 0.0, qb, vb, tau, 0.01)
    assert np.max(np.abs(panda.difference(qa, qb))) < 1e-9
    assert np.max(np.abs(va - vb)) < 1e-9
    assert abs(np.linalg.norm(qa[3:7]) - 1.0) < 1e-12
    assert np.max(np.abs(qa[7:] - q[7:])) > 1e-3  # it moved


def _mixed_step_reference(m, q, v, tau, h):
    """The free flyer's mixed-coordinate RK4 written out on the free-flyer model itself
    (before issue 15's speed work): each stage converts to Pinocchio's LOCAL velocity,
    calls ``aba`` and converts the acceleration back (``R (a_lin + w x v_lin)``); the
    position advances in world axes, the quaternion by ``pin.integrate`` with no linear
    part, renormalized."""
    import pinocchio as pin

    def rot(qq):
        x, y, z, w = qq[3:7]
        return pin.Quaternion(w, x, y, z).matrix()

    def fd(qq, u):
        R = rot(qq)
        vv = u.copy()
        vv[:3] = R.T @ u[:3]
        a = np.array(pin.aba(m.model, m.data, qq, vv, m.input_matrix @ tau))
        a[:3] = R @ (a[:3] + np.cross(vv[3:6], vv[:3]))
        return a

    def advance(qq, du):
        local = du.copy()
        local[:3] = 0.0
        out = pin.integrate(m.model, qq, local)
        out[:3] = qq[:3] + du[:3]
        return out

    u = v.copy()
    u[:3] = rot(q) @ v[:3]
    a1 = fd(q, u)
    u2 = u + h / 2 * a1
    a2 = fd(advance(q, h / 2 * u), u2)
    u3 = u + h / 2 * a2
    a3 = fd(advance(q, h / 2 * u2), u3)
    u4 = u + h * a3
    a4 = fd(advance(q, h * u3), u4)
    qn = advance(q, h / 6 * (u + 2 * u2 + 2 * u3 + u4))
    un = u + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    qn[3:7] /= np.linalg.norm(qn[3:7])
    vn = un.copy()
    vn[:3] = rot(qn).T @ un[:3]
    return qn, vn


def test_mixed_twin_model_step_matches_the_written_out_step(panda):
    """The free flyer's step runs on a twin Pinocchio model (a translation + spherical
    base joint, whose velocity is the mixed coordinates) with the final sums as one matrix
    product (issue 15, speed). Against the stage-by-stage conversions on the free-flyer
    model itself, at random states, efforts and steps up to 0.5 s: the same step to
    1e-12. Catches a twin model with a wrong joint placement or inertia (the accelerations
    differ at O(1)), the linear velocity left in the wrong axes, or a wrong RK4 weight."""
    rng = np.random.default_rng(15)
    for _ in range(20):
        q = panda.neutral()
        quat = rng.normal(size=4)
        q[:3] = rng.normal(size=3)
        q[3:7] = quat / np.linalg.norm(quat)
        q[7:] = 0.5 * (panda.lower_limits + panda.upper_limits) + 0.2 * rng.normal(size=7)
        v = 0.3 * rng.normal(size=panda.nv)
        tau = rng.normal(size=7) * np.array([5, 5, 5, 5, 1, 1, 1])
        h = float(rng.choice([0.001, 0.01, 0.1, 0.5]))
        qa, va = panda.rk4_step(0.0, q, v, tau, h)
        qb, vb = _mixed_step_reference(panda, q, v, tau, h)
        assert np.max(np.abs(qa - qb)) < 1e-12
        assert np.max(np.abs(va - vb)) < 1e-12 * max(1.0, np.max(np.abs(vb)))
        assert abs(np.linalg.norm(qa[3:7]) - 1.0) < 1e-14
