"""Bag format without DDS: BagWriter -> files -> rosbags / mcap / read_bag, and repair().

Every bag written here is opened with independent readers: ``rosbags`` (what
DESIGN.md names as the reference for bags) and the ``mcap`` library's indexed
reader. Messages are serialized with rclpy (no Context needed) from types whose
rclpy serialization rosbags accepts (String, PoseStamped).
"""
import os

import pytest
import yaml

rclpy_serialization = pytest.importorskip("rclpy.serialization")
rosbags_rosbag2 = pytest.importorskip("rosbags.rosbag2")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from space_docking.bag import BagWriter, read_bag, repair, scan_mcap  # noqa: E402
from space_docking.bag.metadata import dump_qos_profiles  # noqa: E402

TYPESTORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
T0 = 1_700_000_000_000_000_000  # [ns] log time of the first message
DT = 10_000_000  # [ns] 100 Hz

# What rosbag2 writes for a keep_last(7), reliable, volatile publisher, as
# `mcap list channels` prints the channel metadata of a bag recorded by `ros2 bag
# record` (yaml-cpp Dump, no trailing newline).
ROSBAG2_QOS_TEXT = (
    "- history: keep_last\n  depth: 7\n  reliability: reliable\n  durability: volatile\n"
    "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  liveliness: automatic\n"
    "  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  avoid_ros_namespace_conventions: false")
INF = {"sec": 9223372036, "nsec": 854775807}
QOS = {"history": "keep_last", "depth": 7, "reliability": "reliable", "durability": "volatile",
       "deadline": INF, "lifespan": INF, "liveliness": "automatic",
       "liveliness_lease_duration": INF, "avoid_ros_namespace_conventions": False}


def _pose(i):
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.frame_id = i, "world"
    msg.pose.position.x, msg.pose.orientation.w = 0.5 * i, 1.0
    return rclpy_serialization.serialize_message(msg)


def _string(i):
    return rclpy_serialization.serialize_message(String(data=f"message {i}"))


def _write(folder, n_pose, n_string, *, chunk_size=4096, close=True):
    """A bag of ``n_pose`` PoseStamped on /pose and ``n_string`` String on /chatter."""
    writer = BagWriter(folder, chunk_size=chunk_size, metadata={"scenario": "unit", "seed": "7"})
    writer.add_topic("/pose", "geometry_msgs/msg/PoseStamped", [QOS])
    writer.add_topic("/chatter", "std_msgs/msg/String", [QOS, QOS])
    for i in range(max(n_pose, n_string)):
        if i < n_pose:
            writer.write("/pose", _pose(i), T0 + i * DT)
        if i < n_string:
            writer.write("/chatter", _string(i), T0 + i * DT + 1)
    if close:
        writer.close()
    return writer


def _rosbags_read(folder):
    """{topic: [(t_ns, deserialized)]} and {topic: type} through rosbags."""
    out, types = {}, {}
    with rosbags_rosbag2.Reader(folder) as reader:
        for conn in reader.connections:
            types[conn.topic] = conn.msgtype
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, TYPESTORE.deserialize_cdr(raw, conn.msgtype)))
    return out, types


def test_qos_text_is_what_rosbag2_writes():
    assert dump_qos_profiles([QOS]) == ROSBAG2_QOS_TEXT
    assert dump_qos_profiles([]) == "[]"


def test_written_bag_reads_back_in_rosbags_mcap_and_read_bag(tmp_path):
    folder = tmp_path / "run"
    _write(folder, 300, 120)
    assert sorted(p.name for p in folder.iterdir()) == ["metadata.yaml", "run_0.mcap"]

    msgs, types = _rosbags_read(folder)
    assert types == {"/pose": "geometry_msgs/msg/PoseStamped", "/chatter": "std_msgs/msg/String"}
    assert [m.pose.position.x for _, m in msgs["/pose"]] == [0.5 * i for i in range(300)]
    assert [m.data for _, m in msgs["/chatter"]] == [f"message {i}" for i in range(120)]
    assert [t for t, _ in msgs["/pose"]] == [T0 + i * DT for i in range(300)]

    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["message_count"] == 420
    assert meta["starting_time"]["nanoseconds_since_epoch"] == T0
    assert meta["duration"]["nanoseconds"] == 299 * DT  # last /pose at T0 + 299 DT
    assert meta["files"] == [{"path": "run_0.mcap", "message_count": 420,
                              "starting_time": {"nanoseconds_since_epoch": T0},
                              "duration": {"nanoseconds": 299 * DT}}]
    chatter = meta["topics_with_message_count"][1]
    assert chatter["message_count"] == 120
    assert chatter["topic_metadata"]["offered_qos_profiles"] == [QOS, QOS]
    assert chatter["topic_metadata"]["type_description_hash"].startswith("RIHS01_")

    with open(folder / "run_0.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        assert summary.statistics.message_count == 420
        assert len(summary.chunk_indexes) > 5  # 4 KiB chunks
        channel = next(c for c in summary.channels.values() if c.topic == "/chatter")
        assert channel.metadata["offered_qos_profiles"] == dump_qos_profiles([QOS, QOS])
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    assert records["space_docking"] == {"scenario": "unit", "seed": "7"}
    assert "version: 9" in records["rosbag2"]["serialized_metadata"]

    bag = read_bag(folder)
    assert not bag.truncated and not bag.recovered
    assert bag.metadata == {"scenario": "unit", "seed": "7"}
    assert bag.summary().splitlines()[:2] == [
        f"bag {folder}: 420 messages, over 2.990 s (receive time), file complete",
        "  /chatter       120  std_msgs/msg/String"]
    assert {t.name: (t.type, t.message_count) for t in bag.topics.values()} == {
        "/pose": ("geometry_msgs/msg/PoseStamped", 300), "/chatter": ("std_msgs/msg/String", 120)}
    assert [m.header.stamp.sec for _, m in bag.messages("/pose")] == list(range(300))
    with pytest.raises(KeyError, match="/nope not in bag"):
        bag.messages("/nope")


def test_writer_refuses_a_folder_that_is_not_empty(tmp_path):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "keep.txt").write_text("x")
    with pytest.raises(FileExistsError, match="not an empty folder"):
        BagWriter(tmp_path / "old")


def test_killed_writer_loses_only_what_followed_the_last_sync(tmp_path):
    folder = tmp_path / "killed"
    writer = _write(folder, 200, 100, chunk_size=1 << 20, close=False)
    writer.sync()  # 300 messages on disk
    for i in range(200, 250):
        writer.write("/pose", _pose(i), T0 + i * DT)  # in the chunk in memory only
    writer.abort()  # what SIGKILL leaves: no summary, no footer, no metadata.yaml
    assert not (folder / "metadata.yaml").exists()
    with pytest.raises(FileNotFoundError, match="metadata"):
        _rosbags_read(folder)

    scan = scan_mcap(folder / "killed_0.mcap")
    assert not scan.complete and len(scan.messages) == 300
    bag = read_bag(folder)
    assert bag.truncated and bag.message_count == 300

    report = repair(folder)
    assert report.repaired and report.message_count == 300
    assert report.topics == {"/pose": 200, "/chatter": 100}
    assert (report.start_ns, report.end_ns) == (T0, T0 + 199 * DT)
    assert (folder / "killed_0.mcap.damaged").is_file()
    msgs, _ = _rosbags_read(folder)
    assert [m.pose.position.x for _, m in msgs["/pose"]] == [0.5 * i for i in range(200)]
    assert len(msgs["/chatter"]) == 100

    bag = read_bag(folder)
    assert bag.recovered and not bag.truncated
    assert bag.metadata == {"scenario": "unit", "seed": "7"}
    assert bag.metadata_records["space_docking.repair"]["messages"] == "300"
    assert bag.custom_data["space_docking.recovered"] == "true"
    assert "recovered 300 messages" in str(report)
    # A second repair finds nothing to do.
    again = repair(folder)
    assert not again.repaired and not again.metadata_written


def test_repair_keeps_every_complete_chunk_of_a_cut_file(tmp_path):
    folder = tmp_path / "cut"
    _write(folder, 600, 0, chunk_size=2048)
    path = folder / "cut_0.mcap"
    with open(path, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    # Cut in the middle of the 6th chunk: the first 5 chunks are whole.
    cut = chunks[5].chunk_start_offset + chunks[5].chunk_length // 2
    with open(path, "r+b") as f:
        f.truncate(cut)
    os.remove(folder / "metadata.yaml")
    last_whole = chunks[4].message_end_time

    report = repair(folder)
    expected = (last_whole - T0) // DT + 1  # messages are 1 per DT from T0
    assert report.message_count == expected and report.end_ns == last_whole
    msgs, _ = _rosbags_read(folder)
    assert [m.header.stamp.sec for _, m in msgs["/pose"]] == list(range(expected))


def test_repair_rebuilds_a_missing_metadata_yaml(tmp_path):
    folder = tmp_path / "nometa"
    _write(folder, 50, 50)
    os.remove(folder / "metadata.yaml")
    report = repair(folder)
    assert report.metadata_written and not report.repaired
    msgs, types = _rosbags_read(folder)
    assert {t: len(v) for t, v in msgs.items()} == {"/pose": 50, "/chatter": 50}


def test_read_bag_reads_a_bag_written_by_rosbags(tmp_path):
    """An independent writer (rosbags: version 9, MCAP storage); read_bag gives its values."""
    folder = tmp_path / "foreign"
    ts = TYPESTORE.types
    pose_type, header, stamp = (ts["geometry_msgs/msg/PoseStamped"], ts["std_msgs/msg/Header"],
                                ts["builtin_interfaces/msg/Time"])
    pose, point, quat = (ts["geometry_msgs/msg/Pose"], ts["geometry_msgs/msg/Point"],
                         ts["geometry_msgs/msg/Quaternion"])
    with rosbags_rosbag2.Writer(folder, version=9,
                                storage_plugin=rosbags_rosbag2.StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/pose", "geometry_msgs/msg/PoseStamped", typestore=TYPESTORE)
        for i in range(20):
            msg = pose_type(header(stamp(i, 0), "map"),
                            pose(point(0.5 * i, 0.0, 0.0), quat(0.0, 0.0, 0.0, 1.0)))
            writer.write(conn, T0 + i * DT, TYPESTORE.serialize_cdr(msg, conn.msgtype))
    bag = read_bag(folder)
    assert bag.topics["/pose"].type == "geometry_msgs/msg/PoseStamped"
    got = bag.messages("/pose")
    assert [t for t, _ in got] == [T0 + i * DT for i in range(20)]
    assert [(m.header.frame_id, m.pose.position.x) for _, m in got] == [
        ("map", 0.5 * i) for i in range(20)]
