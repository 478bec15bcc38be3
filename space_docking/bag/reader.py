"""Read bags written by :class:`~space_docking.bag.writer.BagWriter` (or by rosbag2 in MCAP).

>>> bag = read_bag("runs/docking")                          # doctest: +SKIP
>>> bag.topics["/space_robot/joint_states"].type            # doctest: +SKIP
'sensor_msgs/msg/JointState'
>>> t_ns, msg = bag.messages("/space_robot/joint_states")[0]  # doctest: +SKIP

The MCAP file is read as a stream, record after record, so that a file whose
writer was killed (no summary, no footer) still gives every complete chunk;
such a bag says ``truncated`` and :func:`space_docking.bag.repair` rebuilds it.
"""
from __future__ import annotations

import importlib
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from space_docking.bag.metadata import parse_qos_text, read_metadata_file
from space_docking.bag.writer import METADATA_RECORD

RECOVERED_KEY = "space_docking.recovered"
"""``custom_data`` key (value ``'true'``) of a bag rebuilt by :func:`repair`."""
REPAIR_RECORD = "space_docking.repair"
"""MCAP metadata record that :func:`repair` adds, describing what it recovered."""


@dataclass(frozen=True)
class TopicInfo:
    """A topic of a bag: name, type, number of messages read, QoS and type hash recorded."""

    name: str
    type: str
    message_count: int
    offered_qos_profiles: list = field(default_factory=list, compare=False)
    type_description_hash: str = ""


# ------------------------------------------------------------ stream scanning

@dataclass
class McapScan:
    """Everything readable from an MCAP file, in file order (see :func:`scan_mcap`)."""

    path: Path
    header: Header | None = None
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)
    chunks: int = 0
    complete: bool = False
    """The footer was reached: the file was closed properly."""
    good_bytes: int = 0
    """[bytes] offset just past the last complete record."""
    total_bytes: int = 0
    stop_reason: str = ""
    """Why reading stopped before the footer (empty when ``complete``)."""


def scan_mcap(path: str | os.PathLike) -> McapScan:
    """Read an MCAP file as a stream, keeping every complete record and chunk.

    Stops at the footer, or at the first record that is cut short or fails its
    CRC (what a killed writer leaves), and says why in ``stop_reason``.
    """
    scan = McapScan(Path(path))
    scan.total_bytes = scan.path.stat().st_size
    with open(scan.path, "rb") as f:
        records = StreamReader(f, emit_chunks=True).records
        while True:
            try:
                record = next(records)
                if isinstance(record, Chunk):
                    inner = breakup_chunk(record, validate_crc=True)
                    scan.chunks += 1
                else:
                    inner = [record]
            except StopIteration:
                break
            except Exception as exc:  # noqa: BLE001 - any damage ends the readable part
                scan.stop_reason = type(exc).__name__ + (f": {exc}" if str(exc) else "")
                break
            scan.good_bytes = f.tell()
            for rec in inner:
                if isinstance(rec, Message):
                    scan.messages.append(rec)
                elif isinstance(rec, Schema):
                    scan.schemas[rec.id] = rec
                elif isinstance(rec, Channel):
                    scan.channels[rec.id] = rec
                elif isinstance(rec, Metadata):
                    scan.metadata.append(rec)
                elif isinstance(rec, Header):
                    scan.header = rec
                elif isinstance(rec, Footer):
                    scan.complete = True
    if scan.complete:
        scan.good_bytes = scan.total_bytes
        scan.stop_reason = ""
    elif scan.good_bytes == scan.total_bytes:
        scan.stop_reason = "the file ends after a whole record, before the summary and footer"
    elif scan.stop_reason.startswith("EndOfFile"):
        scan.stop_reason = "the file ends inside a record"
    return scan


def find_bag_files(path: str | os.PathLike) -> tuple[Path, Path]:
    """``(bag folder, MCAP file)`` for a bag folder or for its ``.mcap`` file."""
    path = Path(path)
    if path.is_file():
        return path.parent, path
    if not path.is_dir():
        raise FileNotFoundError(f"no bag at {path}")
    meta = read_metadata_file(path)
    if meta and meta.get("relative_file_paths"):
        candidate = path / meta["relative_file_paths"][0]
        if candidate.is_file():
            return path, candidate
    files = sorted(path.glob("*.mcap"))
    if len(files) != 1:
        raise FileNotFoundError(
            f"{path}: expected one .mcap file, found {len(files)}"
            + (f" ({', '.join(f.name for f in files)})" if files else ""))
    return path, files[0]


# --------------------------------------------------------------------- reading

def message_class(type_name: str) -> type:
    """The rclpy message class of ``pkg/msg/Type`` (``pkg/Type`` accepted)."""
    parts = type_name.split("/")
    if len(parts) == 2:
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"not a message type name: {type_name!r}")
    module = importlib.import_module(f"{parts[0]}.{parts[1]}")
    try:
        return getattr(module, parts[2])
    except AttributeError:
        raise ImportError(f"{parts[0]}.{parts[1]} has no type {parts[2]}") from None


class Bag:
    """A bag read into memory. Build it with :func:`read_bag`.

    Attributes: ``path`` (folder), ``mcap_path``, ``topics`` (name ->
    :class:`TopicInfo`, counting the messages actually read), ``metadata`` (the
    ``space_docking`` metadata record: the run's string -> string map, ``{}`` if
    none), ``metadata_records`` (every MCAP metadata record, name -> map),
    ``custom_data`` (of metadata.yaml), ``start_ns``/``end_ns`` (log times of the
    first and last message), ``truncated`` (the MCAP file has no footer: its
    writer was killed; what was complete is here) and ``recovered`` (the bag was
    rebuilt by :func:`repair`).
    """

    def __init__(self, path: Path, scan: McapScan, custom_data: dict[str, str]) -> None:
        self.path = path
        self.mcap_path = scan.path
        self.truncated = not scan.complete
        self.custom_data = custom_data
        self.metadata_records: dict[str, dict[str, str]] = {
            m.name: dict(m.metadata) for m in scan.metadata}
        self.metadata: dict[str, str] = self.metadata_records.get(METADATA_RECORD, {})
        self.recovered = (custom_data.get(RECOVERED_KEY) == "true"
                          or REPAIR_RECORD in self.metadata_records)
        by_channel: dict[int, list[tuple[int, bytes]]] = {cid: [] for cid in scan.channels}
        for msg in scan.messages:
            by_channel.setdefault(msg.channel_id, []).append((msg.log_time, msg.data))
        self._raw: dict[str, list[tuple[int, bytes]]] = {}
        self.topics: dict[str, TopicInfo] = {}
        for cid, channel in scan.channels.items():
            schema = scan.schemas.get(channel.schema_id)
            items = sorted(by_channel.get(cid, []), key=lambda item: item[0])
            self._raw[channel.topic] = items
            qos_text = channel.metadata.get("offered_qos_profiles", "")
            self.topics[channel.topic] = TopicInfo(
                name=channel.topic,
                type=schema.name if schema else "",
                message_count=len(items),
                offered_qos_profiles=parse_qos_text(qos_text),
                type_description_hash=channel.metadata.get("topic_type_hash", ""))
        times = [t for items in self._raw.values() for t, _ in items[:1] + items[-1:]]
        self.start_ns = min(times) if times else 0
        self.end_ns = max(times) if times else 0
        self._decoded: dict[str, list[tuple[int, Any]]] = {}

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics.values())

    def _check(self, topic: str) -> None:
        if topic not in self.topics:
            known = ", ".join(sorted(self.topics)) or "none"
            raise KeyError(f"topic {topic} not in bag {self.path} (topics: {known})")

    def raw_messages(self, topic: str) -> list[tuple[int, bytes]]:
        """``[(log_time_ns, CDR bytes), ...]`` of a topic, in log-time order."""
        self._check(topic)
        return list(self._raw[topic])

    def messages(self, topic: str) -> list[tuple[int, Any]]:
        """``[(log_time_ns, message), ...]`` of a topic, deserialized with rclpy, in log-time order.

        ``log_time_ns`` is when the recorder received it (wall clock); the
        simulation time is in the message's own stamp. Deserialized once, then cached.
        """
        self._check(topic)
        if topic not in self._decoded:
            from rclpy.serialization import deserialize_message

            cls = message_class(self.topics[topic].type)
            self._decoded[topic] = [(t, deserialize_message(data, cls))
                                    for t, data in self._raw[topic]]
        return list(self._decoded[topic])

    def summary(self) -> str:
        """A few lines for the user (``space-docking bag info``): span, flags, topics, metadata."""
        span = (self.end_ns - self.start_ns) * 1e-9 if self.message_count else 0.0
        state = ("file cut short (writer killed): run `space-docking bag repair`"
                 if self.truncated else "recovered by repair" if self.recovered
                 else "file complete")
        run_state = self.run_state()
        if run_state:
            state += f"; {run_state}"
        sim = self.sim_time_span()
        when = (f"sim time {sim[0]:.3f}-{sim[1]:.3f} s (/clock), recorded over {span:.3f} s of "
                "wall time" if sim else f"over {span:.3f} s (receive time)")
        lines = [f"bag {self.path}: {self.message_count} messages, {when}, {state}"]
        width = max((len(name) for name in self.topics), default=0)
        lines += [f"  {t.name:<{width}}  {t.message_count:>8}  {t.type}"
                  for t in sorted(self.topics.values(), key=lambda t: t.name)]
        lines += [f"  {key}: {value if len(value) <= 72 else value[:69] + '...'}"
                  for key, value in self.metadata.items()]
        return "\n".join(lines)

    def sim_time_span(self) -> tuple[float, float] | None:
        """First and last ``/clock`` time [s] (the run's sim time), or None without /clock."""
        import struct
        items = self._raw.get("/clock") or []
        if not items:
            return None

        def clock(data: bytes) -> float:  # CDR: 4-byte encapsulation, int32 sec, uint32 nanosec
            order = "<" if len(data) > 1 and data[1] == 1 else ">"
            sec, nsec = struct.unpack_from(order + "iI", data, 4)
            return sec + nsec * 1e-9
        try:
            return clock(items[0][1]), clock(items[-1][1])
        except struct.error:
            return None

    def run_state(self) -> str:
        """How the run ended, as the recorder wrote it from the plant's report ("" if unknown)."""
        done = self.custom_data.get("space_docking.run_complete")
        if done is None:
            return ""
        if done == "true":
            return "run complete"
        outcome = self.custom_data.get("space_docking.run_outcome", "unknown")
        error = self.custom_data.get("space_docking.run_error", "")
        return f"run cut short ({outcome}{': ' + error if error else ''})"

    def __repr__(self) -> str:
        flags = "".join([", truncated" if self.truncated else "",
                         ", recovered" if self.recovered else ""])
        return (f"Bag({str(self.path)!r}, {len(self.topics)} topics, "
                f"{self.message_count} messages{flags})")


def read_bag(path: str | os.PathLike) -> Bag:
    """Read a bag (its folder, or its ``.mcap`` file) into a :class:`Bag`.

    Never raises for a bag cut short by a killed recorder: it reads what was
    complete and sets ``bag.truncated``. Raises ``FileNotFoundError`` when there
    is no bag, and ``ValueError`` when the file is not MCAP at all.
    """
    folder, mcap_path = find_bag_files(path)
    scan = scan_mcap(mcap_path)
    if scan.header is None:
        raise ValueError(f"{mcap_path} is not an MCAP file ({scan.stop_reason})")
    meta = read_metadata_file(folder) or {}
    custom = {str(k): str(v) for k, v in (meta.get("custom_data") or {}).items()}
    return Bag(folder, scan, custom)
