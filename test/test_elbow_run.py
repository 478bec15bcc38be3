"""Elbow tracking runs: the ik_trajectory node, the tracking controller nodes, the scenarios.

Over DDS the nodes run in the test process on a Context of their own; the numbers are
checked against the in-process ``simulate_scenario`` (lockstep: equal bit for bit).
"""
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from trajectory_msgs.msg import JointTrajectory  # noqa: E402

from space_docking.errors import ProtocolError  # noqa: E402
from space_docking.nodes.common import make_executor  # noqa: E402
from space_docking.nodes.ik_trajectory import IkTrajectory, trajectory_message  # noqa: E402
from space_docking.nodes.plant_simulator import PlantSimulator  # noqa: E402
from space_docking.nodes.tracking_controllers import (CONTROLLERS,  # noqa: E402
                                                      table_from_message)
from space_docking.planning import JointTable, Sinusoid, plan  # noqa: E402
from space_docking.run import simulate_scenario  # noqa: E402
from space_docking.scenario import load_scenario  # noqa: E402
from space_docking.tracking_run import (limit_violations, ns_to_times,  # noqa: E402
                                        reference_from_params, times_to_ns, wire_table)

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
BIN = Path(sys.executable).parent


def ros_args(scenario, extra=()):
    files = list(scenario.files) + list(extra)
    return ["--ros-args"] + sum((["--params-file", str(f)] for f in files), [])


def stamp_ns(m):
    return m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec


def spin_until(ex, cond, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end and not cond():
        ex.spin_once(timeout_sec=0.05)
    return cond()


# ---------------------------------------------------------------- lockstep over DDS
@pytest.mark.parametrize("controller", ["pd_controller", "sliding_mode_controller"])
def test_lockstep_over_dds_matches_simulate_scenario(ros_context, controller):
    # 0.5 s of Eq. (89) at 1 kHz: 500 lockstep steps, plant + ik_trajectory + controller
    # in this process; the in-process run of the same scenario must agree bit for bit.
    duration = 0.5
    sc = load_scenario("elbow_sine").with_controller(controller)
    ns, args = sc.namespace, ros_args(sc)
    plant = PlantSimulator(context=ros_context, namespace=ns, cli_args=args,
                           parameter_overrides=[Parameter("duration", value=duration)])
    ik = IkTrajectory(context=ros_context, namespace=ns, cli_args=args)
    ctrl = CONTROLLERS[controller](context=ros_context, namespace=ns, cli_args=args)
    probe = rclpy.create_node("probe", namespace=ns, context=ros_context)
    states, commands, trajs = {}, {}, []
    probe.create_subscription(JointState, "joint_states", lambda m: states.setdefault(
        stamp_ns(m), (list(m.position), list(m.velocity))), 1000)
    probe.create_subscription(JointState, "effort_command",
                              lambda m: commands.setdefault(stamp_ns(m), list(m.effort)), 1000)
    probe.create_subscription(JointTrajectory, "joint_trajectory", trajs.append, LATCHED)
    ex = make_executor(ros_context)
    for n in (plant, ik, ctrl, probe):
        ex.add_node(n)
    try:
        ex.spin_until_future_complete(plant.done, timeout_sec=60.0)
        assert plant.done.done() and plant.done.result() == 0
        spin_until(ex, lambda: len(states) >= plant.cfg.steps + 1 and trajs, 1.0)
        assert ctrl.cfg.values["model_mismatch"] == "nominal"  # the default
        assert ctrl.model.payload.is_constant and not plant.model.payload.is_constant
    finally:
        for n in (plant, ik, ctrl, probe):
            n.destroy_node()
    res = simulate_scenario(sc, {"plant_simulator": {"duration": duration}})
    traj = res.trajectory
    keys = [k * plant.cfg.dt_ns for k in range(traj.t.size)]
    got = [k for k in keys if k in states]
    assert len(got) >= traj.t.size - 2
    idx = [keys.index(k) for k in got]
    q = np.array([states[k][0] for k in got])
    v = np.array([states[k][1] for k in got])
    assert np.array_equal(q, traj.q[idx]) and np.array_equal(v, traj.v[idx])  # bit for bit
    cmd = [k for k in got if k in commands]
    tau = np.array([commands[k] for k in cmd])
    assert np.array_equal(tau, traj.tau[[keys.index(k) for k in cmd]])
    # the published table is the one the in-process run interpolates, number for number
    ref = reference_from_params(sc.node_params("ik_trajectory"), res.plant)
    got_table = table_from_message(trajs[-1], ref.table.joint_names)
    np.testing.assert_array_equal(got_table.times, ref.table.times)
    for name in ("positions", "velocities", "accelerations"):
        np.testing.assert_array_equal(getattr(got_table, name), getattr(ref.table, name))


def test_trajectory_message_round_trip_is_exact():
    # times go through integer ns both ways; float64 values are carried unchanged
    p = plan(Sinusoid(frequency=0.3), _arm(), duration=1.0, dt=1e-3)
    wired = wire_table(p.table)
    back = table_from_message(trajectory_message(wired), wired.joint_names)
    np.testing.assert_array_equal(back.times, wired.times)
    np.testing.assert_array_equal(back.positions, p.table.positions)
    # 0.001 k [s] -> k 1e6 ns exactly; back within one ulp of the float product
    assert np.array_equal(times_to_ns(p.table.times), np.arange(1001) * 1_000_000)
    np.testing.assert_allclose(ns_to_times(times_to_ns(p.table.times)), p.table.times,
                               rtol=0, atol=1e-15)


def test_controller_rejects_a_trajectory_without_accelerations():
    msg = trajectory_message(wire_table(plan(Sinusoid(frequency=0.3), _arm(), duration=0.1,
                                             dt=1e-2).table))
    msg.points[3].accelerations = []
    with pytest.raises(ProtocolError, match=r"point 3 has 0 accelerations for 2 joints"):
        table_from_message(msg, ("elbow_pitch", "wrist_pitch"))
    with pytest.raises(ProtocolError, match=r"not \['shoulder'\]"):
        table_from_message(msg, ("elbow_pitch", "shoulder"))


def _arm():
    from space_docking.models import build_model
    return build_model("elbow_2dof")


# ---------------------------------------------------------------- re-planning
def test_replan_on_parameter_set_and_refusal_keeps_the_previous_trajectory(ros_context,
                                                                           tmp_path):
    # rate_policy reject: 0.3 Hz fits Table 10 (max 0.3847 Hz), 1 Hz does not.
    sc = load_scenario("elbow_sine")
    extra = tmp_path / "reject.yaml"
    extra.write_text(yaml.safe_dump({"/**/ik_trajectory": {"ros__parameters": {
        "planning": {"rate_policy": "reject"},
        "trajectory": {"sinusoid": {"frequency": 0.2}}}}}))
    ik = IkTrajectory(context=ros_context, namespace=sc.namespace,
                      cli_args=ros_args(sc, [extra]))
    probe = rclpy.create_node("probe", namespace=sc.namespace, context=ros_context)
    got = []
    probe.create_subscription(JointTrajectory, "joint_trajectory", got.append, LATCHED)
    from rclpy.parameter_client import AsyncParameterClient
    client = AsyncParameterClient(probe, "ik_trajectory")
    ex = make_executor(ros_context)
    ex.add_node(ik)
    ex.add_node(probe)
    arm = _arm()

    def expected(f):
        return wire_table(plan(Sinusoid(frequency=f), arm, duration=3.0, dt=1e-3).table)

    def set_frequency(f):
        fut = client.set_parameters([Parameter("trajectory.sinusoid.frequency", value=f)])
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        return fut.result().results[0]

    try:
        assert spin_until(ex, lambda: len(got) >= 1, 10.0)
        assert spin_until(ex, lambda: client.wait_for_services(timeout_sec=0.0), 10.0)
        names = ("elbow_pitch", "wrist_pitch")
        np.testing.assert_array_equal(table_from_message(got[-1], names).positions,
                                      expected(0.2).positions)
        # a feasible frequency: accepted, a new trajectory published
        r = set_frequency(0.3)
        assert r.successful, r.reason
        assert spin_until(ex, lambda: len(got) >= 2, 10.0)
        np.testing.assert_array_equal(table_from_message(got[-1], names).velocities,
                                      expected(0.3).velocities)
        # an infeasible one: refused with the planner's one line, nothing published
        r = set_frequency(1.0)
        assert not r.successful
        assert "largest frequency that fits is 0.3847 Hz (asked 1 Hz)" in r.reason
        assert "\n" not in r.reason
        spin_until(ex, lambda: len(got) >= 3, 0.5)
        assert len(got) == 2
        assert ik.get_parameter("trajectory.sinusoid.frequency").value == 0.3
        # out of reach, whatever the rate policy: refused as well
        fut = client.set_parameters([Parameter("trajectory.sinusoid.amplitude",
                                               value=[2.0, 2.0])])
        ex.spin_until_future_complete(fut, timeout_sec=10.0)
        r = fut.result().results[0]
        assert not r.successful and "out of reach" in r.reason
        # a late joiner still gets the 0.3 Hz trajectory (transient local)
        late = []
        probe.create_subscription(JointTrajectory, "joint_trajectory", late.append, LATCHED)
        assert spin_until(ex, lambda: late, 10.0)
        np.testing.assert_array_equal(table_from_message(late[-1], names).velocities,
                                      expected(0.3).velocities)
    finally:
        ik.destroy_node()
        probe.destroy_node()


def test_infeasible_trajectory_at_startup_exits_2_with_one_line(ros_env, tmp_path):
    sc = load_scenario("elbow_sine")
    extra = tmp_path / "reject.yaml"
    extra.write_text(yaml.safe_dump({"/**/ik_trajectory": {"ros__parameters": {
        "planning": {"rate_policy": "reject"}}}}))
    proc = subprocess.run([str(BIN / "ik_trajectory")] + ros_args(sc, [extra])
                          + ["-r", "__ns:=/elbow"],
                          env=ros_env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("ik_trajectory: error: joint 'wrist_pitch' acceleration peaks "
                               "at 3238.7 deg/s^2")


# ---------------------------------------------------------------- in process
def test_feedback_linearization_with_the_matched_model_tracks_within_001_deg():
    # Eq. (89) at 1 Hz, 1 kHz, starting at rest on the path's first point (its velocity
    # there is not zero, so the error starts at ~0.05 deg and lambda = 100 /s removes it).
    fl = "feedback_linearization_controller"
    res = simulate_scenario("elbow_sine", {"plant_simulator": {"duration": 1.0},
                                           fl: {"model_mismatch": "matched"}}, controller=fl)
    assert not res.controller.model.payload.is_constant
    t, e = res.trajectory.t, np.degrees(np.abs(res.trajectory.info["error"]))
    late = e[t >= 0.1].max(axis=0)
    assert np.all(late < 0.01), late  # measured (0.0011, 0.0011) deg
    assert e[(t > 0.0) & (t < 0.02)].max() > 0.01  # it did start off the path
    # with the nominal model (the default) the error is far larger
    nom = simulate_scenario("elbow_sine", {"plant_simulator": {"duration": 1.0}},
                            controller=fl)
    assert nom.controller.model.payload.is_constant
    e_nom = np.degrees(np.abs(nom.trajectory.info["error"]))[t >= 0.1].max(axis=0)
    assert e_nom.max() > 10.0 * late.max()


def test_controller_swap_and_metrics():
    over = {"plant_simulator": {"duration": 0.8}}
    pd = simulate_scenario("elbow_sine", over)
    ff = simulate_scenario("elbow_sine", over, controller="pd_feedforward_controller")
    assert pd.metrics["controller"] == "pd_controller"
    assert ff.metrics["controller"] == "pd_feedforward_controller"
    assert ff.scenario.nodes == ["plant_simulator", "ik_trajectory",
                                 "pd_feedforward_controller"]
    m_pd, m_ff = pd.metrics, ff.metrics
    # PD lags by tens of degrees on the 1 Hz path (27.0, 13.3 deg over [0.5, 0.8] s), PD+FF
    # with the nominal model less (9.1, 1.3 deg): the feedforward of the constant payload
    assert max(m_pd["max_error_deg"]) > 10.0
    assert max(m_ff["max_error_deg"]) < max(m_pd["max_error_deg"]) / 2.0
    tr = m_pd["trajectory"]
    assert tr["branch"] == "plus" and tr["time_scale"] == 1.0 and tr["rate_policy"] == "ignore"
    assert tr["max_frequency"] == pytest.approx(0.3847, abs=1e-4)
    assert tr["required_time_scale"] == pytest.approx(2.599, abs=1e-3)
    assert m_pd["error_window_start"] == 0.5
    assert set(m_pd["limit_violations"]) == {"position", "velocity", "acceleration"}
    assert m_pd["controller_model"] == "nominal"


def test_launch_swaps_the_controller_and_the_bag_gives_the_in_process_metrics(ros_domain,
                                                                              tmp_path):
    # the scenario's nodes as processes over DDS (console scripts), SMC instead of PD,
    # 0.2 s recorded; the report from the bag alone equals the in-process metrics
    from space_docking.analysis.report import report_bag
    from space_docking.run import launch_scenario

    over = {"plant_simulator": {"duration": 0.2}}
    smc = "sliding_mode_controller"
    res = launch_scenario("elbow_sine", tmp_path / "run", over, controller=smc,
                          domain_id=ros_domain, timeout=120.0)
    assert res.ok, {k: v.read_text()[-500:] for k, v in res.logs.items()}
    assert set(res.logs) == {"bag_recorder", "plant_simulator", "ik_trajectory", smc,
                             "lifecycle_manager"}  # launch drives smc's transitions
    text = res.logs[smc].read_text()
    assert "controller model nominal" in text and "trajectory 1: 3001 points" in text
    rep = report_bag(res.bag, tmp_path / "report")
    ref = simulate_scenario("elbow_sine", over, controller=smc).metrics
    assert rep.metrics["controller"] == smc and rep.metrics["samples"] == 201
    for key in ("max_error_deg", "rms_error_deg", "peak_effort"):
        np.testing.assert_allclose(rep.metrics[key], ref[key], rtol=0, atol=1e-9)
    assert rep.metrics["limit_violations"] == ref["limit_violations"]
    assert rep.metrics["trajectory"] == ref["trajectory"]  # re-planned: the same table


def test_switched_reference_follows_the_latest_table():
    from space_docking.tracking_run import SwitchedReference
    zero = JointTable(np.array([0.0, 1.0]), np.zeros((2, 2)), np.zeros((2, 2)),
                      np.zeros((2, 2)))
    one = JointTable(zero.times, np.ones((2, 2)), zero.velocities, zero.accelerations)
    ref = SwitchedReference(None, (zero, one), (-math.inf, 0.5))
    q, _, _ = ref(np.array([0.2, 0.5, 0.7]))
    np.testing.assert_array_equal(q, [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]])
    np.testing.assert_array_equal(ref(0.4)[0], [0.0, 0.0])


@pytest.mark.parametrize("name", ["elbow_sine", "elbow_step"])
def test_scenarios_start_at_rest_on_the_path(name):
    sc = load_scenario(name)
    assert sc.nodes == ["plant_simulator", "ik_trajectory", "pd_controller"]
    plant = sc.node_params("plant_simulator")
    assert plant["dt"] == 0.001
    ref = reference_from_params(sc.node_params("ik_trajectory"))
    np.testing.assert_allclose(plant["initial_positions"], ref.table.positions[0], atol=1e-15)
    assert plant["initial_velocities"] == [0.0, 0.0]
    if name == "elbow_step":  # the thesis step, q1 -> 50 deg, q2 -> -60 deg from t = 0 on
        np.testing.assert_allclose(np.degrees(ref(0.0)[0]), [50.0, -60.0], atol=1e-12)


def test_limit_violations_count_samples_strictly_beyond_each_limit():
    class Stub:  # limits: q in [-1, 1], |v| <= 2, |a| <= 3 (per joint); a = tau
        position_limits = np.array([[-1.0, 1.0], [-1.0, 1.0]])
        velocity_limits = np.array([2.0, 2.0])
        acceleration_limits = np.array([3.0, 3.0])

        def forward_dynamics(self, q, v, tau, t):
            return tau

    q = np.array([[1.0, -1.0], [1.5, 0.0], [-1.2, 0.0], [0.0, 1.0001]])
    v = np.array([[2.0, 0.0], [-2.1, 0.0], [0.0, 0.0], [0.0, 5.0]])
    tau = np.array([[3.0, -3.0], [0.0, -3.5], [4.0, 0.0], [0.0, 0.0]])
    # position: joint 0 at samples 1, 2 (1.0 and -1.0 are on the limit, not beyond);
    # joint 1 at sample 3. velocity: joint 0 at 1, joint 1 at 3. acceleration: joint 0
    # at 2, joint 1 at 1.
    got = limit_violations(Stub(), np.arange(4) * 1e-3, q, v, tau)
    assert got == {"position": [2, 1], "velocity": [1, 1], "acceleration": [1, 1]}


def test_workspace_command_writes_a_titled_png(tmp_path):
    from space_docking.cli import main
    out = tmp_path / "ws.png"
    assert main(["workspace", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from space_docking.models import build_model
    from space_docking.planning.cli import workspace_figure
    ax = workspace_figure(build_model("elbow_2dof")).axes[0]
    assert ax.get_xlabel() == "y [m]" and ax.get_ylabel() == "z [m]"
    assert "Table 10" in ax.get_title()
    assert main(["workspace", "--out", str(tmp_path / "ws.svg")]) == 2


def test_joint_table_from_message_uses_the_header_stamp_as_origin():
    tab = JointTable(np.array([0.0, 0.5]), np.zeros((2, 2)), np.zeros((2, 2)),
                     np.zeros((2, 2)))
    msg = trajectory_message(tab)
    msg.header.stamp.sec = 2
    back = table_from_message(msg, tab.joint_names)
    np.testing.assert_array_equal(back.times, [2.0, 2.5])
    assert math.isclose(back.start_time, 2.0)



def test_the_readme_elbow_table_as_published():
    """README "Results" (and docs/elbow.md): max error after 0.5 s, elbow / wrist [deg], of
    ``space-docking simulate elbow_sine --controller NAME``, each number to the digits it
    is printed with (the runs are deterministic: the run-to-run spread is zero)."""
    import re
    from published import as_printed
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    rows = {"PD": ("pd_controller", {}),
            "PD + feedforward": ("pd_feedforward_controller", {}),
            "feedback linearization": ("feedback_linearization_controller", {}),
            "matched model": ("feedback_linearization_controller",
                              {"feedback_linearization_controller": {"model_mismatch": "matched"}}),
            "sliding mode": ("sliding_mode_controller", {})}
    pair = r"([\d.]+) / ([\d.]+)"
    for label, (controller, over) in rows.items():
        m = re.search((r"\(matched model: " if label == "matched model" else
                       rf"^\| {re.escape(label)} \| ") + pair, readme, re.M)
        assert m, f"no row '{label}' in the README's elbow table"
        got = simulate_scenario("elbow_sine", over, controller=controller
                                ).metrics["max_error_deg"]
        for text, x in zip(m.groups(), got):
            assert as_printed(x, text), (label, text, x)
