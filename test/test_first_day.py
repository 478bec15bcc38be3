"""Issue 13, the first day as a user: nothing silently ignored, closest names, no tracebacks.

Each test names the old behaviour it shows gone; most go through the CLI's ``main()`` in
this process (no DDS), a few start node processes on a domain of the test's own.
"""
import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from space_docking.cli import main
from space_docking.scenario import config_dir, load_scenario

from cli_output import one_line

CONFIG = config_dir()
BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parent.parent
C1 = "space_robot_control1"


# ------------------------------------------------------------ 1: --set for a node not run
@pytest.mark.parametrize("item,texts", [
    ("plant_simulatr.duration=5.0", ["runs no node 'plant_simulatr'",
                                     "did you mean 'plant_simulator'?"]),
    ("apm_control2.gains.k1=500.0", ["runs no node 'apm_control2'",
                                     "--controller apm_control2"]),
    ("ik_trajectory.planning.dt=0.01", ["runs no node 'ik_trajectory'", "does not start it"]),
    ("bag_recorder.chunk_size=2048", ["runs no node 'bag_recorder'"]),  # simulate records nothing
    ("apm_control1.gains.kp1=500.0", ["'gains.kp1' of apm_control1 is not a known parameter",
                                      "did you mean 'gains.kp'?"]),
])
def test_set_for_what_the_run_ignores_is_refused(item, texts, tmp_path, capsys):
    """Old: `simulate space_robot_control1 --set plant_simulatr.duration=5.0` ran the full
    60 s with exit 0 (and a control-2 gain on a control-1 run did nothing)."""
    out = tmp_path / "out"
    assert main(["simulate", C1, "--out", str(out), "--set", item]) == 2
    line = one_line(capsys)
    for t in texts:
        assert t in line, line
    assert not out.exists()


def test_launch_refuses_a_mistyped_node_before_writing_overrides(tmp_path, capsys):
    """Old: `launch` wrote the mistyped key into params/overrides.yaml and ran."""
    out = tmp_path / "out"
    assert main(["launch", C1, "--out", str(out), "--domain-id", "231",
                 "--set", "plant_simulatr.duration=5.0"]) == 2
    assert "did you mean 'plant_simulator'?" in one_line(capsys)
    assert not (out / "params" / "overrides.yaml").exists()
    assert not out.exists()


def test_launch_accepts_set_for_the_recorder():
    """The recorder is started by launch, so --set bag_recorder.X is known there (and goes to
    its command in the overrides file); simulate, which records nothing, refuses it."""
    from space_docking.catalog import check_overrides
    sc = load_scenario(C1)
    got = check_overrides(sc, {"bag_recorder": {"chunk_size": 2048}}, ["bag_recorder"])
    assert got == {"bag_recorder": {"chunk_size": 2048}}


# ------------------------------------------------------------ 11: integers, closest names
def test_integer_literal_is_the_double_on_the_command_line(tmp_path, capsys):
    """Old: `--set apm_control1.gains.kp=200` was refused ("expected a double (write 200.0)").
    Now it runs, and gives exactly the run `gains.kp=200.0` gives."""
    runs = {}
    for text in ("200", "200.0"):
        out = tmp_path / text
        assert main(["simulate", C1, "--out", str(out), "--set", f"apm_control1.gains.kp={text}",
                     "--set", "plant_simulator.duration=1", "--set",
                     "plant_simulator.initial_positions=[0, 0, 0, 0.7853981633974483, "
                     "-1.5707963267948966, 0]"]) == 0
        runs[text] = json.loads((out / "metrics.json").read_text())
    capsys.readouterr()
    assert runs["200"] == runs["200.0"]
    assert runs["200"]["duration"] == pytest.approx(1.0)


def test_integer_for_double_typed_as_double():
    """The value handed on is a float (so overrides.yaml holds 200.0, which rcl accepts)."""
    from space_docking.catalog import check_overrides
    got = check_overrides(load_scenario(C1), {"apm_control1": {"gains.kp": 200,
                                                               "gains.kd": [1, 2.0, 3]}})
    assert type(got["apm_control1"]["gains.kp"]) is float
    assert [type(x) for x in got["apm_control1"]["gains.kd"]] == [float] * 3
    # ...but a bool is never a number, and an int parameter keeps its integer
    from space_docking.errors import ConfigError
    with pytest.raises(ConfigError, match="expected a double"):
        check_overrides(load_scenario(C1), {"plant_simulator": {"dt": True}})
    got = check_overrides(load_scenario(C1), {"plant_simulator": {"substeps": 2}})
    assert type(got["plant_simulator"]["substeps"]) is int


@pytest.mark.parametrize("argv,texts", [
    (["simulate", "space_robot_contrl1", "--out", "X"], ["did you mean 'space_robot_control1'?"]),
    (["simulate", C1, "--out", "X", "--controller", "apm_contrl2"],
     ["did you mean 'apm_control2'?"]),
    (["run", "plant_simulatr"], ["did you mean 'plant_simulator'?", "nodes: plant_simulator"]),
    (["params", "bag_recordr"], ["did you mean 'bag_recorder'?"]),
    (["simulate", C1, "--out", "X", "--set", "plant_simulator.durration=5.0"],
     ["did you mean 'duration'?"]),
])
def test_every_unknown_name_says_the_closest(argv, texts, tmp_path, capsys):
    """Old: an unknown scenario listed folders, an unknown node said 'is space_docking
    installed?', a parameter typo got a hint only when its last part matched exactly."""
    argv = [str(tmp_path / "out") if a == "X" else a for a in argv]
    assert main(argv) == 2
    line = one_line(capsys)
    for t in texts:
        assert t in line, line


def test_not_found_lists_each_folder_once(capsys):
    """Old: "looked in /a, /a/config, /a" (the working folder twice)."""
    assert main(["simulate", "no_such_scenario", "--out", "x"]) == 2
    line = one_line(capsys)
    looked = line.split("looked in ", 1)[1].split(";")[0].split(", ")
    assert len(looked) == len(set(looked)), line


def test_closest_name_rules():
    from space_docking.names import closest
    assert closest("plant_simulatr", ["plant_simulator", "apm_control1"]) == "plant_simulator"
    assert closest("kp", ["gains.kp", "gains.kd", "dt"]) == "gains.kp"
    assert closest("zzz", ["plant_simulator"]) is None


# ------------------------------------------------------------ 11: domains
def test_domains_are_distinct_and_released():
    """Old: a launch took $ROS_DOMAIN_ID or pid % 90 + 10 (the Makefile fixed 42), so two
    launches could share one; now each lease is exclusive until released. (A range of ids
    no launch uses, 223-229, so runs elsewhere on the machine cannot interfere.)"""
    from space_docking.domains import allocate_domain
    from space_docking.errors import SpaceDockingError
    env = {}
    leases = [allocate_domain(env=env, lo=223, hi=229) for _ in range(7)]
    ids = [lease.domain_id for lease in leases]
    assert sorted(ids) == list(range(223, 230))
    with pytest.raises(SpaceDockingError, match="every ROS domain id 223..229 is held"):
        allocate_domain(env=env, lo=223, hi=229)
    leases[2].release()
    again = allocate_domain(env=env, lo=223, hi=229)
    assert again.domain_id == ids[2]
    for lease in leases + [again]:
        lease.release()
    assert allocate_domain(7, env=env).domain_id == 7
    lease = allocate_domain(env={"ROS_DOMAIN_ID": "33"})
    assert (lease.domain_id, lease.source) == (33, "ROS_DOMAIN_ID")


def test_domain_lease_is_exclusive_across_processes():
    """A lease held by another process (another launch) is never handed out here, and it is
    free again once that process is gone (the kernel drops its lock)."""
    from space_docking.domains import allocate_domain
    from space_docking.errors import SpaceDockingError
    code = ("import time; from space_docking.domains import allocate_domain; "
            "l = allocate_domain(env={}, lo=220, hi=222); print(l.domain_id, flush=True); "
            "time.sleep(30)")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        held = int(child.stdout.readline())
        mine = [allocate_domain(env={}, lo=220, hi=222) for _ in range(2)]
        assert held not in {lease.domain_id for lease in mine}
        with pytest.raises(SpaceDockingError):
            allocate_domain(env={}, lo=220, hi=222)
    finally:
        child.kill()
        child.wait()
    free = allocate_domain(env={}, lo=220, hi=222)
    assert free.domain_id == held
    for lease in mine + [free]:
        lease.release()


def test_makefile_fixes_no_domain():
    text = (ROOT / "Makefile").read_text()
    assert "ROS_DOMAIN_ID ?=" not in text


# ------------------------------------------------------------ 8: node names
def test_run_help_lists_the_nodes(capsys):
    """Old: `run --help` listed no nodes."""
    from space_docking.catalog import NODE_NAMES
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = capsys.readouterr().out
    for node in NODE_NAMES:
        assert f"  {node} " in text, node


def test_node_names_are_the_console_scripts():
    """The catalogue and setup.py's NODES name the same executables (a new node must be in
    both, or `run` would refuse it)."""
    from space_docking.catalog import NODE_NAMES
    tree = ast.parse((ROOT / "setup.py").read_text())
    nodes = next(ast.literal_eval(n.value) for n in ast.walk(tree)
                 if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "NODES")
    assert set(nodes) == set(NODE_NAMES)


def test_params_bag_recorder(capsys):
    """Old: `params bag_recorder` was refused though the recorder has required parameters."""
    assert main(["params", "bag_recorder"]) == 0
    out = capsys.readouterr().out
    assert "| `output` | string | (required)" in out
    assert "| `topics` | string_array | (required)" in out


def test_recorder_specs_match_the_node(ros_context, tmp_path):
    """The specs `params bag_recorder` prints are the ones the node declares (a second
    source: the node itself, asked through rclpy)."""
    from rclpy.parameter import Parameter
    from space_docking.catalog import RECORDER_SPECS
    from space_docking.nodes.bag_recorder import BagRecorder
    node = BagRecorder(context=ros_context, parameter_overrides=[
        Parameter("output", value=str(tmp_path / "bag")),
        Parameter("topics", value=["joint_states"])])
    try:
        kinds = {"string": Parameter.Type.STRING, "string_array": Parameter.Type.STRING_ARRAY,
                 "int": Parameter.Type.INTEGER, "double": Parameter.Type.DOUBLE}
        for spec in RECORDER_SPECS:
            p = node.get_parameter(spec.name)
            assert p.type_ == kinds[spec.type], spec.name
            if not spec.required:
                assert p.value == spec.default, spec.name
    finally:
        node.close() if hasattr(node, "close") else None
        node.destroy_node()


# ------------------------------------------------------------ 7: -p lost to a params file
def test_lost_cli_params_pure(tmp_path):
    from space_docking.nodes.params import lost_cli_params
    f = tmp_path / "p.yaml"
    f.write_text("/**/plant_simulator:\n  ros__parameters:\n    duration: 60.0\n    dt: 0.01\n")
    args = ["--ros-args", "--params-file", str(f), "-p", "duration:=5.0", "-p", "dt:=0.01",
            "-p", "substeps:=2", "-p", "other_node:duration:=1.0"]
    lost = lost_cli_params("plant_simulator", "/space_robot", args)
    assert [(n, t) for n, t, _, _ in lost] == [("duration", "5.0")]


def test_node_warns_when_p_loses_to_a_params_file(ros_env, tmp_path):
    """Old: `-p duration:=5.0` after --params-file was ignored by rcl without a word; now the
    node says so at start-up (and a -p the files do not set is not warned about)."""
    f = tmp_path / "run.yaml"
    f.write_text("/**/plant_simulator:\n  ros__parameters:\n    duration: 60.0\n"
                 "    initial_positions: [0.0, 0.0, 0.0, 0.7853981633974483, "
                 "-1.5707963267948966, 0.0]\n")
    cmd = [str(BIN / "plant_simulator"), "--ros-args", "--params-file",
           str(CONFIG / "space_robot.yaml"), "--params-file", str(f),
           "-p", "duration:=5.0", "-p", "startup_timeout:=0.5"]
    proc = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    text = proc.stdout + proc.stderr
    warned = [ln for ln in text.splitlines() if "is ignored, params file" in ln]
    assert len(warned) == 1, text
    assert "-p duration:=5.0" in warned[0] and "60.0" in warned[0]
    assert "startup_timeout" not in warned[0]
    assert "Traceback" not in text


# ------------------------------------------------------------ 3: --controller on docking
def test_controller_swap_on_a_docking_scenario(tmp_path, capsys):
    """Old: `simulate space_robot_control1 --controller apm_control2` failed ("parameter
    'target.pose' of apm_control2 is missing") and the run kept the name
    space_robot_control1. The target comes from the file (read here with plain YAML)."""
    from space_docking.run import simulate_scenario
    res = simulate_scenario(C1, {"plant_simulator": {"duration": 0.5}}, "apm_control2")
    raw = yaml.safe_load((CONFIG / f"{C1}.yaml").read_text())
    target = raw["/**/apm_control1"]["ros__parameters"]["target"]["pose"]
    assert list(res.controller.values["target.pose"]) == target
    assert res.controller.name == "apm_control2"
    assert res.scenario.name == f"{C1}+apm_control2"
    # gains keep the new law's meaning: control 1's kd is no control-2 parameter, and
    # control 2's schedule gains stay at their defaults (not control 1's stiffness values)
    assert "gains.kd" not in res.controller.values
    assert main(["simulate", C1, "--out", str(tmp_path), "--controller", "apm_control2",
                 "--set", "plant_simulator.duration=0.5"]) == 0
    assert capsys.readouterr().out.startswith(f"{C1}+apm_control2: ")


def test_controller_swap_does_not_carry_gains(tmp_path):
    """Control 1's gains.kp (a stiffness, N/m) must not become control 2's gains.kp (a
    schedule gain, N s/m): the swapped run uses control 2's default."""
    from space_docking.control import law_specs
    text = (CONFIG / f"{C1}.yaml").read_text().replace("kp: 180.0 ", "kp: 7.0 ")
    text = text.replace("include: [space_robot.yaml]",
                        f"include: [{CONFIG / 'space_robot.yaml'}]")
    f = tmp_path / "c1.yaml"
    f.write_text(text)
    sc = load_scenario(f)
    assert sc.node_params("apm_control1")["gains.kp"] == 7.0
    swapped = sc.with_controller("apm_control2")
    default = next(s.default for s in law_specs("apm_control2") if s.name == "gains.kp")
    assert swapped.node_params("apm_control2").get("gains.kp", default) == default
    assert "target.pose" in swapped.carried["apm_control2"]


# ------------------------------------------------------------ 5: no tracebacks, nothing left
@pytest.fixture(scope="module")
def sim_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "c2"
    assert main(["simulate", "space_robot_control2", "--out", str(out),
                 "--set", "plant_simulator.duration=3.0"]) == 0
    return out


def test_report_on_a_npz_or_nothing_is_one_line(sim_folder, tmp_path, capsys):
    """Old: `report` on a .npz raised ValueError, `bag info /nonexistent` a traceback with
    exit 1, and a failed report left an empty --out folder."""
    capsys.readouterr()
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\ngarbage")
    empty = tmp_path / "empty"
    empty.mkdir()
    cases = [
        (["report", str(sim_folder / "trajectory.npz")], "not an MCAP file"),
        (["report", str(tmp_path / "nonexistent")], "no such file or folder"),
        (["report", str(empty)], "not a bag"),
        (["report", str(bad)], "cannot be reported"),
        (["bag", "info", "/nonexistent"], "no such file or folder"),
        (["bag", "info", str(bad)], "cannot be read"),
        (["bag", "repair", str(tmp_path / "nonexistent")], "no such file or folder"),
    ]
    for i, (argv, text) in enumerate(cases):
        out = tmp_path / f"out{i}"
        if argv[0] == "report":
            argv = argv + ["--out", str(out)]
        assert main(argv) == 2, argv
        assert text in one_line(capsys), argv
        assert not out.exists(), argv


# ------------------------------------------------------------ 6: simulate makes figures
DOCKING_FIGURES = {"distance.png", "speed_vs_distance.png", "motion.png", "path.png",
                   "efforts.png", "lyapunov.png", "joints.png"}


def test_simulate_writes_the_figures(sim_folder):
    """Old: `simulate` wrote metrics.json and trajectory.npz only; to see a run one had to
    launch it over DDS. (test_report.py checks these names against a launch's report.)"""
    names = {p.name for p in sim_folder.glob("*.png")}
    assert DOCKING_FIGURES <= names
    for name in DOCKING_FIGURES:
        assert (sim_folder / name).stat().st_size > 10_000, name


def test_report_accepts_a_simulate_folder(sim_folder, tmp_path, capsys):
    """Old: `report` on a simulate output folder raised FileNotFoundError. The metrics it
    computes from run.json + trajectory.npz (configs rebuilt from the JSON values) equal
    those simulate computed from the live objects."""
    out = tmp_path / "rep"
    assert main(["report", str(sim_folder), "--out", str(out)]) == 0
    capsys.readouterr()
    got = json.loads((out / "metrics.json").read_text())
    ref = json.loads((sim_folder / "metrics.json").read_text())
    for k, v in ref.items():
        assert got[k] == (pytest.approx(v) if isinstance(v, float) else v), k
    assert DOCKING_FIGURES <= {p.name for p in out.glob("*.png")}


def test_simulate_no_figures(tmp_path, capsys):
    assert main(["simulate", C1, "--out", str(tmp_path), "--no-figures",
                 "--set", "plant_simulator.duration=0.5"]) == 0
    assert not list(tmp_path.glob("*.png"))
    assert (tmp_path / "run.json").is_file()


# ------------------------------------------------------------ 4: checks before a run
def _c1_configs(target=None, wall_normal=None, controller=None, extra=None):
    from space_docking.run import configs
    sc = load_scenario(C1)
    if controller:
        sc = sc.with_controller(controller)
    ov = {"plant_simulator": {}, sc.controller: {}}
    if target is not None:
        ov[sc.controller]["target.pose"] = list(target)
        ov["plant_simulator"]["wall.point"] = list(target[:2])
    if wall_normal is not None:
        ov["plant_simulator"]["wall.normal"] = list(wall_normal)
    for node, params in (extra or {}).items():
        ov.setdefault(node, {}).update(params)
    return configs(sc, ov)


def test_target_beyond_reach_is_warned():
    """Old: a target 7.11 m from joint 1 (arm 7 m) ran 40 s and ended "not docked" with no
    hint. Closed form (base held): a planar arm's tip gets no nearer than d - L to a point
    d > L from its first joint (the arm straight towards it): 7.11 - 7 = 0.11 m."""
    import math
    from space_docking.preflight import inspect_docking
    j1 = (1.5, 0.0)  # joint 1: half the 3 m body from the base centre at the origin
    ang = math.atan2(-1.7071067811865475, 7.449747468305834 - 1.5)
    far = (j1[0] + 7.11 * math.cos(ang), j1[1] + 7.11 * math.sin(ang), ang)
    pc, cc = _c1_configs(target=far)
    ins = inspect_docking(pc, cc)
    assert ins.closest_position == pytest.approx(0.11, abs=1e-4)
    assert any("out of reach" in w and "0.1100 m" in w for w in ins.warnings), ins.warnings
    near = (j1[0] + 6.9 * math.cos(ang), j1[1] + 6.9 * math.sin(ang), ang)
    ins = inspect_docking(*_c1_configs(target=near))
    assert ins.closest_position < 1e-3 and not ins.warnings, ins.warnings


def test_schedule_for_another_path_is_warned_with_scaled_breakpoints():
    """Old: control 2's default breakpoints (1.4142 m path) on a 0.8 m path gave schedule
    error 1.0 and 10x the peak effort, unannounced."""
    from space_docking.preflight import inspect_docking
    start = (6.449747468305834, -0.7071067811865476)
    d = 0.8 / 2 ** 0.5
    target = (start[0] + d, start[1] - d, -0.7853981633974483)
    ins = inspect_docking(*_c1_configs(target=target, controller="apm_control2",
                                       wall_normal=[-1.0, 1.0]))
    assert ins.path_length == pytest.approx(0.8, abs=1e-9)
    bp = (0.3536, 1.0607, 1.4142)
    assert ins.suggested_breakpoints == pytest.approx([b * 0.8 / 1.4142 for b in bp], abs=1e-4)
    assert any("longer than the path (0.8000 m" in w for w in ins.warnings), ins.warnings
    # the shipped control-2 case is made for its path: no warning
    from space_docking.run import configs
    sc = load_scenario("space_robot_control2")
    assert not inspect_docking(*configs(sc)).warnings


def test_schedule_time_against_quadrature():
    """The closed form of int dd / vd(d) against scipy's adaptive quadrature of the same
    SpeedSchedule.speed (catches a wrong log term in the ramp, as a trapezoid rule on a
    coarse grid got: 105 s instead of 100 s for Table 3)."""
    from scipy.integrate import quad
    from space_docking.control.apm import SpeedSchedule
    from space_docking.preflight import schedule_time
    for bp, vM, vm, d0 in [((0.3536, 1.0607, 1.4142), 0.05, 0.0001, 1.4142),
                           ((0.2, 0.6, 0.8), 0.05, 0.0001, 1.0),   # beyond ep_ini too
                           ((0.3, 0.5, 0.9), 0.02, 0.001, 0.4)]:   # ends on the plateau
        sched = SpeedSchedule(*bp, vM, vm)
        pts = [p for p in bp if 1e-3 < p < d0]
        ref, _ = quad(lambda d: 1.0 / sched.speed(d), 1e-3, d0, points=pts, limit=500,
                      epsabs=1e-10, epsrel=1e-10)
        assert schedule_time(sched, d0) == pytest.approx(ref, rel=1e-8)


def test_duration_too_short_for_the_schedule_is_warned(tmp_path, capsys):
    """control 2 on the control-1 scenario (60 s) cannot dock: the schedule needs ~105 s."""
    assert main(["simulate", C1, "--out", str(tmp_path), "--controller", "apm_control2",
                 "--no-figures", "--set", "plant_simulator.duration=0.5"]) == 0
    err = capsys.readouterr().err
    assert "duration = 0.5 s is shorter than the speed schedule needs" in err


def test_start_behind_the_wall_is_refused(tmp_path, capsys):
    """Old: a wall normal pointing the wrong way ran and reported "precontact 0.00-16.93 s"."""
    out = tmp_path / "out"
    for cmd in ("simulate", "launch"):
        assert main([cmd, C1, "--out", str(out), "--set",
                     "plant_simulator.wall.normal=[1.0, -1.0]"]) == 2
        line = one_line(capsys)
        assert "'wall.normal' = [0.7071, -0.7071]" in line and "beyond the wall" in line, line
        assert "[-0.7071, 0.7071]" in line
        assert not out.exists()


def test_inspect_prints_the_start_pose_and_reach(capsys):
    """`inspect` gives what a scenario of one's own is built from: the start's end-effector
    pose (here the closed form of the reference start: base at the origin, joints 45, -90,
    0 deg, links 3 m, 3 m, 1 m after a 1.5 m offset: (1.5 + 3 cos45 + 3 cos45 + 1 cos45,
    3 sin45 - 3 sin45 - 1 sin45) = (6.4497, -0.7071) m), the reach and the schedule."""
    assert main(["inspect", "space_robot_control2"]) == 0
    out = capsys.readouterr().out
    assert "start end-effector pose: (6.4497, -0.7071) m, yaw -45.00 deg" in out
    assert "joint 1 at (1.5000, 0.0000) m, arm length 7.000 m" in out
    assert "path 1.4142 m" in out and "no problem found" in out


def test_inspect_before_a_target_and_path_suggestion(tmp_path, capsys):
    """A file with the start alone: `inspect --path 0.8` gives the start pose and a target
    0.8 m along the hand's axis: start + 0.8 (cos yaw, sin yaw), closed form of the
    reference start (6.4497, -0.7071) m, yaw -45 deg -> (7.0154, -1.2728)."""
    f = tmp_path / "start.yaml"
    f.write_text(f"scenario:\n  ros__parameters:\n    namespace: space_robot\n"
                 f"    include: [{CONFIG / 'space_robot.yaml'}]\n"
                 "    nodes: [plant_simulator, apm_control2]\n"
                 "/**/plant_simulator:\n  ros__parameters:\n    initial_positions: "
                 "[0.0, 0.0, 0.0, 0.7853981633974483, -1.5707963267948966, 0.0]\n")
    assert main(["inspect", str(f), "--path", "0.8"]) == 0
    out = capsys.readouterr().out
    assert "start end-effector pose: (6.4497, -0.7071) m" in out
    assert "target: {pose: [7.0154, -1.2728, -0.78539816339744" in out
    assert "normal: [-0.7071, 0.7071]" in out and "breakpoints: [0.2, 0.6, 0.8]" in out
    assert "'target.pose' of apm_control2 is missing" in out  # a note, not a failure


def test_docs_scenario_is_complete_and_clean(tmp_path):
    """The page's scenario file is whole (no [...]) and passes every check before a run."""
    import re
    from space_docking.preflight import inspect_docking
    from space_docking.run import configs
    text = (ROOT / "docs" / "your-own-scenario.md").read_text()
    assert "[...]" not in text and "..." not in text.split("## 2.")[0]
    body = re.search(r"cat > my_docking.yaml <<'EOF'\n(.*?)\nEOF\n", text, re.S).group(1)
    f = tmp_path / "my_docking.yaml"
    f.write_text(body)
    ins = inspect_docking(*configs(load_scenario(f)))
    assert not ins.warnings and not ins.errors
    assert ins.path_length == pytest.approx(0.8, abs=1e-4)


# ------------------------------------------------------------ 10: signals
def test_sigint_then_sigterm_to_a_controller_is_quiet(ros_env):
    """Old: SIGINT then SIGTERM to a controller printed a KeyboardInterrupt traceback (the
    second signal hit the clean-up); measured 3 of 3 before the fix, 0 of 5 after. Timing
    dependent: the two signals are sent back to back, so the second lands during the
    clean-up of the first nearly every time."""
    import signal
    import time
    cmd = [str(BIN / "apm_control1"), "--ros-args", "-r", "__ns:=/space_robot",
           "--params-file", str(CONFIG / "space_robot.yaml"),
           "--params-file", str(CONFIG / f"{C1}.yaml")]
    for _ in range(2):
        p = subprocess.Popen(cmd, env=ros_env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
        try:
            line = p.stdout.readline()  # its first log line: the handlers are in place
            assert "apm_control1:" in line, line
            time.sleep(0.2)
            p.send_signal(signal.SIGINT)
            p.send_signal(signal.SIGTERM)
            out, _ = p.communicate(timeout=30)
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        assert "Traceback" not in out and "race condition" not in out, out
        assert p.returncode == 0, (p.returncode, out)


def test_launcher_stopped_by_sigterm_says_so(ros_env, tmp_path):
    """Old: a launch stopped with SIGTERM stopped its nodes with SIGINT, and the plant's log
    said "stopped by SIGINT"; the launcher said "interrupted"."""
    import signal
    import time
    out = tmp_path / "run"
    p = subprocess.Popen([str(BIN / "space-docking"), "launch", C1, "--out", str(out),
                          "--no-record", "--set", "plant_simulator.duration=600.0"],
                         env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        deadline = time.monotonic() + 60
        log = out / "logs" / "plant_simulator.log"
        while time.monotonic() < deadline:  # wait until the plant runs
            if log.exists() and "progress:" in log.read_text():
                break
            time.sleep(0.2)
        p.send_signal(signal.SIGTERM)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert "stopped by SIGTERM" in stderr, stderr
    assert "stopped by SIGTERM" in log.read_text()
    assert "SIGINT" not in log.read_text()
    assert "Traceback" not in stderr


# ------------------------------------------------------------ 10: details
def test_bag_info_says_sim_time_and_how_the_run_ended(tmp_path):
    """Old: `bag info` gave the receive-time span (wall time) of a sim-time run and said
    "complete" for a run the plant cut short (report said "cut short"). The /clock stamps
    are written here by rclpy's serializer, read back by the summary's own CDR parsing."""
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from space_docking.bag import BagWriter, read_bag
    folder = tmp_path / "bag"
    w = BagWriter(folder, custom_data={"space_docking.run_complete": "false",
                                       "space_docking.run_outcome": "interrupted",
                                       "space_docking.run_error": "stopped by SIGTERM"})
    w.add_topic("/clock", "rosgraph_msgs/msg/Clock", [])
    t0 = 1_700_000_000_000_000_000
    for k in range(251):  # sim time 0 .. 2.5 s at 0.01 s, received over 0.25 s of wall time
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(k * 10_000_000, 1_000_000_000)
        w.write("/clock", serialize_message(c), t0 + k * 1_000_000)
    w.close()
    line = read_bag(folder).summary().splitlines()[0]
    assert "sim time 0.000-2.500 s (/clock)" in line and "0.250 s of wall time" in line, line
    assert "file complete; run cut short (interrupted: stopped by SIGTERM)" in line, line


def test_duration_is_a_round_number(tmp_path, capsys):
    """Old: metrics.json held "duration": 120.00000000000001 (a float difference of sums);
    sim time is whole nanoseconds, so it is rounded to them."""
    assert main(["simulate", C1, "--out", str(tmp_path), "--no-figures",
                 "--set", "plant_simulator.duration=0.3"]) == 0
    capsys.readouterr()
    got = json.loads((tmp_path / "metrics.json").read_text())["duration"]
    assert repr(got) == "0.3"


def test_summary_says_docked_first_then_precontact():
    """Old: "precontact 36.73-41.87 s ... docked at 36.03 s": docked first, in words."""
    from space_docking.analysis.metrics import summarize
    m = {"final_distance": 1e-4, "precontact": True, "precontact_interval": [36.73, 41.87],
         "min_signed_distance": -0.0004, "docking_time": 36.03}
    text = summarize(m)
    assert text.startswith("docked at 36.03 s (within 1 mm of the target from then on), then "
                           "precontact 36.73-41.87 s"), text
    m["docking_time"] = 50.0
    assert summarize(m).startswith("precontact 36.73-41.87 s"), summarize(m)


def _figures(monkeypatch, tmp_path):
    """Run simulate with the report's _save patched to keep each figure (name -> Figure)."""
    from space_docking.analysis import report
    kept = {}
    real = report._save

    def keep(fig, path, figures):
        kept[path.name] = fig
        fig.canvas.draw()
        figures.append(path)
    monkeypatch.setattr(report, "_save", keep)
    assert main(["simulate", C1, "--out", str(tmp_path), "--set",
                 "plant_simulator.duration=7.0"]) == 0
    monkeypatch.setattr(report, "_save", real)
    return kept


def test_figure_details(monkeypatch, tmp_path, capsys):
    """Old: joints.png coloured a joint differently in the effort panel, motion.png had no
    colour bar for time, the Lyapunov plot's symlog switch at 1e-6 drew a kink."""
    figs = _figures(monkeypatch, tmp_path)
    capsys.readouterr()
    pos, vel, eff = figs["joints.png"].axes[:3]
    colour = {ln.get_label().split(" [")[0]: ln.get_color() for ln in pos.lines}
    for ax in (vel, eff):
        for ln in ax.lines:
            assert ln.get_color() == colour[ln.get_label()], ln.get_label()
    motion = figs["motion.png"]
    bars = [ax for ax in motion.axes if ax.get_ylabel().startswith("time")]
    assert len(bars) == 1
    assert bars[0].get_ylim() == pytest.approx((0.0, 7.0))  # drawn at 0, 3, 6 s and the last, 7 s
    assert figs["lyapunov.png"].axes[0].get_yscale() == "log"
    import matplotlib.pyplot as plt
    for f in figs.values():
        plt.close(f)


def test_help_has_no_rst_quoting(capsys):
    """Old: `space-docking --help` showed ``double backquotes`` (reStructuredText)."""
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "``" not in capsys.readouterr().out


def test_launch_prints_its_own_domain_and_what_no_record_leaves_out(ros_env, tmp_path):
    """Old: `launch` did not say which domain it ran on (pid % 90 + 10, or 42 from the
    Makefile), and `--no-record` wrote no metrics.json without a word."""
    import re
    env = {k: v for k, v in ros_env.items() if k != "ROS_DOMAIN_ID"}
    out = tmp_path / "run"
    proc = subprocess.run([str(BIN / "space-docking"), "launch", C1, "--out", str(out),
                           "--no-record", "--set", "plant_simulator.duration=0.2"],
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    m = re.search(r"domain: ROS_DOMAIN_ID=(\d+) \(a domain of its own\)", proc.stdout)
    assert m and 10 <= int(m.group(1)) <= 99, proc.stdout
    assert "no bag recorded (--no-record): no metrics.json" in proc.stdout
    assert not (out / "metrics.json").exists()


# ------------------------------------------------------------ 9: topic and param verbs
@pytest.fixture
def talker(ros_context, ros_domain):
    """A node on this test's domain: /demo/joint_states at 50 Hz (wall timer), a double
    parameter 'gain' that may change, and a second node that refuses changes."""
    import threading
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from space_docking.nodes.params import refuse_runtime_changes
    node = Node("talker", namespace="demo", context=ros_context)
    node.declare_parameter("gain", 1.5)
    fixed = Node("fixed", namespace="demo", context=ros_context)
    fixed.declare_parameter("gain", 2.5)
    refuse_runtime_changes(fixed)
    pub = node.create_publisher(JointState, "joint_states", 10)
    sent = []

    def tick():
        msg = JointState(name=["j1"], position=[float(len(sent))])
        pub.publish(msg)
        sent.append(msg)
    node.create_timer(0.02, tick)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    ex.add_node(fixed)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.05)
    th = threading.Thread(target=spin, daemon=True)
    th.start()
    yield ros_domain, node, sent
    stop.set()
    th.join(5)
    ex.shutdown()
    node.destroy_node()
    fixed.destroy_node()


def test_topic_verbs_without_ros2(talker):
    """`topic list|echo|hz` through rclpy, against a publisher whose messages and rate are
    known: echo prints a message that was sent, hz finds the 50 Hz timer (loose bounds: a
    loaded machine)."""
    from space_docking import rostools
    domain, _, sent = talker
    lines: list[str] = []
    assert "/demo/joint_states" in rostools.topic_list(domain, out=lines.append)
    msgs = rostools.topic_echo("/demo/joint_states", domain, count=2, out=lines.append)
    assert [m.position[0] for m in msgs] in ([s.position[0] for s in sent[i:i + 2]]
                                             for i in range(len(sent)))
    assert "name: [j1]" in lines[-1] and lines[-1].endswith("---")
    hz = rostools.topic_hz("/demo/joint_states", domain, duration=2.0, out=lines.append)
    assert 25.0 < hz["rate"] < 60.0, hz


def test_param_verbs_without_ros2(talker):
    from space_docking import rostools
    from space_docking.errors import ConfigError, SpaceDockingError
    domain, node, _ = talker
    out: list[str] = []
    assert "gain" in rostools.param_list("/demo/talker", domain, out=out.append)
    assert rostools.param_get("/demo/talker", "gain", domain, out=out.append) == 1.5
    # an integer literal for a double parameter is that double (as with --set)
    assert rostools.param_set("/demo/talker", "gain", "3", domain, out=out.append) == 3.0
    assert node.get_parameter("gain").value == 3.0
    with pytest.raises(ConfigError, match="did you mean 'gain'"):
        rostools.param_get("/demo/talker", "gian", domain, out=out.append)
    # a node that reads its parameters at start-up refuses a set instead of ignoring it
    with pytest.raises(ConfigError, match="reads its parameters at start-up only"):
        rostools.param_set("/demo/fixed", "gain", "4.0", domain, out=out.append)
    with pytest.raises(SpaceDockingError, match="did you mean '/demo/talker'"):
        rostools.param_get("/demo/talkr", "gain", domain, wait=4.0, out=out.append)


# ------------------------------------------------------------ 2: the plant's wait
def _plant_waits(ros_context, recorder_topics, startup_timeout=3.0):
    """Plant (start.wait_for_recorder) + controller + a 'recorder' started by hand that
    says ready and subscribes to ``recorder_topics`` only; returns the plant's end."""
    import rclpy
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool
    from space_docking.nodes.apm_controller import ApmControl1
    from space_docking.nodes.common import make_executor
    from space_docking.nodes.plant_simulator import PlantSimulator
    sc = load_scenario(C1)
    args = ["--ros-args"] + sum((["--params-file", str(f)] for f in sc.files), [])
    plant = PlantSimulator(context=ros_context, namespace=sc.namespace, cli_args=args,
                           parameter_overrides=[
                               Parameter("start.wait_for_recorder", value=True),
                               Parameter("startup_timeout", value=startup_timeout),
                               Parameter("duration", value=0.05)])
    ctrl = ApmControl1(context=ros_context, namespace=sc.namespace, cli_args=args)
    rec = rclpy.create_node("bag_recorder", namespace=sc.namespace, context=ros_context)
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    rec.create_publisher(Bool, "~/ready", latched).publish(Bool(data=True))
    for t in recorder_topics:
        rec.create_subscription(JointState, t, lambda m: None, 10)
    ex = make_executor(ros_context)
    for n in (plant, ctrl, rec):
        ex.add_node(n)
    ex.spin_until_future_complete(plant.done, timeout_sec=startup_timeout + 30)
    out = (plant.done.result() if plant.done.done() else None, plant.error)
    for n in (plant, ctrl, rec):
        n.destroy_node()
    return out


def test_plant_says_what_it_waits_for(ros_context):
    """Old: with start.wait_for_recorder and a recorder that records only joint_states and
    effort_command, the plant waited out startup_timeout and said "no controller answered";
    the true cause is that nobody subscribes to pose, twist, odometry and /clock."""
    code, error = _plant_waits(ros_context, ["joint_states", "effort_command"])
    assert code not in (None, 0), (code, error)
    assert "no controller answered" not in error
    assert "still waiting for a subscriber of /space_robot/end_effector/pose, " \
           "/space_robot/end_effector/twist, /space_robot/base/odom, /clock" in error, error
    assert "controller (no publisher" not in error  # the controller was there


def test_plant_waiting_logs_while_it_waits(ros_env, tmp_path):
    """While it waits, the plant's log says for what (here: no controller at all)."""
    cmd = [str(BIN / "plant_simulator"), "--ros-args", "-r", "__ns:=/space_robot",
           "--params-file", str(CONFIG / "space_robot.yaml"),
           "--params-file", str(CONFIG / f"{C1}.yaml"), "-p", "startup_timeout:=2.5"]
    proc = subprocess.run(cmd, env=ros_env, capture_output=True, text=True, timeout=60)
    text = proc.stdout + proc.stderr
    assert "waiting to start (" in text and "for a controller (no publisher of " \
           "effort_command)" in text, text
    assert "still waiting for a controller" in text and "is a controller running" in text


def test_closest_name_for_a_node_key_and_a_choice(tmp_path, capsys):
    """A params-file node key and a string choice get the closest known name too."""
    f = tmp_path / "s.yaml"
    f.write_text(f"scenario:\n  ros__parameters:\n    namespace: space_robot\n"
                 f"    include: [{CONFIG / 'space_robot.yaml'}]\n"
                 "    nodes: [plant_simulator, apm_control1]\n"
                 "/**/plant_simulatr:\n  ros__parameters:\n    dt: 0.1\n")
    assert main(["simulate", str(f), "--out", str(tmp_path / "o")]) == 2
    assert "did you mean '/**/plant_simulator'?" in one_line(capsys)
    assert main(["simulate", C1, "--out", str(tmp_path / "o"), "--set",
                 "plant_simulator.mode=lockstp"]) == 2
    assert "did you mean 'lockstep'?" in one_line(capsys)


def test_controller_swap_across_kinds_is_one_clear_line(tmp_path, capsys):
    """A tracking law on a docking scenario (or the reverse) is refused naming the laws that
    fit, instead of failing later on a parameter it lacks (model_mismatch, target.pose)."""
    assert main(["simulate", C1, "--out", str(tmp_path), "--controller", "pd_controller"]) == 2
    line = one_line(capsys)
    assert "a tracking law" in line and "expected one of apm_control0, apm_control1" in line
    assert main(["simulate", "elbow_sine", "--out", str(tmp_path), "--controller",
                 "apm_control1"]) == 2
    assert "expected one of pd_controller" in one_line(capsys)


def test_launch_progress_shows_the_plants_wait(tmp_path):
    """A launch's console shows the plant's 'waiting to start' line while it waits (the
    plant's log line, read as a launch reads it), and progress once it runs."""
    from space_docking.run import last_progress
    log = tmp_path / "plant_simulator.log"
    log.write_text("[INFO] [1.0] [p]: space_robot: 6 coordinates\n"
                   "[INFO] [2.0] [p]: waiting to start (1 s of startup_timeout = 60 s): for "
                   "a controller (no publisher of effort_command)\n")
    assert last_progress(log).startswith("waiting to start (1 s of startup_timeout = 60 s)")
    log.write_text(log.read_text() + "[INFO] [3.0] [p]: progress: t = 0.5 / 5.0 s\n")
    assert last_progress(log) == "t = 0.5 / 5.0 s"


def test_checks_before_a_3d_run_use_the_3d_position():
    """Catches the planar checks applied to a 3-D plant: the wall's signed distance of a
    7-value pose cut to (x, y) raised a broadcasting traceback before every 3-D run. By
    hand: the shipped 3-D port lies on its wall, so the target's distance is 0 and the
    start's equals the straight path's length (the wall is square to the path)."""
    from space_docking.preflight import describe, inspect_docking
    from space_docking.run import configs
    sc = load_scenario("space_robot3d_control2")
    pc, cc = configs(sc, {})
    ins = inspect_docking(pc, cc)
    assert not ins.errors and not ins.warnings, (ins.errors, ins.warnings)
    assert ins.target_wall_distance == pytest.approx(0.0, abs=1e-12)
    assert ins.start_wall_distance == pytest.approx(ins.path_length, rel=1e-9)
    assert ins.direction.shape == (3,)
    text = describe(ins, pc, cc)
    assert "attitude quaternion" in text and "not searched for a 3-D plant" in text
    flipped = configs(sc, {"plant_simulator": {"wall.normal": [-c for c in pc.wall.normal]}})
    assert inspect_docking(*flipped).errors  # start behind the wall: refused in 3-D too


def test_inspect_refuses_a_bad_controller_setting(capsys):
    """Catches inspect printing "no problem found" and exiting 0 when a controller setting
    is wrong (a 2-value target for a planar plant): a target that is given must be valid."""
    assert main(["inspect", "space_robot_control2", "--set",
                 "apm_control2.target.pose=[1.0, 2.0]"]) == 2
    assert "target.pose" in one_line(capsys)


def test_inspect_with_another_controller_keeps_the_target(capsys):
    """`--controller` carries the scenario's target over in inspect as in simulate and
    launch (catches inspect dropping it: "no target" and no path checks)."""
    assert main(["inspect", "space_robot_control1", "--controller", "apm_control2"]) == 0
    out = capsys.readouterr().out
    assert "target: (7.4497, -1.7071) m" in out and "schedule.breakpoints" in out


def test_output_into_a_closed_pipe_is_no_traceback():
    """`space-docking params --markdown | head -1`: the reader leaves early; the command
    ends with 141 (128 + SIGPIPE, as a shell reports it) and prints nothing (it printed a
    BrokenPipeError traceback)."""
    p = subprocess.Popen([sys.executable, "-m", "space_docking.cli", "params", "--markdown"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()  # before the command writes
    err = p.stderr.read().decode()
    assert p.wait(timeout=60) == 141 and err == "", err[-500:]
