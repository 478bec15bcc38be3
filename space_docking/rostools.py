"""``space-docking topic list|echo|hz`` and ``param list|get|set``: the ros2 CLI verbs a
PyPI-only set-up lacks, through rclpy alone.

Each call makes its own rclpy Context on the domain it is given (``--domain-id N``, else
``$ROS_DOMAIN_ID``, else 0; a launch prints the domain it runs on), with discovery on
loopback, and shuts it down before it returns. Functions take an output callable, so
tests run them in process against nodes of their own.
"""
from __future__ import annotations

import math
import os
import time
from typing import Any, Callable

from space_docking.errors import ConfigError, SpaceDockingError
from space_docking.names import did_you_mean

Out = Callable[[str], None]
DISCOVERY_WAIT = 10.0  # [s] for a named topic or node to appear (a loaded machine: seconds)


class _Session:
    """A Context, a node and an executor on one domain; closes everything on exit."""

    def __init__(self, domain_id: int | None, name: str = "space_docking_cli"):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        if domain_id is None:
            text = os.environ.get("ROS_DOMAIN_ID", "").strip()
            domain_id = int(text) if text.isdigit() else 0
        self.domain_id = domain_id
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(f"{name}_{os.getpid()}", context=self.context,
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def spin(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.05, max(0.0, end - time.monotonic())))

    def close(self) -> None:
        try:
            self.executor.shutdown()
            self.node.destroy_node()
        finally:
            self.context.try_shutdown()

    def __enter__(self) -> "_Session":
        return self

    def __exit__(self, *exc) -> bool:
        self.close()
        return False

    def nothing_here(self, what: str) -> SpaceDockingError:
        return SpaceDockingError(f"{what} on ROS domain {self.domain_id}: a launch prints the "
                                 "domain it runs on ('domain: ROS_DOMAIN_ID=N'); pass "
                                 "--domain-id N")


def _topics(s: _Session, wait: float, settle: float = 1.0) -> dict[str, list[str]]:
    """The graph's topics once the list has not grown for ``settle`` s (at most ``wait``)."""
    end = time.monotonic() + wait
    seen: dict[str, list[str]] = {}
    last_change = time.monotonic()
    while True:
        s.spin(0.1)
        now = {name: types for name, types in s.node.get_topic_names_and_types()}
        if set(now) != set(seen):
            seen, last_change = now, time.monotonic()
        own = {"/parameter_events", "/rosout"}
        settled = set(seen) - own and time.monotonic() - last_change >= settle
        if settled or time.monotonic() >= end:
            return seen


def topic_list(domain_id: int | None = None, wait: float = 1.5, types: bool = False,
               out: Out = print) -> list[str]:
    """The topics seen on the domain within ``wait`` seconds of discovery."""
    with _Session(domain_id) as s:
        seen = _topics(s, wait)
        own = {"/parameter_events", "/rosout"}
        names = sorted(n for n in seen if n not in own) or sorted(seen)
        if not [n for n in seen if n not in own]:
            raise s.nothing_here("no topics")
        for n in names:
            out(f"{n} [{', '.join(seen[n])}]" if types else n)
        return names


def _resolve_type(s: _Session, topic: str, wait: float) -> str:
    end = time.monotonic() + wait
    while time.monotonic() < end:
        s.spin(0.1)
        for name, types in s.node.get_topic_names_and_types():
            if name == topic and types:
                return types[0]
    known = sorted(n for n, _ in s.node.get_topic_names_and_types())
    hint = did_you_mean(topic, known)
    if known:
        raise SpaceDockingError(f"topic '{topic}' not seen on ROS domain {s.domain_id} within "
                                f"{wait:g} s{hint}; topics: {', '.join(known)}")
    raise s.nothing_here(f"topic '{topic}' not seen (no topics at all)")


def to_plain(msg: Any) -> Any:
    """A message as nested dicts and lists (field order kept), for YAML output."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {f: to_plain(getattr(msg, f)) for f in msg.get_fields_and_field_types()}
    if isinstance(msg, (bytes, bytearray)):
        return list(msg)
    if hasattr(msg, "tolist"):
        return msg.tolist()
    if isinstance(msg, (list, tuple)):
        return [to_plain(x) for x in msg]
    return msg


def _qos_for(s: _Session, topic: str):
    """A subscription QoS that matches the publishers (reliable/transient local when all
    of them are, as `ros2 topic echo` picks)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    pubs = s.node.get_publishers_info_by_topic(topic)
    rel = (ReliabilityPolicy.RELIABLE if pubs and all(
        p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        else ReliabilityPolicy.BEST_EFFORT)
    dur = (DurabilityPolicy.TRANSIENT_LOCAL if pubs and all(
        p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
        else DurabilityPolicy.VOLATILE)
    return QoSProfile(depth=100, reliability=rel, durability=dur)


def topic_echo(topic: str, domain_id: int | None = None, count: int = 1,
               timeout: float = 10.0, out: Out = print) -> list[Any]:
    """Print ``count`` messages of ``topic`` as YAML documents; the messages too."""
    import yaml
    from space_docking.bag.reader import message_class
    with _Session(domain_id) as s:
        end = time.monotonic() + timeout
        cls = message_class(_resolve_type(s, topic, timeout))
        got: list[Any] = []
        s.node.create_subscription(cls, topic, got.append, _qos_for(s, topic))
        shown = 0
        while shown < count and time.monotonic() < end:
            s.spin(0.05)
            while shown < min(count, len(got)):
                out(yaml.safe_dump(to_plain(got[shown]), sort_keys=False,
                                   default_flow_style=None).rstrip() + "\n---")
                shown += 1
        if shown < count:
            raise SpaceDockingError(f"topic '{topic}': {shown} of {count} messages within "
                                    f"{timeout:g} s")
        return got[:count]


def topic_hz(topic: str, domain_id: int | None = None, duration: float = 3.0,
             out: Out = print) -> dict[str, float]:
    """Receive rate of ``topic`` over ``duration`` seconds: mean rate, min, max and standard
    deviation of the periods (wall time of arrival, as `ros2 topic hz`)."""
    from space_docking.bag.reader import message_class
    with _Session(domain_id) as s:
        cls = message_class(_resolve_type(s, topic, DISCOVERY_WAIT))
        stamps: list[float] = []
        s.node.create_subscription(cls, topic, lambda _m: stamps.append(time.monotonic()),
                                   _qos_for(s, topic), raw=True)
        s.spin(duration)
    if len(stamps) < 2:
        raise SpaceDockingError(f"topic '{topic}': {len(stamps)} message(s) in {duration:g} s, "
                                "too few for a rate")
    periods = [b - a for a, b in zip(stamps, stamps[1:])]
    mean = sum(periods) / len(periods)
    std = math.sqrt(sum((p - mean) ** 2 for p in periods) / len(periods))
    res = {"rate": 1.0 / mean if mean > 0 else math.inf, "min": min(periods),
           "max": max(periods), "std": std, "messages": len(stamps)}
    out(f"average rate: {res['rate']:.3f} Hz over {len(stamps)} messages\n"
        f"  min: {res['min']:.6f} s max: {res['max']:.6f} s std dev: {res['std']:.6f} s")
    return res


# ------------------------------------------------------------------ parameters
def _client(s: _Session, node: str, wait: float):
    from rclpy.parameter_client import AsyncParameterClient
    node = node if node.startswith("/") else "/" + node
    client = AsyncParameterClient(s.node, node)
    end = time.monotonic() + wait
    while time.monotonic() < end:
        if client.services_are_ready():
            return node, client
        s.spin(0.1)
    names = sorted(f"{ns.rstrip('/')}/{n}" for n, ns in s.node.get_node_names_and_namespaces()
                   if not n.startswith("space_docking_cli"))
    if names:
        raise SpaceDockingError(f"node '{node}': no parameter services on ROS domain "
                                f"{s.domain_id} within {wait:g} s{did_you_mean(node, names)}; "
                                f"nodes: {', '.join(names)}")
    raise s.nothing_here(f"node '{node}' not found (no nodes at all)")


def _wait(s: _Session, future, what: str, timeout: float = 5.0):
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        s.spin(0.05)
    if not future.done():
        raise SpaceDockingError(f"{what}: no answer within {timeout:g} s")
    return future.result()


def param_list(node: str, domain_id: int | None = None, wait: float = 5.0,
               out: Out = print) -> list[str]:
    with _Session(domain_id) as s:
        node, client = _client(s, node, wait)
        res = _wait(s, client.list_parameters(), f"list parameters of {node}")
        names = sorted(res.result.names)
        for n in names:
            out(n)
        return names


def param_get(node: str, name: str, domain_id: int | None = None, wait: float = 5.0,
              out: Out = print) -> Any:
    from rclpy.parameter import parameter_value_to_python
    from rcl_interfaces.msg import ParameterType
    with _Session(domain_id) as s:
        node, client = _client(s, node, wait)
        res = _wait(s, client.get_parameters([name]), f"get {name} of {node}")
        value = res.values[0] if res.values else None
        if value is None or value.type == ParameterType.PARAMETER_NOT_SET:
            names = sorted(_wait(s, client.list_parameters(), "list").result.names)
            raise ConfigError(f"parameter '{name}' of {node}: not set"
                              f"{did_you_mean(name, names)}")
        py = parameter_value_to_python(value)
        py = list(py) if isinstance(py, (tuple,)) or hasattr(py, "tolist") else py
        out(f"{name}: {py!r}")
        return py


def param_set(node: str, name: str, text: str, domain_id: int | None = None,
              wait: float = 5.0, out: Out = print) -> Any:
    """Set ``name`` of ``node`` to the YAML value ``text``, typed like its current value (an
    integer literal for a double parameter is that double, as with ``--set``)."""
    import yaml
    from rcl_interfaces.msg import ParameterType
    from rclpy.parameter import Parameter, parameter_value_to_python
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        raise ConfigError(f"param set {name}: {text!r} is not a YAML value") from None
    with _Session(domain_id) as s:
        node, client = _client(s, node, wait)
        cur = _wait(s, client.get_parameters([name]), f"get {name} of {node}").values
        if not cur or cur[0].type == ParameterType.PARAMETER_NOT_SET:
            names = sorted(_wait(s, client.list_parameters(), "list").result.names)
            raise ConfigError(f"parameter '{name}' of {node}: not declared"
                              f"{did_you_mean(name, names)}")
        kind = cur[0].type
        if kind == ParameterType.PARAMETER_DOUBLE and isinstance(value, int) \
                and not isinstance(value, bool):
            value = float(value)
        if kind == ParameterType.PARAMETER_DOUBLE_ARRAY and isinstance(value, list):
            value = [float(v) if isinstance(v, int) and not isinstance(v, bool) else v
                     for v in value]
        try:
            param = Parameter(name, value=value)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"param set {name} = {text!r}: {err}") from None
        res = _wait(s, client.set_parameters([param]), f"set {name} of {node}")
        r = res.results[0]
        if not r.successful:
            raise ConfigError(f"param set {name} = {text!r} on {node} refused: "
                              f"{r.reason or 'no reason given'}")
        got = parameter_value_to_python(
            _wait(s, client.get_parameters([name]), "get").values[0])
        out(f"set {name} = {got!r} on {node}")
        return got


__all__ = ["topic_list", "topic_echo", "topic_hz", "param_list", "param_get", "param_set"]
