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
