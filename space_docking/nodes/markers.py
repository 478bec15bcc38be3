"""The plant seen in Foxglove or RViz: visualization_msgs/MarkerArray on ``~/markers``.

The shapes come from :func:`space_docking.sim.scene.scene` (no ROS there); this module only
turns them into messages, in frame ``world``, stamped with sim time, decimated to at most
``markers.rate`` (30 Hz) of sim time: the first state, every ``ceil(1 / (rate dt))``-th and
the last. The static shapes (wall, target, desired path) go out with every message too,
so a viewer that joins late or seeks in a bag sees them at once.

The desired path: for a docking plant with ``markers.target`` the straight line from the
hand's start to the target; for a plant whose trajectory node publishes ``desired_path``
(nav_msgs/Path, transient local: the elbow's IK trajectory) that path, drawn with at most
``MAX_PATH_POINTS`` (500) of its points (:func:`thin_path`).

A URDF plant (3-D, or the six-joint arm in its elbow plane) is drawn from its URDF's
boxes, cylinders and spheres at Pinocchio's frame placements, lines between joint origins
where the geometry is a mesh or missing (:mod:`space_docking.sim.urdf_scene`), and its
URDF text goes out once on ``robot_description`` (std_msgs/String, reliable, transient
local, depth 1), as robot_state_publisher offers it.

With a wall, ``~/wall_distance`` (sensor_msgs/JointState, name ``signed_distance``,
position [m], negative beyond the wall) goes out with the markers, for plots.

/tf: these wheels have no tf2_msgs, so nothing goes on /tf and the markers are all in
``world`` (what a viewer needs: its fixed frame set to ``world``). Where ``tf2_msgs`` can be
imported (a full ROS install), :class:`PlantMarkers` also publishes /tf at the same rate:
for a URDF plant one transform per URDF link, ``world -> <namespace>/<link>`` (flat: every
link from ``world``), so RViz's RobotModel or Foxglove's URDF layer on
``robot_description`` (TF prefix: the namespace) moves with the plant; for another plant
one per drawn body, ``world -> <namespace>/<ns>_<id>``.
"""
from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray

from space_docking.errors import ConfigError
from space_docking.nodes.marker_wire import MarkerArrayWire
from space_docking.nodes.wire import JointStateWire, WireError, decode_path_positions
from space_docking.sim.scene import (Shape, body_shapes, can_draw, static_shapes, straight_path,
                                     target_lengths)
from space_docking.sim.urdf_scene import drawing_of, is_urdf_model

FRAME = "world"
TOPIC = "~/markers"
WALL_TOPIC = "~/wall_distance"
QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
PATH_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)
DESCRIPTION_TOPIC = "robot_description"
"""std_msgs/String: the URDF text of a URDF plant, once, transient local (in the namespace)."""
DESCRIPTION_QOS = PATH_QOS
KINDS = {"box": Marker.CUBE, "cylinder": Marker.CYLINDER, "sphere": Marker.SPHERE,
         "line_strip": Marker.LINE_STRIP, "arrow": Marker.ARROW}
NS = 1_000_000_000

try:  # a full ROS install; not in these wheels
    from tf2_msgs.msg import TFMessage
except ImportError:  # pragma: no cover - depends on the install
    TFMessage = None


def marker_of(shape: Shape, sec: int, nanosec: int) -> Marker:
    m = Marker()
    m.header.frame_id = FRAME
    m.header.stamp.sec, m.header.stamp.nanosec = sec, nanosec
    m.ns, m.id = shape.ns, shape.id
    m.type = KINDS[shape.kind]
    m.action = Marker.ADD
    p = m.pose.position
    p.x, p.y, p.z = shape.position
    o = m.pose.orientation
    o.x, o.y, o.z, o.w = shape.orientation
    m.scale.x, m.scale.y, m.scale.z = shape.scale
    m.color.r, m.color.g, m.color.b, m.color.a = shape.color
    if shape.points:
        m.points = [Point(x=a, y=b, z=c) for a, b, c in shape.points]
    m.frame_locked = False
    return m


MAX_PATH_POINTS = 500
"""The most points a drawn desired path keeps (:func:`thin_path`)."""


def thin_path(points: np.ndarray, limit: int = MAX_PATH_POINTS) -> np.ndarray:
    """``limit`` points of a longer path, evenly spread over its samples (the first and
    the last among them): what the line strip draws. The six-joint arm's 4 s sweep at
    1 kHz has 4,001; sent whole with every marker message (98 KB, 30 times a second) it
    cost a 1 kHz plant 7 % of its periods; the path itself stays whole on
    ``desired_path``."""
    n = len(points)
    if n <= limit:
        return points
    return points[np.unique(np.round(np.linspace(0.0, n - 1, limit)).astype(int))]


def decimation(rate: float, dt: float) -> int:
    """States between two marker messages: at most ``rate`` per second of sim time."""
    return max(1, math.ceil(1.0 / (rate * dt) - 1e-9))


class PlantMarkers:
    """``~/markers`` of a plant node (``plant.model``, ``plant.cfg``, ``plant.q``)."""

    def __init__(self, plant):
        self.plant = plant
        cfg = plant.cfg
        rate = float(cfg.values.get("markers.rate", 0.0))
        target = list(cfg.values.get("markers.target", ()))
        self.planar = planar = target_lengths(cfg.model, cfg.q0) == (2, 3)
        if target and len(target) not in target_lengths(cfg.model, cfg.q0):
            raise ConfigError(f"parameter 'markers.target' = {target}: expected none, " + (
                "(x, y) or (x, y, yaw) [m, rad]" if planar else
                "(x, y, z) [m] or a pose (x, y, z [m], qx, qy, qz, qw)"))
        self.enabled = rate > 0 and can_draw(cfg.model, cfg.q0, cfg.wall)
        if rate > 0 and not self.enabled:
            plant.get_logger().info("no ~/markers: sim/scene.py cannot draw this plant")
        # a URDF plant: its URDF on robot_description, once (transient local: late joiners)
        self.description = None
        if is_urdf_model(cfg.model):
            self.description = plant.create_publisher(String, DESCRIPTION_TOPIC,
                                                      DESCRIPTION_QOS)
            self.description.publish(String(data=drawing_of(cfg.model).urdf_text))
        self.every = decimation(rate, cfg.dt) if self.enabled else 0
        self.sent = 0
        self._last_k = -1
        self._pending = None  # a marker message in the making: [(sec, ns), q, shapes, bytes]
        self.target = target or None
        self.path = (straight_path(cfg.model, cfg.q0, target) if target else None)
        self._static = static_shapes(cfg.model, cfg.wall, self.target, self.path)
        self.publisher = None
        self.wall_pub = None
        self.tf = None
        if not self.enabled:
            return
        self.publisher = plant.create_publisher(MarkerArray, TOPIC, QOS)
        self._wire = MarkerArrayWire(FRAME, KINDS)  # what marker_of's messages serialize to
        self._wall_wire = JointStateWire(["signed_distance"], FRAME)
        # the hand's signed distance to the wall, for plots (a stamped scalar in the stack's
        # internals convention: JointState, name 'signed_distance', position [m])
        self.wall_pub = (plant.create_publisher(JointState, WALL_TOPIC, QOS)
                         if cfg.wall is not None else None)
        plant.create_subscription(Path, "desired_path", self._on_path, PATH_QOS, raw=True)
        if TFMessage is not None:
            self.tf = plant.create_publisher(TFMessage, "/tf", QOS)
        else:
            plant.get_logger().info("markers in frame 'world' on ~/markers; no /tf (tf2_msgs "
                                    "is not installed)")

    def _on_path(self, data: bytes) -> None:
        """desired_path as bytes (rclpy's Path objects took ~0.2 s for the six-joint arm's
        4,001 poses, a stall when it came in during a 1 kHz run)."""
        try:
            pts = decode_path_positions(data)
        except WireError as err:
            self.plant.get_logger().warning(f"desired_path not drawn: {err}")
            return
        if self.planar:
            pts = pts[:, :2]
        if len(pts) >= 2 and np.isfinite(pts).all():
            self.path = thin_path(pts)
            self._static = static_shapes(self.plant.cfg.model, self.plant.cfg.wall,
                                         self.target, self.path)

    def due(self, k: int, last: bool) -> bool:
        """Whether state ``k`` gets markers (once: a re-published state does not)."""
        if not self.enabled or k == self._last_k:
            return False
        return k % self.every == 0 or last

    def shapes(self, q) -> list[Shape]:
        return body_shapes(self.plant.cfg.model, q) + self._static

    def with_state(self, k: int, t_ns: int, q, last: bool, busy: bool = False) -> None:
        """Called with every state the plant publishes: a marker message for state ``k``
        when it is due, made in three parts, one with each state published (the shapes;
        their CDR bytes and the hand's distance to the wall; the publish), none with a
        ``busy`` state (one whose period has other work already: the plant's aux topics);
        the last state's at once, and a message in progress finished first when the next
        is due. Measured: the whole at once took 0.4-0.75 ms on this 2-vCPU VM (a 3-D
        plant), an overrun at the marker ticks of a 1 kHz run; each part 0.13-0.35 ms, and
        the shapes (0.23-0.41 ms) with the aux topics (0.15-0.2 ms) in one 1 kHz period
        made the six-joint plant's longest periods (1.0-1.2 ms of work). The message is
        stamped with its state's time, so a viewer and the bag see the same messages,
        published a few states later."""
        if self._pending is not None and (last or self.due(k, last)):
            self.flush()
        if self.due(k, last):
            self._last_k = k
            self._pending = [divmod(t_ns, NS), list(q), None, None]
            if last:
                self.flush()
            elif not busy:
                self._advance()  # the shapes now
        elif self._pending is not None and not busy:
            self._advance()

    def flush(self) -> None:
        """Finish the marker message in progress (the run's end, or a new one due)."""
        while self._pending is not None:
            self._advance()

    def _advance(self) -> None:
        """The next part of the marker message in progress: shapes, bytes, publish."""
        (sec, nanosec), q, shapes, data = self._pending
        if shapes is None:
            try:
                self._pending[2] = self.shapes(q)
            except Exception as err:  # noqa: BLE001 - a model scene.py cannot draw: no markers
                self.enabled, self._pending = False, None
                self.plant.get_logger().warning(
                    f"markers off: cannot draw this model ({err!r})")
            return
        if data is None:
            self._pending[3] = self._wire.encode(sec, nanosec, shapes)  # CDR bytes
            if self.wall_pub is not None:
                cfg = self.plant.cfg
                pose = np.asarray(cfg.model.end_effector(np.asarray(q, dtype=float)))
                self.wall_pub.publish(self._wall_wire.encode(
                    sec, nanosec, [float(cfg.wall.signed_distance(pose))]))
            return
        self._pending = None
        self.publisher.publish(data)
        self.sent += 1
        if self.tf is not None:  # pragma: no cover - needs tf2_msgs
            self.tf.publish(TFMessage(transforms=transforms(
                self.tf_frames(q, shapes), sec, nanosec, self.plant.get_namespace())))

    def tf_frames(self, q, shapes: list[Shape]) -> list[tuple[str, tuple, tuple]]:
        """``(child frame, position, quaternion)`` of each /tf transform at ``q``: a URDF
        plant's links (so a robot model of ``robot_description`` moves), another plant's
        drawn bodies (``<ns>_<id>``: it has no URDF)."""
        if is_urdf_model(self.plant.cfg.model):
            return drawing_of(self.plant.cfg.model).link_frames(q)
        return [(f"{s.ns}_{s.id}", s.position, s.orientation) for s in shapes if not s.static]


def transforms(frames, sec: int, nanosec: int, namespace: str = "") -> list:
    """geometry_msgs/TransformStamped ``world -> <namespace>/<child>`` for each
    ``(child, position, quaternion x y z w)`` (the contents of one /tf message)."""
    from geometry_msgs.msg import TransformStamped
    ns = namespace.strip("/")
    out = []
    for child, position, quaternion in frames:
        tf = TransformStamped()
        tf.header.frame_id = FRAME
        tf.header.stamp.sec, tf.header.stamp.nanosec = sec, nanosec
        tf.child_frame_id = f"{ns}/{child}" if ns else child
        tr = tf.transform.translation
        tr.x, tr.y, tr.z = (float(x) for x in position)
        r = tf.transform.rotation
        r.x, r.y, r.z, r.w = (float(x) for x in quaternion)
        out.append(tf)
    return out


__all__ = ["PlantMarkers", "marker_of", "decimation", "thin_path", "FRAME", "TOPIC"]
