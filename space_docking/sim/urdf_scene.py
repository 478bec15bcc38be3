"""What a URDF (Pinocchio) plant looks like at a configuration, in 3-D, no ROS.

A :class:`UrdfDrawing` is built once per model (a
:class:`~space_docking.models.urdf.UrdfModel` or an
:class:`~space_docking.models.mta6.Mta6Arm`: anything with a ``pinocchio.Model`` as
``model``, its URDF as ``source`` and the task frame as ``frame_id``). At a configuration
``q`` it places, from Pinocchio's frame placements (``forwardKinematics`` then
``updateFramePlacements``):

- every link's ``<visual>`` (else ``<collision>``) box, cylinder and sphere
  (:mod:`space_docking.models.urdf_geometry`) at ``oMf(link) * origin``, with the URDF's
  sizes (box edges; cylinder diameter and length along its z axis; sphere diameter);
- for a body (a joint and the links fixed to it) whose links have only meshes or no
  geometry, a line from its joint origin to each child joint origin and to the task frame
  when that frame is on it (ns ``link_lines``);
- the hand or docking port (the task frame): a sphere and an arrow along the frame's x
  axis.

Static shapes (:meth:`UrdfDrawing.static_shapes`): the wall, a thin box whose x axis is the
wall normal and whose face passes through ``wall.point``; the target, a sphere at its
position and, given a quaternion (x, y, z, w), an arrow along its x axis; the desired path,
a line strip. For a planar task (the six-joint arm reduced to the elbow plane: the task is
``(y, z, angle)`` in the plane) plane points go into the world by the affine map fitted
once from the task point's world position (:func:`plane_embedding`).

Sizes that the URDF does not give (lines, the port, the target) are shares of the arm's
reach (the largest distance from the first joint origin to a joint origin or the task frame
at the neutral configuration): :data:`space_docking.sim.scene.RADIUS_SHARE`, a drawing
choice.
"""
from __future__ import annotations

import math
import weakref
from typing import Sequence

import numpy as np

from space_docking import se3
from space_docking.se3 import quat_xyzw_floats as _quat  # (x, y, z, w), w >= 0
from space_docking.models.urdf_files import parse_urdf, resolve_urdf_path
from space_docking.models.urdf_geometry import PRIMITIVES, link_geometries

WALL_THICKNESS_SHARE = 0.02  # of the reach [-]
WALL_SPAN_SHARE = 1.5  # of the reach [-]
ARROW_SHARE = 0.2  # the port's and the target's arrows, of the reach [-]


def is_urdf_model(model) -> bool:
    """A model :class:`UrdfDrawing` can draw (a Pinocchio model read from a URDF)."""
    src = getattr(model, "source", "")
    return bool(src) and hasattr(model, "frame_id") and \
        type(getattr(model, "model", None)).__name__ == "Model"


def _perpendicular_frame(x: np.ndarray) -> np.ndarray:
    """A rotation whose x axis is the unit vector ``x``."""
    x = x / np.linalg.norm(x)
    helper = np.array([0.0, 0.0, 1.0]) if abs(x[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    y = np.cross(helper, x)
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def plane_embedding(model, samples: int = 6, tol: float = 1e-9):
    """``(origin (3,), axes (3, 2))`` with world = origin + axes @ plane point, fitted by
    least squares from ``model.task_point(q)`` (the planar task point's world position)
    against ``model.end_effector(q)[:2]`` at a few configurations; None when the model has
    no such point or the map is not affine (residual above ``tol`` of the reach)."""
    point = getattr(model, "task_point", None)
    if point is None:
        return None
    rng = np.random.default_rng(0)
    lo = np.maximum(getattr(model, "position_limits", np.full((model.n, 2), np.inf))[:, 0], -1.0)
    hi = np.minimum(getattr(model, "position_limits", np.full((model.n, 2), np.inf))[:, 1], 1.0)
    Q = rng.uniform(lo, hi, (samples, model.n))
    P2 = np.array([np.asarray(model.end_effector(q))[:2] for q in Q])
    P3 = np.array([point(q) for q in Q])
    A = np.column_stack([np.ones(samples), P2])
    X = np.linalg.lstsq(A, P3, rcond=None)[0]
    scale = max(1.0, float(np.max(np.abs(P3))))
    if float(np.max(np.abs(A @ X - P3))) > tol * scale:
        return None
    return X[0], X[1:].T


class UrdfDrawing:
    """The shapes of one URDF plant (module docstring); built once, evaluated per ``q``."""

    def __init__(self, model):
        import pinocchio as pin
        from space_docking.sim.scene import RADIUS_SHARE
        self._pin = pin
        self.model = model
        pm = model.model
        self.pm = pm
        self.data = pm.createData()  # scratch: filled at every evaluation
        path = resolve_urdf_path(model.source)
        self.urdf_text = path.read_text()
        geoms = link_geometries(parse_urdf(path, model.source))
        body = pin.FrameType.BODY
        self.items = []  # (frame id, LinkGeometry)
        drawn = set()
        for link, gs in geoms.items():
            if not pm.existFrame(link, body):
                continue
            fid = pm.getFrameId(link, body)
            for g in gs:
                if g.kind in PRIMITIVES:
                    self.items.append((fid, g))
                    drawn.add(int(pm.frames[fid].parentJoint))
        with_links = {int(f.parentJoint) for f in pm.frames
                      if f.type == body and f.name != "universe"}
        self.links = [i for i, f in enumerate(pm.frames)  # every URDF link, in file order
                      if f.type == body and f.name != "universe"]
        self.ee = int(model.frame_id)
        ee_joint = int(pm.frames[self.ee].parentJoint)
        self.segments = []  # (joint, ("joint" | "frame", index))
        for j in sorted(with_links - drawn):
            for c in range(1, pm.njoints):
                if int(pm.parents[c]) == j:
                    self.segments.append((j, ("joint", c)))
            if ee_joint == j:
                self.segments.append((j, ("frame", self.ee)))
        self._drawn_frames = sorted({fid for fid, _ in self.items} | {self.ee} | {
            k for _, (kind, k) in self.segments if kind == "frame"})
        self.planar = np.asarray(model.end_effector(np.array(pin.neutral(pm)))).shape == (3,)
        self.embedding = plane_embedding(model) if self.planar else None
        # the drawing's scale: the arm's reach at the neutral configuration
        pin.forwardKinematics(pm, self.data, pin.neutral(pm))
        pin.updateFramePlacements(pm, self.data)
        first = 2 if getattr(model, "free_floating", False) else 1
        o = np.array(self.data.oMi[min(first, pm.njoints - 1)].translation)
        pts = [np.array(self.data.oMi[i].translation) for i in range(1, pm.njoints)]
        pts.append(np.array(self.data.oMf[self.ee].translation))
        self.reach = max(1e-3, max(float(np.linalg.norm(p - o)) for p in pts))
        self.r = RADIUS_SHARE * self.reach

    # ------------------------------------------------------------------ per configuration
    def body_shapes(self, q) -> list:
        from space_docking.sim.scene import COLORS, Shape
        pin, pm, d = self._pin, self.pm, self.data
        pin.forwardKinematics(pm, d, np.asarray(q, dtype=float))
        for fid in self._drawn_frames:  # only the frames drawn (30 drawings a second)
            pin.updateFramePlacement(pm, d, fid)
        out = []
        for i, (fid, g) in enumerate(self.items):
            M = d.oMf[fid]
            Rf = np.array(M.rotation)
            R = Rf @ g.origin[:3, :3]
            p = Rf @ g.origin[:3, 3] + np.array(M.translation)
            if g.kind == "box":
                scale = tuple(float(x) for x in g.size)
            elif g.kind == "cylinder":
                scale = (2.0 * g.size[0], 2.0 * g.size[0], float(g.size[1]))
            else:
                scale = (2.0 * g.size[0],) * 3
            out.append(Shape(g.kind, "links", i, tuple(p.tolist()), _quat(R), scale,
                             COLORS["link"]))
        oMi, oMf = d.oMi, d.oMf
        for i, (j, (kind, k)) in enumerate(self.segments):
            a = tuple(oMi[j].translation.tolist())
            b = tuple((oMi[k] if kind == "joint" else oMf[k]).translation.tolist())
            if math.dist(a, b) < 1e-9:
                continue
            out.append(Shape("line_strip", "link_lines", i, (0.0, 0.0, 0.0),
                             scale=(self.r, 0.0, 0.0), color=COLORS["link"], points=(a, b)))
        M = d.oMf[self.ee]
        p, R = np.array(M.translation), np.array(M.rotation)
        out.append(Shape("sphere", "hand", 0, tuple(p.tolist()), scale=(5 * self.r,) * 3,
                         color=COLORS["hand"]))
        out.append(Shape("arrow", "hand", 1, tuple(p.tolist()), _quat(R),
                         (ARROW_SHARE * self.reach, self.r, 2 * self.r), COLORS["hand"]))
        return out

    def link_frames(self, q) -> list[tuple[str, tuple[float, ...], tuple[float, ...]]]:
        """``(link, position, quaternion x y z w)`` in world of every URDF link at ``q``
        (Pinocchio's BODY frames, the links fixed to a joint included): what /tf carries
        so that a viewer's robot model of ``robot_description`` moves with the plant."""
        pin, pm, d = self._pin, self.pm, self.data
        pin.forwardKinematics(pm, d, np.asarray(q, dtype=float))
        pin.updateFramePlacements(pm, d)
        out = []
        for fid in self.links:
            M = d.oMf[fid]
            out.append((pm.frames[fid].name, tuple(np.array(M.translation).tolist()),
                        _quat(np.array(M.rotation))))
        return out

    def hand_position(self, q) -> np.ndarray:
        pin, pm, d = self._pin, self.pm, self.data
        pin.forwardKinematics(pm, d, np.asarray(q, dtype=float))
        return np.array(pin.updateFramePlacement(pm, d, self.ee).translation)

    # ------------------------------------------------------------------ static
    def to_world(self, p) -> np.ndarray | None:
        """Task points ``(..., 2 or 3)`` in the world: 3-D as they are, plane points by the
        embedding (None when there is none)."""
        p = np.asarray(p, dtype=float)
        if not self.planar:
            return p[..., :3]
        if self.embedding is None:
            return None
        o, A = self.embedding
        return o + p[..., :2] @ A.T

    def static_shapes(self, wall=None, target: Sequence[float] | None = None,
                      path=None) -> list:
        from space_docking.sim.scene import COLORS, Shape
        out = []
        r = self.r
        if wall is not None and np.asarray(wall.point).shape == (3,):
            n = np.asarray(wall.normal, dtype=float)
            th = WALL_THICKNESS_SHARE * self.reach
            span = WALL_SPAN_SHARE * self.reach
            centre = np.asarray(wall.point, dtype=float) - 0.5 * th * n
            out.append(Shape("box", "wall", 0, tuple(centre.tolist()),
                             _quat(_perpendicular_frame(n)), (th, span, span), COLORS["wall"],
                             static=True))
        if target is not None and len(target) >= 2:
            p = self.to_world(np.asarray(target, dtype=float)[:2 if self.planar else 3])
            if p is not None:
                out.append(Shape("sphere", "target", 0, tuple(p.tolist()), scale=(4 * r,) * 3,
                                 color=COLORS["target"], static=True))
                if not self.planar and len(target) == 7:
                    R = se3.quat_xyzw_to_matrix(*target[3:7])
                    out.append(Shape("arrow", "target", 1, tuple(p.tolist()), _quat(R),
                                     (ARROW_SHARE * self.reach, r, 2 * r),
                                     COLORS["target"], static=True))
        if path is not None and len(path) >= 2:
            pts = self.to_world(np.asarray(path, dtype=float))
            if pts is not None:
                out.append(Shape("line_strip", "desired_path", 0, (0.0, 0.0, 0.0),
                                 scale=(0.5 * r, 0.0, 0.0), color=COLORS["path"],
                                 points=tuple(tuple(x) for x in pts.tolist()), static=True))
        return out

    def straight_path(self, q0, target: Sequence[float]) -> np.ndarray:
        """The docking's desired path: the hand's start to the target (task coordinates)."""
        if self.planar:
            p0 = np.asarray(self.model.end_effector(np.asarray(q0, dtype=float)))[:2]
            p1 = np.asarray(target[:2], dtype=float)
        else:
            p0 = self.hand_position(q0)
            p1 = np.asarray(target[:3], dtype=float)
        return np.array([p0, p1])


_DRAWINGS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def drawing_of(model) -> UrdfDrawing:
    """The model's :class:`UrdfDrawing` (built on first use, kept while the model lives)."""
    d = _DRAWINGS.get(model)
    if d is None:
        d = _DRAWINGS[model] = UrdfDrawing(model)
    return d


__all__ = ["UrdfDrawing", "drawing_of", "is_urdf_model", "plane_embedding"]
