"""Inverse kinematics of the six-joint arm along a pose path (planning/pose.py): the table
against the target poses, its rates against finite differences, the limits, and every
refusal (out of reach, singular, a branch jump, beyond the rates)."""
import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from space_docking.models import build_model  # noqa: E402
from space_docking.planning import PlanningError  # noqa: E402
from space_docking.planning import pose as pose_mod  # noqa: E402
from space_docking.planning.pose import AttitudeSweep, plan_pose  # noqa: E402
from space_docking.se3 import angle_between  # noqa: E402

HOME = np.radians([0.0, 10.0, 0.0, 50.0, -60.0, 0.0])


@pytest.fixture(scope="module")
def arm():
    return build_model("mta6", {})


def sweep(arm, angle="alpha", rng=(-10.0, 20.0), period=4.0, home=HOME, offset=(0, 0, 0)):
    p, R, _, _ = arm.frame_kinematics(home)
    return AttitudeSweep(tuple(p + np.asarray(offset, dtype=float)), tuple(map(tuple, R)), angle,
                         math.radians(rng[0]), math.radians(rng[1]), period)


@pytest.mark.parametrize("angle", ["alpha", "beta"])
def test_table_reaches_every_pose_inside_the_limits_with_consistent_rates(arm, angle):
    """FK of every table sample is the target pose (to 1e-9 m / rad), every joint inside
    Table 10's range, the rates from the Jacobian equal the central differences of the
    positions (and the accelerations those of the rates), and the swept angle reaches its
    far end at T/2. Catches a wrong sign of the angular velocity, the Jdot qdot term left
    out, a twist taken in the wrong frame, or an angle swept about the wrong axis."""
    tr = sweep(arm, angle)
    dt = 0.002
    pl = plan_pose(tr, arm, duration=4.0, dt=dt, rate_policy="reject", home=HOME)
    tab = pl.table
    target = tr.poses(tab.times)
    for k in range(0, len(tab), 50):
        got = arm.pose(tab.positions[k])
        assert np.linalg.norm(got[:3] - target[k, :3]) < 1e-9
        assert angle_between(got, target[k]) < 1e-9
    lim = arm.position_limits
    assert np.all(tab.positions >= lim[:, 0]) and np.all(tab.positions <= lim[:, 1])
    fd_v = (tab.positions[2:] - tab.positions[:-2]) / (2 * dt)
    fd_a = (tab.velocities[2:] - tab.velocities[:-2]) / (2 * dt)
    scale_v = np.abs(tab.velocities).max()
    scale_a = np.abs(tab.accelerations).max()
    assert np.abs(fd_v - tab.velocities[1:-1]).max() < 1e-3 * scale_v
    assert np.abs(fd_a - tab.accelerations[1:-1]).max() < 1e-3 * scale_a
    # the swept angle: the model's attitude at T/2 is the start's turned by 30 deg
    half = int(round(2.0 / dt))
    assert angle_between(arm.pose(tab.positions[0]), arm.pose(tab.positions[half])) == \
        pytest.approx(math.radians(30.0), abs=1e-9)
    axis = {"alpha": 0, "beta": 2}[angle]
    R0, R1 = arm.end_effector_rotation(tab.positions[0]), arm.end_effector_rotation(
        tab.positions[half])
    w = pose_mod.rotation_vector(R1 @ R0.T)
    assert abs(w[axis]) == pytest.approx(math.radians(30.0), abs=1e-9)
    assert pl.required_scale == 1.0 and pl.within_rate_limits


def test_rate_policies_on_a_fast_sweep(arm):
    """A 1 s sweep is beyond Table 10's accelerations: reject names the joint, its peak,
    its limit and the period that fits; time_scale stretches the period by exactly the
    required factor and then fits; ignore keeps the asked period. Catches a scale applied
    to the velocity only (the accelerations scale with its square)."""
    tr = sweep(arm, period=1.0)
    with pytest.raises(PlanningError, match=r"joint '\w+' (velocity|acceleration) peaks at .* "
                       r"beyond its limit of .*the longest period that fits is"):
        plan_pose(tr, arm, duration=1.0, dt=0.005, rate_policy="reject", home=HOME)
    pl = plan_pose(tr, arm, duration=1.0, dt=0.005, rate_policy="time_scale", home=HOME)
    k = pl.required_scale
    assert k > 1.0 and pl.time_scale == k
    assert pl.table.end_time == pytest.approx(k * 1.0, abs=0.005)
    lim = pl.limits
    assert np.all(np.abs(pl.table.velocities).max(axis=0) <= lim.velocity * (1 + 1e-6))
    assert np.all(np.abs(pl.table.accelerations).max(axis=0) <= lim.acceleration * (1 + 1e-3))
    ign = plan_pose(tr, arm, duration=1.0, dt=0.005, rate_policy="ignore", home=HOME)
    assert ign.time_scale == 1.0 and ign.table.end_time == pytest.approx(1.0)


def test_unreachable_and_singular_paths_are_refused_with_their_time(arm):
    """A centre 1.5 m further out is out of reach at t = 0; a stretched arm (elbow pitch
    0: the wrist on the elbow roll axis) is singular at t = 0; a sweep from a nearly
    stretched arm that pitches down runs out of reach part-way, at a time > 0. Catches a
    bounded solver whose residual is not checked (it returns the nearest configuration
    as if it reached the pose)."""
    with pytest.raises(PlanningError, match=r"^pose out of reach at t = 0 s: .* misses it by"):
        plan_pose(sweep(arm, offset=(0.0, 1.5, 0.0)), arm, duration=1.0, dt=0.01,
                  rate_policy="ignore", home=HOME)
    straight = np.radians([0.0, 10.0, 0.0, 0.0, -30.0, 0.0])
    with pytest.raises(PlanningError, match=r"^singular path at t = 0 s: the Jacobian's "
                       r"smallest singular value is"):
        plan_pose(sweep(arm, rng=(0.0, 0.0), home=straight), arm, duration=1.0, dt=0.01,
                  rate_policy="ignore", home=straight)
    near = np.radians([0.0, 10.0, 0.0, 8.0, -40.0, 0.0])
    with pytest.raises(PlanningError, match=r"^pose out of reach at t = 0\.\d+ s"):
        plan_pose(sweep(arm, rng=(0.0, -20.0), home=near), arm, duration=4.0, dt=0.01,
                  rate_policy="ignore", home=near)


def test_a_branch_jump_is_refused_with_its_time(arm, monkeypatch):
    """The wrist roll's range covers 724 deg, so q and q + 360 deg give the same pose: an
    IK that hops to that branch at t = 1 s reaches every pose but is not continuous; the
    path is refused naming the joint and the time. Catches a continuity check on the poses
    (they are all reached) instead of the joints."""
    real = pose_mod.solve_pose

    def hopping(model, p_d, R_d, seed, lower, upper, t):
        q = real(model, p_d, R_d, seed, lower, upper, t)
        if t >= 1.0 and seed[5] < math.pi:
            q = q.copy()
            q[5] += 2.0 * math.pi
        return q

    monkeypatch.setattr(pose_mod, "solve_pose", hopping)
    with pytest.raises(PlanningError, match=r"^IK branch jump at t = 1 s: wrist_roll moves "
                       r"3\d\d.\d\d deg in one sample"):
        plan_pose(sweep(arm, "beta"), arm, duration=2.0, dt=0.01, rate_policy="ignore",
                  home=HOME)


def test_the_ik_trajectory_parameters_plan_the_same_table(arm):
    """The scenario's ik_trajectory parameters (what the node and simulate_scenario call)
    give the table plan_pose gives, and the plant starts at rest on its first sample."""
    from space_docking.scenario import load_scenario
    from space_docking.tracking_run import plan_trajectory, resolve_trajectory_params

    sc = load_scenario("mta6_beta_sweep")
    values = resolve_trajectory_params(sc.node_params("ik_trajectory"))
    values["planning.duration"] = 0.5
    _, table = plan_trajectory(values)
    direct = plan_pose(sweep(arm, "beta"), arm, duration=0.5, dt=0.001, rate_policy="reject",
                       home=HOME).table
    np.testing.assert_allclose(table.positions, direct.positions, atol=1e-12)
    q0 = np.array(sc.node_params("plant_simulator")["initial_positions"])
    np.testing.assert_allclose(q0, table.positions[0], atol=1e-12)
    np.testing.assert_allclose(table.velocities[0], 0.0, atol=1e-12)


def test_workspace_cloud_lies_within_the_arms_reach_and_the_command_draws_it(arm, tmp_path,
                                                                              capsys):
    """Every sampled centre is within the shoulder-to-centre reach (upper arm 1.0 + forearm
    1.354 + sting 0.808 + 0.186 m) and the cloud comes within 5 % of it; the point at the
    home configuration is the home pose's centre; ``space-docking workspace --params
    mta6.yaml`` writes a PNG and prints the extent; the figure's two sections draw exactly
    the points of their slabs, in the plane's own coordinates. Catches a cloud drawn from
    the wrong frame (e.g. the wrist instead of the model's centre) and a section cut along
    the wrong axis."""
    from space_docking.cli import main
    from space_docking.planning.workspace3d import reachable_cloud

    cloud = reachable_cloud(arm, samples=3000)
    shoulder = np.array([0.0, 0.0, 1.2])
    d = np.linalg.norm(cloud.points - shoulder, axis=1)
    reach = 1.0 + 1.354 + 0.808 + 0.186
    assert d.max() <= reach + 1e-9 and d.max() > 0.95 * reach
    np.testing.assert_allclose(arm.pose(cloud.q[7])[:3], cloud.points[7])
    # the figure: the cloud in 3-D and its sections x = x0 and z = z0, each drawing the
    # points of its slab (+- 0.05 m, counted here from the points' own coordinates)
    from space_docking.planning.workspace3d import workspace3d_figure
    c = np.array([0.0, 1.0, 2.0])
    fig = workspace3d_figure(arm, cloud, center=c)
    ax3, ax_x, ax_z = fig.axes[:3]
    assert ax3.name == "3d" and len(fig.axes) == 3
    for ax, axis, (i, j) in ((ax_x, 0, (1, 2)), (ax_z, 2, (0, 1))):
        slab = cloud.points[np.abs(cloud.points[:, axis] - c[axis]) <= 0.05]
        x, y = ax.lines[0].get_data()
        assert len(slab) > 0 and len(x) == len(slab)
        np.testing.assert_array_equal(np.c_[x, y], slab[:, [i, j]])
    out = tmp_path / "ws.png"
    assert main(["workspace", "--params", "mta6.yaml", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert "workspace: x in [" in capsys.readouterr().out
