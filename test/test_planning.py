"""Planning for the elbow arm: IK branches, limits, rates, policies, tables, workspace."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from space_docking.errors import ConfigError
from space_docking.models import build_model
from space_docking.params import resolve
from space_docking.planning import (PLANNING_SPECS, TRAJECTORY_SPECS, JointLimits, JointStep,
                                    JointTable, Line, PlanningError, Sinusoid, Waypoints,
                                    build_trajectory, forward_kinematics, in_workspace,
                                    interpolate, inverse_kinematics, joint_rates,
                                    load_arm_limits, plan, plan_from_params, plot_workspace,
                                    reachable_workspace, solve_path)

L = (1.354, 0.808)  # Table 9 [m]
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def arm():
    return build_model("elbow_2dof")


@pytest.fixture(scope="module")
def limits(arm):
    return JointLimits.from_model(arm)


def wide_limits(wrist=(-360.0, 360.0)):
    """Both joints free over +-360 deg (and wrist as given), no rate limits."""
    return JointLimits(("elbow_pitch", "wrist_pitch"), np.radians([-360.0, wrist[0]]),
                       np.radians([360.0, wrist[1]]), np.inf, np.inf, np.inf)


# ---------------------------------------------------------------- inverse kinematics
@pytest.mark.parametrize("branch", ["plus", "minus"])
def test_fk_of_ik_is_identity_on_both_branches(branch):
    rng = np.random.default_rng(1)
    r = rng.uniform(abs(L[0] - L[1]) + 1e-3, L[0] + L[1] - 1e-3, 500)
    ang = rng.uniform(-math.pi, math.pi, 500)
    x = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    q = inverse_kinematics(x, L, branch)
    np.testing.assert_allclose(forward_kinematics(q, L), x, atol=1e-12)
    # Eq. (90): plus = pi + alpha (wrist bent negative), minus = pi - alpha
    assert np.all(q[:, 1] <= 0.0) if branch == "plus" else np.all(q[:, 1] >= 0.0)


def test_branches_are_mirror_images_about_the_line_to_the_point():
    # Eq. (91): q1 = atan2(z, y) +- beta, so the two q1 average to the point's direction,
    # and Eq. (90): q2 = pi +- alpha flips sign between the branches.
    x = np.array([[1.2, 0.7], [-0.3, -1.5]])
    qp, qm = inverse_kinematics(x, L, "plus"), inverse_kinematics(x, L, "minus")
    np.testing.assert_allclose(qp[:, 1], -qm[:, 1], atol=1e-12)
    mean = np.angle(np.exp(0.5j * (qp[:, 0] + qm[:, 0])))
    np.testing.assert_allclose(mean, np.arctan2(x[:, 1], x[:, 0]), atol=1e-12)


def test_sinusoid_of_eq89_takes_the_plus_branch_within_table10(arm, limits):
    t = np.linspace(0.0, 1.0, 1001)
    x, _, _ = Sinusoid().sample(t)
    q, branch = solve_path(x, L, limits, times=t)
    assert branch == "plus"
    assert np.all(limits.within(q))
    # the minus branch has the wrist on the positive side, outside -180.4 .. -0.6 deg
    with pytest.raises(PlanningError, match=r"IK branch minus does not keep the path inside "
                       r"the position limits: branch minus leaves 'wrist_pitch' \[-180.4, -0.6\] "
                       r"deg at sample 0 at t = 0 s, point \(1.346, -0.3\) m"):
        solve_path(x, L, limits, times=t, branch="minus")


def test_limit_choice_takes_the_other_branch_when_the_first_leaves_the_range():
    # Mirror the wrist range (0.6 .. 180.4 deg): now only the minus branch fits.
    lim = wide_limits(wrist=(0.6, 180.4))
    t = np.linspace(0.0, 1.0, 201)
    x, _, _ = Sinusoid().sample(t)
    q, branch = solve_path(x, L, lim, times=t)
    assert branch == "minus" and np.all(lim.within(q))


def test_whole_turns_are_shifted_into_the_range():
    # q1 near 180 deg crosses atan2's cut: unwrapped, then kept inside -90.3 .. 184.5 deg
    lim = JointLimits(("elbow_pitch", "wrist_pitch"), np.radians([-90.3, -180.4]),
                      np.radians([184.5, -0.6]), np.inf, np.inf, np.inf)
    q_true = np.column_stack([np.radians(np.linspace(150.0, 182.0, 50)),
                              np.full(50, np.radians(-20.0))])
    q, branch = solve_path(forward_kinematics(q_true, L), L, lim)
    assert branch == "plus"
    np.testing.assert_allclose(q, q_true, atol=1e-10)


def test_unreachable_point_names_time_point_and_reason(limits):
    x = np.array([[1.5, 0.0], [3.0, 0.0]])
    with pytest.raises(PlanningError, match=r"^point \(3, 0\) m at t = 0.5 s is out of reach: "
                       r"r = 3 m is beyond the outstretched arm, outside \[\|l1 - l2\|, l1 \+ l2\] "
                       r"= \[0.546, 2.162\] m$"):
        solve_path(x, L, limits, times=np.array([0.0, 0.5]))
    with pytest.raises(PlanningError, match=r"r = 0.1 m is inside the folded arm's reach"):
        inverse_kinematics([0.1, 0.0], L)


def test_no_branch_in_limits_names_both_branches(limits):
    t = np.linspace(0.0, 1.0, 101)
    x, _, _ = Line((2.0, 0.0), (-1.0, -1.5)).sample(t)
    with pytest.raises(PlanningError) as err:
        solve_path(x, L, limits, times=t)
    msg = str(err.value)
    assert msg.startswith("no IK branch keeps the path inside the position limits: branch plus "
                          "leaves 'elbow_pitch' [-90.3, 184.5] deg at sample")
    assert "; branch minus leaves" in msg and "\n" not in msg


def test_singular_point_is_an_error_not_a_division(arm):
    # A line out to the outstretched arm (r = l1 + l2 at the end), wrist allowed at 0 deg.
    traj = Line((1.5, 0.0), (L[0] + L[1], 0.0), duration=1.0)
    with pytest.raises(PlanningError, match=r"^point \(2.162, 0\) m at t = 1 s is singular: "
                       r"\|det J\| / \(l1 l2\) = \|sin q2\| = .* < singular_tolerance 0.001 "
                       r"\(wrist_pitch = -?0.000 deg\); joint rates are unbounded there$"):
        plan(traj, arm, dt=0.01, limits=wide_limits(), rate_policy="ignore")


# ---------------------------------------------------------------- rates
def test_rates_from_the_jacobian_match_differences_of_ik_positions():
    # Independent check: central differences of the IK positions along Eq. (89).
    traj = Sinusoid()
    t = np.linspace(0.0, 1.0, 37)
    x, xd, xdd = traj.sample(t)
    q = inverse_kinematics(x, L, "plus")
    qd, qdd = joint_rates(q, xd, xdd, L)
    h = 1e-4
    qp = inverse_kinematics(traj.sample(t + h)[0], L, "plus")
    qm = inverse_kinematics(traj.sample(t - h)[0], L, "plus")
    np.testing.assert_allclose(qd, (qp - qm) / (2 * h), rtol=0, atol=2e-6)
    np.testing.assert_allclose(qdd, (qp - 2 * q + qm) / h ** 2, rtol=0, atol=2e-3)
    assert np.abs(qdd).max() > 10.0  # the tolerance is small against the accelerations


def test_eq89_at_1hz_is_inside_the_position_limits_but_not_the_rate_limits(arm, limits):
    p = plan(Sinusoid(), arm, duration=1.0, rate_policy="ignore")
    assert p.branch == "plus"
    assert np.all(limits.within(p.table.positions))
    deg = np.degrees
    # measured: elbow 236.2 deg/s (limit 197), 1630.1 deg/s^2 (253.5);
    #           wrist 256.6 deg/s (280), 3238.7 deg/s^2 (479.4)
    np.testing.assert_allclose(deg(p.peak_velocity), [236.2, 256.6], atol=0.05)
    np.testing.assert_allclose(deg(p.peak_acceleration), [1630.1, 3238.7], atol=0.05)
    # wrist acceleration sets the scale: sqrt(3238.7 / 479.4) = 2.599 -> f <= 0.3847 Hz
    assert p.required_scale == pytest.approx(math.sqrt(3238.7 / 479.4), rel=1e-4)
    assert p.max_frequency == pytest.approx(0.3847, abs=1e-4)
    assert not p.within_rate_limits
    # the claim, both ways: just below the largest frequency it plans, just above it does not
    plan(Sinusoid(frequency=0.999 * p.max_frequency), arm, rate_policy="reject", dt=1e-3,
         duration=3.0)
    with pytest.raises(PlanningError):
        plan(Sinusoid(frequency=1.001 * p.max_frequency), arm, rate_policy="reject", dt=1e-3,
             duration=3.0)


def test_rate_reject_names_joint_peak_limit_and_largest_frequency(arm):
    with pytest.raises(PlanningError, match=r"^joint 'wrist_pitch' acceleration peaks at "
                       r"3238.7 deg/s\^2 \(t = .* s\), beyond its limit of 479.4 deg/s\^2: the "
                       r"largest frequency that fits is 0.3847 Hz \(asked 1 Hz\); or choose "
                       r"rate_policy time_scale or ignore$"):
        plan(Sinusoid(), arm, duration=3.0)


def test_rate_reject_of_a_non_periodic_path_gives_the_time_scale(arm):
    # Quintic line (1.8, 0.3) -> (1.2, -0.6) in 0.5 s: the elbow's acceleration limit.
    with pytest.raises(PlanningError, match=r"^joint 'elbow_pitch' acceleration peaks at 937.9 "
                       r"deg/s\^2 .* beyond its limit of 253.5 deg/s\^2: it fits when slowed by "
                       r"a factor 1.923"):
        plan(Line((1.8, 0.3), (1.2, -0.6), duration=0.5), arm)


def test_rate_reject_of_a_velocity_limit(arm):
    lim = JointLimits.from_model(arm)
    slow = JointLimits(lim.names, lim.lower, lim.upper, np.radians([10.0, 280.0]),
                       np.full(2, np.inf), lim.effort)
    with pytest.raises(PlanningError, match=r"^joint 'elbow_pitch' velocity peaks at 236.2 deg/s "
                       r"\(t = .* s\), beyond its limit of 10.0 deg/s: the largest frequency that "
                       r"fits is 0.04234 Hz"):
        plan(Sinusoid(), arm, duration=1.0, limits=slow)


def test_time_scale_slows_the_whole_path_uniformly(arm, limits):
    p = plan(Sinusoid(), arm, duration=1.0, rate_policy="time_scale")
    k = p.time_scale
    assert k == pytest.approx(2.599, abs=1e-3) and k == p.required_scale
    tab = p.table
    assert tab.end_time == pytest.approx(k * 1.0, abs=1e-3)
    # rates now inside (to sampling), the same path in space
    assert np.all(np.abs(tab.velocities) <= limits.velocity * (1 + 1e-9))
    assert np.all(np.abs(tab.accelerations) <= limits.acceleration * (1 + 1e-6))
    x = forward_kinematics(tab.positions, L)
    expected, _, _ = Sinusoid().sample(tab.times / k)
    np.testing.assert_allclose(x, expected, atol=1e-12)
    assert "applied 2.599" in p.summary()


def test_ignore_keeps_the_trajectory_and_reports(arm):
    p = plan(Sinusoid(), arm, duration=1.0, rate_policy="ignore")
    assert p.time_scale == 1.0 and p.required_scale > 2.5
    assert p.table.end_time == 1.0 and len(p.table) == 1001


def test_unknown_rate_policy(arm):
    with pytest.raises(PlanningError, match="rate_policy 'clip': expected one of reject, "
                       "time_scale, ignore"):
        plan(Sinusoid(), arm, rate_policy="clip")


# ---------------------------------------------------------------- trajectories
def test_joint_step_jump_is_held_exactly_and_rejected_by_rate_policy(arm):
    start = (0.0, math.radians(-90.0))
    step = JointStep(start, t0=0.5)
    with pytest.raises(PlanningError, match=r"^the trajectory jumps 'elbow_pitch' by 50.00 deg at "
                       r"t = 0.5 s: an unbounded rate, beyond its limit of 197.0 deg/s"):
        plan(step, arm, duration=2.0)
    p = plan(step, arm, duration=2.0, rate_policy="ignore")
    q, qd, qdd = interpolate(p.table, np.array([0.4999, 0.5, 1.5]))
    np.testing.assert_allclose(np.degrees(q), [[0.0, -90.0], [50.0, -60.0], [50.0, -60.0]],
                               atol=1e-12)
    assert np.all(qd == 0.0) and np.all(qdd == 0.0)


def test_smooth_step_fits_table10_and_a_fast_one_does_not(arm):
    # Quintic rest-to-rest: peak rate 1.875 D/T, peak acceleration 5.7735 D/T^2.
    # D = 50 deg, T = 1.5 s: 62.5 deg/s, 128.3 deg/s^2 (< 253.5); T = 1 s: 288.7 deg/s^2 > 253.5
    start = (0.0, math.radians(-90.0))
    p = plan(JointStep(start, smooth=True), arm, duration=3.0)
    np.testing.assert_allclose(np.degrees(p.peak_velocity), [62.5, 37.5], atol=1e-3)
    np.testing.assert_allclose(np.degrees(p.peak_acceleration), [128.3, 77.0], atol=0.05)
    np.testing.assert_allclose(np.degrees(p.table.positions[-1]), [50.0, -60.0])
    with pytest.raises(PlanningError, match=r"'elbow_pitch' acceleration peaks at 288.7 deg/s\^2"):
        plan(JointStep(start, smooth=True, rise_time=1.0), arm, duration=3.0)


def test_joint_trajectory_outside_the_position_limits(arm):
    with pytest.raises(PlanningError, match=r"^joint trajectory leaves 'wrist_pitch' \[-180.4, "
                       r"-0.6\] deg at t = 0.5 s: wrist_pitch = 10.00 deg$"):
        plan(JointStep((0.0, -1.0), target=(0.0, math.radians(10.0)), t0=0.5), arm,
             rate_policy="ignore", duration=1.0)


def test_cartesian_line_is_straight_with_a_quintic_time_law(arm):
    a, b = np.array([1.8, 0.3]), np.array([1.2, -0.6])
    p = plan(Line(tuple(a), tuple(b), duration=2.0, t0=0.5), arm, duration=3.0)
    x = forward_kinematics(p.table.positions, L)
    d = (b - a) / np.linalg.norm(b - a)
    off = (x - a) @ np.array([-d[1], d[0]])
    assert np.abs(off).max() < 1e-12
    np.testing.assert_allclose(x[0], a, atol=1e-12)
    np.testing.assert_allclose(x[-1], b, atol=1e-12)
    # halfway in time, halfway in space (s(1/2) = 1/2)
    i = int(np.argmin(np.abs(p.table.times - 1.5)))
    np.testing.assert_allclose(x[i], (a + b) / 2, atol=1e-12)
    assert np.all(p.table.velocities[[0, -1]] == 0.0)


@pytest.mark.parametrize("blend", ["stop", "spline"])
def test_waypoints_pass_through_their_points(arm, blend):
    wp = Waypoints((0.0, 1.5, 3.0), ((1.8, 0.3), (1.4, 0.0), (1.2, -0.6)), blend=blend)
    p = plan(wp, arm, duration=3.0, rate_policy="ignore")
    x = forward_kinematics(interpolate(p.table, np.array([0.0, 1.5, 3.0]))[0], L)
    np.testing.assert_allclose(x, [[1.8, 0.3], [1.4, 0.0], [1.2, -0.6]], atol=1e-12)
    if blend == "stop":
        assert np.abs(interpolate(p.table, 1.5)[1]).max() < 1e-12


# ---------------------------------------------------------------- look-up table
def test_quintic_interpolation_is_exact_for_a_quintic():
    c = np.array([[0.3, -1.0, 0.5, 2.0, -0.7, 0.11], [1.0, 0.2, -0.3, 0.4, 0.05, -0.02]])
    t = np.array([0.0, 0.4, 1.1, 1.5, 2.7, 3.0])

    def poly(tt, d):
        tt = np.asarray(tt)[..., None]
        out = 0.0
        for i in range(d, 6):
            out = out + c[:, i] * math.factorial(i) / math.factorial(i - d) * tt ** (i - d)
        return out

    table = JointTable(t, poly(t, 0), poly(t, 1), poly(t, 2))
    tq = np.linspace(0.0, 3.0, 77)
    for got, d in zip(interpolate(table, tq), range(3)):
        np.testing.assert_allclose(got, poly(tq, d), rtol=0, atol=1e-11)
    # shapes: scalar -> (2,), (3, 4) -> (3, 4, 2)
    assert interpolate(table, 1.0)[0].shape == (2,)
    assert interpolate(table, np.ones((3, 4)))[2].shape == (3, 4, 2)
    # one time at a time (the controllers' path, on Python floats): the same closed form
    for tk in (0.0, 0.4, 0.77, 2.9, 3.0):
        for got, d in zip(interpolate(table, tk), range(3)):
            np.testing.assert_allclose(got, poly(tk, d), rtol=0, atol=1e-11)


def test_interpolation_at_one_time_gives_the_array_forms_bits():
    """The scalar look-up (a controller's every period) against the array form: the same
    bits inside, on the samples, at a jump (a repeated time), at both ends and outside."""
    rng = np.random.default_rng(7)
    t = np.sort(np.concatenate([np.linspace(0.0, 2.0, 41), [0.5, 1.25]]))
    P, V, A = (rng.normal(size=(t.size, 3)) for _ in range(3))
    table = JointTable(t, P, V, A, ("a", "b", "c"))
    tq = np.concatenate([rng.uniform(-0.5, 2.5, 400), t, [np.nextafter(2.0, 0.0)]])
    arrays = interpolate(table, tq)
    for i, tk in enumerate(tq):
        for d, got in enumerate(interpolate(table, float(tk))):
            assert got.shape == (3,)
            np.testing.assert_array_equal(got, arrays[d][i], err_msg=f"t = {tk!r}, d = {d}")
    # the jump: at 0.5 the later sample holds, with its own rates
    j = int(np.flatnonzero(t == 0.5)[-1])
    np.testing.assert_array_equal(interpolate(table, 0.5)[1], V[j])
    # the last sample: its own rates; after it: rest
    np.testing.assert_array_equal(interpolate(table, 2.0)[1], V[-1])
    assert np.all(interpolate(table, 2.0 + 1e-9)[1] == 0.0)


def test_interpolation_of_the_sampled_sinusoid_is_close_and_rests_outside(arm):
    p = plan(Sinusoid(), arm, duration=1.0, rate_policy="ignore", dt=0.01)
    t = np.linspace(0.0, 1.0, 333)
    x, xd, xdd = Sinusoid().sample(t)
    q = inverse_kinematics(x, L, "plus")
    qd, qdd = joint_rates(q, xd, xdd, L)
    got = interpolate(p.table, t)
    np.testing.assert_allclose(got[0], q, atol=1e-8)
    np.testing.assert_allclose(got[1], qd, atol=1e-6)
    np.testing.assert_allclose(got[2], qdd, atol=1e-3)
    before, after = interpolate(p.table, np.array([-1.0, 5.0]))[0], p.table.positions
    np.testing.assert_array_equal(before, [after[0], after[-1]])
    assert np.all(interpolate(p.table, 5.0)[1] == 0.0)


# ---------------------------------------------------------------- workspace and limits
def test_workspace_points_and_membership(arm, limits):
    ws = reachable_workspace(L, limits, samples=61)
    assert ws.points.shape == (61 * 61, 2)
    assert np.all(in_workspace(ws.points, L, limits))
    labels = [label for label, _ in ws.boundary]
    assert "q2 = -180 deg (folded)" in labels and len(labels) == 5
    x, _, _ = Sinusoid().sample(np.linspace(0.0, 1.0, 101))
    assert np.all(in_workspace(x, L, limits))
    # independent check by brute force on a fine joint grid: a point judged outside is far
    # from every reachable point, one judged inside is near one
    fine = reachable_workspace(L, limits, samples=401).points
    rng = np.random.default_rng(5)
    pts = rng.uniform(-2.3, 2.3, size=(300, 2))
    inside = in_workspace(pts, L, limits)
    dist = np.min(np.linalg.norm(pts[:, None, :] - fine[None, :, :], axis=-1), axis=1)
    assert np.all(dist[inside] < 0.01)
    spacing = 0.01 * (L[0] + L[1])
    near_edge = dist[~inside] < spacing
    assert np.mean(near_edge) < 0.1  # points judged outside are (nearly all) away from it
    assert not in_workspace(np.array([3.0, 0.0]), L, limits)
    assert inside.any() and (~inside).any()


def test_plot_workspace_draws_on_given_axes_and_the_package_does_not_import_pyplot(limits):
    calls = []

    class Axes:  # records what is drawn
        def __getattr__(self, name):
            return lambda *a, **k: calls.append(name)

    plot_workspace(Axes(), L, limits, path=np.zeros((3, 2)), samples=11)
    assert calls.count("plot") == 6 and "scatter" in calls and "set_aspect" in calls
    code = ("import sys, space_docking.planning, space_docking.control.tracking;"
            "assert 'matplotlib' not in sys.modules and 'rclpy' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT,
                   env={"PYTHONPATH": str(ROOT), "PATH": ""})


def test_arm_limits_file_loads_all_six_joints_in_radians(arm):
    lim = load_arm_limits()
    assert lim.names == ("torso_yaw", "shoulder_pitch", "elbow_pitch", "elbow_roll",
                         "wrist_pitch", "wrist_roll")
    np.testing.assert_allclose(np.degrees(lim.lower), [-93.0, -55.5, -90.3, -249.4, -180.4, -354.4])
    np.testing.assert_allclose(np.degrees(lim.velocity), [200.0, 120.0, 197.0, 320.0, 280.0, 499.0])
    two = load_arm_limits(joints=arm.actuated_joints)
    mine = JointLimits.from_model(arm)
    for f in ("lower", "upper", "velocity", "acceleration"):
        np.testing.assert_allclose(getattr(two, f), getattr(mine, f), err_msg=f)


# ---------------------------------------------------------------- parameters
@pytest.mark.parametrize("kind", ["sinusoid", "step", "line", "waypoints"])
def test_every_trajectory_type_plans_from_its_defaults(arm, kind):
    values = resolve(TRAJECTORY_SPECS + PLANNING_SPECS,
                     {"trajectory.type": kind, "planning.rate_policy": "ignore",
                      "planning.duration": 1.0, "planning.dt": 0.01})
    p = plan_from_params(values, arm)
    assert len(p.table) >= 101 and np.all(JointLimits.from_model(arm).within(p.table.positions))


def test_waypoint_parameters_must_pair_up():
    values = resolve(TRAJECTORY_SPECS, {"trajectory.type": "waypoints",
                                        "trajectory.waypoints.points": [1.0, 0.0, 1.2]})
    with pytest.raises(ConfigError, match=r"'trajectory.waypoints.points' = "
                       r"\[1.0, 0.0, 1.2\]: expected 6 values, a pair per time"):
        build_trajectory(values)
