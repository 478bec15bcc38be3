"""What a URDF says its links look like: the ``<visual>`` (else ``<collision>``) boxes,
cylinders and spheres of each link with their ``<origin>`` in the link's frame. No ROS.

:func:`link_geometries` reads them from the XML (Pinocchio's dynamics ignore them), so a
drawing (:mod:`space_docking.sim.urdf_scene`) can place them at the link frames' poses.
A ``<mesh>`` (or a link without geometry) is kept as kind ``mesh`` / not listed: the
drawing puts a line between joint origins there instead.

Conventions (URDF): ``<origin xyz="x y z" rpy="r p y"/>`` is the geometry frame in the
link frame, the rotation ``Rz(y) Ry(p) Rx(r)`` (fixed axes x, y, z); a cylinder's axis is
its frame's z axis, ``length`` along it; sizes in metres.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

PRIMITIVES = ("box", "cylinder", "sphere")


@dataclass(frozen=True)
class LinkGeometry:
    """One geometry of a link: ``kind`` box | cylinder | sphere | mesh; ``size``: box edges
    (x, y, z), cylinder (radius, length), sphere (radius,), mesh (); ``origin``: the 4 x 4
    homogeneous transform of the geometry frame in the link frame; ``source``: visual or
    collision."""

    link: str
    kind: str
    size: tuple[float, ...]
    origin: np.ndarray
    source: str


def _floats(text: str | None, n: int, default: float = 0.0) -> list[float]:
    if text is None:
        return [default] * n
    vals = [float(x) for x in text.split()]
    if len(vals) != n:
        raise ValueError(f"expected {n} numbers, got {text!r}")
    return vals


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's ``rpy``: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    Ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return Rz @ Ry @ Rx


def origin_transform(el: ET.Element | None) -> np.ndarray:
    """The 4 x 4 transform of an ``<origin>`` element (identity when absent)."""
    T = np.eye(4)
    if el is None:
        return T
    T[:3, :3] = rpy_matrix(*_floats(el.get("rpy"), 3))
    T[:3, 3] = _floats(el.get("xyz"), 3)
    return T


def _geometry(link: str, el: ET.Element, source: str) -> LinkGeometry | None:
    g = el.find("geometry")
    if g is None or len(g) == 0:
        return None
    shape = g[0]
    origin = origin_transform(el.find("origin"))
    if shape.tag == "box":
        size = tuple(_floats(shape.get("size"), 3))
    elif shape.tag == "cylinder":
        size = (float(shape.get("radius")), float(shape.get("length")))
    elif shape.tag == "sphere":
        size = (float(shape.get("radius")),)
    else:  # mesh, or a kind this drawing does not know
        return LinkGeometry(link, "mesh", (), origin, source)
    return LinkGeometry(link, shape.tag, size, origin, source)


def link_geometries(root: ET.Element) -> dict[str, list[LinkGeometry]]:
    """Every link's geometries: its ``<visual>`` elements, or its ``<collision>`` ones when
    it has no visual; links without geometry are left out."""
    out: dict[str, list[LinkGeometry]] = {}
    for link in root.iter("link"):
        name = link.get("name")
        for source in ("visual", "collision"):
            found = [g for el in link.findall(source)
                     if (g := _geometry(name, el, source)) is not None]
            if found:
                out[name] = found
                break
    return out


__all__ = ["LinkGeometry", "link_geometries", "origin_transform", "rpy_matrix", "PRIMITIVES"]
