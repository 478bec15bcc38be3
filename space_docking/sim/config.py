"""Configurations of the plant and of a controller, from parameter values (no ROS).

The plant node, the controller nodes and the in-process ``simulate`` path all go
through these functions (:func:`configs`: both of a scenario's), so a parameter means the same thing everywhere and a
bad value fails the same way: one :class:`ConfigError` line naming it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from space_docking.control import build_law, law_specs
from space_docking.errors import ConfigError
from space_docking.models import NAME_SPEC, model_module, model_specs
from space_docking.params import ParamSpec, fail, resolve, subtree
from space_docking.scenario import Scenario

THREAD_PRIORITY_SPEC = ParamSpec(
    "thread_priority", "int", 0, "SCHED_FIFO priority (1-99) for every thread of the node's "
    "process, like ros2_control's thread_priority (real time: 50); 0: normal scheduling. "
    "Needs root, CAP_SYS_NICE or an rtprio limit; refused, the node warns and runs with "
    "normal scheduling", min=0, max=99)

PLANT_SPECS = (
    ParamSpec("mode", "string", "lockstep", "lockstep: wait for each command (reproducible); "
              "realtime: wall-clock timer, latest command held", choices=("lockstep", "realtime")),
    ParamSpec("dt", "double", 0.01, "control period; the effort is held over it", "s",
              min=0.0, min_exclusive=True, max=10.0),
    ParamSpec("substeps", "int", 1, "RK4 steps per control period", min=1, max=100000),
    ParamSpec("duration", "double", 60.0, "simulated time of the run", "s", min=0.0,
              min_exclusive=True),
    ParamSpec("initial_positions", "double_array", description="initial configuration, in "
              "joint_names order (base coordinates first for a free-floating plant)",
              unit="m, rad"),
    ParamSpec("initial_velocities", "double_array", (), "initial velocities (empty: zero)",
              "m/s, rad/s"),
    ParamSpec("effort_limits", "double_array", (), "symmetric effort limit per actuated joint "
              "(empty: none)", "N m or N", min=0.0, min_exclusive=True),
    ParamSpec("effort_limit_policy", "string", "clamp",
              "a command beyond effort_limits is clamped (and counted) or rejected",
              choices=("clamp", "reject")),
    ParamSpec("wall.point", "double_array", (), "a point of the docking wall (empty: no wall): "
              "(x, y) for a planar model, (x, y, z) for a 3-D (URDF) model, where the wall is "
              "a plane", "m", length=None),
    ParamSpec("wall.normal", "double_array", (), "wall normal pointing to the free side; the "
              "signed distance is negative beyond the wall (2 or 3 values, as wall.point)",
              "m"),
    ParamSpec("command_timeout", "double", 5.0, "wall time without an answering command "
              "before the run ends with an error (lockstep) or the effort is zeroed (realtime)",
              "s", min=0.0, min_exclusive=True),
    ParamSpec("startup_timeout", "double", 60.0, "wall time to wait for the first command "
              "(controllers start up)", "s", min=0.0, min_exclusive=True),
    ParamSpec("republish_period", "double", 0.2, "lockstep: re-publish the waiting state after "
              "this wall time without an answer", "s", min=0.0, min_exclusive=True),
    ParamSpec("expected_controller", "string", "", "fully qualified name of the node whose "
              "effort_command is applied (the stack's controllers name themselves in "
              "header.frame_id; launch sets it); a command naming another node is rejected "
              "as foreign_publisher and every other publisher the graph shows on "
              "effort_command is reported. A guard against mistakes and stray nodes, not "
              "authentication (without DDS Security a name can be forged). '': any"),
    ParamSpec("start.wait_for_watcher", "bool", False, "wait for run_watcher/ready before "
              "the first state: a scenario split across hosts, whose other side ends on this "
              "plant's run report (launch --only sets it)"),
    ParamSpec("start.wait_for_recorder", "bool", False, "wait for bag_recorder/ready before "
              "the first state, so a bag holds every message"),
    ParamSpec("start.wait_for_active", "bool", False, "wait before the first state until "
              "expected_controller (a lifecycle node) says 'active' through its get_state "
              "service: its lifecycle manager may activate it after the plant is up (launch "
              "sets it, as it drives the transitions itself)"),
    ParamSpec("pacing.max_recorder_lead", "int", 0, "lockstep with a recorder: hold a state "
              "back while it is more than this many steps ahead of what bag_recorder/progress "
              "says is written, so a fast loop cannot outrun the recorder into dropped "
              "samples (launch sets 200 when it records); 0: no pacing, else at least 50 "
              "(the recorder reports every 20 states)", min=0, max=1_000_000_000),
    ParamSpec("pacing.timeout", "double", 60.0, "wall time a held-back state waits for the "
              "recorder to catch up before the run ends with an error", "s", min=0.0,
              min_exclusive=True),
    ParamSpec("publish.aux_every", "int", 1, "publish end_effector/pose, end_effector/twist, "
              "base/odom and /clock with every N-th state (t = 0, N dt, 2N dt, ... and the "
              "last state); joint_states goes out with every state. 0: never", min=0,
              max=1_000_000_000),
    # --- real time, command validation, faults (issue #6) ---
    ParamSpec("divergence_limit", "double", 1.0e6, "a coordinate or velocity of the state "
              "beyond this (in magnitude) ends the run as a numerical blow-up, like a "
              "non-finite one", "m, rad, m/s, rad/s", min=0.0, min_exclusive=True),
    ParamSpec("warn_period", "double", 1.0, "repeated warnings of one kind (a rejected "
              "command, a stale command) are logged at most once per this wall time, with "
              "the number left out", "s", min=0.0, min_exclusive=True),
    THREAD_PRIORITY_SPEC,
    # --- markers for Foxglove and RViz (issue 17) ---
    ParamSpec("markers.rate", "double", 30.0, "~/markers (visualization_msgs/MarkerArray, "
              "frame world) at most this often in sim time (decimated: every "
              "ceil(1 / (rate dt)) states and the last); 0: no markers", "Hz", min=0.0,
              max=30.0),
    ParamSpec("markers.target", "double_array", (), "the target drawn in ~/markers, with "
              "the straight path to it from the hand's start: (x, y[, yaw]) for a planar "
              "task, (x, y, z[, qx, qy, qz, qw]) for a 3-D one (empty: none; launch sets the "
              "controller's target.pose)", "m, rad"),
    # --- controller switches within a run (issue 17) ---
    ParamSpec("switch.at", "double_array", (), "sim times of controller switches (the "
              "scenario's switch.at; launch passes it)", "s", min=0.0),
    ParamSpec("switch.deactivate", "string_array", (), "per switch: the controller node to "
              "deactivate (lifecycle)"),
    ParamSpec("switch.activate", "string_array", (), "per switch: the controller node to "
              "activate (lifecycle; launch starts it with autostart false, the plant "
              "configures it before the run)"),
    ParamSpec("switch.timeout", "double", 10.0, "wall time a switch may take (both "
              "transitions confirmed) before the run ends with an error", "s", min=0.0,
              min_exclusive=True),
)



def switch_schedule(values: Mapping[str, Any], dt: float, steps: int) -> list[tuple[int, str, str]]:
    """``[(k, deactivate, activate), ...]`` from ``switch.*``: steps in increasing order,
    one node name per switch each. A switch at or after the end of the run (a run shortened
    with ``--set plant_simulator.duration=...``) is never reached and left out."""
    at, off, on = (list(values.get(f"switch.{k}", ())) for k in ("at", "deactivate", "activate"))
    if not (len(at) == len(off) == len(on)):
        raise fail("switch.at", at, f"one time per switch: switch.deactivate has {len(off)}, "
                   f"switch.activate {len(on)} entries")
    out = []
    for i, t in enumerate(at):
        k = int(round(t / dt))
        if abs(k * dt - t) > 1e-9 * max(1.0, t) or k <= 0:
            raise fail("switch.at", at, f"times on the dt = {dt:g} s grid, after 0 s")
        if out and k <= out[-1][0]:
            raise fail("switch.at", at, "increasing times")
        if not off[i] or not on[i] or off[i] == on[i]:
            raise fail("switch.activate", on, "per switch two different controller nodes")
        if k < steps:
            out.append((k, off[i], on[i]))
    return out

ROS2_CONTROL_SPECS = (
    ParamSpec("command_interface", "string", "native", "native: effort_command "
              "(JointState, stamped with the state answered: lockstep or real time); "
              "ros2_control: Float64MultiArray on <ros2_control.effort_controller>/commands "
              "and JointState by name on ros2_control.joint_states, as "
              "JointGroupEffortController and joint_state_broadcaster (real time only)",
              choices=("native", "ros2_control")),
    ParamSpec("ros2_control.effort_controller", "string", "effort_controller", "ros2_control: "
              "the effort controller's name; commands go on <name>/commands"),
    ParamSpec("ros2_control.joints", "string_array", (), "ros2_control: the controller's "
              "'joints' order of the command values (empty: the model's actuated joints)"),
    ParamSpec("ros2_control.joint_states", "string", "/joint_states", "ros2_control: the "
              "joint_state_broadcaster's topic"),
)

AUTOSTART_SPEC = ParamSpec(
    "autostart", "bool", True, "configure and activate the (lifecycle) controller by itself at "
    "start-up; false: wait for a lifecycle manager's transitions (space-docking lifecycle)")

PLANT_SPECS = PLANT_SPECS + ROS2_CONTROL_SPECS

CONTROLLER_SPECS = (
    ParamSpec("state_timeout", "double", 0.0, "realtime: stop commanding when no state came "
              "for this wall time (0: never)", "s", min=0.0),
    ParamSpec("publish_internals", "bool", True, "publish ~/internals (errors, V, W)"),
    ParamSpec("internals_every", "int", 1, "~/internals with the first command and every N-th "
              "after it (1: with every command; the 1 kHz scenarios set 10)", min=1,
              max=1_000_000),
    ParamSpec("start.min_subscribers", "int", 1, "answer the first state only once "
              "effort_command has this many matched subscriptions (and ~/internals one fewer): "
              "2 when a recorder must get every command", min=1, max=100),
    THREAD_PRIORITY_SPEC,
    AUTOSTART_SPEC,
) + ROS2_CONTROL_SPECS

# --- tracking controllers: which model the controller carries (model mismatch) ---------
TRACKING_CONTROLLER_SPECS = (
    ParamSpec("model_mismatch", "string", "nominal",
              "the controller's own model: nominal (the model.* values with the payload frozen "
              "at its constant part, no friction or disturbance: the realistic case) or matched "
              "(the model.* values as given, time-varying payload included)",
              choices=("nominal", "matched")),
)


def _law_extra_specs(law: str) -> tuple[ParamSpec, ...]:
    from space_docking.control import uses_trajectory
    return TRACKING_CONTROLLER_SPECS if uses_trajectory(law) else ()


def _controller_model(model, values: Mapping[str, Any]):
    if values.get("model_mismatch", "matched") == "matched":
        return model
    if not hasattr(model, "nominal"):
        raise fail("model_mismatch", values["model_mismatch"],
                   f"matched: model {type(model).__name__} has no nominal variant")
    return model.nominal()


def _law_values(law: str, values: Mapping[str, Any]) -> Mapping[str, Any]:
    """A tracking law's builder takes its own gains only (it rejects other names)."""
    from space_docking.control import uses_trajectory
    if not uses_trajectory(law):
        return values
    return {s.name: values[s.name] for s in law_specs(law)}
# --- end tracking controllers -----------------------------------------------------------


@dataclass(frozen=True)
class Wall:
    """A straight wall (planar) or a plane (3-D): ``point`` on it, unit ``normal`` towards
    the free side, both of the task's dimension (2 or 3)."""

    point: np.ndarray
    normal: np.ndarray

    def signed_distance(self, p: np.ndarray) -> np.ndarray:
        """Signed distance of points ``p (..., dim)`` [m] (extra columns, e.g. a yaw or a
        quaternion after the position, ignored); negative beyond the wall."""
        return (np.asarray(p)[..., :self.point.size] - self.point) @ self.normal


@dataclass(frozen=True)
class PlantConfig:
    model: Any
    values: dict[str, Any]
    q0: np.ndarray
    v0: np.ndarray
    dt: float
    dt_ns: int
    steps: int
    substeps: int
    effort_limits: np.ndarray | None
    wall: Wall | None


@dataclass(frozen=True)
class ControllerConfig:
    name: str
    model: Any
    values: dict[str, Any]
    law: Callable


def model_from_params(params: Mapping[str, Any]):
    """The model that ``model.*`` in ``params`` describes; the validated values too."""
    name = params.get("model.name", NAME_SPEC.default)
    given = {k: v for k, v in params.items() if k.startswith("model.")}
    values = resolve(model_specs(name), given, where=f"model {name!r}")
    return model_module(name).build(subtree(values, "model")), values


def plant_specs(model_name: str) -> tuple[ParamSpec, ...]:
    return model_specs(model_name) + PLANT_SPECS


def controller_specs(law: str, model_name: str) -> tuple[ParamSpec, ...]:
    return model_specs(model_name) + tuple(law_specs(law)) + CONTROLLER_SPECS + \
        _law_extra_specs(law)


def _wall(values: Mapping[str, Any], dim: int = 2) -> Wall | None:
    point, normal = values["wall.point"], values["wall.normal"]
    if not point and not normal:
        return None
    axes = "(x, y)" if dim == 2 else "(x, y, z)"
    kind = "a planar" if dim == 2 else "a 3-D"
    if len(point) != dim:
        raise fail("wall.point", list(point), f"{dim} values {axes} [m] for {kind} model")
    if len(normal) != dim:
        raise fail("wall.normal", list(normal), f"{dim} values {axes} for {kind} model")
    n = np.asarray(normal, dtype=float)
    norm = float(np.linalg.norm(n))
    if norm < 1e-12:
        raise fail("wall.normal", list(normal), "a non-zero vector")
    return Wall(np.asarray(point, dtype=float), n / norm)


def plant_config(params: Mapping[str, Any]) -> PlantConfig:
    """Validate the plant's parameters (model included) and derive what the loop needs."""
    model, mvalues = model_from_params(params)
    values = resolve(PLANT_SPECS, {k: v for k, v in params.items()
                                   if not k.startswith("model.")}, where="plant_simulator")
    values.update(mvalues)
    n, na = len(model.joint_names), len(model.actuated_joints)
    q0 = np.asarray(values["initial_positions"], dtype=float)
    if q0.size != n:
        raise fail("initial_positions", q0.tolist(), f"{n} values, one per joint "
                   f"({', '.join(model.joint_names)})")
    check_q = getattr(model, "check_configuration", None)
    if check_q is not None:  # e.g. a free-flyer's unit quaternion
        q0 = check_q("initial_positions", q0)
    nv = getattr(model, "nv", n)
    v0 = np.asarray(values["initial_velocities"], dtype=float)
    if v0.size == 0:
        v0 = np.zeros(nv)
    elif v0.size != nv:
        names = getattr(model, "velocity_names", model.joint_names)
        raise fail("initial_velocities", v0.tolist(), f"{nv} values or none" + (
            "" if nv == n else f" ({', '.join(names)})"))
    lim = values["effort_limits"]
    if lim and len(lim) != na:
        raise fail("effort_limits", list(lim), f"{na} values, one per actuated joint "
                   f"({', '.join(model.actuated_joints)}), or none")
    dt_ns = int(round(values["dt"] * 1e9))
    if dt_ns < 1:
        raise fail("dt", values["dt"], "at least 1 ns")
    steps = int(round(values["duration"] * 1e9)) // dt_ns
    if steps < 1:
        raise fail("duration", values["duration"], f">= dt = {values['dt']} s")
    if 0 < values["pacing.max_recorder_lead"] < 50:
        raise fail("pacing.max_recorder_lead", values["pacing.max_recorder_lead"],
                   "0 (no pacing) or at least 50 steps (the recorder reports every 20)")
    return PlantConfig(model, values, q0, v0, dt_ns * 1e-9, dt_ns, steps, values["substeps"],
                       np.asarray(lim, dtype=float) if lim else None,
                       _wall(values, 3 if getattr(model, "task_dim", 3) == 6 else 2))


def controller_config(law: str, params: Mapping[str, Any]) -> ControllerConfig:
    """Validate a controller's parameters: its own model, its law's gains and target."""
    model, mvalues = model_from_params(params)
    rest = {k: v for k, v in params.items() if not k.startswith("model.")}
    values = resolve(tuple(law_specs(law)) + CONTROLLER_SPECS + _law_extra_specs(law), rest,
                     where=law)
    values.update(mvalues)
    model = _controller_model(model, values)
    try:
        fn = build_law(law, _law_values(law, values), model)
    except ConfigError:
        raise
    return ControllerConfig(law, model, values, fn)


Overrides = Mapping[str, Mapping[str, Any]]
"""Per-node parameter overrides: ``{node: {dotted name: value}}``."""


def configs(scenario: Scenario, overrides: Overrides | None = None):
    """Validated plant and controller configurations of ``scenario``."""
    overrides = overrides or {}
    ctrl = scenario.controller
    if ctrl is None:
        raise ConfigError(f"scenario '{scenario.name}': no controller among its nodes "
                          f"{scenario.nodes}")
    pparams = {**scenario.node_params("plant_simulator"),
               **overrides.get("plant_simulator", {})}
    cparams = {**scenario.node_params(ctrl), **overrides.get(ctrl, {})}
    pc = plant_config(pparams)
    cc = controller_config(ctrl, cparams)
    if list(cc.model.joint_names) != list(pc.model.joint_names):
        raise ConfigError(f"joint names disagree: plant {list(pc.model.joint_names)}, "
                          f"{ctrl} {list(cc.model.joint_names)}")
    return pc, cc
