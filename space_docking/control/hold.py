"""``joint_hold``: a PD law that holds the actuated joints where they are (no ROS).

    tau = -Kp (q_a - q_hold) - Kd v_a                                   [N m]

``q_a``, ``v_a``: the actuated joints' positions [rad] and rates [rad/s] (the last
``len(actuated_joints)`` coordinates; a free-floating base is not held, its momentum is
conserved anyway). ``q_hold``: ``hold.positions`` when given, else the actuated positions of
the first state the law answers (in a controller switch: the state at the switch time), kept
in the law's state (:class:`HoldState`), so the same law in process and in the node start
from the same state. With no stiffness (``hold.kp`` = 0) it is a pure joint damper.
``info``: ``hold_error`` (the norm of ``q_a - q_hold``) [rad] and the power ``P = tau . v_a``
[W] (never positive with Kp = 0: the damper only takes energy out).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from space_docking.params import ParamSpec, fail

SPECS = (
    ParamSpec("hold.kp", "double_array", (), "stiffness per actuated joint (one value: all "
              "joints; empty: 0)", "N m/rad", min=0.0),
    ParamSpec("hold.kd", "double_array", description="damping per actuated joint (one "
              "value: all joints)", unit="N m s/rad", min=0.0),
    ParamSpec("hold.positions", "double_array", (), "positions to hold (empty: those of the "
              "first state answered)", "rad"),
)


@dataclass
class HoldState:
    q_hold: np.ndarray | None = None


def _per_joint(name: str, value, n: int) -> np.ndarray:
    arr = np.asarray(value if len(value) else (0.0,), dtype=float)
    if arr.size == 1:
        return np.full(n, float(arr[0]))
    if arr.size != n:
        raise fail(name, list(value), f"1 or {n} values, one per actuated joint")
    return arr


def build_hold_law(values: Mapping[str, Any], model):
    """``law(t, q, v, ref) -> (tau, info)`` with its own :class:`HoldState`."""
    n = len(model.actuated_joints)
    kp = _per_joint("hold.kp", values["hold.kp"], n)
    kd = _per_joint("hold.kd", values["hold.kd"], n)
    given = values["hold.positions"]
    if given and len(given) != n:
        raise fail("hold.positions", list(given), f"{n} values or none")
    state = HoldState(np.asarray(given, dtype=float) if given else None)

    def joint_hold(t, q, v, ref=None):
        qa = np.asarray(q, dtype=float)[-n:]
        va = np.asarray(v, dtype=float)[-n:]
        if state.q_hold is None:
            state.q_hold = qa.copy()
        e = qa - state.q_hold
        tau = -kp * e - kd * va
        return tau, {"hold_error": float(np.linalg.norm(e)), "P": float(tau @ va)}

    joint_hold.state = state
    return joint_hold
