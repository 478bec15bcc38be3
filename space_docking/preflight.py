"""Checks before a docking run: is the target in reach, the start on the free side of the
wall, the speed schedule made for this path, the duration long enough?

A scenario of one's own fails in ways the run itself reports only at the end ("not
docked" after 40 s). :func:`inspect_docking` looks at the start configuration, the target,
the wall and control 2's schedule before anything runs; ``space-docking inspect SCENARIO``
prints what it finds, and ``simulate``/``launch`` print its warnings and refuse what
cannot work (the start behind the wall: precontact from t = 0).

Numbers only, no ROS: the model's ``end_effector`` and a least-squares inverse kinematics
over the actuated coordinates, the base held at its start pose.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from space_docking.control.apm import SpeedSchedule
from space_docking.errors import ConfigError

REACH_TOLERANCE = 1e-3  # [m] the docked tolerance: a target farther than this is not reached
SCHEDULE_TOLERANCE = 0.05  # relative mismatch of ep_ini and the path length that is warned
SCHEDULE_TIME_SHARE = 0.85
"""A run shorter than this share of the schedule's time to 1 mm is warned: the shipped control-2
run of the space robot docks at 0.96 of :func:`schedule_time` (95.7 s of 100.0 s)."""
PAPER_FRACTIONS = (0.25, 0.75, 1.0)  # Table 3: ep1, ep2, ep_ini = 0.3536, 1.0607, 1.4142 m


@dataclass
class Inspection:
    """What :func:`inspect_docking` found; ``warnings`` and ``errors`` are one line each."""

    start_pose: np.ndarray
    target: np.ndarray | None
    path_length: float | None = None
    direction: np.ndarray | None = None
    closest_position: float | None = None  # [m] the nearest the hand gets to the target xy
    closest_pose: np.ndarray | None = None
    attitude_error: float | None = None  # [rad] at the best pose reaching the position
    arm: dict[str, Any] = field(default_factory=dict)
    start_wall_distance: float | None = None
    target_wall_distance: float | None = None
    schedule: tuple[float, float, float] | None = None
    suggested_breakpoints: tuple[float, float, float] | None = None
    schedule_time: float | None = None
    duration: float | None = None
    warnings: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)


def _least_squares(residual, x0, lo, hi, iters: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Levenberg-Marquardt with a forward-difference Jacobian, iterates clipped to
    ``[lo, hi]``: ``(x, residual(x))`` (numpy only; scipy.optimize's import alone took
    1.1 s, more than a short run)."""
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    r = residual(x)
    lam = 1e-3
    for _ in range(iters):
        J = np.empty((r.size, x.size))
        for j in range(x.size):
            h = 1e-7 * max(1.0, abs(x[j]))
            xh = x.copy()
            xh[j] += h
            J[:, j] = (residual(xh) - r) / h
        g = J.T @ r
        if np.linalg.norm(g) < 1e-14:
            break
        A = J.T @ J
        while True:
            step = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-12), -g)
            xn = np.clip(x + step, lo, hi)
            rn = residual(xn)
            if rn @ rn < r @ r:
                x, r, lam = xn, rn, max(lam / 3.0, 1e-12)
                break
            lam *= 4.0
            if lam > 1e12:
                return x, r
        if np.linalg.norm(step) < 1e-13 * (1.0 + np.linalg.norm(x)):
            break
    return x, r


def _ik(model, q0: np.ndarray, target: np.ndarray, with_attitude: bool, seed: int = 0):
    """The actuated coordinates that bring the hand nearest ``target``, base held at q0:
    ``(score, q, position residual)`` over a few starts (q0 and seeded perturbations)."""
    names = list(model.joint_names)
    idx = [names.index(j) for j in model.actuated_joints]
    lim = getattr(model, "position_limits", None)
    if lim is not None:
        lim = np.asarray(lim, dtype=float)
        span = lim[:, 1] - lim[:, 0]
        lo, hi = lim[:, 0] + 1e-6 * span, lim[:, 1] - 1e-6 * span
    else:
        lo, hi = np.full(len(idx), -np.inf), np.full(len(idx), np.inf)

    def residual(x):
        q = q0.copy()
        q[idx] = x
        p = model.end_effector(q)
        r = [p[0] - target[0], p[1] - target[1]]
        if with_attitude:
            r.append(math.remainder(p[2] - target[2], 2 * math.pi))  # 1 rad weighs as 1 m
        return np.asarray(r, dtype=float)

    rng = np.random.default_rng(seed)
    x0 = np.clip(q0[idx], lo, hi)
    starts = [x0]
    for _ in range(8):
        if np.isfinite(lo).all():
            starts.append(rng.uniform(lo, hi))
        else:
            starts.append(x0 + rng.uniform(-math.pi, math.pi, len(idx)))
    best = (math.inf, None, math.inf)
    for x in starts:
        try:
            xs, fun = _least_squares(residual, x, lo, hi)
        except Exception:  # noqa: BLE001 - a model that cannot evaluate there: next start
            continue
        score = float(np.linalg.norm(fun))
        if score < best[0]:
            q = q0.copy()
            q[idx] = xs
            best = (score, q, float(np.linalg.norm(fun[:2])))
        if score < 1e-9:
            break
    if best[1] is None:
        return math.inf, q0, math.inf
    return best


def schedule_time(sched, d0: float, d_end: float = REACH_TOLERANCE) -> float:
    """Time [s] the schedule ``vd(d)`` (Eq. 35) takes from ``d0`` down to ``d_end``:
    ``int_{d_end}^{d0} dd / vd(d)``, piece by piece in closed form (linear below e1,
    plateau to e2, the ramp to e_ini, v_min beyond); inf when vd is zero on the way."""
    e1, e2, ei, vM, vm = sched.e1, sched.e2, sched.e_ini, sched.v_max, sched.v_min
    if d0 <= d_end:
        return 0.0
    if vM <= 0.0:
        return math.inf

    def part(a, b):  # [a, b] clipped to the path
        return max(a, d_end), min(b, d0)

    total = 0.0
    a, b = part(0.0, e1)
    if b > a:
        total += e1 / vM * math.log(b / a)
    a, b = part(e1, e2)
    if b > a:
        total += (b - a) / vM
    a, b = part(e2, ei)
    if b > a:
        if vM == vm:
            total += (b - a) / vM
        else:
            slope = (vM - vm) / (ei - e2)  # vd falls by this per metre
            va, vb = vM - slope * (a - e2), vM - slope * (b - e2)
            if vb <= 0.0:
                return math.inf
            total += math.log(va / vb) / slope
    a, b = part(ei, math.inf)
    if b > a:
        if vm <= 0.0:
            return math.inf
        total += (b - a) / vm
    return total


def _vec(p) -> str:
    return ", ".join(f"{float(c):.4f}" for c in p)


def inspect_docking(pc, cc) -> Inspection:
    """Look at a docking run's configuration (``PlantConfig``, ``ControllerConfig``).

    Planar plants (pose ``(x, y, yaw)``) get every check; a 3-D plant (pose = position +
    unit quaternion) gets the wall, path and schedule checks, its reach is not searched
    here (the 3-D study checks its start and port by inverse kinematics in its tests)."""
    model, q0 = pc.model, np.asarray(pc.q0, dtype=float)
    start = np.asarray(model.end_effector(q0), dtype=float)
    planar = start.size == 3
    dim = 2 if planar else 3  # position components of a pose
    target = cc.values.get("target.pose") if cc is not None else None
    ins = Inspection(start, None if target is None else np.asarray(target, dtype=float))
    ins.duration = pc.steps * pc.dt
    if hasattr(model, "joint_positions") and hasattr(model, "lengths"):
        joints = model.joint_positions(q0)
        ins.arm = {"joint1": joints[1], "arm_length": float(np.sum(model.lengths[1:]))}
    if pc.wall is not None:
        ins.start_wall_distance = float(pc.wall.signed_distance(start[:dim]))
        if ins.start_wall_distance < -REACH_TOLERANCE:
            n = pc.wall.normal
            ins.errors.append(
                f"parameter 'wall.normal' = [{', '.join(f'{c:.4g}' for c in n)}]: the start of "
                f"the hand ({_vec(start[:dim])}) m is {-ins.start_wall_distance:.4f} m "
                "beyond the wall (signed distance < 0: precontact from t = 0); expected the "
                f"normal to point to the free side, where the hand starts: "
                f"[{', '.join(f'{-c:.4g}' for c in n)}]?")
    if ins.target is None:
        return ins
    tgt = ins.target
    delta = tgt[:dim] - start[:dim]
    ins.path_length = float(np.linalg.norm(delta))
    ins.direction = delta / ins.path_length if ins.path_length > 0 else None
    if pc.wall is not None:
        ins.target_wall_distance = float(pc.wall.signed_distance(tgt[:dim]))
        if ins.target_wall_distance < -REACH_TOLERANCE and not ins.errors:
            ins.warnings.append(
                f"target.pose ({_vec(tgt[:dim])}) is {-ins.target_wall_distance:.4f} m "
                "beyond the wall: the hand must cross it (precontact) to dock; put the "
                "target on the wall or in front of it")
    if planar:
        _check_reach(ins, model, q0, cc)
    if cc is not None and cc.name == "apm_control2" and "schedule.breakpoints" in cc.values:
        bp = tuple(float(b) for b in cc.values["schedule.breakpoints"])
        ins.schedule = bp
        d0 = ins.path_length
        scale = d0 / bp[2] if bp[2] > 0 else 1.0
        ins.suggested_breakpoints = tuple(round(b * scale, 4) for b in bp)
        if d0 > 0 and abs(bp[2] - d0) > SCHEDULE_TOLERANCE * d0:
            what = "longer" if bp[2] > d0 else "shorter"
            ins.warnings.append(
                f"schedule.breakpoints = [{bp[0]:g}, {bp[1]:g}, {bp[2]:g}] end at ep_ini = "
                f"{bp[2]:g} m, {what} than the path ({d0:.4f} m from start to target): the "
                "speed schedule was made for another path; scaled to this one: "
                f"[{', '.join(f'{b:g}' for b in ins.suggested_breakpoints)}]")
        try:
            sched = SpeedSchedule(*bp, cc.values["schedule.v_max"], cc.values["schedule.v_min"])
            ins.schedule_time = schedule_time(sched, d0)
        except ConfigError:
            ins.schedule_time = None
        if ins.schedule_time is not None and ins.duration < SCHEDULE_TIME_SHARE * ins.schedule_time:
            ins.warnings.append(
                f"duration = {ins.duration:g} s is shorter than the speed schedule needs to "
                f"bring the hand from {d0:.4f} m to 1 mm of the target (about "
                f"{ins.schedule_time:.0f} s): the run will end before docking")
    return ins


def _check_reach(ins: Inspection, model, q0, cc) -> None:
    """A planar target's reach and attitude, by least squares from the start (base held)."""
    tgt = ins.target
    pos_res, _, _ = _ik(model, q0, tgt, with_attitude=False)
    ins.closest_position = pos_res
    if pos_res > REACH_TOLERANCE:
        extra = ""
        if ins.arm:
            d1 = float(np.hypot(*(tgt[:2] - ins.arm["joint1"])))
            extra = (f"; joint 1 is at ({ins.arm['joint1'][0]:.3f}, {ins.arm['joint1'][1]:.3f}) "
                     f"m, {d1:.3f} m from the target, and the arm is "
                     f"{ins.arm['arm_length']:.3f} m long")
        free = " (base held at its start pose)" if getattr(model, "free_floating", False) else ""
        ins.warnings.append(f"target.pose ({tgt[0]:.4f}, {tgt[1]:.4f}) is out of reach{free}: "
                            f"the hand gets no nearer than {pos_res:.4f} m{extra}")
    else:
        score, qbest, _ = _ik(model, q0, tgt, with_attitude=True)
        pose = np.asarray(model.end_effector(qbest), dtype=float)
        ins.closest_pose = pose
        ins.attitude_error = abs(math.remainder(pose[2] - tgt[2], 2 * math.pi))
        ktheta = cc.values.get("gains.ktheta", 0.0) or 0.0
        if ins.attitude_error > math.radians(0.5) and ktheta > 0:
            ins.warnings.append(
                f"target.pose yaw {math.degrees(tgt[2]):.2f} deg cannot be held at the target "
                f"position: the nearest attitude there is {math.degrees(pose[2]):.2f} deg "
                f"({math.degrees(ins.attitude_error):.2f} deg off)")


def refuse_or_warn(pc, cc, warn) -> Inspection:
    """Raise ConfigError for what cannot work; call ``warn(line)`` for each warning."""
    ins = inspect_docking(pc, cc)
    if ins.errors:
        raise ConfigError(ins.errors[0])
    for w in ins.warnings:
        warn(w)
    return ins


def suggest(start_pose, d: float) -> str:
    """Target, wall and control-2 breakpoints for a path of ``d`` metres along the hand's
    axis from ``start_pose`` (the lines ``inspect --path D`` prints, ready for YAML).
    Planar poses only: a 3-D pose has no single "hand's axis" to go along."""
    if len(start_pose) != 3:
        raise ConfigError(f"inspect --path {d:g}: a planar plant's start pose (x, y, yaw) is "
                          f"needed; this plant's pose has {len(start_pose)} values (3-D)")
    x, y, yaw = (float(v) for v in start_pose)
    c, s = math.cos(yaw), math.sin(yaw)
    tx, ty = x + d * c, y + d * s
    return "\n".join([
        f"for a {d:g} m path along the hand's axis:",
        f"  target: {{pose: [{tx:.4f}, {ty:.4f}, {yaw!r}]}}   # apm_control1/2",
        f"  wall: {{point: [{tx:.4f}, {ty:.4f}], normal: [{-c:.4f}, {-s:.4f}]}}   "
        "# plant_simulator",
        "  schedule: {breakpoints: [" + ", ".join(f"{f * d:.4g}" for f in PAPER_FRACTIONS)
        + "]}   # apm_control2 (Table 3's proportions)"])


def _xy(p) -> str:
    return f"({p[0]:.4f}, {p[1]:.4f}) m"


def _pose(p) -> str:
    """A planar pose ``(x, y, yaw)`` or a 3-D one (position + quaternion x, y, z, w)."""
    if len(p) == 3:
        return f"{_xy(p)}, yaw {math.degrees(p[2]):.2f} deg ({p[2]:.6f} rad)"
    return f"({_vec(p[:3])}) m, attitude quaternion (x, y, z, w) ({_vec(p[3:7])})"


def describe(ins: Inspection, pc, cc) -> str:
    """The text of ``space-docking inspect``."""
    model = pc.model
    lines = ["start configuration: "
             + ", ".join(f"{n} = {v:.4f}" for n, v in zip(model.joint_names, pc.q0))]
    dim = 2 if len(ins.start_pose) == 3 else 3
    lines.append(f"start end-effector pose: {_pose(ins.start_pose)}")
    if ins.arm:
        j1 = ins.arm["joint1"]
        lines.append(f"reach: joint 1 at {_xy(j1)}, arm length {ins.arm['arm_length']:.3f} m "
                     f"(hand {float(np.hypot(*(ins.start_pose[:2] - j1))):.3f} m from joint 1 "
                     "at the start)")
    if ins.target is not None:
        t = ins.target
        lines.append(f"target: {_pose(t)}; path {ins.path_length:.4f} m" + (
                         f" along ({_vec(ins.direction)})" if ins.direction is not None else ""))
        if ins.arm:
            lines.append(f"target from joint 1: "
                         f"{float(np.hypot(*(t[:2] - ins.arm['joint1']))):.3f} m")
        if dim == 3:
            lines.append("in reach: not searched for a 3-D plant (check the port by inverse "
                         "kinematics)")
        elif ins.closest_position is not None:
            lines.append("in reach: " + ("yes" if ins.closest_position <= REACH_TOLERANCE
                                         else f"no, the hand gets no nearer than "
                                              f"{ins.closest_position:.4f} m")
                         + (" (base held at its start pose)"
                            if getattr(model, "free_floating", False) else ""))
    if pc.wall is not None:
        lines.append(f"wall: point ({_vec(pc.wall.point)}) m, normal ({_vec(pc.wall.normal)}); "
                     f"signed distance of the start "
                     f"{ins.start_wall_distance:.4f} m" + (
                         f", of the target {ins.target_wall_distance:.4f} m"
                         if ins.target_wall_distance is not None else ""))
    if ins.target is not None and ins.direction is not None:
        n = -ins.direction
        lines.append(f"a wall through the target, square to the path: point "
                     f"({_vec(ins.target[:dim])}) m, normal ({_vec(n)})")
    if ins.schedule is not None:
        lines.append(f"schedule.breakpoints: [{', '.join(f'{b:g}' for b in ins.schedule)}]; "
                     f"for this path: [{', '.join(f'{b:g}' for b in ins.suggested_breakpoints)}]"
                     + (f"; the schedule takes about {ins.schedule_time:.0f} s to 1 mm "
                        f"(duration {ins.duration:g} s)" if ins.schedule_time else ""))
    elif ins.path_length:
        d = ins.path_length
        lines.append("control 2 schedule for this path (Table 3's proportions): "
                     f"breakpoints [{', '.join(f'{f * d:.4g}' for f in PAPER_FRACTIONS)}]")
    for e in ins.errors:
        lines.append(f"error: {e}")
    for w in ins.warnings:
        lines.append(f"warning: {w}")
    if not ins.errors and not ins.warnings:
        lines.append("no problem found")
    return "\n".join(lines)


__all__ = ["Inspection", "inspect_docking", "refuse_or_warn", "describe", "schedule_time",
           "suggest"]
