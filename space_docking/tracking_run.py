"""Trajectory-following runs of the elbow arm: the reference and the tracking metrics (no ROS).

The ``ik_trajectory`` node and the in-process :func:`space_docking.run.simulate_scenario`
get their reference from the same two functions here:

- :func:`plan_trajectory` plans the trajectory its parameters describe (model,
  ``trajectory.*``, ``planning.*``) with :func:`space_docking.planning.plan_from_params`;
- :func:`wire_table` (:mod:`space_docking.planning.messages`) is the look-up table as a ``trajectory_msgs/JointTrajectory``
  carries it: positions, velocities and accelerations are float64 (unchanged), times
  become integer nanoseconds (``time_from_start`` as ``sec``/``nanosec``) and are read
  back as ``sec + nanosec 1e-9``, the way a controller node converts them.

So the reference a controller node interpolates over DDS and the one the in-process
loop interpolates are the same numbers, and a lockstep run reproduces
``simulate_scenario`` to round-off.

:func:`tracking_metrics` computes the numbers of a run (see its docstring for the exact
definitions).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from space_docking.errors import ConfigError
from space_docking.models import NAME_SPEC, model_specs
from space_docking.params import resolve
from space_docking.planning import PLANNING_SPECS, TRAJECTORY_SPECS, JointTable, Plan, \
    interpolate, plan_from_params
from space_docking.planning.ik import forward_kinematics
from space_docking.planning.messages import (NS_PER_S, ns_to_times,  # noqa: F401
                                            table_from_message, times_to_ns, wire_table)

ERROR_WINDOW_START = 0.5
"""[s] Tracking errors are taken over ``t >= 0.5 s`` (the start from rest is a transient)."""


# ------------------------------------------------------------------ the wire format
# ------------------------------------------------------------------ planning
IK_TRAJECTORY_SPECS = TRAJECTORY_SPECS + PLANNING_SPECS
"""The ``ik_trajectory`` node's own parameters (besides the shared ``model.*``)."""


def trajectory_specs(model_name: str):
    """Every parameter of the ``ik_trajectory`` node: the model's and the trajectory's."""
    return model_specs(model_name) + IK_TRAJECTORY_SPECS


def planning_model(values: Mapping[str, Any]):
    """The model whose link lengths and joint limits the planner uses."""
    from space_docking.models import model_module
    from space_docking.params import subtree

    name = values.get("model.name", NAME_SPEC.default)
    model = model_module(name).build(subtree(
        {k: v for k, v in values.items() if k.startswith("model.")}, "model"))
    six = values.get("trajectory.type") == "attitude_sweep"
    if not six and not (hasattr(model, "l1") and hasattr(model, "l2")):
        raise ConfigError(f"parameter 'model.name' = {name!r}: ik_trajectory plans for a "
                          "two-link arm; expected elbow_2dof (or trajectory.type "
                          "attitude_sweep for the six-joint arm)")
    return model


def resolve_trajectory_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """Validate the ``ik_trajectory`` parameters (flat dotted names); defaults filled in."""
    name = params.get("model.name", NAME_SPEC.default)
    return resolve(trajectory_specs(name), params, where="ik_trajectory")


def plan_trajectory(values: Mapping[str, Any]) -> tuple[Plan, JointTable]:
    """``(plan, table)`` for validated ik_trajectory values; ``table`` is the wire table
    (:func:`wire_table`), the one published and interpolated. Raises ``PlanningError``
    (one line) when the trajectory is infeasible."""
    p = plan_from_params(values, planning_model(values))
    return p, wire_table(p.table)


def desired_path(table: JointTable, lengths) -> np.ndarray:
    """Tip positions ``(N, 2)`` [m] of the table's joint positions (Eq. 88)."""
    return forward_kinematics(table.positions, lengths)


@dataclass(frozen=True)
class TrackingReference:
    """``ref(t) -> (qd, qd_dot, qd_ddot)``: the wire table interpolated (quintic) at ``t``."""

    plan: Plan
    table: JointTable

    def __call__(self, t):
        return interpolate(self.table, t)


def reference_from_params(params: Mapping[str, Any], plant_config=None) -> TrackingReference:
    """The reference of a scenario's ``ik_trajectory`` node from its flat parameters.

    ``plant_config`` (optional) is checked to command the table's joints.
    """
    values = resolve_trajectory_params(params)
    p, table = plan_trajectory(values)
    if plant_config is not None:
        act = tuple(plant_config.model.actuated_joints)
        if tuple(table.joint_names) != act:
            raise ConfigError(f"joint names disagree: ik_trajectory plans "
                              f"{list(table.joint_names)}, the plant actuates {list(act)}")
    return TrackingReference(p, table)


# ------------------------------------------------------------------ from a bag
@dataclass(frozen=True)
class TableSummary:
    """The numbers of a trajectory known only by its table (a recorded run): peaks of the
    table itself against the plant's limits; branch, time scale and rate policy unknown
    (``None``). Field names as :class:`~space_docking.planning.Plan`'s."""

    peak_velocity: np.ndarray
    peak_acceleration: np.ndarray
    required_scale: float
    limits: Any
    branch: None = None
    time_scale: None = None
    frequency: None = None
    max_frequency: None = None
    rate_policy: None = None

    @property
    def within_rate_limits(self) -> bool:
        return self.required_scale <= 1.0


def table_summary(table: JointTable, model) -> TableSummary:
    from space_docking.planning import JointLimits, required_scale

    limits = JointLimits.from_model(model)
    pv = np.max(np.abs(table.velocities), axis=0)
    pa = np.max(np.abs(table.accelerations), axis=0)
    jumps = bool(np.any(np.diff(table.times) == 0.0))
    k = math.inf if jumps else required_scale(pv, pa, limits)[0]
    return TableSummary(pv, pa, k, limits)


@dataclass(frozen=True)
class SwitchedReference:
    """Several trajectories in one run (re-planned while it ran): from ``switch_times[i]``
    [s] on the reference is ``tables[i]`` (``switch_times[0]`` = -inf)."""

    plan: Any
    tables: tuple
    switch_times: tuple

    @property
    def table(self) -> JointTable:
        return self.tables[-1]

    def __call__(self, t):
        t_arr = np.asarray(t, dtype=float)
        outs = [interpolate(tab, t_arr) for tab in self.tables]
        idx = np.searchsorted(np.asarray(self.switch_times), t_arr, side="right") - 1
        return tuple(np.choose(idx[..., None] if np.ndim(idx) else idx,
                               [o[i] for o in outs]) for i in range(3))


def reference_from_bag(run, bag) -> TrackingReference | SwitchedReference | None:
    """The reference of a recorded run: the ``joint_trajectory`` message(s) in its bag.

    The table is the one the controller interpolated (exactly). The plan's numbers come
    from re-planning the recorded scenario's ``ik_trajectory`` parameters when that gives
    the very same table; otherwise (overrides, a re-plan) from the table alone
    (:func:`table_summary`). With several trajectories the switch to each is put at the
    first state the recorder received after it (approximate: the bag cannot say which
    state the controller answered with the new table). None when the bag has none.
    """
    from space_docking.bag import read_bag

    b = read_bag(bag)
    ns = run.metadata.get("namespace", "").strip("/")
    topic = f"/{ns}/joint_trajectory" if ns else "/joint_trajectory"
    if topic not in b.topics or run.plant is None:
        return None
    joints = tuple(run.plant.model.actuated_joints)
    msgs = b.messages(topic)
    if not msgs:
        return None
    tables = [table_from_message(m, joints) for _, m in msgs]
    summary = table_summary(tables[-1], run.plant.model)
    try:
        from space_docking.scenario import load_scenario
        sc = load_scenario(run.metadata["scenario_path"])
        p, tab = plan_trajectory(resolve_trajectory_params(sc.node_params("ik_trajectory")))
        if all(np.array_equal(getattr(tab, f), getattr(tables[-1], f))
               for f in ("times", "positions", "velocities", "accelerations")):
            summary = p
    except (KeyError, ConfigError):
        pass
    if len(tables) == 1:
        return TrackingReference(summary, tables[0])
    state_topic = f"/{ns}/joint_states" if ns else "/joint_states"
    states = b.messages(state_topic)
    switches = [-math.inf]
    for log_time, _ in msgs[1:]:
        after = [m for lt, m in states if lt > log_time]
        switches.append(math.inf if not after else
                        after[0].header.stamp.sec + after[0].header.stamp.nanosec * 1e-9)
    return SwitchedReference(summary, tuple(tables), tuple(switches))


# ------------------------------------------------------------------ metrics
def _deg(x) -> list[float]:
    return [float(v) for v in np.degrees(np.asarray(x, dtype=float))]


def limit_violations(model, t, q, v, tau) -> dict[str, list[int]]:
    """Samples beyond the plant's joint limits, per joint (lists in actuated-joint order).

    Over every control instant ``t_k`` of the run (all ``K`` samples):

    - ``position``: ``q_k < lower`` or ``q_k > upper`` (Table 10 range);
    - ``velocity``: ``|v_k| > max_velocity``;
    - ``acceleration``: ``|a_k| > max_acceleration`` with ``a_k`` the plant's acceleration
      at the sample under the effort held from it, ``forward_dynamics(q_k, v_k, tau_k,
      t_k)`` (the acceleration just after ``t_k``);

    strict inequalities, no tolerance; ``inf`` limits are never violated.
    """
    t = np.asarray(t, dtype=float)
    q, v, tau = (np.asarray(x, dtype=float) for x in (q, v, tau))
    lim = np.asarray(model.position_limits, dtype=float)
    a = np.asarray(model.forward_dynamics(q, v, tau, t), dtype=float)
    vmax = np.asarray(model.velocity_limits, dtype=float)
    amax = np.asarray(model.acceleration_limits, dtype=float)
    return {
        "position": np.sum((q < lim[:, 0]) | (q > lim[:, 1]), axis=0).astype(int).tolist(),
        "velocity": np.sum(np.abs(v) > vmax, axis=0).astype(int).tolist(),
        "acceleration": np.sum(np.abs(a) > amax, axis=0).astype(int).tolist(),
    }


def tracking_errors(traj, ref) -> np.ndarray:
    """``q - qd`` ``(K, n)`` [rad] at the run's samples (``ref`` interpolated at ``t_k``)."""
    qd, _, _ = ref(traj.t)
    return np.asarray(traj.q, dtype=float) - qd


def tracking_metrics(pc, cc, traj, ref, *, window_start: float = ERROR_WINDOW_START
                     ) -> dict[str, Any]:
    """Metrics of a trajectory-following run (per joint lists in actuated-joint order).

    - ``max_error_deg``, ``rms_error_deg``: ``max |q - qd|`` and ``sqrt(mean (q - qd)^2)``
      over the samples with ``t >= window_start`` (0.5 s) [deg];
    - ``final_error_deg``: ``|q - qd|`` at the last sample [deg];
    - ``peak_effort``: ``max |tau|`` over the run [N m];
    - ``peak_velocity_deg_s``: ``max |v|`` over the run;
    - ``limit_violations``: sample counts beyond position / velocity / acceleration
      limits (:func:`limit_violations`);
    - ``trajectory``: the reference's own numbers: IK branch, time scale applied and
      required, frequency and the largest that fits Table 10, its peak rates, the rate
      policy, the table's span and sample count;
    - ``controller_model``: the controller's model (``model_mismatch``).
    """
    t = np.asarray(traj.t, dtype=float)
    err = tracking_errors(traj, ref)
    win = t >= window_start
    if not np.any(win):  # a run shorter than the window's start: all of it
        win = np.ones_like(t, dtype=bool)
        window_start = float(t[0])
    ew = np.abs(err[win])
    model = pc.model
    n = len(model.actuated_joints)
    act = np.asarray(traj.q, dtype=float)[:, -n:]
    actv = np.asarray(traj.v, dtype=float)[:, -n:]
    p = ref.plan
    out: dict[str, Any] = {
        "joints": list(model.actuated_joints),
        "duration": float(t[-1] - t[0]),
        "samples": int(t.size),
        "error_window_start": float(window_start),
        "max_error_deg": _deg(ew.max(axis=0)),
        "rms_error_deg": _deg(np.sqrt(np.mean(err[win] ** 2, axis=0))),
        "final_error_deg": _deg(np.abs(err[-1])),
        "peak_effort": [float(x) for x in np.abs(traj.tau).max(axis=0)],
        "peak_velocity_deg_s": _deg(np.abs(actv).max(axis=0)),
        "limit_violations": limit_violations(model, t, act, actv, traj.tau),
        "controller_model": cc.values.get("model_mismatch", "matched"),
        "trajectory": {
            "branch": p.branch,
            "time_scale": None if p.time_scale is None else float(p.time_scale),
            "required_time_scale": float(p.required_scale),
            "within_rate_limits": bool(p.within_rate_limits),
            "frequency": p.frequency,
            "max_frequency": p.max_frequency,
            "rate_policy": p.rate_policy,
            "peak_velocity_deg_s": _deg(p.peak_velocity),
            "peak_acceleration_deg_s2": _deg(p.peak_acceleration),
            "start_time": ref.table.start_time,
            "end_time": ref.table.end_time,
            "samples": len(ref.table),
        },
    }
    if getattr(model, "task_dim", 3) == 6 and hasattr(model, "pose"):
        out.update(task_metrics(model, t, act, actv, traj.tau, ref, win))
    if not math.isfinite(out["trajectory"]["required_time_scale"] or 0.0):
        out["trajectory"]["required_time_scale"] = None  # a jump: no time scale fits
    return out


def task_metrics(model, t, q, v, tau, ref, window) -> dict[str, Any]:
    """The six-joint arm's task numbers (a model with a 6-D task and ``pose``):

    - ``attitude_error_deg``, ``position_error_mm``: ``[max, rms]`` over the error window
      of the rotation angle between the model's pose ``pose(q_k)`` and the reference's
      ``pose(qd_k)`` [deg], and of the distance between their centres [mm] (``qd`` the
      table interpolated at ``t_k``: the planned pose to the IK's 1e-9);
    - ``position_margin_deg``: per joint ``min_k min(q_k - lower, upper - q_k)`` [deg];
    - ``velocity_margin``, ``acceleration_margin``: per joint ``1 - max_k |v_k| / v_max``
      and ``1 - max_k |a_k| / a_max`` (``a_k`` as in :func:`limit_violations`); negative
      when a limit was exceeded.
    """
    from space_docking.se3 import angle_between

    qd, _, _ = ref(t)
    idx = np.flatnonzero(window)
    att, pos = [], []
    for k in idx:
        a, b = model.pose(q[k]), model.pose(qd[k])
        att.append(angle_between(a, b))
        pos.append(float(np.linalg.norm(a[:3] - b[:3])))
    att, pos = np.degrees(np.array(att)), 1e3 * np.array(pos)
    lim = np.asarray(model.position_limits, dtype=float)
    acc = np.asarray(model.forward_dynamics(q, v, tau, t), dtype=float)
    margin = np.minimum(q - lim[:, 0], lim[:, 1] - q).min(axis=0)
    return {
        "attitude_error_deg": [float(att.max()), float(np.sqrt(np.mean(att ** 2)))],
        "position_error_mm": [float(pos.max()), float(np.sqrt(np.mean(pos ** 2)))],
        "position_margin_deg": _deg(margin),
        "velocity_margin": [float(x) for x in
                            1.0 - np.abs(v).max(axis=0) / np.asarray(model.velocity_limits)],
        "acceleration_margin": [float(x) for x in 1.0 - np.abs(acc).max(axis=0)
                                / np.asarray(model.acceleration_limits)],
    }


def summarize_tracking(metrics: Mapping[str, Any]) -> str:
    """One line for a terminal: the errors per joint and the trajectory's rate status."""
    j = metrics.get("joints", [])
    err = ", ".join(f"{n} {e:.4g} deg max / {r:.4g} rms" for n, e, r in
                    zip(j, metrics["max_error_deg"], metrics["rms_error_deg"]))
    tr = metrics.get("trajectory", {})
    rate = ("within Table 10 rates" if tr.get("within_rate_limits")
            else f"beyond the rate limits (rate_policy {tr.get('rate_policy')})")
    return (f"{metrics.get('controller', '')} ({metrics.get('controller_model')} model): "
            f"error after {metrics['error_window_start']:g} s {err}; reference {rate}")


__all__ = ["ERROR_WINDOW_START", "IK_TRAJECTORY_SPECS", "SwitchedReference", "TableSummary",
           "TrackingReference", "desired_path", "limit_violations", "ns_to_times",
           "plan_trajectory", "planning_model", "reference_from_bag", "reference_from_params",
           "resolve_trajectory_params", "summarize_tracking", "table_summary", "task_metrics",
           "times_to_ns",
           "tracking_errors", "tracking_metrics", "trajectory_specs", "wire_table"]
