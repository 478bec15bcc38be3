"""Markers (issue 17, Seeing it): the geometry of sim/scene.py against the models, and a
launched run's bag opened with rosbags: markers, diagnostics, the report's motion.gif.

The geometry is checked against the models' own kinematics with an independent rotation
(scipy's Rotation from the marker quaternion): a cylinder of each link's length whose axis
runs from joint to joint, the base box turned by base_yaw, the hand at end_effector, the
wall's face through wall.point.
"""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from space_docking.scenario import load_scenario
from space_docking.sim.config import plant_config
from space_docking.sim.scene import RADIUS_SHARE, body_shapes, scene, static_shapes

rosbags_rosbag2 = pytest.importorskip("rosbags.rosbag2")
rosbags_typesys = pytest.importorskip("rosbags.typesys")
TYPESTORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)


def _pc(name):
    return plant_config(load_scenario(name).node_params("plant_simulator"))


def _axis(shape, k=2):
    return Rotation.from_quat(shape.orientation).as_matrix()[:, k]


def test_space_robot_shapes_match_the_model():
    """Catches links drawn with the wrong length or turned the wrong way (a quaternion of
    the inverse rotation), and a base box that does not turn with base_yaw."""
    pc = _pc("space_robot_control2")
    m = pc.model
    q = pc.q0.copy()
    q[2] += 0.4  # turn the base, bend the joints
    q[3:] += np.array([0.3, -0.5, 0.2])
    shapes = body_shapes(m, q)
    links = [s for s in shapes if s.ns == "links"]
    pts = m.joint_positions(q)
    assert len(links) == len(m.lengths) - 1
    for i, s in enumerate(links):
        assert s.kind == "cylinder"
        assert s.scale[2] == pytest.approx(m.lengths[i + 1], rel=1e-12)
        d = np.append(pts[i + 2] - pts[i + 1], 0.0)
        assert _axis(s) == pytest.approx(d / np.linalg.norm(d), abs=1e-12)
        assert np.array(s.position[:2]) == pytest.approx(0.5 * (pts[i + 1] + pts[i + 2]))
        assert s.scale[0] == pytest.approx(2 * RADIUS_SHARE * max(m.lengths))
    base = next(s for s in shapes if s.ns == "base")
    assert base.scale[:2] == (m.lengths[0], m.lengths[0])
    assert _axis(base, 0) == pytest.approx([math.cos(q[2]), math.sin(q[2]), 0.0], abs=1e-12)
    hand = next(s for s in shapes if s.ns == "hand")
    assert np.array(hand.position) == pytest.approx(
        np.append(m.end_effector(q)[:2], 0.0), abs=1e-12)


def test_truss_members_and_elbow_plane():
    """Truss members as long as the model's segments; the vertical elbow in world y-z
    (gravity along -z): catches a plane mapped onto x-y for a vertical arm."""
    pc = _pc("truss_control2")
    shapes = body_shapes(pc.model, pc.q0)
    segs = pc.model.segments(pc.q0)
    links = [s for s in shapes if s.ns == "links"]
    assert len(links) == len(segs) == 13
    for s, (a, b) in zip(links, segs):
        assert s.scale[2] == pytest.approx(np.linalg.norm(b - a), rel=1e-12)
    pe = _pc("elbow_step")
    shapes = body_shapes(pe.model, pe.q0)
    tip = next(s for s in shapes if s.ns == "hand").position
    y, z, _ = pe.model.end_effector(pe.q0)
    assert tip == pytest.approx((0.0, y, z), abs=1e-12)
    lengths = sorted(s.scale[2] for s in shapes if s.ns == "links")
    assert lengths == pytest.approx(sorted([pe.model.l1, pe.model.l2]))


def test_wall_target_and_path():
    """The wall box's x axis is the wall normal and its face passes through wall.point; the
    target arrow points along the target yaw; the path runs from the hand to the target."""
    pc = _pc("space_robot_control2")
    target = [5.0, 3.0, 0.7]
    shapes = scene(pc.model, pc.q0, pc.wall, target,
                   np.array([pc.model.end_effector(pc.q0)[:2], target[:2]]))
    wall = next(s for s in shapes if s.ns == "wall")
    x = _axis(wall, 0)
    assert x[:2] == pytest.approx(pc.wall.normal, abs=1e-12)
    face = np.array(wall.position) + 0.5 * wall.scale[0] * x
    assert pc.wall.signed_distance(face[:2]) == pytest.approx(0.0, abs=1e-12)
    arrow = next(s for s in shapes if s.kind == "arrow")
    assert _axis(arrow, 0) == pytest.approx([math.cos(0.7), math.sin(0.7), 0.0], abs=1e-12)
    path = next(s for s in shapes if s.kind == "line_strip")
    assert path.points[-1] == pytest.approx((5.0, 3.0, 0.0))
    assert all(s.static for s in static_shapes(pc.model, pc.wall, target))


@pytest.mark.parametrize("n", [2, 499, 500, 501, 4001, 4002])
def test_a_long_desired_path_is_drawn_with_at_most_500_of_its_points(n):
    """thin_path: 500 points of a longer path, the first and the last kept, every one a
    point of the path in its order, evenly spread (index steps differ by at most one); a
    path that fits is drawn whole."""
    from space_docking.nodes.markers import MAX_PATH_POINTS, thin_path
    pts = np.column_stack([np.arange(n, dtype=float), np.sin(np.arange(n)), np.zeros(n)])
    got = thin_path(pts)
    assert len(got) <= MAX_PATH_POINTS == 500
    np.testing.assert_array_equal(got[[0, -1]], pts[[0, -1]])
    idx = got[:, 0].astype(int)
    np.testing.assert_array_equal(got, pts[idx])
    steps = np.diff(idx)
    assert steps.min() >= 1 and steps.max() - steps.min() <= 1
    assert len(got) == min(n, 500)


def test_decimation_is_at_most_30_hz():
    """Catches floor instead of ceil (dt = 0.01: every 3 states would be 33 Hz)."""
    from space_docking.nodes.markers import decimation
    assert decimation(30.0, 0.01) == 4
    assert decimation(30.0, 0.05) == 1
    assert decimation(30.0, 0.001) == 34
    assert decimation(10.0, 0.01) == 10


def rosbags_messages(folder):
    out = {}
    with rosbags_rosbag2.Reader(folder) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append(TYPESTORE.deserialize_cdr(raw, conn.msgtype))
    return out


@pytest.fixture(scope="module")
def docking(tmp_path_factory):
    import os
    from space_docking.run import launch_scenario
    out = tmp_path_factory.mktemp("dock")
    domain = 120 + (os.getpid() * 7 + 57) % 100
    res = launch_scenario("space_robot_control2", out,
                          {"plant_simulator": {"duration": 6.0}}, domain_id=domain, timeout=120)
    assert res.ok, res.returncodes
    return res


def test_bag_holds_markers_and_diagnostics(docking):
    """Through rosbags: one MarkerArray every 4 states (25 Hz of sim time at dt = 0.01 s)
    plus the last, frame world, the base as a 3 m box; /diagnostics from the plant, the
    controller and the recorder, the plant's last status OK 'run complete'."""
    msgs = rosbags_messages(docking.bag)
    markers = msgs["/space_robot/plant_simulator/markers"]
    stamps = [m.markers[0].header.stamp.sec + m.markers[0].header.stamp.nanosec * 1e-9
              for m in markers]
    assert len(markers) == 600 // 4 + 1
    assert np.diff(stamps) == pytest.approx(0.04)
    assert {mk.header.frame_id for m in markers for mk in m.markers} == {"world"}
    base = [mk for mk in markers[0].markers if mk.ns == "base"][0]
    assert (base.type, base.scale.x, base.scale.y) == (1, 3.0, 3.0)  # CUBE
    assert {mk.ns for mk in markers[-1].markers} >= {"base", "links", "hand", "wall", "target",
                                                     "desired_path"}
    wall = msgs["/space_robot/plant_simulator/wall_distance"]
    assert len(wall) == len(markers) and wall[0].name == ["signed_distance"]
    from space_docking.analysis.from_bag import load_run
    run = load_run(docking.bag)
    pose = run.plant.model.end_effector(run.trajectory.q[-1])
    assert wall[-1].position[0] == pytest.approx(float(run.plant.wall.signed_distance(
        pose[:2])), abs=1e-12)
    diags = msgs["/diagnostics"]
    names = {s.name for d in diags for s in d.status}
    assert {"plant_simulator: simulation", "apm_control2: control",
            "bag_recorder: recording"} <= names
    assert {s.hardware_id for d in diags for s in d.status} == {"space_robot"}
    plant = [s for d in diags for s in d.status if s.name.startswith("plant")]
    assert plant[-1].message == "run complete" and plant[-1].level == 0


def test_report_writes_motion_gif(docking, tmp_path):
    """motion.gif: 10 s at 10 fps (100 frames picked of 151 marker messages), 512 x 384
    pixels; the report lists WARN/ERROR statuses (none in a clean run)."""
    from PIL import Image
    from space_docking.analysis.report import report_bag
    rep = report_bag(docking.bag, tmp_path)
    gif = tmp_path / "motion.gif"
    assert gif in rep.figures
    with Image.open(gif) as im:
        assert im.n_frames == 100
        assert im.size == (512, 384)
    assert rep.metrics["diagnostics"]["events"] == []
    assert rep.metrics["diagnostics"]["summary"]["plant_simulator: simulation"]["OK"] >= 1


def test_foxglove_layout_plots_what_the_bag_holds(docking):
    """Every plot path of config/foxglove_docking.json names a topic of the bag and a field
    that exists; the internals indices are the ones the controller names (distance to the
    target, speed, vd, W, V). Catches a layout left behind when internals change order."""
    import json
    import re
    from space_docking.bag import read_bag
    from space_docking.scenario import config_dir
    layout = json.loads((config_dir() / "foxglove_docking.json").read_text())
    bag = read_bag(docking.bag)
    scene_cfg = layout["configById"]["3D!scene"]
    assert scene_cfg["followTf"] == "world"
    assert set(scene_cfg["topics"]) <= set(bag.topics)
    expect = {"speed |v|": "speed", "schedule vd(d)": "vd", "W": "W", "V": "V"}
    for key, cfg in layout["configById"].items():
        for p in cfg.get("paths", ()):
            m = re.fullmatch(r"(/[\w/]+)\.(\w+)\[(\d+)\]", p["value"])
            assert m, p["value"]
            topic, fieldname, index = m.group(1), m.group(2), int(m.group(3))
            assert topic in bag.topics, topic
            msg = bag.messages(topic)[-1][1]
            assert index < len(getattr(msg, fieldname)), p["value"]
            if p["label"] in expect:
                assert msg.name[index] == expect[p["label"]], p


def test_desired_path_taken_as_bytes_and_drawn():
    """The plant's desired_path callback (a raw subscription) on rclpy's own bytes of a
    4,001-pose Path: the drawn line is thin_path of the poses' positions, in the plane for a
    planar plant; bytes that are no Path leave the drawn path as it was, with a warning."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    from rclpy.serialization import serialize_message

    from space_docking.nodes.markers import PlantMarkers, thin_path

    class Plant:  # what _on_path uses of the plant node
        cfg = _pc("elbow_sine")
        warnings: list = []

        def get_logger(self):
            return self

        def warning(self, text):
            self.warnings.append(text)

    mk = object.__new__(PlantMarkers)
    mk.plant, mk.target, mk.path = Plant(), None, None
    mk.planar = True
    msg = Path()
    msg.header.frame_id = "world"
    xyz = np.column_stack([np.linspace(0.0, 1.0, 4001), np.sin(np.arange(4001)), np.zeros(4001)])
    for x, y, z in xyz:
        ps = PoseStamped()
        ps.header.frame_id = "world"
        ps.pose.position.x, ps.pose.position.y, ps.pose.position.z = x, y, z
        msg.poses.append(ps)
    mk._on_path(serialize_message(msg))
    np.testing.assert_array_equal(mk.path, thin_path(xyz[:, :2]))
    line = next(s for s in mk._static if s.kind == "line_strip")
    assert len(line.points) == 500
    mk._on_path(b"\x00\x01\x00\x00" + bytes(8))
    assert len(mk.path) == 500 and "desired_path not drawn" in Plant.warnings[-1]


def test_a_marker_message_is_made_over_three_states_and_none_is_lost():
    """The plant's markers for the 3-D docking scenario (every 4th state at dt = 0.01 s):
    the message of a due state is made in three parts over the states published after it
    (shapes; bytes and the wall distance; publish), so at most one part falls on any state;
    each message equals the one made at once (bit for bit), stamped with its own state;
    a re-published state moves the one in progress on without starting another; the last
    state's goes out at once, and ``flush`` finishes one in progress (a run cut short).

    Catches: a marker message published with a later state's stamp or shapes, one lost at
    the end, a part skipped, two parts on one state, a duplicate for a re-published state."""
    from space_docking.nodes.marker_wire import MarkerArrayWire
    from space_docking.nodes.markers import FRAME, KINDS, PlantMarkers, decimation
    from space_docking.nodes.wire import JointStateWire

    pc = _pc("space_robot3d_control2")
    sent = []

    class Pub:
        def __init__(self, name):
            self.name = name

        def publish(self, data):
            sent.append((self.name, data))

    mk = object.__new__(PlantMarkers)
    mk.plant = type("Plant", (), {"cfg": pc})()
    mk.enabled, mk.every, mk._last_k = True, decimation(30.0, pc.dt), -1
    mk._pending, mk.sent = None, 0
    assert mk.every == 4
    mk._static = static_shapes(pc.model, pc.wall, None, None)
    mk._wire, mk._wall_wire = MarkerArrayWire(FRAME, KINDS), JointStateWire(["signed_distance"],
                                                                            FRAME)
    mk.publisher, mk.wall_pub, mk.tf = Pub("markers"), Pub("wall"), None
    rng = np.random.default_rng(3)
    qs = [np.asarray(pc.q0) + np.r_[np.zeros(7), rng.uniform(-0.2, 0.2, 7)] for _ in range(13)]
    ns = round(pc.dt * 1e9)

    def at_once(k):
        sec, nanosec = divmod(k * ns, 1_000_000_000)
        return mk._wire.encode(sec, nanosec, body_shapes(pc.model, qs[k]) + mk._static)

    parts = []
    advance = mk._advance
    mk._advance = lambda: (parts.append(1), advance())
    published_at = {}
    for k in range(13):
        before, parts[:] = len(sent), []
        mk.with_state(k, k * ns, qs[k], k == 12)
        # one part a state; none at 6 (4's went out with 5's re-publication); 12's at once
        assert len(parts) == {6: 0, 12: 3}.get(k, 1 if k % 4 < 3 else 0), k
        if k == 5:
            mk.with_state(k, k * ns, qs[k], False)  # re-published while 4's is in progress
        for name, data in sent[before:]:
            if name == "markers":
                published_at[k] = data
    assert sorted(published_at) == [2, 5, 10, 12] and mk.sent == 4  # 0's, 4's, 8's, 12's
    assert [d for n, d in sent if n == "markers"] == [at_once(k) for k in (0, 4, 8, 12)]
    assert sum(n == "wall" for n, _ in sent) == 4
    mk.with_state(16, 16 * ns, qs[0], False)
    assert mk._pending is not None and mk.sent == 4
    mk.flush()
    assert mk._pending is None and mk.sent == 5


def test_no_part_of_a_marker_message_is_made_with_a_busy_state():
    """A state whose period has other work (the plant's aux topics, every 10th state at
    1 kHz) gets no part of a marker message: the parts wait for the next states, and the
    messages are the same, bit for bit, and none is lost (the six-joint plant's longest
    periods were a marker's shapes and the aux topics in one period)."""
    from space_docking.nodes.markers import PlantMarkers

    made = []

    mk = object.__new__(PlantMarkers)
    mk.enabled, mk.every, mk._last_k, mk._pending, mk.sent = True, 4, -1, None, 0

    def advance():
        made.append(mk._k_now)
        part = mk._pending
        if part[2] is None:
            part[2] = "shapes"
        elif part[3] is None:
            part[3] = "bytes"
        else:
            mk._pending = None
            mk.sent += 1
            published.append((mk._k_now, part[0]))

    published = []
    mk._advance = advance
    busy = {1, 5, 6, 10}
    for k in range(13):
        mk._k_now = k
        mk.with_state(k, k * 10**7, [0.0], k == 12, k in busy)
        if k in busy and k != 12:
            assert k not in made, k
    # 0's message: its parts at 0, 2, 3; 4's at 4, 7 and, as 8's is due, 8; 8's at 8, 9,
    # 11; 12's at once (the last state)
    assert [k for k, _ in published] == [3, 8, 11, 12]
    assert [stamp for _, stamp in published] == [divmod(k * 10**7, 10**9)
                                                 for k in (0, 4, 8, 12)]


def test_quaternions_of_markers_are_scipys():
    """``scene.quat_from_matrix`` (every marker's orientation, on Python floats) against
    scipy's ``Rotation.from_matrix``: the same rotation up to the sign, unit norm, on random
    rotations and on those near a half turn about each axis (the branches with trace <= 0
    and each largest pivot)."""
    from space_docking.sim.scene import quat_from_matrix
    rng = np.random.default_rng(9)
    mats = list(Rotation.random(200, random_state=rng).as_matrix())
    for axis in np.eye(3):
        for angle in (np.pi, np.pi - 1e-3, 2.5, -2.9):
            mats.append(Rotation.from_rotvec(angle * (axis + 0.05 * rng.normal(size=3)))
                        .as_matrix())
    for R in mats:
        q = np.array(quat_from_matrix(R))
        ref = Rotation.from_matrix(R).as_quat()
        assert all(type(x) is float for x in quat_from_matrix(R))
        assert min(np.abs(q - ref).max(), np.abs(q + ref).max()) < 1e-14
        assert abs(np.linalg.norm(q) - 1.0) < 1e-14


def _marker(kind, x, rgb, size, t):
    from types import SimpleNamespace as NS
    sec = int(t)
    return NS(type=kind, header=NS(stamp=NS(sec=sec, nanosec=int(round((t - sec) * 1e9)))),
              pose=NS(position=NS(x=x, y=0.0, z=0.0),
                      orientation=NS(x=0.0, y=0.0, z=0.0, w=1.0)),
              scale=NS(x=size, y=size, z=size), points=[],
              color=NS(r=rgb[0], g=rgb[1], b=rgb[2], a=1.0))


class _MovingSphere:
    """A bag of 31 marker messages: a red sphere (diameter 1 m) going from x = 0 to 10 m
    past a blue cube (1 m) standing at x = 5 m, all in the x-y plane."""
    topics = ["/r/plant_simulator/markers"]

    def messages(self, topic):
        from types import SimpleNamespace as NS
        out = []
        for k in range(31):
            t = 0.1 * k
            out.append((t, NS(markers=[_marker(1, 5.0, (0, 0, 1), 1.0, t),
                                       _marker(2, k / 3.0, (1, 0, 0), 1.0, t)])))
        return out


def test_motion_gif_draws_each_frame_at_its_place_and_scale(tmp_path):
    """Pixels of the GIF against the markers' data: the red sphere's centroid moves from
    left of the blue cube to right of it, each frame shows one sphere (its area the same in
    every frame: no trail of earlier frames left in a drawn-once background) of pi/4 the
    cube's area, and the title's time changes. Catches a frame drawn over the previous one,
    shapes at the wrong size or place, a title drawn once."""
    from PIL import Image
    from space_docking.analysis.animation import motion_gif
    gif, how = motion_gif(_MovingSphere(), tmp_path / "m.gif", title="t")
    assert gif is not None, how
    cx, area, tops = [], [], []
    with Image.open(gif) as im:
        assert im.n_frames == 31
        for k in range(im.n_frames):
            im.seek(k)
            px = np.asarray(im.convert("RGB")).astype(int)
            red = (px[..., 0] > 200) & (px[..., 1] < 60) & (px[..., 2] < 60)
            blue = (px[..., 2] > 200) & (px[..., 0] < 60) & (px[..., 1] < 60)
            ys, xs = np.nonzero(red)
            cx.append((xs.mean(), np.nonzero(blue)[1].mean()))
            area.append((red.sum(), blue.sum()))
            above = np.nonzero(blue.any(axis=1))[0].min() - 5  # the title: above the axes
            tops.append(px[:above].tobytes())
    assert cx[0][0] < cx[0][1] < cx[-1][0]
    xs = np.array([c[0] for c in cx])
    assert np.all(np.diff(xs) > 0)
    # equal steps in x: the centroids' steps agree to a pixel
    assert np.ptp(np.diff(xs)) < 1.5
    reds = np.array([a[0] for a in area], float)
    blues = np.array([a[1] for a in area if a[1]], float)  # covered when the sphere passes
    assert reds.max() / reds.min() < 1.15
    assert abs(np.median(reds) / blues.max() - np.pi / 4) < 0.1
    assert len(set(tops)) == 31
