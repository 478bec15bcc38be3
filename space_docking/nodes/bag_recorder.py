"""bag_recorder: record a list of topics into a rosbag2 bag (MCAP), losing nothing.

Parameters (``--ros-args -p name:=value``):

- ``output`` (string, required): the bag folder; refused if it exists and is not empty.
- ``topics`` (string array, required): topics to record; relative names resolve in
  the node's namespace. Types and QoS come from the ROS graph as publishers appear.
- ``metadata`` (string, default ``{}``): JSON object of string -> string, written
  as the MCAP metadata record ``space_docking`` (describes the run).
- ``chunk_size`` (int, [bytes], default 65536): MCAP chunk size.
- ``flush_period`` (double, [s], default 1.0): the chunk in progress is written
  and the file fsynced this often (wall time), so a SIGKILL loses at most this.

The plant's final report (``plant_simulator/run_report``, std_msgs/String JSON) says how
the run ended; it goes into metadata.yaml's ``custom_data`` (``space_docking.run_complete``
``'true'``/``'false'``, ``space_docking.run_outcome``, ``space_docking.run_error``,
``space_docking.run_report``), so a bag of a run cut short says so. A plant seen but
silent at the end counts as cut short (outcome ``no report``).

When every topic is subscribed (and matched with its publishers), the node
publishes ``std_msgs/Bool(data=True)`` on ``~/ready`` (transient local, reliable),
so a plant can wait for it before it starts. It also publishes how far it has written:
``~/progress`` (rosgraph_msgs/Clock, reliable) carries the stamp of the latest
``joint_states`` message in the bag, every ``PROGRESS_EVERY`` of them, so a lockstep plant
can stay within a bounded lead of the recorder (``pacing.max_recorder_lead``) instead of
outrunning it into dropped samples. On SIGINT or SIGTERM it takes what is
still pending in its subscriptions, closes the MCAP file, writes metadata.yaml
and exits 0. A bad parameter ends it at start-up with one line and exit code 2.
"""
from __future__ import annotations

import json
import os
import signal
import struct
import sys
import time
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (
    InvalidParameterTypeException, InvalidParameterValueException,
    ParameterUninitializedException)
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock as RosClock
from std_msgs.msg import Bool, String

from space_docking.bag import (
    BagWriter, message_class, offered_qos_from_endpoints, type_hash_from_endpoints)
from space_docking.bag.msgdefs import DefinitionNotFound
from space_docking.errors import ConfigError
from space_docking.nodes.common import take_waiting, unspun_node, unspun_subscription
from space_docking.nodes.diagnostics import StampGaps, recorder_diagnostics

PROGRESS_EVERY = 20  # [joint_states messages] between two ~/progress messages
QUEUE_DEPTH = 1000  # [messages] per subscription, so that a burst waits instead of dropping
DISCOVERY_PERIOD = 0.1  # [s] wall time between looks at the ROS graph
TAKE_PERIOD = 0.01
"""[s] wall time between two takes of everything waiting in the subscriptions. The topics'
subscriptions belong to a second node that no executor spins (``_<name>_take``, hidden
from ``ros2 node list``), so a message that arrives wakes no Python thread: a 1 kHz run's
six topics woke the recorder 6,000 times a second, and on this 2-core VM that cost more
than the writing (docs/performance.md, "The recorder at 1 kHz"). Each message keeps the
time DDS received it as its log time, and its source time as its publish time."""
DRAIN_QUIET = 0.5  # [s] at exit, stop once no message came for this long (a sample lost
# on the way, e.g. a shared-memory queue overflowing in a burst, comes again only after the
# writer's next heartbeat, 0.1 s in the stack's profile, then a NACK: 0.3 s once lost the
# last /clock of a 900-message burst in CI)...
DRAIN_MAX = 3.0  # [s] ...or after this long
RUN_REPORT_TOPIC = "plant_simulator/run_report"


class BagRecorder(Node):
    """Subscribes raw to ``topics`` as their publishers appear and writes every message."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("bag_recorder", **kwargs)
        self._declare("output", Parameter.Type.STRING, None, "a bag folder path",
                      "bag folder to create (metadata.yaml and <folder>_0.mcap); "
                      "must not exist or be empty")
        self._declare("topics", Parameter.Type.STRING_ARRAY, None, "a list of topic names",
                      "topics to record; relative names resolve in the node's namespace")
        self._declare("metadata", Parameter.Type.STRING, "{}", "a JSON object string",
                      "JSON object of string -> string, written as the MCAP metadata "
                      "record space_docking")
        self._declare("chunk_size", Parameter.Type.INTEGER, 64 * 1024,
                      "an integer in [1024, 2^30]", "MCAP chunk size [bytes]",
                      integer_range=[IntegerRange(from_value=1024, to_value=1 << 30, step=1)])
        self._declare("flush_period", Parameter.Type.DOUBLE, 1.0, "a double in [0.01, 60.0]",
                      "the chunk in progress is written and fsynced this often [s, wall time]",
                      floating_point_range=[
                          FloatingPointRange(from_value=0.01, to_value=60.0, step=0.0)])

        from space_docking.nodes.params import warn_lost_cli_params
        warn_lost_cli_params(self, kwargs.get("cli_args"))
        output = self._required("output", "a bag folder path")
        topics = self._required("topics", "a non-empty list of topic names")
        if not topics or not all(isinstance(t, str) and t.strip() for t in topics):
            raise ConfigError(f"parameter 'topics': expected a non-empty list of topic names, "
                              f"got {list(topics)!r}")
        metadata = self._metadata(self.get_parameter("metadata").value)
        chunk_size = self.get_parameter("chunk_size").value
        flush_period = self.get_parameter("flush_period").value

        try:
            resolved = [self.resolve_topic_name(t.strip()) for t in topics]
        except Exception as exc:  # rclpy raises its own types for invalid names
            raise ConfigError(f"parameter 'topics': invalid topic name ({exc})") from None
        try:
            self._writer = BagWriter(output, chunk_size=chunk_size, metadata=metadata)
        except FileExistsError:
            raise ConfigError(f"parameter 'output': {output} exists and is not empty; "
                              "choose a new folder") from None
        except OSError as exc:
            raise ConfigError(f"parameter 'output': cannot create {output} ({exc})") from None

        self.pending: list[str] = list(dict.fromkeys(resolved))
        self.counts: dict[str, int] = {t: 0 for t in self.pending}
        self.received = 0
        self.ready = False
        self._raw_subs: dict[str, Any] = {}
        self._taker = unspun_node(self, "take")
        self._last_log_ns = 0
        self._closed = False
        self._started = time.monotonic()
        self._last_warning = self._started

        ready_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                               durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._ready_pub = self.create_publisher(Bool, "~/ready", ready_qos)
        self._progress_pub = self.create_publisher(
            RosClock, "~/progress", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self._progress = RosClock()
        self._states_written = 0
        self._gaps = StampGaps()  # joint_states missing from the bag (diagnostics)
        self.last_state_ns = 0
        self.behind_by = 0.0  # [s] sim time: the plant's latest t (its status) - the bag's
        self._run_report: str | None = None
        self._plant_seen = False
        self._report_sub = self.create_subscription(String, RUN_REPORT_TOPIC,
                                                    self._on_run_report, ready_qos)
        wall = Clock(clock_type=ClockType.STEADY_TIME)  # also under use_sim_time
        self._discovery_timer = self.create_timer(DISCOVERY_PERIOD, self._discover, clock=wall)
        self._flush_timer = self.create_timer(flush_period, self._flush, clock=wall)
        self._take_timer = self.create_timer(TAKE_PERIOD, self.take_all, clock=wall)
        self.get_logger().info(
            f"recording {', '.join(self.pending)} into {self._writer.path}")
        self.diagnostics = recorder_diagnostics(self)  # /diagnostics, 1 Hz wall
        self._discover()

    @property
    def dropped_states(self) -> int:
        return self._gaps.dropped

    # ------------------------------------------------------------- parameters
    def _declare(self, name: str, kind: Parameter.Type, default: Any, expected: str,
                 description: str, **ranges: Any) -> None:
        descriptor = ParameterDescriptor(type=kind.value, description=description, **ranges)
        try:
            self.declare_parameter(name, kind if default is None else default, descriptor)
        except (InvalidParameterTypeException, InvalidParameterValueException) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ConfigError(f"parameter '{name}': expected {expected} ({reason})") from None

    def _required(self, name: str, expected: str) -> Any:
        try:
            value = self.get_parameter(name).value
        except ParameterUninitializedException:
            value = None
        if value is None or value == "":
            raise ConfigError(f"parameter '{name}' is required: expected {expected}")
        return value

    @staticmethod
    def _metadata(text: str) -> dict[str, str]:
        try:
            data = json.loads(text or "{}")
        except ValueError as exc:
            raise ConfigError(f"parameter 'metadata': expected a JSON object, got {text!r} "
                              f"({exc})") from None
        if not isinstance(data, dict) or not all(
                isinstance(k, str) and isinstance(v, str) for k, v in data.items()):
            raise ConfigError("parameter 'metadata': expected a JSON object of string -> string, "
                              f"got {text!r}")
        return data

    # -------------------------------------------------------------- discovery
    def _discover(self) -> None:
        if self._closed:
            return
        if self.pending:
            types = dict(self.get_topic_names_and_types())
            for topic in list(self.pending):
                if topic in types and self._subscribe(topic, types[topic]):
                    self.pending.remove(topic)
        if not self.pending and not self.ready:
            if all(sub.get_publisher_count() > 0 for sub in self._raw_subs.values()):
                self.ready = True
                self._ready_pub.publish(Bool(data=True))
                self._discovery_timer.cancel()
                self.get_logger().info(f"ready: {len(self._raw_subs)} topics subscribed")
        now = time.monotonic()
        if not self.ready and now - self._last_warning > 5.0:
            self._last_warning = now
            missing = self.pending or [t for t, s in self._raw_subs.items()
                                       if s.get_publisher_count() == 0]
            self.get_logger().warning(f"still waiting for publishers on {', '.join(missing)}")

    def _subscribe(self, topic: str, type_names: list[str]) -> bool:
        endpoints = self.get_publishers_info_by_topic(topic)
        if not endpoints:
            return False  # the topic is known from its subscribers only
        type_name = endpoints[0].topic_type
        if len(set(type_names)) > 1:
            self.get_logger().warning(
                f"{topic} has several types {type_names}; recording {type_name}")
        endpoints = [e for e in endpoints if e.topic_type == type_name]
        try:
            msg_type = message_class(type_name)
            self._writer.add_topic(topic, type_name, offered_qos_from_endpoints(endpoints),
                                   type_hash_from_endpoints(endpoints) or None)
        except (ImportError, ValueError, DefinitionNotFound) as exc:
            self.get_logger().error(f"cannot record {topic} ({type_name}): {exc}")
            return False
        offered = [e.qos_profile for e in endpoints]
        # As rosbag2 adapts its request: reliable / transient local only when every
        # publisher offers it (else the subscription would match none of them).
        reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
        latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=QUEUE_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        self._raw_subs[topic] = unspun_subscription(self._taker, msg_type, topic, qos)
        self.get_logger().info(
            f"subscribed {topic} [{type_name}], {len(endpoints)} publisher(s), "
            f"{'reliable' if reliable else 'best effort'}"
            f"{', transient local' if latched else ''}")
        return True

    # ---------------------------------------------------------------- writing
    def take_all(self) -> int:
        """Take every message waiting in the topics' subscriptions and write them in the
        order DDS received them; the number taken."""
        if self._closed:
            return 0
        got = [(info["received_timestamp"], info["source_timestamp"], topic, data)
               for topic, sub in self._raw_subs.items() for data, info in take_waiting(sub)]
        got.sort(key=_received)
        for received, source, topic, data in got:
            self._on_message(topic, data, received, source)
        return len(got)

    def _on_message(self, topic: str, data: bytes, received_ns: int,
                    source_ns: int) -> None:
        # log times never go back in the file (two transports' receive threads stamp
        # their messages; one taken late must not come before one already written); an
        # RMW that gives no reception or source time (0): the time it is written
        log_ns = self._last_log_ns = max(received_ns or time.time_ns(), self._last_log_ns)
        self._writer.write(topic, data, log_ns, source_ns or log_ns)
        self.counts[topic] += 1
        self.received += 1
        if topic.endswith("/joint_states"):
            self._states_written += 1
            # a JointState's CDR starts with its header stamp: int32 sec, uint32 nanosec
            sec, nanosec = struct.unpack_from("<iI", data, 4)
            self.last_state_ns = sec * 1_000_000_000 + nanosec
            self._gaps.add(self.last_state_ns)
            if self._states_written % PROGRESS_EVERY == 0:
                self._progress.clock.sec, self._progress.clock.nanosec = sec, nanosec
                self._progress_pub.publish(self._progress)
        elif topic == "/diagnostics":
            self._on_diagnostics(data)

    def _on_diagnostics(self, data: bytes) -> None:
        """How far the bag is behind the plant: its status carries its sim time."""
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.serialization import deserialize_message
        try:
            arr = deserialize_message(data, DiagnosticArray)
        except Exception:  # noqa: BLE001 - not ours to judge; it is recorded as it came
            return
        if any(st.name.startswith("plant_simulator") for st in arr.status):
            plant_ns = arr.header.stamp.sec * 1_000_000_000 + arr.header.stamp.nanosec
            self.behind_by = max(0.0, (plant_ns - self.last_state_ns) * 1e-9)

    def _flush(self) -> None:
        if not self._closed:
            self._plant_seen = self._plant_seen or self._report_sub.get_publisher_count() > 0
            self._writer.sync()

    def _on_run_report(self, msg: String) -> None:
        self._run_report = msg.data

    def _run_status(self) -> dict[str, str]:
        """custom_data entries saying how the run ended (none if no plant was ever seen)."""
        if self._run_report is None:
            if not (self._plant_seen or self._report_sub.get_publisher_count() > 0):
                return {}
            return {"space_docking.run_complete": "false",
                    "space_docking.run_outcome": "no report",
                    "space_docking.run_error": "plant_simulator ended without a run report"}
        try:
            rep = json.loads(self._run_report)
        except ValueError:
            rep = {}
        return {"space_docking.run_complete": "true" if rep.get("complete") else "false",
                "space_docking.run_outcome": str(rep.get("outcome", "unknown")),
                "space_docking.run_error": str(rep.get("error") or ""),
                "space_docking.run_report": self._run_report}

    def drain(self, executor: Any, quiet: float = DRAIN_QUIET, limit: float = DRAIN_MAX) -> None:
        """Take and spin ``executor`` until no message came for ``quiet`` seconds (at most
        ``limit``)."""
        start = last = time.monotonic()
        seen = self.received
        while True:
            now = time.monotonic()
            if now - last >= quiet or now - start >= limit:
                return
            self.take_all()
            executor.spin_once(timeout_sec=TAKE_PERIOD)
            if self.received != seen:
                seen, last = self.received, time.monotonic()

    def close(self):
        """Close the bag (summary, footer, metadata.yaml) and log the counts. Idempotent."""
        if self._closed:
            return self._writer.info
        self.take_all()
        self._closed = True
        for timer in (self._discovery_timer, self._flush_timer, self._take_timer):
            timer.cancel()
        self.diagnostics.stop()
        status = self._run_status()
        self._writer.custom_data.update(status)
        if status.get("space_docking.run_complete") == "false":
            self.get_logger().warning(
                f"the run was cut short ({status['space_docking.run_outcome']}: "
                f"{status['space_docking.run_error']}); the bag says so")
        info = self._writer.close()
        counts = ", ".join(f"{t}: {n}" for t, n in self.counts.items())
        self.get_logger().info(f"closed {self._writer.path}: {self.received} messages ({counts})")
        if self.pending:
            self.get_logger().warning(f"never saw a publisher on {', '.join(self.pending)}")
        return info

    def destroy_node(self) -> None:
        self._taker.destroy_node()
        super().destroy_node()


def _received(entry: tuple) -> int:
    return entry[0]


def main(args: list[str] | None = None) -> int:
    """Entry point: spin until SIGINT/SIGTERM, then drain, close the bag and exit 0.

    Exit codes: 0 done, 2 bad parameter or ROS arguments (one line on stderr).
    """
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from space_docking import transport
    transport.apply()  # loopback-only unless the user chose otherwise
    try:
        # Our own signal handlers: rclpy's would shut the context down before the drain.
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl's argument and params-file errors
        print(f"bag_recorder: error: {str(exc).splitlines()[0]}", file=sys.stderr)
        return 2
    stop: list[int] = []
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda num, _frame: stop.append(num))
    node = None
    try:
        node = BagRecorder()
        executor = EventsExecutor()
        executor.add_node(node)
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        if rclpy.ok():
            node.drain(executor)
    except ConfigError as exc:
        print(f"bag_recorder: error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
