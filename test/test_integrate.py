"""The plant's RK4 step: its two code paths against each other and against a plain RK4.

``plant_step`` steps a model that has ``forward_dynamics_list`` on Python floats
(``plant_step_lists``) and any other model with numpy. Calling ``plant_step`` on the
space robot therefore compares the list path with itself; here the numpy path is
forced by hiding ``forward_dynamics_list`` behind a wrapper, and the two must agree bit
for bit along a closed-loop run (the README's claim). Catches: a stage of either path
with a different weight, time or order of the sums (the numbers would differ in the
last bits or more), a substep count ignored by one path.
"""
from __future__ import annotations

import numpy as np
import pytest

from space_docking.control.apm import SPECS_BY_LAW, build_apm_law
from space_docking.models import build_model
from space_docking.params import resolve
from space_docking.sim.integrate import plant_step, plant_step_lists


class NumpyOnly:
    """The model without ``forward_dynamics_list``: ``plant_step`` takes the numpy path."""

    def __init__(self, model):
        self._m = model

    def forward_dynamics(self, q, v, tau, t=0.0):
        return self._m.forward_dynamics(q, v, tau, t)

    def check_state(self, q, v, t):
        check = getattr(self._m, "check_state", None)
        if check is not None:
            check(q, v, t)


def _rk4_reference(model, t, q, v, tau, h):
    """Textbook RK4 on the stacked state x = (q, v), written independently of sim/."""
    n = q.size

    def f(tt, x):
        return np.concatenate([x[n:], model.forward_dynamics(x[:n], x[n:], tau, tt)])

    x = np.concatenate([q, v])
    k1 = f(t, x)
    k2 = f(t + h / 2, x + h / 2 * k1)
    k3 = f(t + h / 2, x + h / 2 * k2)
    k4 = f(t + h, x + h * k3)
    x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:n], x[n:]


@pytest.mark.parametrize("substeps", [1, 3])
def test_numpy_and_list_paths_agree_bit_for_bit(substeps):
    m = build_model("space_robot")
    assert m.forward_dynamics_list is not None  # the list path is the one plant_step takes
    law = build_apm_law("apm_control1", resolve(SPECS_BY_LAW["apm_control1"],
                                                {"target.pose": [7.0, -1.0, 0.0]}), m)
    q = np.array([0.0, 0.0, 0.0, np.radians(45.0), np.radians(-90.0), 0.0])
    v = np.zeros(6)
    wrapped = NumpyOnly(m)
    dt = 0.01
    ql, vl = q.tolist(), v.tolist()
    for k in range(300):  # 3 s of control 1: the arm accelerates, saturated then not
        tau, _ = law(k * dt, q, v)
        qa, va = plant_step(m, k * dt, q, v, tau, dt, substeps)
        qn, vn = plant_step(wrapped, k * dt, q, v, tau, dt, substeps)
        ql, vl = plant_step_lists(m, k * dt, ql, vl, list(tau), dt, substeps)
        assert np.array_equal(qa, qn) and np.array_equal(va, vn), k
        assert qa.tolist() == ql and va.tolist() == vl, k
        q, v = qa, va
    assert np.abs(v[3:]).max() > 1e-3  # the arm is moving


def test_step_matches_a_textbook_rk4():
    """Both paths against RK4 on the stacked state (the same sums reordered: round-off)."""
    m = build_model("space_robot")
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = np.concatenate([rng.normal(0, 1, 3), rng.uniform(-2, 2, 3)])
        v = rng.normal(0, 0.2, 6)
        tau = rng.normal(0, 10, 3)
        qr, vr = _rk4_reference(m, 0.0, q, v, tau, 0.01)
        for model in (m, NumpyOnly(m)):
            qa, va = plant_step(model, 0.0, q, v, tau, 0.01)
            # measured: equal (0.0); a few ulps of the entries allowed
            np.testing.assert_allclose(qa, qr, rtol=0, atol=1e-15)
            np.testing.assert_allclose(va, vr, rtol=0, atol=1e-15)
