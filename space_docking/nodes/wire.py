"""``sensor_msgs/msg/JointState`` as the bytes DDS carries (CDR, XCDR1), for the two
messages of the lockstep loop's critical path.

In rclpy a JointState costs about 15 µs to convert when published and 17.5 µs to
deserialize into Python objects when taken (measured, README "Performance"); packing
and unpacking the same bytes with :mod:`struct` costs about 3 µs each way.
``publish(bytes)`` and ``create_subscription(..., raw=True)`` are rclpy's own API for
serialized messages: the topic, its type and every byte on the wire stay those of a
JointState, so any other subscriber (a recorder, ``ros2 topic echo``) sees the same
message. Checked against ``rclpy.serialization`` both ways (``test/test_wire.py``).

Layout (XCDR1; alignment counted from the end of the 4-byte encapsulation header):
``int32 sec, uint32 nanosec, string frame_id, sequence<string> name,
sequence<float64> position, velocity, effort``; a string is ``uint32 length``
(including its NUL), the bytes and the NUL; a sequence is ``uint32 count`` then its
elements, doubles aligned to 8.
"""
from __future__ import annotations

import struct
from typing import NamedTuple, Sequence

import numpy as np

CDR_LE = b"\x00\x01"
_HEADER_LE = CDR_LE + b"\x00\x00"


class JointStateData(NamedTuple):
    sec: int
    nanosec: int
    frame_id: str
    name: list[str]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


class WireError(ValueError):
    """Bytes that are not a serialized JointState."""


def _cdr_string(text: str) -> bytes:
    raw = text.encode("utf-8") + b"\x00"
    return struct.pack("<I", len(raw)) + raw


class JointStateWire:
    """Encode JointStates with a fixed ``frame_id`` and ``names``; decode any JointState.

    ``encode`` writes the names part once (it never changes in a run); ``decode`` skips
    parsing the names when they are the expected ones, byte for byte.
    """

    def __init__(self, names: Sequence[str], frame_id: str = ""):
        self.names = list(names)
        self.frame_id = frame_id
        body = _cdr_string(frame_id)  # after the 8-byte stamp
        body += b"\x00" * (-(8 + len(body)) % 4)
        body += struct.pack("<I", len(self.names))
        for name in self.names:
            body += _cdr_string(name)
            body += b"\x00" * (-(8 + len(body)) % 4)
        self._prefix = body  # frame_id and names, little-endian, padded
        self._end = 8 + len(body)  # offset of the position count
        self._packers: dict[tuple[int, int, int], struct.Struct] = {}
        self._last_layout: tuple[tuple[int, int, int], struct.Struct] | None = None

    # ------------------------------------------------------------------ encode
    def _packer(self, n_pos: int, n_vel: int, n_eff: int):
        """One struct for the three sequences (counts, padding, doubles)."""
        key = (n_pos, n_vel, n_eff)
        p = self._packers.get(key)
        if p is None:
            fmt, off = "<", self._end
            for n in key:
                pad = -off % 4
                fmt += f"{pad}x" if pad else ""
                off += pad
                fmt += "I"
                off += 4
                if n:
                    pad = -off % 8
                    fmt += f"{pad}x" if pad else ""
                    off += pad
                    fmt += f"{n}d"
                    off += 8 * n
            p = self._packers[key] = struct.Struct(fmt)
        return p

    def encode(self, sec: int, nanosec: int, position: Sequence[float] = (),
               velocity: Sequence[float] = (), effort: Sequence[float] = ()) -> bytes:
        """The serialized message (what ``serialize_message`` gives, padding zeroed)."""
        packer = self._packer(len(position), len(velocity), len(effort))
        return b"".join((_HEADER_LE, struct.pack("<iI", sec, nanosec), self._prefix,
                         packer.pack(len(position), *position, len(velocity), *velocity,
                                     len(effort), *effort)))

    # ------------------------------------------------------------------ decode
    def decode(self, data: bytes) -> JointStateData:
        """Any little-endian serialized JointState (what every x86 and ARM publisher
        sends); :class:`WireError` if ``data`` is not one."""
        try:
            return self._decode(data)
        except (struct.error, UnicodeDecodeError, IndexError) as err:
            raise WireError(f"not a serialized sensor_msgs/JointState ({len(data)} bytes): "
                            f"{err}") from None

    def _decode(self, data: bytes) -> JointStateData:
        if type(data) is not bytes:
            data = bytes(data)
        layout = self._last_layout
        if layout is not None and data.startswith(self._prefix, 12):  # the usual message
            fast = self._same_layout(data, layout)
            if fast is not None:
                return fast
        enc = data[:2]
        if enc != CDR_LE:
            raise WireError(f"encapsulation {enc.hex()} is not little-endian CDR (0001)")
        e = "<"
        buf = memoryview(data)[4:]
        sec, nanosec = struct.unpack_from(e + "iI", buf, 0)
        end = self._end
        expected = buf[8:end] == self._prefix  # the expected frame and names
        if expected:
            frame_id, names, off = self.frame_id, list(self.names), end
        else:
            frame_id, off = _string(buf, 8, e)
            off += -off % 4
            (count,) = struct.unpack_from(e + "I", buf, off)
            off += 4
            names = []
            for _ in range(count):
                name, off = _string(buf, off, e)
                names.append(name)
                off += -off % 4
        seqs = []
        for _ in range(3):
            off += -off % 4
            (n,) = struct.unpack_from(e + "I", buf, off)
            off += 4
            if n:
                off += -off % 8
                seqs.append(struct.unpack_from(f"{e}{n}d", buf, off))
                off += 8 * n
            else:
                seqs.append(())
        if expected:  # the next one of these counts in one unpack
            key = (len(seqs[0]), len(seqs[1]), len(seqs[2]))
            whole = struct.Struct(f"<4xiI{end - 8}x" + self._packer(*key).format[1:])
            self._last_layout = (key, whole)
        return JointStateData(sec, nanosec, frame_id, names, *seqs)

    def _same_layout(self, data: bytes, layout) -> JointStateData | None:
        """The whole message in one ``unpack_from`` when it has the encapsulation, frame,
        names and counts of the last expected one decoded (the loop's messages never change
        them); None otherwise."""
        (a, b, c), whole = layout
        if len(data) < whole.size or data[:2] != CDR_LE:
            return None
        v = whole.unpack_from(data)
        if v[2] != a or v[3 + a] != b or v[4 + a + b] != c:
            return None
        return JointStateData(v[0], v[1], self.frame_id, list(self.names), v[3:3 + a],
                              v[4 + a:4 + a + b], v[5 + a + b:])


def _string(buf: memoryview, off: int, e: str) -> tuple[str, int]:
    (n,) = struct.unpack_from(e + "I", buf, off)
    off += 4
    if n == 0 or off + n > len(buf) or buf[off + n - 1] != 0:
        raise WireError(f"a string at byte {off} of length {n} is not NUL-terminated "
                        "inside the message")
    return bytes(buf[off:off + n - 1]).decode("utf-8"), off + n


class StampedWire:
    """Encoder of a message that is a ``std_msgs/Header``, fixed strings, then only
    float64 fields: ``PoseStamped`` (7 values: position x y z, orientation x y z w),
    ``TwistStamped`` (6: linear, angular), ``Odometry`` (``child_frame_id``, then 85:
    pose, its 36 covariances, twist, its 36 covariances); with ``frame_id=None``, a
    message that is only a ``builtin_interfaces/Time`` (``rosgraph_msgs/Clock``)."""

    def __init__(self, frame_id: str | None, n_values: int, strings: Sequence[str] = ()):
        body = b""
        if frame_id is not None:
            for text in (frame_id, *strings):
                body += b"\x00" * (-(8 + len(body)) % 4)
                body += _cdr_string(text)
            if n_values:
                body += b"\x00" * (-(8 + len(body)) % 8)
        self._prefix = body
        self._values = struct.Struct(f"<{n_values}d")

    def encode(self, sec: int, nanosec: int, values: Sequence[float] = ()) -> bytes:
        return b"".join((_HEADER_LE, struct.pack("<iI", sec, nanosec), self._prefix,
                         self._values.pack(*values)))


_ODOM_VALUES = struct.Struct("<7d288x6d")  # pose, (its 36 covariances skipped), twist


class OdometryWire(StampedWire):
    """``nav_msgs/Odometry`` with ``frame_id`` and ``child_frame_id``: ``encode(sec,
    nanosec, pose + twist)`` (13 values; both covariances zero: not estimated) and
    ``decode(data)`` of any little-endian one, as :func:`decode_odometry`; its frames'
    bytes, once seen, are compared instead of parsed again."""

    def __init__(self, frame_id: str = "", child_frame_id: str = "base"):
        super().__init__(frame_id, 85, (child_frame_id,))
        self._values = struct.Struct("<7d288x6d288x")  # the covariances: zero bytes
        self._frames: tuple[bytes, struct.Struct] | None = None  # the last one's frames

    def decode(self, data: bytes) -> tuple[int, int, tuple[float, ...], tuple[float, ...]]:
        if type(data) is not bytes:
            data = bytes(data)
        known = self._frames
        if known is not None and data.startswith(known[0], 12) and data[:2] == CDR_LE \
                and len(data) >= known[1].size:
            v = known[1].unpack_from(data)
            return v[0], v[1], v[2:9], v[9:]
        out = decode_odometry(data)
        buf = memoryview(data)[4:]
        _, off = _string(buf, 8, "<")
        off += -off % 4
        _, off = _string(buf, off, "<")
        off += -off % 8  # where the pose begins: the header's frames before it, compared
        # (to the twist's covariances' end: a shorter message is refused, as decode_odometry does)
        self._frames = (data[12:4 + off], struct.Struct(f"<4xiI{off - 8}x7d288x6d288x"))
        return out


def decode_odometry(data: bytes) -> tuple[int, int, tuple[float, ...], tuple[float, ...]]:
    """``(sec, nanosec, pose, twist)`` of a little-endian serialized nav_msgs/Odometry:
    the pose ``(x, y, z, qx, qy, qz, qw)`` and twist ``(vx, vy, vz, wx, wy, wz)``, the
    covariances skipped (what :class:`StampedWire` ``(frame, 85, (child,))`` encodes, and
    any other publisher's); :class:`WireError` if ``data`` is not one."""
    try:
        if bytes(data[:2]) != CDR_LE:
            raise WireError(f"encapsulation {bytes(data[:2]).hex()} is not little-endian "
                            "CDR (0001)")
        buf = memoryview(data)[4:]
        sec, nanosec = struct.unpack_from("<iI", buf, 0)
        _, off = _string(buf, 8, "<")  # header.frame_id
        off += -off % 4
        _, off = _string(buf, off, "<")  # child_frame_id
        off += -off % 8
        values = _ODOM_VALUES.unpack_from(buf, off)
        if len(buf) < off + 85 * 8:
            raise WireError(f"{len(data)} bytes: shorter than its 85 values")
    except (struct.error, UnicodeDecodeError, IndexError) as err:
        raise WireError(f"not a serialized nav_msgs/Odometry ({len(data)} bytes): "
                        f"{err}") from None
    return sec, nanosec, values[:7], values[7:]


def decode_path_positions(data: bytes) -> np.ndarray:
    """The ``(N, 3)`` positions of a little-endian serialized nav_msgs/Path (its header and
    every pose's header and orientation skipped); :class:`WireError` if ``data`` is not
    one. rclpy builds 4,001 PoseStamped objects in ~0.2 s, which stalled a 1 kHz plant that
    had its desired path come in during the run; here, when every pose's frame_id has the
    same length (the poses then lie at one stride), a strided numpy view, else one
    ``unpack_from`` per pose."""
    try:
        if bytes(data[:2]) != CDR_LE:
            raise WireError(f"encapsulation {bytes(data[:2]).hex()} is not little-endian "
                            "CDR (0001)")
        buf = memoryview(data)[4:]
        _, off = _string(buf, 8, "<")  # header.frame_id
        off += -off % 4
        (n,) = struct.unpack_from("<I", buf, off)
        off += 4
        if n > (len(buf) - off) // 64:  # a pose is at least 64 bytes
            raise WireError(f"not a serialized nav_msgs/Path: {n} poses do not fit in "
                            f"{len(data)} bytes")
        if n == 0:
            return np.empty((0, 3))
        first, pos, off = _pose(buf, off)
        if n >= 3:
            second = off + -off % 4
            stride = second - first
            if stride % 8 == 0 and 4 + first + n * stride <= len(data):  # one padding for all
                lengths = np.ndarray((n,), "<u4", data, 4 + first + 8, (stride,))
                if (lengths == lengths[0]).all():
                    at = 4 + first + _pose_position_offset(first, lengths[0])
                    return np.ndarray((n, 3), "<f8", data, at, (stride, 8)).astype(float)
        out = np.empty((n, 3))  # frame_ids of different lengths (or few poses): one by one
        out[0] = pos
        for i in range(1, n):
            _, out[i], off = _pose(buf, off)
        return out
    except WireError:
        raise
    except (struct.error, UnicodeDecodeError, IndexError, ValueError, TypeError) as err:
        raise WireError(f"not a serialized nav_msgs/Path ({len(data)} bytes): "
                        f"{err}") from None


def _pose(buf: memoryview, off: int) -> tuple[int, tuple[float, float, float], int]:
    """The PoseStamped at ``off`` (before its alignment): ``(start, position, end)``."""
    off += -off % 4
    start = off
    _, off = _string(buf, off + 8, "<")  # after the stamp: header.frame_id
    off += -off % 8
    return start, struct.unpack_from("<3d", buf, off), off + 56


def _pose_position_offset(start: int, frame_len: int) -> int:
    """From a PoseStamped's start (4-aligned) to its position: the stamp, the frame_id
    (``uint32`` length ``frame_len`` with its NUL, its bytes), padding to 8."""
    off = start + 8 + 4 + int(frame_len)
    off += -off % 8
    return off - start
