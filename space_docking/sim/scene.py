"""What a plant looks like at a configuration: shapes with their real sizes, in 3-D, no ROS.

:func:`scene` turns a model and a configuration into :class:`Shape` s (boxes, cylinders,
spheres, line strips) in one fixed frame, ``world``; the plant node sends them as
visualization_msgs/MarkerArray (:mod:`space_docking.nodes.markers`), the report draws its
animation from the markers recorded in a bag, so both show one geometry.

The plane of motion goes into 3-D by :func:`plane_axes`: the planar space plants (space
robot, truss) move in world x-y (z up out of the plane); the elbow in its ``vertical``
orientation in world y-z (gravity along -z, as the model says), ``horizontal`` in x-y.

Sizes come from the model: the space robot's base is a square box of side ``lengths[0]``
[m], each arm body a cylinder of its length between its joints; the truss's 13 members are
cylinders between their nodes (their current lengths), its nodes spheres; the elbow's links
are cylinders of ``l1`` and ``l2``. The models have no thickness: cylinders get a radius of
:data:`RADIUS_SHARE` of the longest body (a drawing choice, stated), boxes a depth of the
same. The hand or docking port is a sphere at ``end_effector``; the wall a thin box through
``wall.point`` normal to ``wall.normal``; the target a sphere with an arrow along its yaw;
the desired path a line strip.

URDF plants (3-D, or the six-joint arm reduced to a plane) are drawn from their URDF's
shapes at Pinocchio's frame placements: :mod:`space_docking.sim.urdf_scene`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from space_docking.se3 import quat_xyzw_floats
from space_docking.sim.urdf_scene import drawing_of, is_urdf_model

RADIUS_SHARE = 0.03
"""Cylinder radius as a share of the longest body [-] (the models have no thickness)."""
WALL_SPAN = 8.0  # [m] drawn length of the wall along the plane
WALL_HEIGHT = 2.0  # [m] drawn extent out of the plane
WALL_THICKNESS = 0.05  # [m]

COLORS = {
    "base": (0.55, 0.6, 0.7, 1.0), "link": (0.85, 0.55, 0.2, 1.0), "hand": (0.9, 0.1, 0.1, 1.0),
    "node": (0.3, 0.3, 0.3, 1.0), "wall": (0.4, 0.4, 0.45, 0.5), "target": (0.1, 0.7, 0.2, 0.9),
    "path": (0.2, 0.4, 0.9, 0.8),
}


@dataclass(frozen=True)
class Shape:
    """One marker: ``kind`` box | cylinder | sphere | line_strip | arrow; ``ns`` and ``id``
    name it (a marker with the same pair replaces the previous one); ``position`` [m] and
    ``orientation`` (x, y, z, w) place it; ``scale`` [m] is its size (box: edges; cylinder:
    diameter, diameter, length along its z axis; sphere: diameters; line_strip: x = line
    width; arrow: length, shaft and head diameters); ``points`` [m] of a line strip;
    ``static``: the same at every configuration (wall, target, path)."""

    kind: str
    ns: str
    id: int
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    color: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    points: tuple[tuple[float, float, float], ...] = field(default=())
    static: bool = False


def plane_axes(model) -> np.ndarray:
    """``(3, 2)``: world coordinates of the plane's two unit axes (columns)."""
    if getattr(model, "orientation", "horizontal") == "vertical":
        return np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])  # (a, b) -> (0, a, b)
    return np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])  # (a, b) -> (a, b, 0)


def to_world(model, p) -> np.ndarray:
    """Plane points ``(..., 2)`` to world ``(..., 3)``."""
    return np.asarray(p, dtype=float)[..., :2] @ plane_axes(model).T


def _cross(a, b) -> np.ndarray:
    """``a x b`` of two 3-vectors on floats (np.cross costs ~40 us at this size: the
    markers of a planar plant, 25 times per second of sim time, spent half their time in
    it)."""
    ax, ay, az = (float(x) for x in a)
    bx, by, bz = (float(x) for x in b)
    return np.array([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx])


def normal_of(model) -> np.ndarray:
    """The world direction out of the plane of motion (the joints' axes)."""
    a = plane_axes(model)
    return _cross(a[:, 0], a[:, 1])


def quat_z_to(d: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the shortest rotation taking the z axis to the unit vector ``d``:
    about ``z x d`` = ``(-d_y, d_x, 0)``."""
    x, y, z = (float(c) for c in d)
    n = math.sqrt(x * x + y * y + z * z)
    x, y, c = x / n, y / n, z / n
    if c < -1.0 + 1e-12:
        return (1.0, 0.0, 0.0, 0.0)  # half a turn about x
    w = math.sqrt(0.5 * (1.0 + c))
    s = 0.5 / w
    return (-y * s, x * s, 0.0, w)


def quat_about(axis: np.ndarray, angle: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``angle`` about the unit ``axis``."""
    s = math.sin(0.5 * angle)
    return (float(axis[0] * s), float(axis[1] * s), float(axis[2] * s),
            math.cos(0.5 * angle))


def quat_from_matrix(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix, ``w >= 0``, on Python floats
    (:func:`space_docking.se3.quat_xyzw_floats`, Shepperd's method)."""
    return quat_xyzw_floats(R)


def frame_quat(x_axis, normal) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the frame with x along ``x_axis`` (in the plane), z along ``normal``."""
    x = np.asarray(x_axis, dtype=float)
    x = x / np.linalg.norm(x)
    z = np.asarray(normal, dtype=float)
    y = _cross(z, x)
    return quat_from_matrix(np.column_stack([x, y, z]))


def quat_mul(a, b) -> tuple[float, float, float, float]:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def _point(model, p) -> tuple[float, float, float]:
    """:func:`to_world` of one plane point, on floats."""
    a, b = float(p[0]), float(p[1])
    return (0.0, a, b) if getattr(model, "orientation", "horizontal") == "vertical" \
        else (a, b, 0.0)


def _cylinder(model, ns: str, i: int, a, b, radius: float, color) -> Shape:
    (ax, ay, az), (bx, by, bz) = _point(model, a), _point(model, b)
    d = (bx - ax, by - ay, bz - az)
    length = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    q = quat_z_to(d) if length > 1e-12 else (0.0, 0.0, 0.0, 1.0)
    return Shape("cylinder", ns, i, (0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)), q,
                 (2 * radius, 2 * radius, length), color)


def _sphere(model, ns: str, i: int, p, diameter: float, color, static=False) -> Shape:
    return Shape("sphere", ns, i, _point(model, p), scale=(diameter,) * 3,
                 color=color, static=static)


def longest_body(model) -> float:
    """[m] the longest body (the scale of the drawing)."""
    for attr in ("lengths",):
        if hasattr(model, attr):
            return float(np.max(getattr(model, attr)))
    if hasattr(model, "l1"):
        return float(max(model.l1, model.l2))
    if hasattr(model, "L"):
        return float(model.L)
    return 1.0


def body_shapes(model, q) -> list[Shape]:
    """The plant's own bodies at configuration ``q`` (see the module docstring; a URDF
    plant's: :mod:`space_docking.sim.urdf_scene`)."""
    if is_urdf_model(model):
        return drawing_of(model).body_shapes(q)
    q = np.asarray(q, dtype=float)
    r = RADIUS_SHARE * longest_body(model)
    out: list[Shape] = []
    normal = normal_of(model)
    if hasattr(model, "lengths") and hasattr(model, "masses") and \
            getattr(model, "free_floating", False) and not hasattr(model, "L"):
        # the space robot: base box, then each body from its joint to the next
        side = float(model.lengths[0])
        pts = model.joint_positions(q)
        yaw = float(q[2])
        out.append(Shape("box", "base", 0, tuple(to_world(model, q[:2]).tolist()),
                         frame_quat(to_world(model, [math.cos(yaw), math.sin(yaw)]), normal),
                         (side, side, 2 * r),
                         COLORS["base"]))
        for i in range(1, len(pts) - 1):
            out.append(_cylinder(model, "links", i - 1, pts[i], pts[i + 1], r,
                                 COLORS["link"]))
    elif hasattr(model, "segments") and hasattr(model, "nodes"):
        # the truss: members between nodes, nodes as spheres
        segs = model.segments(q)
        for i, (a, b) in enumerate(segs):
            out.append(_cylinder(model, "links", i, a, b, r, COLORS["link"]))
        for i, p in enumerate(model.nodes(q)):
            out.append(_sphere(model, "nodes", i, p, 3 * r, COLORS["node"]))
    elif hasattr(model, "joint_positions"):
        pts = np.asarray(model.joint_positions(q))
        for i in range(len(pts) - 1):
            out.append(_cylinder(model, "links", i, pts[i], pts[i + 1], r, COLORS["link"]))
        out.append(_sphere(model, "joints", 0, pts[0], 3 * r, COLORS["node"]))
    hand = np.asarray(model.end_effector(q))[:2]
    out.append(_sphere(model, "hand", 0, hand, 5 * r, COLORS["hand"]))
    return out


def static_shapes(model, wall=None, target: Sequence[float] | None = None,
                  path: np.ndarray | None = None) -> list[Shape]:
    """The wall, the target and the desired path (the same at every configuration)."""
    if is_urdf_model(model):
        return drawing_of(model).static_shapes(wall, target, path)
    r = RADIUS_SHARE * longest_body(model)
    out: list[Shape] = []
    normal = normal_of(model)
    if wall is not None:
        n = np.asarray(wall.normal, dtype=float)
        centre = to_world(model, np.asarray(wall.point) - 0.5 * WALL_THICKNESS * n)
        # the box's x axis along the wall's normal, y along the wall, z out of the plane
        out.append(Shape("box", "wall", 0, tuple(centre.tolist()),
                         frame_quat(to_world(model, n), normal),
                         (WALL_THICKNESS, WALL_SPAN, WALL_HEIGHT), COLORS["wall"], static=True))
    if target is not None and len(target) >= 2:
        out.append(_sphere(model, "target", 0, target[:2], 4 * r, COLORS["target"], True))
        if len(target) >= 3:
            yaw = float(target[2])
            tip = np.asarray(target[:2]) + 0.1 * longest_body(model) * 4 * np.array(
                [math.cos(yaw), math.sin(yaw)])
            d = to_world(model, tip) - to_world(model, target[:2])
            out.append(Shape("arrow", "target", 1, tuple(to_world(model, target[:2]).tolist()),
                             frame_quat(d, normal), (float(np.linalg.norm(d)), r, 2 * r),
                             COLORS["target"], static=True))
    if path is not None and len(path) >= 2:
        pts = to_world(model, np.asarray(path, dtype=float))
        out.append(Shape("line_strip", "desired_path", 0, (0.0, 0.0, 0.0),
                         scale=(0.5 * r, 0.0, 0.0), color=COLORS["path"],
                         points=tuple(tuple(p) for p in pts.tolist()), static=True))
    return out


def straight_path(model, q0, target: Sequence[float], n: int = 2) -> np.ndarray:
    """The docking's desired path: the straight line from the hand at ``q0`` to the target."""
    if is_urdf_model(model):
        return drawing_of(model).straight_path(q0, target)
    p0 = np.asarray(model.end_effector(np.asarray(q0, dtype=float)))[:2]
    p1 = np.asarray(target[:2], dtype=float)
    return p0 + np.linspace(0.0, 1.0, n)[:, None] * (p1 - p0)


def target_lengths(model, q0) -> tuple[int, ...]:
    """How many values ``markers.target`` takes for this model: (x, y) or (x, y, yaw) for a
    planar task; (x, y, z) or a pose (x, y, z, qx, qy, qz, qw) for a 3-D one."""
    planar = np.asarray(model.end_effector(np.asarray(q0, dtype=float))).shape == (3,)
    return (2, 3) if planar else (3, 7)


def can_draw(model, q0, wall=None) -> bool:
    """Whether :func:`scene` draws this plant: a URDF (Pinocchio) plant, or a planar one
    (``end_effector`` gives x, y, yaw) with a planar wall or none."""
    if is_urdf_model(model):
        return True
    try:
        planar = np.asarray(model.end_effector(np.asarray(q0, dtype=float))).shape == (3,)
    except Exception:  # noqa: BLE001 - a model without a planar end effector
        return False
    return planar and (wall is None or np.asarray(wall.point).shape == (2,))


def scene(model, q, wall=None, target=None, path=None) -> list[Shape]:
    """Bodies at ``q``, then the static shapes."""
    return body_shapes(model, q) + static_shapes(model, wall, target, path)


__all__ = ["Shape", "scene", "can_draw", "body_shapes", "static_shapes", "straight_path", "plane_axes",
           "to_world", "quat_z_to", "quat_about", "RADIUS_SHARE", "target_lengths"]
