"""The hand-written JointState codec against rclpy's own serialization, both ways."""
import random
import struct

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from space_docking.nodes.wire import JointStateWire, WireError

NAMES = ["base_x", "base_y", "base_yaw", "q1", "q2", "q3"]


def _message(rng, names, frame="", n=None):
    js = JointState()
    js.header.stamp.sec = rng.randrange(-2**31, 2**31)
    js.header.stamp.nanosec = rng.randrange(0, 10**9)
    js.header.frame_id = frame
    js.name = names
    for field in ("position", "velocity", "effort"):
        k = len(names) if n is None else rng.choice([0, 1, 2, 3, 7])
        setattr(js, field, [rng.uniform(-1e3, 1e3) for _ in range(k)])
    return js


def _cases():
    rng = random.Random(7)
    yield _message(rng, NAMES)
    yield _message(rng, ["q1", "q2", "q3"], n=0)
    yield _message(rng, [], n=0)
    for _ in range(40):
        names = ["".join(rng.choice("abcxyz_0123é") for _ in range(rng.randrange(0, 9)))
                 for _ in range(rng.randrange(0, 6))]
        frame = rng.choice(["", "world", "truss", "ünïcode"])
        yield _message(rng, names, frame, n=0)


@pytest.mark.parametrize("js", list(_cases()))
def test_encode_and_decode_agree_with_rclpy(js):
    wire = JointStateWire(js.name, js.header.frame_id)
    st = js.header.stamp
    data = wire.encode(st.sec, st.nanosec, list(js.position), list(js.velocity),
                       list(js.effort))
    back = deserialize_message(data, JointState)  # rclpy reads our bytes
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (st.sec, st.nanosec)
    assert back.header.frame_id == js.header.frame_id and list(back.name) == list(js.name)
    for field in ("position", "velocity", "effort"):
        assert list(getattr(back, field)) == list(getattr(js, field))
    # and we read rclpy's bytes, with the expected names and with others
    for decoder in (wire, JointStateWire(["other"], "x")):
        got = decoder.decode(serialize_message(js))
        assert (got.sec, got.nanosec, got.frame_id, got.name) == \
            (st.sec, st.nanosec, js.header.frame_id, list(js.name))
        assert (list(got.position), list(got.velocity), list(got.effort)) == \
            (list(js.position), list(js.velocity), list(js.effort))


def test_bytes_that_are_not_a_joint_state_are_refused():
    wire = JointStateWire(NAMES)
    good = serialize_message(_message(random.Random(1), NAMES))
    with pytest.raises(WireError, match="little-endian CDR"):
        wire.decode(b"\x00\x00" + good[2:])
    with pytest.raises(WireError):
        wire.decode(good[:40])
    with pytest.raises(WireError, match="not a serialized sensor_msgs/JointState"):
        wire.decode(good[:-8])  # the effort cut off
    bad = bytearray(good)
    struct.pack_into("<I", bad, 12, 10**6)  # an absurd frame_id length
    with pytest.raises(WireError):
        JointStateWire(["other"]).decode(bytes(bad))


@pytest.mark.parametrize("frame", ["", "space_robot", "truss_é"])
def test_stamped_messages_agree_with_rclpy(frame):
    """PoseStamped, TwistStamped, Odometry and Clock from StampedWire, read by rclpy."""
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from space_docking.nodes.wire import StampedWire
    rng = random.Random(len(frame))
    vals = [rng.uniform(-10, 10) for _ in range(85)]
    sec, nsec = 12345, 678901234

    m = deserialize_message(StampedWire(frame, 7).encode(sec, nsec, vals[:7]), PoseStamped)
    p, o = m.pose.position, m.pose.orientation
    assert (m.header.stamp.sec, m.header.stamp.nanosec, m.header.frame_id) == (sec, nsec, frame)
    assert [p.x, p.y, p.z, o.x, o.y, o.z, o.w] == vals[:7]

    m = deserialize_message(StampedWire(frame, 6).encode(sec, nsec, vals[:6]), TwistStamped)
    lin, ang = m.twist.linear, m.twist.angular
    assert m.header.frame_id == frame and [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z] == vals[:6]

    for child in ("base", "b"):
        m = deserialize_message(StampedWire(frame, 85, (child,)).encode(sec, nsec, vals),
                                Odometry)
        assert m.header.frame_id == frame and m.child_frame_id == child
        pp, po = m.pose.pose.position, m.pose.pose.orientation
        tl, ta = m.twist.twist.linear, m.twist.twist.angular
        assert [pp.x, pp.y, pp.z, po.x, po.y, po.z, po.w] == vals[:7]
        assert list(m.pose.covariance) == vals[7:43]
        assert [tl.x, tl.y, tl.z, ta.x, ta.y, ta.z] == vals[43:49]
        assert list(m.twist.covariance) == vals[49:85]

    m = deserialize_message(StampedWire(None, 0).encode(sec, nsec), Clock)
    assert (m.clock.sec, m.clock.nanosec) == (sec, nsec)


@pytest.mark.parametrize("frame,child", [("", "base"), ("world", "base"), ("w", "bb"),
                                         ("odom_frame", "a_child_frame")])
def test_odometry_decoded_from_rclpys_bytes(frame, child):
    """``decode_odometry`` (the controller's base/odom, as bytes) on what rclpy serializes,
    frame names of every length modulo 8 (the alignment before the doubles): the stamp, pose
    and twist, the covariances (set to other values) skipped. Catches a wrong padding or a
    covariance read as the twist."""
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from space_docking.nodes.wire import decode_odometry
    m = Odometry()
    m.header.frame_id, m.child_frame_id = frame, child
    m.header.stamp.sec, m.header.stamp.nanosec = 12, 345678901
    p, o = m.pose.pose.position, m.pose.pose.orientation
    p.x, p.y, p.z, o.x, o.y, o.z, o.w = 1.0, -2.0, 3.5, 0.1, 0.2, 0.3, 0.9
    lin, ang = m.twist.twist.linear, m.twist.twist.angular
    lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = 4.0, 5.0, 6.0, -7.0, -8.0, -9.0
    m.pose.covariance = [100.0 + i for i in range(36)]
    m.twist.covariance = [200.0 + i for i in range(36)]
    data = serialize_message(m)
    assert decode_odometry(data) == (12, 345678901, (1.0, -2.0, 3.5, 0.1, 0.2, 0.3, 0.9),
                                     (4.0, 5.0, 6.0, -7.0, -8.0, -9.0))
    with pytest.raises(WireError):
        decode_odometry(data[:-8])  # one value short
    with pytest.raises(WireError):
        decode_odometry(b"\x00\x00" + data[2:])  # big-endian encapsulation


def test_path_positions_decoded_from_rclpys_bytes():
    """decode_path_positions against rclpy's own Path: every pose's position, bit for bit,
    for 0-40 poses, header and pose frame_ids of every length (so every alignment of the
    poses: one stride, or pose by pose), and bytes that are no Path refused in one line."""
    import numpy as np
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    from space_docking.nodes.wire import decode_path_positions
    rng = random.Random(5)
    for _ in range(300):
        n = rng.choice([0, 1, 2, 3, 7, 40])
        msg = Path()
        msg.header.frame_id = "w" * rng.randrange(0, 9)
        same, length = rng.random() < 0.7, rng.randrange(0, 9)
        for _ in range(n):
            ps = PoseStamped()
            ps.header.frame_id = "f" * (length if same else rng.randrange(0, 9))
            ps.header.stamp.sec = rng.randrange(0, 100)
            p = ps.pose.position
            p.x, p.y, p.z = (rng.uniform(-9.0, 9.0) for _ in range(3))
            ps.pose.orientation.w = rng.uniform(-1.0, 1.0)
            msg.poses.append(ps)
        got = decode_path_positions(serialize_message(msg))
        ref = np.array([[q.pose.position.x, q.pose.position.y, q.pose.position.z]
                        for q in msg.poses]).reshape(n, 3)
        assert got.shape == (n, 3) and np.array_equal(got, ref)
    with pytest.raises(WireError, match="nav_msgs/Path"):
        decode_path_positions(serialize_message(msg)[:-30])
    with pytest.raises(WireError, match="encapsulation"):
        decode_path_positions(b"\x00\x00\x00\x00" + bytes(60))


def _outcome(decode, data):
    try:
        return decode(data)
    except WireError:
        return "WireError"


def test_a_decoder_that_remembers_the_last_layout_reads_a_mixed_stream_as_a_fresh_one():
    """``JointStateWire.decode`` reads a message with the expected names and the counts of
    the previous one in one unpack; over a stream that changes counts, names, frame and
    encapsulation and cuts messages short, one decoder kept for the stream gives exactly
    what a new decoder (nothing remembered) gives each message, and rclpy's values."""
    rng = random.Random(11)
    kept = JointStateWire(NAMES, "world")
    stream = []
    for _ in range(300):
        kind = rng.random()
        names = NAMES if kind < 0.7 else rng.choice([NAMES[:3], ["q1"], []])
        js = _message(rng, names, "world" if rng.random() < 0.9 else "other")
        if rng.random() < 0.3:  # other counts, as long as the usual ones or longer
            counts = rng.choice([(7, 6, 6), (6, 6, 7), (6, 7, 5), (0, 0, 18), (9, 9, 0)])
            for field, k in zip(("position", "velocity", "effort"), counts):
                setattr(js, field, [rng.uniform(-1e3, 1e3) for _ in range(k)])
        if rng.random() < 0.8:  # as the stack's nodes send it (padding zero)
            data = JointStateWire(js.name, js.header.frame_id).encode(
                js.header.stamp.sec, js.header.stamp.nanosec, list(js.position),
                list(js.velocity), list(js.effort))
        else:  # rclpy's (padding bytes as its buffer held them: the general path)
            data = serialize_message(js)
        cut = rng.random()
        if cut < 0.08:
            data = data[:rng.randrange(0, len(data))]
        elif cut < 0.1:
            data = b"\x00\x00" + data[2:]
        stream.append((js, data))
    fast = 0
    for js, data in stream:
        layout = kept._last_layout
        got = _outcome(kept.decode, data)
        assert got == _outcome(JointStateWire(NAMES, "world").decode, data)
        if got != "WireError":
            back = deserialize_message(data, JointState)
            assert (got.sec, got.nanosec, got.frame_id, got.name) == (
                back.header.stamp.sec, back.header.stamp.nanosec, back.header.frame_id,
                list(back.name))
            assert (list(got.position), list(got.velocity), list(got.effort)) == (
                list(back.position), list(back.velocity), list(back.effort))
            fast += layout is not None and kept._last_layout is layout
    assert fast > 100  # the one-unpack path was taken


def test_odometry_wire_encodes_what_rclpy_serializes_and_decodes_a_mixed_stream():
    """``OdometryWire``: rclpy reads its bytes as the Odometry encoded (covariances zero);
    kept over a stream of frames of every length, values and cut messages, its
    ``decode`` (which compares the last frames instead of parsing them) gives exactly what
    ``decode_odometry`` gives."""
    from nav_msgs.msg import Odometry

    from space_docking.nodes.wire import OdometryWire, decode_odometry
    rng = random.Random(5)
    kept = OdometryWire()
    for i in range(200):
        frame = rng.choice(["", "w", "world", "space_robot3d"]) if i % 3 == 0 else "world"
        child = rng.choice(["base", "b", "a_child_frame"]) if i % 5 == 0 else "base"
        m = Odometry()
        m.header.frame_id, m.child_frame_id = frame, child
        m.header.stamp.sec, m.header.stamp.nanosec = rng.randrange(0, 99), rng.randrange(10**9)
        values = [rng.uniform(-9, 9) for _ in range(13)]
        p, o = m.pose.pose.position, m.pose.pose.orientation
        p.x, p.y, p.z, o.x, o.y, o.z, o.w = values[:7]
        lin, ang = m.twist.twist.linear, m.twist.twist.angular
        lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = values[7:]
        data = serialize_message(m)
        st = m.header.stamp
        back = deserialize_message(OdometryWire(frame, child).encode(st.sec, st.nanosec,
                                                                     values), Odometry)
        bp, bo = back.pose.pose.position, back.pose.pose.orientation
        bl, ba = back.twist.twist.linear, back.twist.twist.angular
        assert [bp.x, bp.y, bp.z, bo.x, bo.y, bo.z, bo.w, bl.x, bl.y, bl.z, ba.x, ba.y,
                ba.z] == values
        assert (back.header.frame_id, back.child_frame_id) == (frame, child)
        assert (back.header.stamp.sec, back.header.stamp.nanosec) == (st.sec, st.nanosec)
        assert list(back.pose.covariance) == list(back.twist.covariance) == [0.0] * 36
        if rng.random() < 0.1:
            data = data[:rng.randrange(0, len(data))]
        assert _outcome(kept.decode, data) == _outcome(decode_odometry, data)
        if i % 7 == 0 and len(data) == len(serialize_message(m)):  # frames known now: the
            short = data[:-rng.randrange(8, 288)]  # twist there, its covariances cut short
            assert _outcome(kept.decode, short) == _outcome(decode_odometry, short) == \
                "WireError"


def test_bytes_published_without_rclpys_wrapper_arrive_as_sent(ros_context):
    """``nodes.common.bytes_publisher``: the loop's critical messages go out through the
    publisher handle's ``publish_raw``; a raw subscription receives every message, byte for
    byte, in order, as from ``Publisher.publish``."""
    import time

    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from space_docking.nodes.common import bytes_publisher, make_executor
    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    node = rclpy.create_node("bytes_pub", context=ros_context)
    got = []
    try:
        pub = node.create_publisher(JointState, "/bytes_probe", qos)
        node.create_subscription(JointState, "/bytes_probe", got.append, qos, raw=True)
        send = bytes_publisher(pub)
        assert send is not pub.publish
        wire = JointStateWire(NAMES)
        sent = [wire.encode(k, 0, [k * 0.5] * 6, [1.0] * 6, [0.0] * 6) for k in range(20)]
        ex = make_executor(ros_context)
        ex.add_node(node)
        for data in sent:
            send(data)
        end = time.monotonic() + 5.0
        while len(got) < len(sent) and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        assert got == sent
    finally:
        node.destroy_node()
