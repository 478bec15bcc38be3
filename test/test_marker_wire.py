"""The hand-written MarkerArray encoder against rclpy's serialization of the same markers
(``marker_of``): the same length, the same bytes but for padding (rclpy leaves its
padding bytes unset, ours are zero), and the same message when rclpy reads both back."""
import random

import pytest
from rclpy.serialization import deserialize_message, serialize_message
from visualization_msgs.msg import MarkerArray

from space_docking.nodes.marker_wire import MarkerArrayWire
from space_docking.nodes.markers import FRAME, KINDS, marker_of
from space_docking.scenario import load_scenario
from space_docking.sim.config import plant_config
from space_docking.sim.scene import Shape, scene, straight_path


def _random_shape(rng, i, static=False):
    n_points = rng.choice([0, 0, 1, 2, 5])
    return Shape(rng.choice(sorted(KINDS)),
                 "".join(rng.choice("abz_é") for _ in range(rng.randrange(0, 9))),
                 rng.randrange(-2**31, 2**31),
                 tuple(rng.uniform(-1e3, 1e3) for _ in range(3)),
                 tuple(rng.uniform(-1, 1) for _ in range(4)),
                 tuple(rng.uniform(0, 5) for _ in range(3)),
                 tuple(rng.uniform(0, 1) for _ in range(4)),
                 tuple(tuple(rng.uniform(-9, 9) for _ in range(3)) for _ in range(n_points)),
                 static)


def _agrees(wire, sec, nanosec, shapes):
    ref = serialize_message(MarkerArray(markers=[marker_of(s, sec, nanosec) for s in shapes]))
    got = wire.encode(sec, nanosec, shapes)
    assert len(got) == len(ref)
    differ = [i for i, (a, b) in enumerate(zip(ref, got)) if a != b]
    assert all(got[i] == 0 for i in differ), f"bytes {differ[:8]} differ and are not padding"
    assert deserialize_message(got, MarkerArray) == deserialize_message(ref, MarkerArray)


def test_random_marker_arrays_serialize_as_rclpy_does():
    """Names of every length (every alignment of what follows), 0-5 points, ids of both
    signs, arrays of 0-12 markers; one encoder for all (its caches keyed right)."""
    rng = random.Random(3)
    wire = MarkerArrayWire(FRAME, KINDS)
    for _ in range(150):
        shapes = [_random_shape(rng, i) for i in range(rng.randrange(0, 13))]
        _agrees(wire, rng.randrange(-2**31, 2**31), rng.randrange(0, 10**9), shapes)


@pytest.mark.parametrize("name", ["space_robot_control1", "space_robot3d_control2",
                                  "truss_control1", "elbow_sine", "mta6_alpha_sweep"])
def test_the_plants_scenes_serialize_as_rclpy_does(name):
    pc = plant_config(load_scenario(name).node_params("plant_simulator"))
    target = list(pc.values.get("markers.target", ())) or None
    path = straight_path(pc.model, pc.q0, target) if target else None
    shapes = scene(pc.model, pc.q0, pc.wall, target, path)
    assert shapes
    wire = MarkerArrayWire(FRAME, KINDS)
    for sec in (0, 7):  # the second time from the caches
        _agrees(wire, sec, 250_000_000, shapes)


def test_static_shapes_points_packed_once_and_again_when_they_change():
    """A static shape's points are packed once (the encoder keeps them) at every alignment
    the shapes before it give, and packed again when the shape comes with new points (a
    desired path that arrives during the run)."""
    rng = random.Random(11)
    wire = MarkerArrayWire(FRAME, KINDS)
    path = Shape("line_strip", "path", 0, (0.0, 0.0, 0.0), points=tuple(
        tuple(rng.uniform(-9, 9) for _ in range(3)) for _ in range(40)), static=True)
    for _ in range(30):  # the same static shape after 0-4 random (moving) ones
        shapes = [_random_shape(rng, i) for i in range(rng.randrange(0, 5))] + [path]
        _agrees(wire, rng.randrange(0, 2**31), rng.randrange(0, 10**9), shapes)
    moved = Shape("line_strip", "path", 0, (0.0, 0.0, 0.0), points=tuple(
        (x + 1.0, y, z) for x, y, z in path.points), static=True)
    _agrees(wire, 1, 2, [moved])
    assert wire.encode(1, 2, [moved]) != wire.encode(1, 2, [path])
    _agrees(wire, 1, 2, [_random_shape(rng, 0, static=True), path])
