"""A catalogue of bad configurations: each ends ``space-docking simulate``/``launch`` or a
node with a non-zero exit and ONE line naming the parameter, the value and what was
expected, no traceback.

Most cases go through the CLI's ``main()`` in this process (no DDS, milliseconds each);
``launch`` validates before it starts any process, so a few cases check that too; the
node cases (params files as rcl reads them) run as processes, all at once.
"""
import re
import subprocess
import sys
from pathlib import Path

import pytest

from space_docking.cli import main
from space_docking.scenario import config_dir

from cli_output import one_line

CONFIG = config_dir()
BIN = Path(sys.executable).parent
C1 = "space_robot_control1"
P = "plant_simulator"
A1 = "apm_control1"
S3 = "space_robot3d_control2"
M6 = "mta6_alpha_sweep"

# (id, scenario, --set items, texts the one line must hold: parameter, value, expectation)
SET_CASES = [
    # wrong types
    # (an integer literal for a double is that double on the command line, issue 13: see
    # test_first_day.py; in a params file it stays an error, FILE_CASES 'file_integer')
    ("dt_bool", C1, [f"{P}.dt=true"], ["'dt' = True", "expected a double"]),
    ("substeps_double", C1, [f"{P}.substeps=1.5"], ["'substeps' = 1.5", "expected an integer"]),
    ("positions_string", C1, [f"{P}.initial_positions=zero"],
     ["'initial_positions' = 'zero'", "expected a list of doubles"]),
    ("mode_unknown", C1, [f"{P}.mode=fast"], ["'mode' = 'fast'", "one of lockstep, realtime"]),
    ("policy_unknown", C1, [f"{P}.effort_limit_policy=ignore"],
     ["'effort_limit_policy' = 'ignore'", "one of clamp, reject"]),
    # wrong lengths and shapes
    ("positions_short", C1, [f"{P}.initial_positions=[0.0, 0.0]"],
     ["'initial_positions' = [", "expected 6 values, one per joint"]),
    ("positions_nested", C1, [f"{P}.initial_positions=[[0.0]]"],
     ["'initial_positions'[0] = [0.0]", "expected a double"]),
    ("velocities_length", C1, [f"{P}.initial_velocities=[0.0]"],
     ["'initial_velocities' = [", "expected 6 values or none"]),
    ("inertias_shape", C1, [f"{P}.model.inertias=[1.0, 2.0, 3.0]"],
     ["'model.inertias' = [1.0, 2.0, 3.0]", "expected 4 values, one per body"]),
    ("joint_names_count", C1, [f"{P}.model.joint_names=[a, b]"],
     ["'model.joint_names' = ['a', 'b']", "expected 3 names"]),
    ("kd_length", C1, [f"{A1}.gains.kd=[1.0, 2.0]"],
     ["'gains.kd' = [1.0, 2.0]", "expected a list of 3 doubles"]),
    ("target_length", C1, [f"{A1}.target.pose=[1.0, 2.0]"],
     ["'target.pose' = [1.0, 2.0]", "expected a list of 3 doubles"]),
    ("wall_point_shape", C1, [f"{P}.wall.point=[0.0, 0.0, 0.0]"],
     ["'wall.point' = [0.0, 0.0, 0.0]", "expected 2 values"]),
    ("effort_limits_length", C1, [f"{P}.effort_limits=[1.0]"],
     ["'effort_limits' = [1.0]", "expected 3 values, one per actuated joint"]),
    # negative or zero masses, lengths, gains, dt, duration; substeps < 1
    ("mass_negative", C1, [f"{P}.model.masses=[-1500.0, 50.0, 50.0, 15.0]"],
     ["'model.masses'[0] = -1500.0", "expected > 0"]),
    ("mass_zero", C1, [f"{P}.model.masses=[1500.0, 0.0, 50.0, 15.0]"],
     ["'model.masses'[1] = 0.0", "expected > 0"]),
    ("length_zero", C1, [f"{P}.model.lengths=[3.0, 0.0, 3.0, 1.0]"],
     ["'model.lengths'[1] = 0.0", "expected > 0"]),
    ("controller_length_negative", C1, [f"{A1}.model.lengths=[3.0, 3.0, -3.0, 1.0]"],
     ["'model.lengths'[2] = -3.0", "expected > 0"]),
    ("kp_negative", C1, [f"{A1}.gains.kp=-180.0"], ["'gains.kp' = -180.0", "expected >= 0"]),
    ("kd_negative", C1, [f"{A1}.gains.kd=[200.0, -200.0, 200.0]"],
     ["'gains.kd'[1] = -200.0", "expected >= 0"]),
    ("ep_max_zero", C1, [f"{A1}.gains.ep_max=0.0"], ["'gains.ep_max' = 0.0", "expected > 0"]),
    ("dt_zero", C1, [f"{P}.dt=0.0"], ["'dt' = 0.0", "expected > 0"]),
    ("dt_negative", C1, [f"{P}.dt=-0.01"], ["'dt' = -0.01", "expected > 0"]),
    ("dt_nan", C1, [f"{P}.dt=.nan"], ["'dt' = nan", "expected a finite number"]),
    ("duration_zero", C1, [f"{P}.duration=0.0"], ["'duration' = 0.0", "expected > 0"]),
    ("duration_negative", C1, [f"{P}.duration=-5.0"], ["'duration' = -5.0", "expected > 0"]),
    ("duration_below_dt", C1, [f"{P}.duration=0.001"], ["'duration' = 0.001", "expected >= dt"]),
    ("substeps_zero", C1, [f"{P}.substeps=0"], ["'substeps' = 0", "expected >= 1"]),
    ("effort_limit_negative", C1, [f"{P}.effort_limits=[1.0, -1.0, 1.0]"],
     ["'effort_limits'[1] = -1.0", "expected > 0"]),
    ("command_timeout_zero", C1, [f"{P}.command_timeout=0.0"],
     ["'command_timeout' = 0.0", "expected > 0"]),
    ("state_timeout_negative", C1, [f"{A1}.state_timeout=-1.0"],
     ["'state_timeout' = -1.0", "expected >= 0"]),
    ("divergence_limit_zero", C1, [f"{P}.divergence_limit=0.0"],
     ["'divergence_limit' = 0.0", "expected > 0"]),
    # unknown model or law names, a typo, a zero wall normal
    ("model_unknown", C1, [f"{P}.model.name=warp_drive"],
     ["'model.name' = 'warp_drive'", "expected one of space_robot"]),
    ("parameter_typo", C1, [f"{A1}.gians.kp=1.0"],
     ["'gians.kp'", "not a known parameter (did you mean 'gains.kp'?)"]),
    ("wall_normal_zero", C1, [f"{P}.wall.normal=[0.0, 0.0]"],
     ["'wall.normal' = [0.0, 0.0]", "expected a non-zero vector"]),
    ("set_malformed", C1, [f"{P}"], ["--set 'plant_simulator'", "expected NODE.PARAM=VALUE"]),
    # the elbow
    ("elbow_link_length_zero", "elbow_step", [f"{P}.model.link1.length=0.0"],
     ["'model.link1.length' = 0.0", "expected > 0"]),
    ("elbow_kp_negative", "elbow_step", ["pd_controller.gains.kp=[-1.0, 2000.0]"],
     ["'gains.kp'[0] = -1.0", "expected >= 0"]),
    # the six-joint wind-tunnel arm (issue 16)
    ("mta6_limits_wrong_order", M6, [f"{P}.model.limits.position_min=[-93.0, -55.5, -249.4, "
                                     "190.0, -180.4, -354.4]"],
     ["'model.limits.position_min' = [", "joint 'elbow_pitch': a lower limit below the upper"]),
    ("mta6_locked_outside_limits", M6, [f"{P}.model.actuated_joints=[torso_yaw, shoulder_pitch, "
                                        "elbow_roll, elbow_pitch, wrist_pitch]",
                                        f"{P}.model.locked_positions=[400.0]"],
     ["'model.locked_positions' = [400.0]", "joint 'wrist_roll' at 400 deg inside its limits"]),
    ("mta6_payload_mass_negative", M6, [f"{P}.model.payload.mass_amplitude=3.0"],
     ["'model.payload.mass_amplitude' = 3.0", "expected |value| <= model.payload.mass = 2.355"]),
    ("mta6_pose_out_of_reach", M6, ["ik_trajectory.trajectory.attitude_sweep.center_offset="
                                    "[0.0, 1.5, 0.0]"],
     ["pose out of reach at t = 0 s", "misses it by"]),
    ("mta6_singular_path", M6, ["ik_trajectory.trajectory.attitude_sweep.home="
                                "[0.0, 10.0, 0.0, 0.0, -30.0, 0.0]",
                                "ik_trajectory.trajectory.attitude_sweep.range=[0.0, 0.0]"],
     ["singular path at t = 0 s", "smallest singular value"]),
    # a robot from URDF (issue 15): the 3-D study's scenario with one value broken
    ("urdf_missing", S3, [f"{P}.model.urdf=/nonexistent/robot.urdf"],
     ["'model.urdf' = '/nonexistent/robot.urdf'", "expected an existing URDF file"]),
    ("urdf_package_missing", S3, [f"{P}.model.urdf=package://space_docking/config/nope.urdf"],
     ["'model.urdf' = 'package://space_docking/config/nope.urdf'", "expected an existing file"]),
    ("urdf_does_not_parse", S3, [f"{P}.model.urdf={CONFIG / 'space_robot.yaml'}"],
     ["'model.urdf' = '", "expected a URDF that parses"]),
    ("urdf_unknown_frame", S3, [f"{P}.model.end_effector_frame=gripper"],
     ["'model.end_effector_frame' = 'gripper'", "expected a link or frame of the URDF"]),
    ("urdf_unknown_joint", S3, [f"{P}.model.actuated_joints=[panda_joint1, elbow]"],
     ["'model.actuated_joints' = ['panda_joint1', 'elbow']", "unknown: elbow"]),
    ("urdf_locked_outside_limits", S3, [f"{P}.model.actuated_joints=[panda_joint1, "
                                        "panda_joint2, panda_joint3, panda_joint5, "
                                        "panda_joint6, panda_joint7]"],
     ["'model.locked_positions' = []", "joint 'panda_joint4' at 0 inside its limits"]),
    ("urdf_inertia_not_positive_definite", S3, [f"{P}.model.base_body.inertia=[1.0, 1.0, -1.0]"],
     ["'model.base_body.inertia' = [1.0, 1.0, -1.0]", "expected a positive-definite inertia"]),
    ("urdf_base_body_massless", S3, [f"{P}.model.base_body.mass=0.0"],
     ["'model.base_body.mass' = 0.0", "expected > 0 [kg] when model.base_body.inertia"]),
    ("urdf_end_effector_not_moved", S3, [f"{P}.model.end_effector_frame=panda_link0"],
     ["'model.end_effector_frame' = 'panda_link0'", "expected a frame that an actuated joint"]),
    ("urdf_quaternion_not_unit", S3, [f"{P}.initial_positions=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, "
                                      "2.0, 0.0, -0.78, 0.0, -2.35, 0.0, 1.57, 0.78]"],
     ["'initial_positions' = [", "expected a unit base quaternion"]),
    ("urdf_joint_outside_limits", S3, [f"{P}.initial_positions=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, "
                                       "1.0, 0.0, -0.78, 0.0, 0.5, 0.0, 1.57, 0.78]"],
     ["'initial_positions' = [", "joint 'panda_joint4' at 0.5 inside its limits"]),
    ("urdf_target_not_unit", S3, ["apm_control2.target.pose=[0.4, 0.0, 0.4, 1.0, 1.0, 0.0, 0.0]"],
     ["'target.pose' = [", "expected a unit quaternion"]),
    ("urdf_target_planar", S3, ["apm_control2.target.pose=[0.4, 0.0, 0.4]"],
     ["'target.pose' = [0.4, 0.0, 0.4]", "expected 7 values"]),
    ("urdf_wall_planar", S3, [f"{P}.wall.point=[0.4, 0.0]"],
     ["'wall.point' = [0.4, 0.0]", "expected 3 values (x, y, z) [m] for a 3-D model"]),
]


def check(line, texts):
    for text in texts:
        assert text in line, f"{text!r} not in {line!r}"


@pytest.mark.parametrize("case", SET_CASES, ids=[c[0] for c in SET_CASES])
def test_simulate_refuses(case, tmp_path, capsys):
    _, scenario, sets, texts = case
    argv = ["simulate", scenario, "--out", str(tmp_path / "out")]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    check(one_line(capsys), texts)


LAUNCH_CASES = [c for c in SET_CASES if c[0] in ("dt_zero", "mass_negative", "wall_normal_zero",
                                                  "mode_unknown", "kd_length")]


@pytest.mark.parametrize("case", LAUNCH_CASES, ids=[c[0] for c in LAUNCH_CASES])
def test_launch_refuses_before_starting_anything(case, tmp_path, capsys):
    _, scenario, sets, texts = case
    out = tmp_path / "out"
    argv = ["launch", scenario, "--out", str(out), "--domain-id", "231"]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    check(one_line(capsys), texts)
    assert not out.exists()  # no process was started, no folder made


def scenario_file(tmp_path, text: str) -> Path:
    """A scenario in tmp_path that includes the package's space_robot.yaml."""
    f = tmp_path / "scenario.yaml"
    f.write_text(text.replace("INCLUDE", str(CONFIG / "space_robot.yaml")))
    return f


PLANT_BLOCK = """
/**/plant_simulator:
  ros__parameters:
    initial_positions: [0.0, 0.0, 0.0, 0.7853981633974483, -1.5707963267948966, 0.0]
    duration: 1.0
"""
HEAD = """scenario:
  ros__parameters:
    namespace: space_robot
    include: [INCLUDE]
    nodes: [plant_simulator, apm_control1]
"""

FILE_CASES = [
    ("does_not_parse", HEAD.replace("apm_control1]", "apm_control1") + PLANT_BLOCK,
     ["does not parse at line 7", "expected ',' or ']'"]),
    ("node_key_matches_no_node", HEAD + PLANT_BLOCK + "plant_simulatr:\n  ros__parameters:\n"
     "    dt: 0.1\n", ["node key 'plant_simulatr' matches no node", "write '/**/NODE:'"]),
    ("missing_target", HEAD + PLANT_BLOCK,
     ["'target.pose' of apm_control1 is missing", "expected desired hand pose"]),
    ("missing_initial_positions", HEAD + "/**/apm_control1:\n  ros__parameters:\n"
     "    target: {pose: [1.0, 2.0, 0.0]}\n",
     ["'initial_positions' of plant_simulator is missing", "expected initial configuration"]),
    ("include_not_found", HEAD.replace("[INCLUDE]", "[no_such_model.yaml]") + PLANT_BLOCK,
     ["'no_such_model.yaml': not found"]),
    ("mixed_list", HEAD + PLANT_BLOCK.replace("[0.0, 0.0, 0.0,", "[0, 0.0, 0.0,"),
     ["'initial_positions'", "mixes float and int in one list", "write every element alike"]),
    ("not_a_mapping", "- just\n- a list\n", ["expected a mapping of node names"]),
    ("file_integer", HEAD + PLANT_BLOCK.replace("duration: 1.0", "duration: 1") +
     "/**/apm_control1:\n  ros__parameters:\n    target: {pose: [1.0, 2.0, 0.0]}\n",
     ["'duration' = 1", "expected a double (write 1.0)"]),
]


@pytest.mark.parametrize("case", FILE_CASES, ids=[c[0] for c in FILE_CASES])
def test_simulate_refuses_file(case, tmp_path, capsys):
    _, text, texts = case
    f = scenario_file(tmp_path, text)
    assert main(["simulate", str(f), "--out", str(tmp_path / "out")]) == 2
    check(one_line(capsys), texts)


def test_unknown_law(tmp_path, capsys):
    assert main(["simulate", C1, "--out", str(tmp_path), "--controller", "magic_law"]) == 2
    check(one_line(capsys), ["--controller 'magic_law'", "expected one of apm_control0"])


def test_trajectory_outside_the_joint_limits(tmp_path, capsys):
    if not (BIN / "ik_trajectory").exists():
        pytest.skip("no ik_trajectory node in this install")
    # wrist_pitch may go from -180.4 to -0.6 deg (Table 10): a step to +10 deg leaves it
    assert main(["simulate", "elbow_step", "--out", str(tmp_path),
                 "--set", "ik_trajectory.trajectory.step.target=[50.0, 10.0]"]) != 0
    check(one_line(capsys), ["wrist_pitch", "[-180.4, -0.6] deg", "10.00 deg"])


# --------------------------------------------------------------- node executables
NODE_CASES = [
    # rcl keeps an earlier file's value when a later one has another type: still refused
    ("plant", "plant_simulator", "    duration: long\n",
     ["'duration' = 'long'", "expected a double", "overrides.yaml"]),
    ("plant_parse", "plant_simulator", "    dt: [0.1\n",
     ["overrides.yaml' does not parse at line"]),
    ("plant_mixed", "plant_simulator", "    initial_positions: [0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
     ["'initial_positions' = [0, 0.0", "expected every element of one type"]),
    ("plant_mode", "plant_simulator", "    mode: fast\n",
     ["'mode' = 'fast'", "expected one of lockstep, realtime"]),
    ("plant_divergence", "plant_simulator", "    divergence_limit: -1.0\n",
     ["'divergence_limit' = -1.0", "expected > 0"]),
    ("plant_limits", "plant_simulator", "    effort_limits: [1.0]\n",
     ["'effort_limits' = [1.0]", "expected 3 values"]),
    ("controller_state_timeout", "apm_control1", "    state_timeout: -1.0\n",
     ["'state_timeout' = -1.0", "expected >= 0"]),
    ("controller_gain_string", "apm_control1", "    gains: {kp: high}\n",
     ["'gains.kp' = 'high'", "expected a double"]),
]


def nodes_refuse(tmp_path, ros_env, cases, namespace: str, files: tuple[str, ...]) -> list:
    """Start each case's node with ``files`` and its override, all at once; the cases that
    did not end in one line ``NODE: error: ...`` with every text, exit 2, no traceback."""
    procs = {}
    for name, node, body, _ in cases:
        d = tmp_path / name
        d.mkdir()
        extra = d / "overrides.yaml"
        extra.write_text(f"/**/{node}:\n  ros__parameters:\n{body}")
        cmd = [str(BIN / node), "--ros-args", "-r", f"__ns:={namespace}"]
        for f in files:
            cmd += ["--params-file", str(CONFIG / f)]
        cmd += ["--params-file", str(extra)]
        procs[name] = subprocess.Popen(cmd, env=ros_env, stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, text=True)
    failures = []
    for name, node, _, texts in cases:
        out, err = procs[name].communicate(timeout=60)
        lines = [ln for ln in (err + out).splitlines() if ln.strip()]
        ok = (procs[name].returncode == 2 and "Traceback" not in err and len(lines) == 1
              and lines[0].startswith(f"{node}: error: ")
              and all(t in lines[0] for t in texts))
        if not ok:
            failures.append((name, procs[name].returncode, lines))
    return failures


def test_nodes_refuse(tmp_path, ros_env):
    failures = nodes_refuse(tmp_path, ros_env, NODE_CASES, "/space_robot",
                            ("space_robot.yaml", "space_robot_control1.yaml"))
    assert not failures, failures


def test_catalogue_size():
    """The README's count, without repeats: a configuration tried through two entry points
    (the LAUNCH_CASES are SET_CASES again, through ``launch``) counts once. 57 through
    ``--set`` (14 of them a robot from URDF, 5 the six-joint arm), 8 scenario files (one an
    integer written for a double, refused in a file though accepted on the command line), 2
    more on the command line (unknown law, a trajectory outside the joint limits), 11 params
    files read by the nodes themselves (3 of them URDF): 78."""
    keys = ({("set", c[1], tuple(c[2])) for c in SET_CASES}
            | {("set", c[1], tuple(c[2])) for c in LAUNCH_CASES}
            | {("file", c[1]) for c in FILE_CASES}
            | {("cli", "unknown_law"), ("cli", "trajectory_outside_limits")}
            | {("node", c[1], c[2]) for c in NODE_CASES}
            | {("node", c[1], c[2]) for c in URDF_NODE_CASES})
    assert len(keys) == 78
    # and no case repeats another under a new name
    assert len({(c[1], tuple(c[2])) for c in SET_CASES}) == len(SET_CASES)
    assert len({(c[1], c[2]) for c in NODE_CASES}) == len(NODE_CASES)
    assert len({c[1] for c in FILE_CASES}) == len(FILE_CASES)
    assert {c[0] for c in LAUNCH_CASES} <= {c[0] for c in SET_CASES}
    ids = [c[0] for c in SET_CASES + FILE_CASES + NODE_CASES + URDF_NODE_CASES]
    assert len(set(ids)) == len(ids)
    assert all(re.fullmatch(r"[a-z_0-9]+", c[0]) for c in SET_CASES + FILE_CASES)


# a robot from URDF (issue 15): the node executables refuse it the same way
URDF_NODE_CASES = [
    ("plant_unknown_frame", "plant_simulator", "    model: {end_effector_frame: gripper}\n",
     ["'model.end_effector_frame' = 'gripper'", "expected a link or frame of the URDF"]),
    ("controller_bad_inertia", "apm_control2",
     "    model: {base_body: {inertia: [1.0, -1.0, 1.0]}}\n",
     ["'model.base_body.inertia' = [1.0, -1.0, 1.0]", "expected a positive-definite"]),
    ("controller_target_not_unit", "apm_control2",
     "    target: {pose: [0.4, 0.0, 0.4, 0.0, 0.0, 0.0, 2.0]}\n",
     ["'target.pose' = [", "expected a unit quaternion"]),
]


def test_urdf_nodes_refuse(tmp_path, ros_env):
    """As test_nodes_refuse, on the 3-D study's files: one line, exit 2, no traceback, and
    nothing from the URDF parser's own logging (the XML is checked before it sees it)."""
    failures = nodes_refuse(tmp_path, ros_env, URDF_NODE_CASES, "/space_robot3d",
                            ("space_robot3d.yaml", "space_robot3d_control2.yaml"))
    assert not failures, failures
