"""Control laws: pure functions of (time, state, setpoint), no ROS.

:func:`law_specs` gives a law's parameter specs, :func:`build_law` the callable
``law(t, q, v, ref) -> (tau, info)`` for the controller's own model; ``info``
holds what the law computed inside (errors, potential V, Lyapunov function W).
"""
from __future__ import annotations

from typing import Any, Mapping

from space_docking.errors import ConfigError
from space_docking.params import ParamSpec

APM_LAWS = ("apm_control0", "apm_control1", "apm_control2")
TRACKING_LAWS = {  # executable name -> law name in control.tracking
    "pd_controller": "pd",
    "pd_feedforward_controller": "pd_feedforward",
    "feedback_linearization_controller": "feedback_linearization",
    "sliding_mode_controller": "sliding_mode",
}
HOLD_LAWS = ("joint_hold",)  # control.hold: a PD joint hold (after docking, in a switch)
LAWS = APM_LAWS + tuple(TRACKING_LAWS) + HOLD_LAWS


def _unknown(name: str) -> ConfigError:
    return ConfigError(f"controller {name!r}: expected one of {', '.join(LAWS)}")


def law_specs(name: str) -> tuple[ParamSpec, ...]:
    """Parameter specs of law ``name`` (its executable name)."""
    if name in APM_LAWS:
        from space_docking.control.apm import SPECS_BY_LAW
        return SPECS_BY_LAW[name]
    if name in TRACKING_LAWS:
        from space_docking.control import tracking
        return tuple(tracking.SPECS_BY_LAW[TRACKING_LAWS[name]])
    if name in HOLD_LAWS:
        from space_docking.control.hold import SPECS
        return SPECS
    raise _unknown(name)


def build_law(name: str, values: Mapping[str, Any], model):
    """The law ``name`` built from validated ``values`` and the controller's ``model``."""
    if name in APM_LAWS:
        from space_docking.control.apm import build_apm_law
        return build_apm_law(name, values, model)
    if name in TRACKING_LAWS:
        from space_docking.control import tracking
        return tracking.build_law(TRACKING_LAWS[name], values, model)
    if name in HOLD_LAWS:
        from space_docking.control.hold import build_hold_law
        return build_hold_law(values, model)
    raise _unknown(name)


def uses_trajectory(name: str) -> bool:
    """Whether the law follows ``joint_trajectory`` (tracking) or a fixed target (APM)."""
    return name in TRACKING_LAWS
