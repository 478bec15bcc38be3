"""``visualization_msgs/MarkerArray`` as the bytes DDS carries (CDR, XCDR1), for
``~/markers``.

A Marker has 19 fields, five of them messages and four sequences; rclpy builds every one
of them as a Python object and converts it again when it publishes (about 0.3 ms per
marker and 0.6 ms per array of nine: a 3-D plant's markers, 25 times per second of sim
time, cost the lockstep loop more than the rest of its step). Packing the same bytes with
:mod:`struct` costs a few µs per marker, and ``publish(bytes)`` puts on the wire exactly
what ``publish(MarkerArray(...))`` does: any viewer, recorder or ``ros2 topic echo``
sees the same message. Checked byte for byte against ``rclpy.serialization``
(``test/test_marker_wire.py``).

Layout (XCDR1, alignment counted from the end of the 4-byte encapsulation header; each
primitive aligned to its size): ``uint32 count``, then per marker: ``header`` (``int32
sec, uint32 nanosec, string frame_id``), ``string ns, int32 id, type, action``, ``pose``
and ``scale`` (ten float64), ``color`` (four float32), ``lifetime`` (``int32, uint32``),
``bool frame_locked``, ``sequence<Point> points``, ``sequence<ColorRGBA> colors``,
``string texture_resource``, ``texture`` (a CompressedImage: header, ``string format``,
``sequence<uint8> data``), ``sequence<UVCoordinate>``, ``string text, mesh_resource``,
``mesh_file`` (``string filename, sequence<uint8> data``), ``bool
mesh_use_embedded_materials``. A string is ``uint32 length`` (including its NUL), the
bytes and the NUL. The markers this stack draws leave every field after ``points`` empty
and ``lifetime`` zero.
"""
from __future__ import annotations

import struct
from typing import Iterable, Protocol

from space_docking.nodes.wire import _HEADER_LE, _cdr_string

ADD = 0  # visualization_msgs/Marker.ADD

_STAMP = struct.Struct("<iI")
_IDS = struct.Struct("<3i")
_POSE_SCALE_COLOR = struct.Struct("<10d4f")
_EMPTY = _cdr_string("")
_COUNT = struct.Struct("<I")


class MarkerShape(Protocol):
    """What a marker is made of (:class:`space_docking.sim.scene.Shape` is one)."""

    ns: str
    id: int
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    scale: tuple[float, float, float]
    color: tuple[float, float, float, float]
    points: tuple[tuple[float, float, float], ...]


def _pad(off: int, align: int) -> bytes:
    return b"\x00" * (-off % align)


def _tail(off: int) -> bytes:
    """Everything after ``points`` (all empty, ``lifetime`` zero), from offset ``off``
    (4-aligned: just after a ``points`` sequence)."""
    out = b""
    for part, align in ((_COUNT.pack(0), 4),    # colors
                        (_EMPTY, 4),            # texture_resource
                        (_STAMP.pack(0, 0), 4),  # texture.header.stamp
                        (_EMPTY, 4),            # texture.header.frame_id
                        (_EMPTY, 4),            # texture.format
                        (_COUNT.pack(0), 4),    # texture.data
                        (_COUNT.pack(0), 4),    # uv_coordinates
                        (_EMPTY, 4),            # text
                        (_EMPTY, 4),            # mesh_resource
                        (_EMPTY, 4),            # mesh_file.filename
                        (_COUNT.pack(0), 4),    # mesh_file.data
                        (b"\x00", 1)):          # mesh_use_embedded_materials
        out += _pad(off + len(out), align) + part
    return out


class MarkerArrayWire:
    """Encode MarkerArrays of shapes in one frame: ``encode(sec, nanosec, shapes)``.

    ``kinds`` maps a shape's ``kind`` to the Marker type (``Marker.CUBE``, ...). The
    parts of a marker that do not depend on the state (its names, the empty fields after
    its points) are packed once per shape and start alignment and reused, and so are the
    points of a static shape (a desired path of 4,001 points took 1-3 ms to pack, 30
    times a second in a 1 kHz real-time plant: it cost 7 % of the periods)."""

    def __init__(self, frame_id: str, kinds: dict[str, int]):
        self.frame = _cdr_string(frame_id)
        self.kinds = dict(kinds)
        self._tails: dict[int, bytes] = {}
        self._heads: dict[tuple[str, int, str, int], bytes] = {}
        self._static_points: dict[tuple[str, int], tuple[object, bytes]] = {}

    def _head(self, shape, kind: str, off: int) -> bytes:
        """From the frame_id to the padding before the pose, at ``off`` (after the
        stamp): constant for a shape at a given alignment."""
        key = (shape.ns, shape.id, kind, off % 8)
        head = self._heads.get(key)
        if head is None:
            head = self.frame
            head += _pad(off + len(head), 4) + _cdr_string(shape.ns)
            head += _pad(off + len(head), 4) + _IDS.pack(shape.id, self.kinds[kind], ADD)
            head += _pad(off + len(head), 8)
            self._heads[key] = head
        return head

    def encode(self, sec: int, nanosec: int, shapes: Iterable[MarkerShape]) -> bytes:
        """The serialized MarkerArray (what ``serialize_message`` gives, padding zeroed)."""
        shapes = list(shapes)
        parts = [_HEADER_LE, _COUNT.pack(len(shapes))]
        off = 4
        stamp = _STAMP.pack(sec, nanosec)
        tails = self._tails
        for s in shapes:
            pad = _pad(off, 4)  # a marker starts with its stamp (int32)
            off += len(pad) + 8
            head = self._head(s, s.kind, off)
            off += len(head)  # now 8-aligned: pose, scale, color
            body = _POSE_SCALE_COLOR.pack(*s.position, *s.orientation, *s.scale, *s.color)
            off += len(body) + 8 + 1  # lifetime (zero) and frame_locked (false)
            parts += (pad, stamp, head, body, b"\x00" * 9)
            pts = s.points
            pad = _pad(off, 4)
            off += len(pad) + 4
            parts += (pad, _COUNT.pack(len(pts)))
            if pts:
                pad = _pad(off, 8)
                packed = (self._points(s) if getattr(s, "static", False) else _pack_points(pts))
                parts += (pad, packed)
                off += len(pad) + len(packed)
            tail = tails.get(off % 8)
            if tail is None:
                tail = tails[off % 8] = _tail(off)
            parts.append(tail)
            off += len(tail)
        return b"".join(parts)

    def _points(self, shape) -> bytes:
        """A static shape's points packed, reused while it keeps the same points."""
        key = (shape.ns, shape.id)
        got = self._static_points.get(key)
        if got is None or got[0] is not shape.points:
            got = self._static_points[key] = (shape.points, _pack_points(shape.points))
        return got[1]


def _pack_points(pts) -> bytes:
    flat = [c for p in pts for c in p]
    return struct.pack(f"<{len(flat)}d", *flat)


__all__ = ["MarkerArrayWire", "MarkerShape"]
