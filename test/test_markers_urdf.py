"""Markers of URDF plants (issue 17, Seeing it): shapes against Pinocchio's own geometry
model, the elbow-plane arm's embedding, and a launched 3-D run's bag through rosbags
(markers and robot_description).

The reference for poses and sizes is independent of sim/urdf_scene.py: Pinocchio's
``buildGeomFromUrdf`` (its own URDF parser and coal shapes) on a model built again from the
file, placed by ``updateGeometryPlacements``; rotations compared through scipy.
"""
import math
import os

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

pin = pytest.importorskip("pinocchio")

from space_docking.models import build_model  # noqa: E402
from space_docking.sim.scene import body_shapes, can_draw, scene  # noqa: E402

URDF = """<?xml version="1.0"?>
<robot name="shapes">
  <link name="base">
    <inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><origin xyz="0.1 -0.2 0.05" rpy="0.3 -0.4 0.7"/>
      <geometry><box size="0.6 0.4 0.2"/></geometry></visual>
    <collision><geometry><sphere radius="9"/></geometry></collision>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 0.25"/><mass value="2"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.25" rpy="0 0.2 0"/>
      <geometry><cylinder radius="0.04" length="0.5"/></geometry></visual>
  </link>
  <link name="knob"><collision><origin xyz="0.05 0 0"/>
    <geometry><sphere radius="0.07"/></geometry></collision></link>
  <link name="link2">
    <inertial><origin xyz="0.2 0 0"/><mass value="1"/>
      <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="package://nowhere/link2.stl"/></geometry></visual>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="link1"/>
    <origin xyz="0.2 0 0.1" rpy="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="knob_joint" type="fixed"><parent link="link1"/><child link="knob"/>
    <origin xyz="0 0.03 0.3" rpy="0.1 0 0"/></joint>
  <joint name="j2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.5"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link2"/><child link="tool"/>
    <origin xyz="0.4 0 0"/></joint>
</robot>
"""


def _model(tmp_path):
    path = tmp_path / "shapes.urdf"
    path.write_text(URDF)
    m = build_model("urdf", {"urdf": str(path), "base": "free_flyer",
                             "end_effector_frame": "tool"})
    return m, path


def _config(m):
    q = m.neutral()
    q[:3] = [0.3, -0.1, 0.2]
    q[3:7] = Rotation.from_rotvec([0.2, -0.5, 0.9]).as_quat()
    q[7:] = [0.6, -1.1]
    return q


def test_urdf_shapes_match_pinocchio_geometry(tmp_path):
    """Box, cylinder and sphere markers at Pinocchio's geometry placements with the URDF's
    sizes (box edges, cylinder diameter and length, sphere diameter = radius * 2). Catches
    the <origin> applied in the wrong order (oMf * origin vs origin * oMf), rpy read as
    intrinsic angles, a sphere's radius used as its marker size, a collision shape drawn for
    a link that has a visual, and a fixed-joint link (knob) placed at its body's joint."""
    m, path = _model(tmp_path)
    q = _config(m)
    shapes = body_shapes(m, q)
    prims = {s.kind: s for s in shapes if s.ns == "links"}
    assert sorted(prims) == ["box", "cylinder", "sphere"]
    # the reference: Pinocchio's own URDF geometry (visual; the knob has collision only;
    # the mesh left out of the copy, so coal need not load it)
    ref = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    rd = ref.createData()
    plain = tmp_path / "plain.urdf"
    plain.write_text(URDF.replace('<visual><geometry><mesh filename="package://nowhere/'
                                  'link2.stl"/></geometry></visual>', ""))
    placed = {}
    for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
        gm = pin.buildGeomFromUrdf(ref, str(plain), kind)
        gd = pin.GeometryData(gm)
        pin.updateGeometryPlacements(ref, rd, gm, gd, q)
        for go, M in zip(gm.geometryObjects, gd.oMg):
            placed.setdefault(type(go.geometry).__name__, []).append(
                (go.name, go.geometry, M.copy()))
    box_name, box, M_box = placed["Box"][0]
    cyl_name, cyl, M_cyl = placed["Cylinder"][0]
    sph = [p for p in placed["Sphere"] if p[0].startswith("knob")][0]
    for s, M in ((prims["box"], M_box), (prims["cylinder"], M_cyl), (prims["sphere"], sph[2])):
        assert np.array(s.position) == pytest.approx(M.translation, abs=1e-12), s.kind
        assert Rotation.from_quat(s.orientation).as_matrix() == pytest.approx(
            M.rotation, abs=1e-12), s.kind
    assert prims["box"].scale == pytest.approx(2 * box.halfSide)  # (0.6, 0.4, 0.2)
    assert prims["cylinder"].scale == pytest.approx(
        (2 * cyl.radius, 2 * cyl.radius, 2 * cyl.halfLength))  # (0.08, 0.08, 0.5)
    assert prims["sphere"].scale == pytest.approx((2 * sph[1].radius,) * 3)  # 0.14
    assert prims["sphere"].scale[0] == pytest.approx(0.14)


def test_mesh_link_is_a_line_between_joint_origins(tmp_path):
    """link2 has a mesh only: one line from j2's origin to the tool frame (its child), at
    the independent model's placements; the port at the tool frame. Catches lines drawn for
    bodies that have primitive shapes and a line to the wrong joint."""
    m, path = _model(tmp_path)
    q = _config(m)
    shapes = body_shapes(m, q)
    lines = [s for s in shapes if s.ns == "link_lines"]
    ref = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
    rd = ref.createData()
    pin.forwardKinematics(ref, rd, q)
    pin.updateFramePlacements(ref, rd)
    a = rd.oMi[ref.getJointId("j2")].translation
    b = rd.oMf[ref.getFrameId("tool")].translation
    assert len(lines) == 1
    assert np.array(lines[0].points) == pytest.approx(np.array([a, b]), abs=1e-12)
    hand = next(s for s in shapes if s.ns == "hand" and s.kind == "sphere")
    assert np.array(hand.position) == pytest.approx(b, abs=1e-12)


def test_3d_wall_target_and_path(tmp_path):
    """The 3-D wall box's x axis is the wall normal and its face passes through wall.point;
    the target arrow along the target quaternion's x axis; the path from the hand's start to
    the target. Catches the planar wall code (x-y only) reached by a 3-D plant."""
    from space_docking.sim.config import Wall
    from space_docking.sim.scene import straight_path
    m, _ = _model(tmp_path)
    q = _config(m)
    n = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    wall = Wall(np.array([1.0, 0.5, -0.2]), n)
    quat = Rotation.from_rotvec([0.4, 0.1, -0.3]).as_quat()
    target = [0.9, 0.4, 0.1, *quat]
    path = straight_path(m, q, target)
    shapes = scene(m, q, wall, target, path)
    w = next(s for s in shapes if s.ns == "wall")
    x = Rotation.from_quat(w.orientation).as_matrix()[:, 0]
    assert x == pytest.approx(n, abs=1e-12)
    face = np.array(w.position) + 0.5 * w.scale[0] * x
    assert float(wall.signed_distance(face)) == pytest.approx(0.0, abs=1e-12)
    arrow = next(s for s in shapes if s.ns == "target" and s.kind == "arrow")
    assert Rotation.from_quat(arrow.orientation).as_matrix()[:, 0] == pytest.approx(
        Rotation.from_quat(quat).as_matrix()[:, 0], abs=1e-12)
    line = next(s for s in shapes if s.ns == "desired_path")
    assert line.points[0] == pytest.approx(tuple(m.end_effector(q)[:3]), abs=1e-12)
    assert line.points[-1] == pytest.approx((0.9, 0.4, 0.1))
    assert can_draw(m, q, wall)


def test_elbow_plane_arm_drawn_where_it_is():
    """The six-joint arm reduced to its elbow plane: the links end at the task frame's world
    position (the model's own pose, Pinocchio), and a plane point (the task's (y, z) of the
    sting tip) goes into the world where the tip is. Catches 3-D joint positions cut to their first two coordinates (the planar
    drawing applied to a 3-D chain)."""
    from space_docking.scenario import load_scenario
    from space_docking.sim.config import plant_config
    from space_docking.sim.urdf_scene import drawing_of
    pc = plant_config(load_scenario("mta6_elbow_sine").node_params("plant_simulator"))
    m = pc.model
    q = np.array([0.4, -0.7])
    tip = m.task_point(q)
    d = drawing_of(m)
    assert d.to_world(m.end_effector(q)) == pytest.approx(tip, abs=1e-9)
    ends = [p for s in body_shapes(m, q) if s.ns == "link_lines" for p in s.points]
    assert ends[-1] == pytest.approx(tuple(m.pose(q)[:3]), abs=1e-12)


def _urdf_forward_kinematics(path, q_by_joint):
    """World pose (R, p) of every link of a fixed-base URDF from its XML alone: each joint's
    <origin> (xyz, rpy: R = Rz(y) Ry(p) Rx(r)) then its motion about/along <axis>."""
    import xml.etree.ElementTree as ET
    root = ET.parse(path).getroot()
    joints = {j.find("child").get("link"): j for j in root.findall("joint")}
    links = [ln.get("name") for ln in root.findall("link")]
    poses = {}

    def pose(link):
        if link not in poses:
            j = joints.get(link)
            if j is None:  # the root link: the world
                poses[link] = (np.eye(3), np.zeros(3))
            else:
                R0, p0 = pose(j.find("parent").get("link"))
                o = j.find("origin")
                xyz = np.array([float(x) for x in (o.get("xyz") if o is not None else "0 0 0").split()])
                rpy = [float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
                Ro = Rotation.from_euler("xyz", rpy).as_matrix()  # extrinsic x, y, z = Rz Ry Rx
                R, p = R0 @ Ro, p0 + R0 @ xyz
                if j.get("type") in ("revolute", "continuous"):
                    axis = np.array([float(x) for x in j.find("axis").get("xyz").split()])
                    R = R @ Rotation.from_rotvec(axis * q_by_joint[j.get("name")]).as_matrix()
                poses[link] = (R, p)
        return poses[link]
    return {ln: pose(ln) for ln in links}


def test_tf_frames_of_a_urdf_plant_are_its_links_where_the_urdf_puts_them():
    """/tf for a URDF plant (published where tf2_msgs exists): one transform per URDF link,
    named as the link, at the pose the URDF's joints give (computed here from the XML, not
    Pinocchio) at a random configuration of the six-joint arm; the messages
    ``world -> <namespace>/<link>``. Catches per-shape frames (a robot model would not move)
    and a frame at the joint instead of the link."""
    from space_docking.models.urdf_files import resolve_urdf_path
    from space_docking.nodes.markers import transforms
    from space_docking.scenario import load_scenario
    from space_docking.sim.config import plant_config
    from space_docking.sim.urdf_scene import drawing_of
    pc = plant_config(load_scenario("mta6_alpha_sweep").node_params("plant_simulator"))
    m = pc.model
    q = np.random.default_rng(5).uniform(-1.0, 1.0, m.model.nq)
    frames = drawing_of(m).link_frames(q)
    names = list(m.model.names)[1:]  # Pinocchio's joints, in q's order
    ref = _urdf_forward_kinematics(resolve_urdf_path(m.source), dict(zip(names, q)))
    assert [f[0] for f in frames] == list(ref)  # every link, in the file's order
    for link, p, quat in frames:
        R, p_ref = ref[link]
        assert np.allclose(p, p_ref, atol=1e-12), link
        assert np.allclose(Rotation.from_quat(quat).as_matrix(), R, atol=1e-12), link
    msgs = transforms(frames, 3, 500, "/mta6")
    assert [t.child_frame_id for t in msgs] == [f"mta6/{f[0]}" for f in frames]
    t = msgs[-1]
    assert (t.header.frame_id, t.header.stamp.sec, t.header.stamp.nanosec) == ("world", 3, 500)
    assert (t.transform.translation.x, t.transform.rotation.w) == (frames[-1][1][0],
                                                                   frames[-1][2][3])


# ------------------------------------------------------------------ a launched 3-D run
rosbags_rosbag2 = pytest.importorskip("rosbags.rosbag2")
rosbags_typesys = pytest.importorskip("rosbags.typesys")
TYPESTORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)


def test_urdf_run_bag_holds_markers_and_robot_description(tmp_path):
    """space_robot_urdf_control2 for 0.2 s over DDS, the bag read by rosbags (and drawn as
    the report's motion.gif):
    robot_description once, the URDF's text; markers every 4 states and the last (21 states:
    k = 0, 4, ..., 20), the body box (3 x 3 m) at the base pose of base/odom with the same
    stamp, three link cylinders, the wall, target and path. Catches robot_description not
    recorded (volatile QoS against a late recorder) and markers placed at the neutral
    configuration instead of the state's."""
    from space_docking.models.urdf_files import resolve_urdf_path
    from space_docking.run import launch_scenario
    domain = 120 + (os.getpid() * 7 + 61) % 100
    res = launch_scenario("space_robot_urdf_control2", tmp_path / "run",
                          {"plant_simulator": {"duration": 0.2}}, domain_id=domain,
                          timeout=120)
    assert res.ok, res.returncodes
    msgs = {}
    with rosbags_rosbag2.Reader(res.bag) as reader:
        for conn, _, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append(TYPESTORE.deserialize_cdr(raw, conn.msgtype))
    desc = msgs["/space_robot/robot_description"]
    text = resolve_urdf_path("package://space_docking/config/space_robot_planar.urdf").read_text()
    assert len(desc) == 1 and desc[0].data == text
    markers = msgs["/space_robot/plant_simulator/markers"]
    assert len(markers) == 6
    odom = {(o.header.stamp.sec, o.header.stamp.nanosec): o for o in msgs["/space_robot/base/odom"]}
    last = markers[-1].markers
    st = last[0].header.stamp
    assert st.sec + st.nanosec * 1e-9 == pytest.approx(0.2)
    body = next(mk for mk in last if mk.ns == "links" and mk.type == 1)  # CUBE
    assert (body.scale.x, body.scale.y) == (3.0, 3.0)
    pose = odom[(st.sec, st.nanosec)].pose.pose
    assert (body.pose.position.x, body.pose.position.y) == pytest.approx(
        (pose.position.x, pose.position.y), abs=1e-12)
    o = body.pose.orientation
    assert abs(o.z * pose.orientation.z + o.w * pose.orientation.w) == pytest.approx(1.0)
    assert sum(mk.type == 3 for mk in last) == 3  # CYLINDER: arm 1, arm 2, hand
    assert {mk.ns for mk in last} >= {"links", "hand", "wall", "target", "desired_path"}
    assert {mk.header.frame_id for m_ in markers for mk in m_.markers} == {"world"}
    assert not math.isnan(body.pose.position.x)
    # motion.gif from these 3-D markers (the report's animation: one frame per message)
    from PIL import Image
    from space_docking.analysis.animation import motion_gif
    from space_docking.bag import read_bag
    gif, how = motion_gif(read_bag(res.bag), tmp_path / "motion.gif")
    assert gif is not None, how
    with Image.open(gif) as im:
        assert im.size == (512, 384)
