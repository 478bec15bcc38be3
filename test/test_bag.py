"""bag_recorder over DDS: in process, and as a process stopped by SIGTERM or killed by SIGKILL.

A talker node publishes sensor_msgs/JointState (names and float64 arrays),
geometry_msgs/PoseStamped (transient local) and rosgraph_msgs/Clock, message
``i`` of each carrying ``i`` in its values, so every message read back can be
checked against what was published. Bags are opened with ``rosbags`` (an
independent reader), the MCAP schema with the ``mcap`` library.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")
rosbags_rosbag2 = pytest.importorskip("rosbags.rosbag2")
rosbags_typesys = pytest.importorskip("rosbags.typesys")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Bool  # noqa: E402

from space_docking.bag import read_bag, repair  # noqa: E402
from space_docking.bag.msgdefs import share_dirs  # noqa: E402
from space_docking.errors import ConfigError  # noqa: E402
from space_docking.nodes.bag_recorder import BagRecorder  # noqa: E402

TYPESTORE = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
REPO = Path(__file__).resolve().parents[1]
NS = "/space_robot"
TOPICS = ["joint_states", "end_effector/pose", "/clock"]  # as a user gives them (relative)
JOINT, POSE, CLOCK = f"{NS}/joint_states", f"{NS}/end_effector/pose", "/clock"
TYPES = {JOINT: "sensor_msgs/msg/JointState", POSE: "geometry_msgs/msg/PoseStamped",
         CLOCK: "rosgraph_msgs/msg/Clock"}
JOINT_NAMES = ["base_x", "base_y", "base_yaw", "joint1", "joint2"]
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


# ----------------------------------------------------------- what is published

def _stamp(i):
    return divmod(i * 10_000_000, 1_000_000_000)  # (sec, nanosec) of t = i * 10 ms


def _joint_values(i):
    """(position, velocity, effort) of message i: distinct, exactly representable doubles."""
    return ([i + 0.25 * k for k in range(5)], [-i - 0.5 * k for k in range(5)],
            [0.125 * i * k for k in range(2)])


def joint_state(i):
    msg = JointState(name=JOINT_NAMES)
    msg.header.stamp.sec, msg.header.stamp.nanosec = _stamp(i)
    msg.position, msg.velocity, msg.effort = _joint_values(i)
    return msg


def pose(i):
    msg = PoseStamped()
    msg.header.stamp.sec, msg.header.stamp.nanosec = _stamp(i)
    msg.header.frame_id = "world"
    msg.pose.position.x, msg.pose.position.y = 0.5 * i, -0.25 * i
    msg.pose.orientation.w = 1.0
    return msg


def clock(i):
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = _stamp(i)
    return msg


class Talker(Node):
    """Publishes message i of each topic on :meth:`publish`."""

    def __init__(self, context):
        super().__init__("talker", namespace=NS, context=context)
        self.pubs = {
            JOINT: (self.create_publisher(JointState, "joint_states", RELIABLE), joint_state),
            POSE: (self.create_publisher(PoseStamped, "end_effector/pose", LATCHED), pose),
            CLOCK: (self.create_publisher(Clock, "/clock", RELIABLE), clock)}
        self.sent = {topic: 0 for topic in self.pubs}
        self.times = {topic: [] for topic in self.pubs}  # (before, after) each publish [ns]

    def publish(self, topic):
        pub, make = self.pubs[topic]
        msg = make(self.sent[topic])
        before = time.time_ns()
        pub.publish(msg)
        self.times[topic].append((before, time.time_ns()))
        self.sent[topic] += 1


class ReadyWatcher(Node):
    """Listens to the recorder's ``~/ready`` (transient local: a late subscriber still hears it)."""

    def __init__(self, context):
        super().__init__("ready_watcher", context=context)
        self.ready = False
        self.create_subscription(Bool, f"{NS}/bag_recorder/ready", self._on_ready,
                                 QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                            durability=DurabilityPolicy.TRANSIENT_LOCAL))

    def _on_ready(self, msg):
        self.ready = self.ready or msg.data


def spin_until(executor, condition, timeout):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.01)
    return True


# ---------------------------------------------------------------- checks

def rosbags_messages(folder):
    """({topic: [deserialized, ...]}, {topic: type}) through rosbags."""
    out, types = {}, {}
    with rosbags_rosbag2.Reader(folder) as reader:
        for conn in reader.connections:
            types[conn.topic] = conn.msgtype
            out.setdefault(conn.topic, [])
        for conn, _t, raw in reader.messages():
            out[conn.topic].append(TYPESTORE.deserialize_cdr(raw, conn.msgtype))
    return out, types


def check_published_values(msgs):
    """Message k of each topic (rosbags objects) carries k: the bag holds 0, 1, 2, ... in order."""
    for i, m in enumerate(msgs.get(JOINT, [])):
        position, velocity, effort = _joint_values(i)
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == _stamp(i)
        assert m.name == JOINT_NAMES
        assert (list(m.position), list(m.velocity), list(m.effort)) == (position, velocity, effort)
    for i, m in enumerate(msgs.get(POSE, [])):
        assert (m.header.frame_id, m.pose.position.x, m.pose.position.y) == ("world", 0.5 * i,
                                                                              -0.25 * i)
    for i, m in enumerate(msgs.get(CLOCK, [])):
        assert (m.clock.sec, m.clock.nanosec) == _stamp(i)


def msg_file(type_name, ext=".msg"):
    pkg, _, name = type_name.split("/")
    return next(d / pkg / "msg" / (name + ext) for d in share_dirs()
                if (d / pkg / "msg" / (name + ext)).is_file())


def recorder_process(env, output, *extra, topics=TOPICS):
    env = dict(env, PYTHONPATH=os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")])))
    cmd = [sys.executable, "-m", "space_docking.nodes.bag_recorder", "--ros-args",
           "-r", f"__ns:={NS}", "-p", f"output:={output}",
           "-p", f"topics:=[{', '.join(topics)}]", *extra]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


@pytest.fixture
def talker_executor(ros_context):
    talker, watcher = Talker(ros_context), ReadyWatcher(ros_context)
    executor = EventsExecutor(context=ros_context)
    executor.add_node(talker)
    executor.add_node(watcher)
    yield talker, watcher, executor
    executor.shutdown()
    talker.destroy_node()
    watcher.destroy_node()


# ----------------------------------------------------------------- tests

def test_recorder_in_process_records_every_message(tmp_path, ros_context, talker_executor):
    n = 400  # of each topic
    talker, watcher, executor = talker_executor
    for _ in range(5):  # before the recorder exists: it gets them as a late joiner
        talker.publish(POSE)
    output = tmp_path / "run"
    run = {"scenario": "in_process", "seed": "3"}
    recorder = BagRecorder(context=ros_context, namespace=NS, parameter_overrides=[
        Parameter("output", value=str(output)), Parameter("topics", value=TOPICS),
        Parameter("metadata", value=json.dumps(run)), Parameter("chunk_size", value=16384)])
    executor.add_node(recorder)
    assert spin_until(executor, lambda: watcher.ready, 10.0), "recorder never ready"
    for _ in range(n):
        for topic in (JOINT, CLOCK):
            talker.publish(topic)
        if talker.sent[POSE] < n:
            talker.publish(POSE)
        executor.spin_once(timeout_sec=0)
    assert spin_until(executor, lambda: all(c == n for c in recorder.counts.values()), 10.0), \
        recorder.counts
    recorder.close()
    executor.remove_node(recorder)
    recorder.destroy_node()

    msgs, types = rosbags_messages(output)
    assert types == TYPES
    assert {t: len(m) for t, m in msgs.items()} == {JOINT: n, POSE: n, CLOCK: n}
    check_published_values(msgs)

    meta = yaml.safe_load((output / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert (meta["version"], meta["storage_identifier"], meta["ros_distro"]) == (9, "mcap", "jazzy")
    assert (meta["compression_format"], meta["compression_mode"]) == ("", "")
    assert meta["message_count"] == 3 * n and meta["relative_file_paths"] == ["run_0.mcap"]
    assert meta["files"][0]["path"] == "run_0.mcap" and meta["files"][0]["message_count"] == 3 * n
    assert meta["duration"] == meta["files"][0]["duration"]
    for entry in meta["topics_with_message_count"]:
        topic = entry["topic_metadata"]
        assert entry["message_count"] == n and topic["serialization_format"] == "cdr"
        # The hash the publisher announced equals the one of the type's .json description.
        described = json.loads(msg_file(topic["type"], ".json").read_text())["type_hashes"][0]
        assert topic["type_description_hash"] == described["hash_string"]
        [qos] = topic["offered_qos_profiles"]  # one publisher
        assert qos["reliability"] == "reliable"
        assert qos["durability"] == ("transient_local" if topic["name"] == POSE else "volatile")

    with open(output / "run_0.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schema = next(s for s in summary.schemas.values() if s.name == TYPES[JOINT])
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    text = schema.data.decode()
    assert schema.encoding == "ros2msg"
    assert text.startswith(msg_file(TYPES[JOINT]).read_text())
    assert "\n" + "=" * 80 + "\n" in text
    assert "\nMSG: std_msgs/Header\n" in text and "\nMSG: builtin_interfaces/Time\n" in text
    assert len(summary.chunk_indexes) > 1
    assert records["space_docking"] == run
    check_message_times(output / "run_0.mcap", talker.times)

    bag = read_bag(output)  # the API the analysis code uses
    assert {name: (t.type, t.message_count) for name, t in bag.topics.items()} == {
        topic: (TYPES[topic], n) for topic in TYPES}
    assert bag.metadata == run and not bag.truncated and not bag.recovered
    joints = bag.messages(JOINT)
    assert list(joints[7][1].position) == _joint_values(7)[0]
    assert all(t1 <= t2 for (t1, _), (t2, _) in zip(joints, joints[1:]))


def check_message_times(mcap_path, sent_times):
    """Each message's publish time is when it was published (its DDS source time, within the
    talker's call to publish), its log time when it was received (not before it was
    published; the recorder takes messages in batches, so the time it wrote one is not it),
    and log times never go back in the file."""
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        seen = {topic: 0 for topic in sent_times}
        last_log = 0
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time >= last_log, (channel.topic, message.log_time, last_log)
            last_log = message.log_time
            before, after = sent_times[channel.topic][seen[channel.topic]]
            seen[channel.topic] += 1
            assert before <= message.publish_time <= after, (channel.topic, seen)
            assert message.publish_time <= message.log_time
    assert seen == {topic: len(t) for topic, t in sent_times.items()}


def test_recorder_refuses_bad_metadata(tmp_path, ros_context):
    with pytest.raises(ConfigError, match="parameter 'metadata'"):
        BagRecorder(context=ros_context, parameter_overrides=[
            Parameter("output", value=str(tmp_path / "x")), Parameter("topics", value=TOPICS),
            Parameter("metadata", value='{"seed": 3}')])
    assert not (tmp_path / "x").exists()


def test_recorder_process_refuses_a_folder_in_use(tmp_path, ros_env):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "metadata.yaml").write_text("x")
    proc = recorder_process(ros_env, tmp_path / "old")
    _out, err = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert err.strip().splitlines() == [
        f"bag_recorder: error: parameter 'output': {tmp_path / 'old'} exists and is not empty; "
        "choose a new folder"]


def test_recorder_process_stopped_by_sigterm_writes_a_complete_bag(tmp_path, ros_env,
                                                                   talker_executor):
    n = 300
    talker, watcher, executor = talker_executor
    output = tmp_path / "sigterm"
    proc = recorder_process(ros_env, output, "-p", "metadata:='{\"scenario\": \"sigterm\"}'")
    try:
        assert spin_until(executor, lambda: watcher.ready, 30.0), "recorder never ready"
        for _ in range(n):  # a burst, then SIGTERM at once: the recorder must drain it
            for topic in (JOINT, POSE, CLOCK):
                talker.publish(topic)
            executor.spin_once(timeout_sec=0)
        proc.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + 20.0
        while proc.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)  # keep the publishers serving
        _out, err = proc.communicate(timeout=5)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert f"{JOINT}: {n}" in err  # counts logged at exit

    msgs, types = rosbags_messages(output)
    assert types == TYPES
    assert {t: len(m) for t, m in msgs.items()} == {JOINT: n, POSE: n, CLOCK: n}
    check_published_values(msgs)
    assert read_bag(output).metadata == {"scenario": "sigterm"}


def test_recorder_process_killed_loses_at_most_a_second(tmp_path, ros_env, talker_executor):
    rate, duration = 400.0, 3.0  # [Hz] JointState and Clock, [s]
    talker, watcher, executor = talker_executor
    output = tmp_path / "sigkill"
    # Chunks of 1 MiB would hold ~9 s of these two streams: only the flush every
    # second (flush_period) bounds what a SIGKILL loses.
    proc = recorder_process(ros_env, output, "-p", "flush_period:=1.0",
                            "-p", "chunk_size:=1048576", topics=["joint_states", "/clock"])
    mcap_file = output / "sigkill_0.mcap"

    def publish_until(done, timeout=10.0):
        start, first = time.monotonic(), talker.sent[JOINT]
        while not done():
            assert time.monotonic() - start < timeout, "publishing never ended"
            if time.monotonic() - start >= (talker.sent[JOINT] - first) / rate:
                talker.publish(JOINT)
                talker.publish(CLOCK)
            executor.spin_once(timeout_sec=0.0005)

    try:
        assert spin_until(executor, lambda: watcher.ready, 30.0), "recorder never ready"
        publish_until(lambda: talker.sent[JOINT] >= rate * duration)
        # Kill it just before its next flush (near the worst case): wait for the
        # file to grow (a flush), then publish 0.9 s more.
        size = mcap_file.stat().st_size
        publish_until(lambda: mcap_file.stat().st_size > size)
        flushed = time.monotonic()
        publish_until(lambda: time.monotonic() - flushed >= 0.9)
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    sent = talker.sent[JOINT]

    assert not (output / "metadata.yaml").exists()
    with pytest.raises(FileNotFoundError, match="metadata"):
        rosbags_messages(output)
    cut = read_bag(output)  # readable as a stream
    assert cut.truncated and not cut.recovered

    report = repair(output)
    assert report.repaired and (output / "sigkill_0.mcap.damaged").is_file()
    msgs, types = rosbags_messages(output)
    assert types == {JOINT: TYPES[JOINT], CLOCK: TYPES[CLOCK]}
    kept = len(msgs[JOINT])
    assert report.topics == {JOINT: kept, CLOCK: len(msgs[CLOCK])}
    assert kept == cut.topics[JOINT].message_count
    check_published_values(msgs)  # the first `kept` messages, all of them, in order
    lost_s = (sent - kept) / rate
    print(f"SIGKILL after {sent} JointState: kept {kept}, lost {sent - kept} ({lost_s:.2f} s)")
    assert 0 < kept and lost_s <= 1.3  # flush_period, and what was in flight
    assert read_bag(output).recovered
