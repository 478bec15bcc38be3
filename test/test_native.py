"""The compiled RK4 step (space_docking/models/native.cpp) against the Python steps
it replaces: bit for bit for the classical step (planar base, fixed base, the six-joint
arm's time-varying payload), to round-off for the free flyer (one BLAS product in Python,
term-by-term sums in C++)."""
from __future__ import annotations

import os
import shutil

import numpy as np
import pytest

from space_docking.models import build_model, native
from space_docking.run import configs
from space_docking.scenario import load_scenario

pytestmark = pytest.mark.skipif(not native.enabled(), reason="SPACE_DOCKING_NATIVE=0")


def test_the_module_is_built_where_a_compiler_is():
    """make builds it (`space-docking native build`); a build that broke shows here, not
    only as a slower bench."""
    if shutil.which(os.environ.get("CXX", "g++")) is None:
        pytest.skip("no C++ compiler: the Python steps are used")
    assert native.module() is not None, native.status()


CONSTANT = {f"payload.{k}_amplitude": 0.0 for k in ("mass", "com", "inertia", "offset_angle")}


def _model(scenario: str):
    if scenario == "mta6":  # the six-joint arm, Table 9's payload
        return build_model("mta6", {})
    if scenario == "mta6_constant":
        return build_model("mta6", CONSTANT)
    return configs(load_scenario(scenario))[0].model


def _pair(scenario: str):
    """Two copies of the scenario's plant model, the second on the Python step."""
    a, b = _model(scenario), _model(scenario)
    if a._native is None:
        pytest.skip(f"native step not available: {native.status()['why']}")
    b._native = None
    return a, b


def _states(model, rng, n):
    if hasattr(model, "position_limits"):  # the six-joint arm: (n, 2) columns lower, upper
        lo, hi = model.position_limits.T
    else:
        lo, hi = model.lower_limits, model.upper_limits
    for _ in range(n):
        j = lo + (hi - lo) * rng.uniform(0.05, 0.95, lo.size)
        if getattr(model, "nq", j.size) > j.size:  # a base: a random pose (unit quaternion for a free flyer)
            base = rng.normal(size=model.nq - j.size)
            if model.base == "free_flyer":
                base[3:7] /= np.linalg.norm(base[3:7])
            q = np.concatenate([base, j])
        else:
            q = j
        v = rng.normal(scale=0.3, size=getattr(model, "nv", j.size))
        tau = rng.normal(scale=20.0, size=len(model.actuated_joints))
        yield q, v, tau


@pytest.mark.parametrize("scenario", ["space_robot_urdf_control2", "mta6", "mta6_constant"])
def test_classical_step_bit_for_bit(scenario):
    """Planar base (the seed's robot as a URDF), the six-joint arm with Table 9's
    time-varying payload and with a constant one: the same bits, step after step, and
    the Python model's later evaluations see the body of their own time."""
    a, b = _pair(scenario)
    rng = np.random.default_rng(7)
    t = 0.3
    for q, v, tau in _states(a, rng, 12):
        a.forward_dynamics(q, v, tau, t)  # the body at t written, then the step's
        qa, va = a.rk4_step(t, q, v, tau, 0.001)
        qb, vb = b.rk4_step(t, q, v, tau, 0.001)
        assert np.array_equal(qa, qb) and np.array_equal(va, vb), (scenario, t)
        fa, fb = a.forward_dynamics(q, v, tau, t), b.forward_dynamics(q, v, tau, t)
        assert np.array_equal(fa, fb), "the payload body after a native step"
        t += 0.137


def test_free_flyer_step_to_round_off():
    """The Panda on its spacecraft (the 3-D study): configuration and velocity to 1e-13
    of their size, the base quaternion unit to 1e-15, and far from equal to a step
    that differs (a step of 0.0100001 s gives a different answer)."""
    a, b = _pair("space_robot3d_control2")
    rng = np.random.default_rng(11)
    for q, v, tau in _states(a, rng, 12):
        qa, va = a.rk4_step(0.0, q, v, tau, 0.01)
        qb, vb = b.rk4_step(0.0, q, v, tau, 0.01)
        assert np.abs(qa - qb).max() <= 1e-13 * max(1.0, np.abs(qb).max())
        assert np.abs(va - vb).max() <= 1e-13 * max(1.0, np.abs(vb).max())
        assert abs(np.linalg.norm(qa[3:7]) - 1.0) < 1e-15 * 4
        qc, _ = b.rk4_step(0.0, q, v, tau, 0.0100001)
        assert np.abs(qa - qc).max() > 1e-9


def test_bad_sizes_are_refused_in_one_line():
    a, _ = _pair("space_robot3d_control2")
    nat = a._native
    with pytest.raises(ValueError, match="nq, nv and nv"):
        nat.rk4_free_flyer(a._mixed, a._mixed_data, np.zeros(3), np.zeros(a.nv),
                           np.zeros(a.nv), 0.01)


def test_a_failed_build_says_why(monkeypatch, tmp_path):
    """No compiler: one line naming it, nothing left in the build folder."""
    monkeypatch.setenv("CXX", str(tmp_path / "no-such-g++"))
    monkeypatch.setenv(native.ENV_DIR, str(tmp_path / "builds"))
    with pytest.raises(native.NativeBuildError, match="no C\\+\\+ compiler"):
        native.build()
    left = list((tmp_path / "builds").rglob("*"))
    assert all(p.is_dir() for p in left), left


def test_switched_off_means_the_python_step(monkeypatch):
    monkeypatch.setenv(native.ENV_OFF, "0")
    monkeypatch.setattr(native, "_loaded", {})
    assert native.module() is None
    assert native.status() == {"used": False, "why": "SPACE_DOCKING_NATIVE=0",
                               "path": str(native.path())}
    assert configs(load_scenario("space_robot3d_control2"))[0].model._native is None


def test_control2_law_compiled_to_round_off(monkeypatch):
    """The 3-D control law 2 (task terms, attitude error by log3, null-space damping in
    C++) against the Python law, at states along and around the docking run: efforts to
    1e-9 of their size, the internals (errors, W) to 1e-9."""
    sc = load_scenario("space_robot3d_control2")
    pc, cc_native = configs(sc)
    if not pc.model.has_native:
        pytest.skip(f"native module not available: {native.status()['why']}")
    monkeypatch.setenv(native.ENV_OFF, "0")
    monkeypatch.setattr(native, "_loaded", {})
    _, cc_python = configs(sc)
    rng = np.random.default_rng(5)
    from space_docking.sim.loop import simulate
    traj = simulate(pc.model, cc_native.law, pc.q0, pc.v0, pc.dt, 6.0)
    for k in range(0, len(traj.q), 60):
        q, v = traj.q[k].copy(), traj.v[k] + rng.normal(scale=0.05, size=pc.model.nv)
        ta, ia = cc_native.law(k * pc.dt, q, v, None)
        tb, ib = cc_python.law(k * pc.dt, q, v, None)
        assert np.abs(ta - tb).max() <= 1e-9 * max(1.0, np.abs(tb).max()), k
        ia, ib = dict(ia), dict(ib)
        assert ia.keys() == ib.keys()
        for name in ib:  # errors, distance, V, T, W, speeds, the schedules
            assert abs(ia[name] - ib[name]) <= 1e-9 * max(1.0, abs(ib[name])), (k, name)
        assert np.abs(ta - 1.001 * tb).max() > 0.0


def test_the_plant_says_which_step():
    """The plant's start-up line names the step a Pinocchio model takes (nothing for the
    hand-coded models)."""
    from space_docking.nodes.plant_simulator import _step_note
    a, _ = _pair("space_robot3d_control2")
    assert _step_note(a) == ", compiled step (models/native.cpp)"
    assert _step_note(build_model("elbow_2dof", {})) == ""
