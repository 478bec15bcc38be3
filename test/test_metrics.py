"""Docking and tracking metrics on synthetic runs whose answers are known by hand.

``analysis.metrics.docking_metrics`` and ``tracking_run.tracking_metrics`` are fed
trajectories built here sample by sample (no simulation), so every number they
return is worked out in the comments below, independently of the code under test.
The bugs these catch: an interval or a time off by samples (docking time taken at
the first entry into the 1 mm ball instead of the last, the precontact interval's
end too late, contact taken at precontact), a wrong speed or deviation formula (a
scaled contact speed, schedule error or path deviation), a strict/loose inequality
at the 1 um precontact mark, an error window that includes the first 0.5 s.
The published reference runs are then pinned to the digits of the README's table.
"""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from space_docking.analysis.metrics import docking_metrics
from space_docking.control.apm import SpeedSchedule
from space_docking.sim.config import Wall

DT = 0.01  # [s]


class Hand:
    """A 'model' whose configuration is the hand pose itself: q = (x, y, yaw), v = twist."""

    def end_effector(self, q, t=0.0):
        return np.asarray(q, float)

    def end_effector_velocity(self, q, v, t=0.0):
        return np.asarray(v, float)


def _run(d, lateral, speed_along, speed_across, yaw_err, u_angle, target):
    """Hand samples at signed distance ``d_k`` from a wall through ``target`` whose
    normal is ``-u`` (``u`` the approach direction at ``u_angle``), ``lateral_k`` across
    the path; twist = speed_along u + speed_across u_perp."""
    u = np.array([math.cos(u_angle), math.sin(u_angle)])
    w = np.array([-u[1], u[0]])
    target = np.asarray(target, float)
    p = target[:2] - np.outer(d, u) + np.outer(lateral, w)
    q = np.column_stack([p, target[2] + np.asarray(yaw_err, float)])
    v = np.column_stack([np.outer(speed_along, u) + np.outer(speed_across, w),
                         np.zeros(len(d))])
    wall = Wall(point=target[:2].copy(), normal=-u)
    t = DT * np.arange(len(d))
    return t, q, v, wall


def _main_case():
    """300 samples, dt = 0.01 s, approach direction 30 deg, target (2, 1, 0.3).

    signed distance d_k:
      k =   0..99   0.1 - 0.001 k        (0.1 -> 0.001 m, 0.1 m/s)
      k = 100       5e-5                  contact (<= 0.1 mm) but not precontact
      k = 101..110  -0.002 (k - 100)      precontact from t = 1.01 s, lowest -0.02 m at 1.10 s
      k = 111..119  -0.02 + 0.002 (k-110) back up to -0.002 at 1.19 s
      k = 120       -5e-7                 above the -1 um mark: the first interval ends at 1.19
      k = 121..130  0.0005 (k - 120)      out to 5 mm
      k = 131..140  -0.003                a second precontact (not the first interval)
      k = 141..160  8e-4                  inside 1 mm
      k = 161..299  0                     on target to the end: docked from t = 1.41 s
    lateral: a triangle 0 -> 3 mm (k = 50) -> 0 over k = 20..80: max path deviation 3 mm
      (the line start -> target is the approach line, the start being on it).
    speed along u 0.1 m/s everywhere, except 0.13 at k = 40 and (0.04 along, 0.03
      across) = 0.05 m/s at k = 100, the contact sample.
    schedule (e1, e2] = (0.03, 0.08] m, v_max 0.1 m/s: the plateau holds the samples
      with 0.03 < hypot(d, lateral) <= 0.08, k = 20..70 or so, all at 0.1 m/s except
      k = 40 (d = 0.06): schedule error |0.13 - 0.1| / 0.1 = 0.3.
    yaw: the last sample 2 pi + 0.01 off the target: final attitude error 0.01 rad.
    """
    n = 300
    k = np.arange(n)
    d = np.zeros(n)
    d[:100] = 0.1 - 0.001 * k[:100]
    d[100] = 5e-5
    d[101:111] = -0.002 * (k[101:111] - 100)
    d[111:120] = -0.02 + 0.002 * (k[111:120] - 110)
    d[120] = -5e-7
    d[121:131] = 0.0005 * (k[121:131] - 120)
    d[131:141] = -0.003
    d[141:161] = 8e-4
    lateral = np.interp(k, [0, 20, 50, 80, n - 1], [0.0, 0.0, 0.003, 0.0, 0.0])
    along = np.full(n, 0.1)
    across = np.zeros(n)
    along[40] = 0.13
    along[100], across[100] = 0.04, 0.03
    yaw = np.zeros(n)
    yaw[-1] = 2 * math.pi + 0.01
    return _run(d, lateral, along, across, yaw, math.radians(30.0), (2.0, 1.0, 0.3))


def test_main_case_by_hand():
    t, q, v, wall = _main_case()
    tau = np.zeros((t.size, 2))
    tau[37] = [3.0, -7.5]
    target = np.array([2.0, 1.0, 0.3])
    sched = SpeedSchedule(0.03, 0.08, 0.09, 0.1, 0.0001)
    m = docking_metrics(Hand(), t, q, v, tau, target, wall=wall, schedule=sched)
    assert m["samples"] == 300 and m["duration"] == pytest.approx(2.99, abs=1e-12)
    assert m["precontact"] is True
    assert m["precontact_interval"] == pytest.approx([1.01, 1.19], abs=1e-12)
    assert m["min_signed_distance"] == pytest.approx(-0.02, abs=1e-12)
    assert m["time_of_min_signed_distance"] == pytest.approx(1.10, abs=1e-12)
    assert m["contact_time"] == pytest.approx(1.00, abs=1e-12)
    assert m["contact_speed"] == pytest.approx(0.05, rel=1e-12)
    assert m["docked"] is True
    assert m["docking_time"] == pytest.approx(1.41, abs=1e-12)
    assert m["final_distance"] == pytest.approx(0.0, abs=1e-12)
    assert m["final_attitude_error"] == pytest.approx(0.01, abs=1e-12)
    assert m["max_path_deviation"] == pytest.approx(0.003, rel=1e-9)
    assert m["peak_speed"] == pytest.approx(0.13, rel=1e-12)
    assert m["peak_effort"] == pytest.approx([3.0, 7.5])
    assert m["schedule_error"] == pytest.approx(0.3, rel=1e-9)
    assert math.isnan(m["momentum_drift"])  # this 'model' has no momentum


def _line(d, yaw=None):
    """A hand on the x axis, wall through the origin with normal +x (signed distance =
    x exactly, no rounding), target at the origin; speed 0.02 m/s towards the wall."""
    d = np.asarray(d, float)
    q = np.column_stack([d, np.zeros(d.size), np.zeros(d.size) if yaw is None else yaw])
    v = np.column_stack([np.full(d.size, -0.02), np.zeros(d.size), np.zeros(d.size)])
    t = DT * np.arange(d.size)
    wall = Wall(point=np.zeros(2), normal=np.array([1.0, 0.0]))
    return t, q, v, wall


def _metrics(d, **kw):
    t, q, v, wall = _line(d)
    return docking_metrics(Hand(), t, q, v, np.zeros((t.size, 1)), np.zeros(3), wall=wall, **kw)


def test_never_docks():
    m = _metrics(np.linspace(0.5, 0.0015, 50))  # ends 1.5 mm short
    assert m["docked"] is False and m["docking_time"] is None
    assert m["final_distance"] == pytest.approx(0.0015)
    assert m["precontact"] is False and m["precontact_interval"] is None
    assert m["contact_time"] is None and m["contact_speed"] is None


def test_docks_then_leaves():
    # within 0.5 mm for samples 10..39, then 2 mm away at the end: not docked
    d = np.concatenate([np.linspace(0.1, 0.01, 10), np.full(30, 5e-4), np.full(5, 2e-3)])
    m = _metrics(d)
    assert m["docked"] is False and m["docking_time"] is None
    # ... and coming back for good at sample 45 docks at t = 0.45 s
    m = _metrics(np.concatenate([d, np.zeros(10)]))
    assert m["docked"] is True and m["docking_time"] == pytest.approx(0.45, abs=1e-12)


def test_touches_exactly_one_micrometre():
    # -1e-6 m exactly is not precontact (strictly below -1 um is); -1.0001e-6 is
    d = np.concatenate([np.linspace(0.01, 0.0, 11), [-1e-6, -1e-6, 0.0], np.zeros(5)])
    m = _metrics(d)
    assert m["min_signed_distance"] == -1e-6
    assert m["precontact"] is False and m["precontact_interval"] is None
    assert m["contact_time"] == pytest.approx(0.10, abs=1e-12)  # d = 1 mm at k = 9, 0 at k = 10
    d[12] = -1.0001e-6
    m = _metrics(d)
    assert m["precontact"] is True
    assert m["precontact_interval"] == pytest.approx([0.12, 0.12], abs=1e-12)


def test_starts_behind_the_wall():
    # starts 5 mm beyond the wall (-5.0, -4.1, ..., -0.5 mm at k = 0..5), on it from k = 6
    d = np.concatenate([np.linspace(-0.005, -0.0005, 6), np.linspace(0.0, 0.0, 10)])
    m = _metrics(d)
    assert m["precontact"] is True
    assert m["precontact_interval"] == pytest.approx([0.0, 0.05], abs=1e-12)
    assert m["contact_time"] == 0.0 and m["contact_speed"] == pytest.approx(0.02)
    assert m["min_signed_distance"] == -0.005 and m["time_of_min_signed_distance"] == 0.0
    assert m["docking_time"] == pytest.approx(0.05, abs=1e-12)  # |d| <= 1 mm from k = 5


def test_docked_from_the_start_and_no_plateau():
    m = _metrics(np.full(20, 2e-4), schedule=SpeedSchedule(0.03, 0.08, 0.09, 0.1, 0.0))
    assert m["docking_time"] == 0.0 and m["docked"] is True
    assert m["schedule_error"] is None  # no sample on the plateau
    assert m["max_path_deviation"] == 0.0


# --------------------------------------------------------------------------- tracking
class Joints:
    """A two-joint unit-inertia plant: qdd = tau; limits by hand."""

    actuated_joints = ("j1", "j2")
    position_limits = np.array([[-1.0, 1.0], [-np.inf, np.inf]])
    velocity_limits = np.array([np.inf, 0.5])
    acceleration_limits = np.array([10.0, np.inf])

    def forward_dynamics(self, q, v, tau, t):
        return np.asarray(tau, float)


class Reference:
    """qd(t) = (0.3 sin t, -0.2): a stand-in for the interpolated trajectory table."""

    plan = SimpleNamespace(branch="elbow_up", time_scale=None, required_scale=1.0,
                           within_rate_limits=True, frequency=1.0, max_frequency=2.0,
                           rate_policy="ignore", peak_velocity=np.zeros(2),
                           peak_acceleration=np.zeros(2))
    class table:  # noqa: N801 - stands in for the JointTable attribute
        start_time, end_time = 0.0, 3.0

        def __len__(self):
            return 301

    table = table()

    def __call__(self, t):
        t = np.asarray(t, float)
        qd = np.column_stack([0.3 * np.sin(t), np.full(t.size, -0.2)])
        return qd, np.zeros_like(qd), np.zeros_like(qd)


def test_tracking_metrics_by_hand():
    """Joint 1: error 0.01 sin(2 pi t) after 0.5 s, 1 rad at t = 0.2 s (outside the window):
    max 0.01 rad (t = 1.25 s is a sample), rms over the 251 samples t = 0.5..3.0 s,
    2.5 periods with both ends at zero: sum sin^2 = 125, rms = 0.01 sqrt(125/251).
    Joint 2: error -0.002 rad throughout: max = rms = final = 0.002 rad."""
    from space_docking.tracking_run import tracking_metrics

    t = DT * np.arange(301)
    qd, _, _ = Reference()(t)
    e1 = 0.01 * np.sin(2 * np.pi * t)
    e1[20] = 1.0  # t = 0.2 s
    q = qd + np.column_stack([e1, np.full(t.size, -0.002)])
    v = np.zeros_like(q)
    v[[50, 60, 70], 1] = 0.6  # over joint 2's 0.5 rad/s: 3 samples
    tau = np.zeros_like(q)
    tau[[5, 6], 0] = -11.0  # joint 1: |qdd| = 11 > 10: 2 samples; peak effort 11
    traj = SimpleNamespace(t=t, q=q, v=v, tau=tau)
    pc = SimpleNamespace(model=Joints())
    cc = SimpleNamespace(values={"model_mismatch": "nominal"})
    m = tracking_metrics(pc, cc, traj, Reference())
    deg = math.degrees
    assert m["max_error_deg"] == pytest.approx([deg(0.01), deg(0.002)], rel=1e-9)
    assert m["rms_error_deg"] == pytest.approx([deg(0.01 * math.sqrt(125 / 251)), deg(0.002)],
                                               rel=1e-9)
    assert m["final_error_deg"] == pytest.approx([0.0, deg(0.002)], abs=1e-9)
    assert m["error_window_start"] == 0.5
    assert m["peak_effort"] == [11.0, 0.0]
    assert m["peak_velocity_deg_s"] == pytest.approx([0.0, deg(0.6)])
    # joint 1's position limit 1 rad is passed once: q = 0.3 sin 0.2 + 1 = 1.06 at t = 0.2 s
    assert m["limit_violations"] == {"position": [1, 0], "velocity": [0, 3],
                                     "acceleration": [2, 0]}
    assert m["controller_model"] == "nominal"


# --------------------------------------------------------------------------- the reference runs
# The README's table (`make demo`, a DDS lockstep run). The in-process run is the same
# loop, deterministic: measured here equal to the table's printed digits, so each band is
# half a unit of the last printed digit (times are samples of the 0.01 s grid).
@pytest.fixture(scope="module")
def control1_metrics():
    from space_docking.run import simulate_scenario
    return simulate_scenario("space_robot_control1").metrics


@pytest.fixture(scope="module")
def control2_metrics():
    from space_docking.run import simulate_scenario
    return simulate_scenario("space_robot_control2").metrics


def test_control1_reference_run_as_published(control1_metrics):
    m = control1_metrics
    assert m["precontact_interval"] == pytest.approx([16.94, 21.41], abs=1e-9)
    assert m["min_signed_distance"] == pytest.approx(-0.0341, abs=5e-5)
    assert m["contact_speed"] == pytest.approx(0.0467, abs=5e-5)
    assert m["docking_time"] == pytest.approx(28.82, abs=1e-9)
    assert m["final_distance"] == pytest.approx(2.17e-8, abs=5e-11)
    assert m["max_path_deviation"] == pytest.approx(0.0100, abs=5e-5)
    for got, printed, half_digit in zip(m["peak_effort"], [23.8, 8.79, 0.838], [0.05, 0.005, 5e-4]):
        assert got == pytest.approx(printed, abs=half_digit)
    assert m["momentum_drift"] < 1.3e-13  # 1.26e-13 measured, README 1.3e-13


def test_control2_reference_run_as_published(control2_metrics):
    m = control2_metrics
    assert not m["precontact"] and m["precontact_interval"] is None
    assert m["min_signed_distance"] == pytest.approx(7.78e-6, abs=5e-9)
    assert m["contact_speed"] == pytest.approx(2.57e-5, abs=5e-8)
    assert m["docking_time"] == pytest.approx(95.72, abs=1e-9)
    assert m["final_distance"] == pytest.approx(1.98e-5, abs=5e-8)
    assert m["max_path_deviation"] == pytest.approx(0.00647, abs=5e-6)
    for got, printed, half_digit in zip(m["peak_effort"], [1.35, 0.132, 0.00278],
                                        [5e-3, 5e-4, 5e-6]):
        assert got == pytest.approx(printed, abs=half_digit)
    assert m["schedule_error"] == pytest.approx(0.096, abs=5e-4)
    assert m["momentum_drift"] < 1.4e-14  # 1.37e-14 measured, README 1.4e-14
