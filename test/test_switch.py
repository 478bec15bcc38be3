"""A controller switch within one run (issue 17): control 2, then a PD joint hold.

Lockstep over DDS (processes, recorded): the bag's effort_command stamps cover every step
once (duplicates of re-published states carry the same values), the old controller's
internals stop before the switch time and the new one's start exactly at it, and two runs
give the same commands bit for bit. Catches a switch that loses a step (the plant publishing
the held state before the new controller is active), one answered by both controllers, or a
race that makes runs differ.
"""
import os

import numpy as np
import pytest

from space_docking.bag import read_bag
from space_docking.run import launch_scenario
from space_docking.scenario import config_dir

DT, DURATION, AT = 0.01, 3.0, 1.5
NS = 1_000_000_000


def _scenario(tmp_path):
    path = tmp_path / "hold_short.yaml"
    path.write_text(f"""
scenario:
  ros__parameters:
    namespace: space_robot
    include: [{config_dir() / 'space_robot_control2_hold.yaml'}]
    nodes: [plant_simulator, apm_control2, joint_hold]
    switch:
      at: [{AT}]
      deactivate: [apm_control2]
      activate: [joint_hold]
""")
    return path


def _stamps(bag, topic):
    return [(m.header.stamp.sec * NS + m.header.stamp.nanosec, m) for _, m in bag.messages(topic)]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = []
    for i in range(2):
        d = tmp_path_factory.mktemp(f"switch{i}")
        domain = 120 + (os.getpid() * 7 + 71 + i) % 100
        res = launch_scenario(_scenario(d), d / "run", {"plant_simulator": {"duration": DURATION}},
                              domain_id=domain, timeout=120)
        assert res.ok, (res.returncodes, res.logs["plant_simulator"].read_text()[-2000:])
        out.append(res)
    return out


def test_switch_is_gapless_and_answered_once(runs):
    bag = read_bag(runs[0].bag)
    steps = int(round(DURATION / DT))
    k_at = int(round(AT / DT))
    by_stamp = {}
    for t, m in _stamps(bag, "/space_robot/effort_command"):
        by_stamp.setdefault(t, set()).add(tuple(m.effort))
    dt_ns = int(round(DT * NS))
    # every step answered, no gap (the last state, t = duration, may be answered too)
    assert sorted(by_stamp)[:steps] == [k * dt_ns for k in range(steps)]
    assert set(by_stamp) <= {k * dt_ns for k in range(steps + 1)}
    assert all(len(v) == 1 for v in by_stamp.values())  # one answer per step
    old = [t for t, _ in _stamps(bag, "/space_robot/apm_control2/internals")]
    new = [t for t, _ in _stamps(bag, "/space_robot/joint_hold/internals")]
    assert max(old) == (k_at - 1) * dt_ns
    assert min(new) == k_at * dt_ns
    import json
    rep = json.loads(bag.messages("/space_robot/plant_simulator/run_report")[-1][1].data)
    sw = rep["switches"][0]
    assert sw["confirmed"] and sw["at"] == pytest.approx(AT)
    assert 0 < sw["confirmed_after_s"] < 5.0


def test_two_runs_give_the_same_commands(runs):
    a, b = (dict(_stamps(read_bag(r.bag), "/space_robot/effort_command")) for r in runs)
    assert set(a) == set(b)
    assert all(tuple(a[t].effort) == tuple(b[t].effort) for t in a)


def test_joint_hold_law_damps():
    """joint_hold's law: with Kp = 0 the power tau . v is never positive (a damper), and
    with Kp > 0 the hold point is the first state's joints (closed form for one call)."""
    from space_docking.control import build_law, law_specs
    from space_docking.models import build_model
    from space_docking.params import resolve
    m = build_model("space_robot", {})
    rng = np.random.default_rng(3)
    damper = build_law("joint_hold", resolve(law_specs("joint_hold"), {"hold.kd": [50.0]}), m)
    for _ in range(20):
        q, v = rng.normal(size=6), rng.normal(size=6)
        tau, info = damper(0.0, q, v)
        assert info["P"] <= 0.0
        assert tau == pytest.approx(-50.0 * v[3:])
    law = build_law("joint_hold", resolve(law_specs("joint_hold"),
                                          {"hold.kd": [2.0], "hold.kp": [10.0, 20.0, 30.0]}), m)
    q0 = rng.normal(size=6)
    law(0.0, q0, np.zeros(6))
    q1 = q0 + 0.1
    tau, _ = law(0.01, q1, np.zeros(6))
    assert tau == pytest.approx(-np.array([10.0, 20.0, 30.0]) * 0.1)


def test_real_time_switch_measures_the_gap(tmp_path):
    """In real time the ticks go on through the switch; the report gives the confirmation's
    wall time and the gap in periods until the new controller's first applied command."""
    import json
    from space_docking.run import realtime_overrides
    d = tmp_path
    ov = realtime_overrides(_scenario(d), None, {"plant_simulator": {"duration": DURATION}})
    domain = 120 + (os.getpid() * 7 + 75) % 100
    res = launch_scenario(_scenario(d), d / "rt", ov, domain_id=domain, timeout=120)
    assert res.ok, res.returncodes
    bag = read_bag(res.bag)
    rep = json.loads(bag.messages("/space_robot/plant_simulator/run_report")[-1][1].data)
    sw = rep["switches"][0]
    assert sw["confirmed"] and 0 < sw["confirmed_after_s"] < 2.0
    assert isinstance(sw["gap_periods"], int) and 0 <= sw["gap_periods"] < 200
    # every state got published: the plant did not hold in real time
    assert rep["steps"] == int(round(DURATION / DT))
    new = [t for t, _ in _stamps(bag, "/space_robot/joint_hold/internals")]
    assert min(new) >= int(round(AT / DT)) * int(round(DT * NS))
