"""Trajectory and planning parameters, declared once (for a trajectory node or a scenario).

``trajectory.type`` picks one of ``sinusoid`` (Eq. 89), ``step`` (the thesis' joint
step), ``line`` (Cartesian, quintic time law) or ``waypoints``; each reads only its own
``trajectory.<type>.*`` block. Task-plane values are in metres; joint angles in
degrees (as Tables 9 and 10), converted to radians here. ``planning.*`` sets the
sampling and the rate-limit policy of :func:`space_docking.planning.plan`.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

from space_docking.params import ParamSpec, fail
from space_docking.planning.plan import RATE_POLICIES, Plan, plan
from space_docking.planning.trajectories import JointStep, Line, Sinusoid, Waypoints

TRAJECTORY_TYPES = ("sinusoid", "step", "line", "waypoints", "attitude_sweep")

TRAJECTORY_SPECS = (
    ParamSpec("trajectory.type", "string", "sinusoid", "reference trajectory",
              choices=TRAJECTORY_TYPES),
    ParamSpec("trajectory.sinusoid.center", "double_array", (1.346, -0.3),
              "centre (y, z) of Eq. (89)", "m", length=2),
    ParamSpec("trajectory.sinusoid.amplitude", "double_array", (0.5, 0.8),
              "amplitudes (y, z) of Eq. (89)", "m", length=2),
    ParamSpec("trajectory.sinusoid.frequency", "double", 1.0, "frequency f of Eq. (89)", "Hz",
              min=0.0, min_exclusive=True),
    ParamSpec("trajectory.sinusoid.phase", "double_array", (0.0, 0.0), "phases (y, z)", "rad",
              length=2),
    ParamSpec("trajectory.step.start", "double_array", (0.0, -90.0),
              "joint configuration before the step (our choice; the thesis does not give it)",
              "deg", length=2),
    ParamSpec("trajectory.step.target", "double_array", (50.0, -60.0),
              "joint configuration after the step (thesis: q1 -> 50 deg, q2 -> -60 deg)", "deg",
              length=2),
    ParamSpec("trajectory.step.time", "double", 0.0, "time of the step", "s", min=0.0),
    ParamSpec("trajectory.step.smooth", "bool", False,
              "a quintic rest-to-rest move over rise_time instead of a jump"),
    ParamSpec("trajectory.step.rise_time", "double", 1.5,
              "duration of the smooth step (>= 1.07 s keeps the thesis step in Table 10)", "s",
              min=0.0, min_exclusive=True),
    ParamSpec("trajectory.line.start", "double_array", (1.8, 0.3), "tip start (y, z)", "m",
              length=2),
    ParamSpec("trajectory.line.end", "double_array", (1.2, -0.6), "tip end (y, z)", "m",
              length=2),
    ParamSpec("trajectory.line.time", "double", 0.0, "start time of the motion", "s", min=0.0),
    ParamSpec("trajectory.line.duration", "double", 2.0, "duration of the motion", "s",
              min=0.0, min_exclusive=True),
    ParamSpec("trajectory.waypoints.space", "string", "cartesian",
              "waypoints as tip points (y, z) [m] or joint angles [deg]",
              choices=("cartesian", "joint")),
    ParamSpec("trajectory.waypoints.times", "double_array", (0.0, 1.0, 2.0),
              "waypoint times, strictly increasing", "s"),
    ParamSpec("trajectory.waypoints.points", "double_array", (1.8, 0.3, 1.4, 0.0, 1.2, -0.6),
              "waypoints, flattened pairs (y0, z0, y1, z1, ...) or (q1, q2, ...)", "m or deg"),
    ParamSpec("trajectory.waypoints.blend", "string", "stop",
              "stop: rest-to-rest quintics; spline: C2 cubic spline through them",
              choices=("stop", "spline")),
    # the six-joint arm (model.name: mta6): a pose path of the wind-tunnel model
    ParamSpec("trajectory.attitude_sweep.angle", "string", "alpha",
              "the angle swept with the model's centre held: alpha (angle of attack, about "
              "the world's x) or beta (sideslip, about the world's z)", choices=("alpha", "beta")),
    ParamSpec("trajectory.attitude_sweep.range", "double_array", (-10.0, 20.0),
              "the swept angle's start and far end (start -> end -> start over the period)",
              "deg", length=2),
    ParamSpec("trajectory.attitude_sweep.period", "double", 4.0,
              "time of one sweep there and back (1 - cos profile, at rest at both ends)", "s",
              min=0.0, min_exclusive=True),
    ParamSpec("trajectory.attitude_sweep.other", "double", 0.0,
              "the other angle (beta when alpha is swept, and back), held", "deg"),
    ParamSpec("trajectory.attitude_sweep.home", "double_array",
              (0.0, 10.0, 0.0, 50.0, -60.0, 0.0),
              "the arm's configuration at alpha = beta = 0 (kinematic order): its pose of the "
              "model is the reference (centre and attitude) and the IK's first seed", "deg"),
    ParamSpec("trajectory.attitude_sweep.center_offset", "double_array", (0.0, 0.0, 0.0),
              "the held centre's offset from the home pose's, world axes", "m", length=3),
)

PLANNING_SPECS = (
    ParamSpec("planning.duration", "double", 3.0, "time covered by the table (before scaling)",
              "s", min=0.0, min_exclusive=True),
    ParamSpec("planning.dt", "double", 1e-3, "sample period of the table", "s", min=0.0,
              min_exclusive=True),
    ParamSpec("planning.rate_policy", "string", "reject",
              "against Table 10 rate limits: reject (an error), time_scale (slow the whole "
              "trajectory until it fits) or ignore", choices=RATE_POLICIES),
    ParamSpec("planning.branch", "string", "auto",
              "IK branch: auto (the one inside the position limits), plus or minus",
              choices=("auto", "plus", "minus")),
    ParamSpec("planning.singular_tolerance", "double", 1e-3,
              "smallest |sin q2| = |det J| / (l1 l2) accepted on a Cartesian path", min=0.0),
)


def build_trajectory(values: Mapping[str, Any]):
    """The trajectory described by validated :data:`TRAJECTORY_SPECS` values."""
    v, kind = values, values["trajectory.type"]
    if kind == "sinusoid":
        return Sinusoid(tuple(v["trajectory.sinusoid.center"]),
                        tuple(v["trajectory.sinusoid.amplitude"]),
                        v["trajectory.sinusoid.frequency"], tuple(v["trajectory.sinusoid.phase"]))
    if kind == "step":
        return JointStep(tuple(math.radians(a) for a in v["trajectory.step.start"]),
                         tuple(math.radians(a) for a in v["trajectory.step.target"]),
                         t0=v["trajectory.step.time"], smooth=v["trajectory.step.smooth"],
                         rise_time=v["trajectory.step.rise_time"])
    if kind == "line":
        return Line(tuple(v["trajectory.line.start"]), tuple(v["trajectory.line.end"]),
                    duration=v["trajectory.line.duration"], t0=v["trajectory.line.time"])
    times, flat = v["trajectory.waypoints.times"], v["trajectory.waypoints.points"]
    space = v["trajectory.waypoints.space"]
    if len(flat) != 2 * len(times):
        raise fail("trajectory.waypoints.points", list(flat),
                   f"{2 * len(times)} values, a pair per time in trajectory.waypoints.times")
    if len(times) < 2 or any(b <= a for a, b in zip(times, times[1:])):
        raise fail("trajectory.waypoints.times", list(times), ">= 2 strictly increasing times")
    conv = math.radians if space == "joint" else float
    points = tuple((conv(flat[2 * i]), conv(flat[2 * i + 1])) for i in range(len(times)))
    return Waypoints(tuple(times), points, space, v["trajectory.waypoints.blend"])


def plan_from_params(values: Mapping[str, Any], model) -> Plan:
    """Plan the trajectory of validated :data:`TRAJECTORY_SPECS` + :data:`PLANNING_SPECS`
    values for ``model``."""
    if values["trajectory.type"] == "attitude_sweep":
        return _plan_attitude_sweep(values, model)
    branch = values["planning.branch"]
    return plan(build_trajectory(values), model, duration=values["planning.duration"],
                dt=values["planning.dt"], rate_policy=values["planning.rate_policy"],
                branch=None if branch == "auto" else branch,
                singular_tolerance=values["planning.singular_tolerance"])


def _plan_attitude_sweep(values: Mapping[str, Any], model) -> Plan:
    """A pose path of the six-joint arm (:mod:`space_docking.planning.pose`)."""
    import numpy as np

    from space_docking.planning.pose import AttitudeSweep, plan_pose

    v = values
    if not hasattr(model, "frame_kinematics") or getattr(model, "task_dim", 0) != 6:
        raise fail("trajectory.type", "attitude_sweep", "a model with a 6-D task and six "
                   "actuated joints (model.name: mta6, every joint actuated)")
    home = v["trajectory.attitude_sweep.home"]
    n = len(model.actuated_joints)
    if len(home) != n:
        raise fail("trajectory.attitude_sweep.home", list(home), f"{n} joint angles [deg] ("
                   + ", ".join(model.actuated_joints) + ")")
    q0 = np.radians(np.asarray(home, dtype=float))
    lim = np.asarray(model.position_limits)
    bad = np.flatnonzero((q0 < lim[:, 0]) | (q0 > lim[:, 1]))
    if bad.size:
        j = int(bad[0])
        raise fail("trajectory.attitude_sweep.home", list(home), f"joint "
                   f"{model.actuated_joints[j]!r} at {home[j]:g} deg inside its limits "
                   f"[{math.degrees(lim[j, 0]):g}, {math.degrees(lim[j, 1]):g}] deg")
    p, R, _, _ = model.frame_kinematics(q0)
    a0, a1 = (math.radians(x) for x in v["trajectory.attitude_sweep.range"])
    traj = AttitudeSweep(tuple(p + np.asarray(v["trajectory.attitude_sweep.center_offset"])),
                         tuple(map(tuple, R)), v["trajectory.attitude_sweep.angle"], a0, a1,
                         v["trajectory.attitude_sweep.period"],
                         math.radians(v["trajectory.attitude_sweep.other"]))
    return plan_pose(traj, model, duration=v["planning.duration"], dt=v["planning.dt"],
                     rate_policy=v["planning.rate_policy"], home=q0,
                     singular_tolerance=v["planning.singular_tolerance"])


def pose_trajectory(values: Mapping[str, Any], model):
    """The :class:`~space_docking.planning.pose.AttitudeSweep` of validated values (the
    target poses of a run's metrics), None for the other trajectory types."""
    import numpy as np

    from space_docking.planning.pose import AttitudeSweep

    v = values
    if v["trajectory.type"] != "attitude_sweep":
        return None
    q0 = np.radians(np.asarray(v["trajectory.attitude_sweep.home"], dtype=float))
    p, R, _, _ = model.frame_kinematics(q0)
    a0, a1 = (math.radians(x) for x in v["trajectory.attitude_sweep.range"])
    return AttitudeSweep(tuple(p + np.asarray(v["trajectory.attitude_sweep.center_offset"])),
                         tuple(map(tuple, R)), v["trajectory.attitude_sweep.angle"], a0, a1,
                         v["trajectory.attitude_sweep.period"],
                         math.radians(v["trajectory.attitude_sweep.other"]))
