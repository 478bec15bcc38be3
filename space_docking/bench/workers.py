"""The helper processes themselves: ``python -m space_docking.bench --worker NAME CONFIG``."""
from __future__ import annotations

import json
import os
import struct
import sys
import time
import traceback
from typing import Any, Callable, Sequence

from space_docking.bench.common import _json_default, NS, percentiles, RESULT_PREFIX


# Each runs in its own process (``python -m space_docking.bench --worker NAME CONFIG``),
# prints ``BENCH_RESULT {json}`` on stdout and exits. The ROS environment comes from the
# parent (dds_env). They mirror the stack: JointState both ways, RELIABLE queues as the
# plant's and the controller's, EventsExecutor spun with spin_once(timeout_sec).
STATE_NAMES = ["base_x", "base_y", "base_yaw", "arm1_joint", "arm2_joint", "hand_joint"]
COMMAND_NAMES = STATE_NAMES[3:]
# the 3-D loop's critical path (``shape: 3d``, bytes as its nodes send them): joint_states of
# the Panda's 7 joints and base/odom (nav_msgs/Odometry, 85 values) one way, 7 efforts back
STATE3D_NAMES = [f"panda_joint{i}" for i in range(1, 8)]
DT_NS = 10_000_000  # stamps on the 0.01 s grid, as the docking run's


def _ros():
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    state_qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    command_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    return rclpy, JointState, state_qos, command_qos


def _state_message(JointState, k: int, x: float):
    from builtin_interfaces.msg import Time
    t_ns = k * DT_NS
    js = JointState()
    js.header.stamp = Time(sec=t_ns // NS, nanosec=t_ns % NS)
    js.name = STATE_NAMES
    js.position = [x, -x, 0.1 * x, 0.7, -1.5, 0.01]
    js.velocity = [0.001, -0.002, 0.0003, 0.01, -0.02, 0.003]
    js.effort = [0.0, 0.0, 0.0, 1.0, -0.5, 0.01]
    return js


def _wait_matched(ex, ok: Callable[[], bool], timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not ok():
        if time.monotonic() > deadline:
            raise RuntimeError(f"no {what} within {timeout:g} s")
        ex.spin_once(timeout_sec=0.05)


def worker_pong(cfg: dict[str, Any]) -> dict[str, Any]:
    """Answer every state with a 3-joint effort command stamped as the state (the controller)."""
    rclpy, JointState, state_qos, command_qos = _ros()
    from space_docking.nodes.common import make_executor
    node = rclpy.create_node("bench_pong")
    pub = node.create_publisher(JointState, "/bench/pong", command_qos)
    count = [0]
    raw = bool(cfg.get("raw"))
    if raw:  # as the stack's nodes do it (nodes/wire.py)
        from space_docking.nodes.wire import JointStateWire
        state_wire, command_wire = JointStateWire(STATE_NAMES), JointStateWire(COMMAND_NAMES)

    def on_state(msg) -> None:
        if raw:
            m = state_wire.decode(msg)
            pub.publish(command_wire.encode(m.sec, m.nanosec, (), (), m.position[3:6]))
        else:
            cmd = JointState()
            cmd.header.stamp = msg.header.stamp
            cmd.name = COMMAND_NAMES
            cmd.effort = [msg.position[3], msg.position[4], msg.position[5]]
            pub.publish(cmd)
        count[0] += 1

    if cfg.get("shape") == "3d":  # joint_states + base/odom paired by stamp, as a controller
        from nav_msgs.msg import Odometry
        from space_docking.nodes.pairing import StampPairer
        from space_docking.nodes.wire import JointStateWire, OdometryWire
        js_wire, cmd_wire, pairer = (JointStateWire(STATE3D_NAMES),
                                     JointStateWire(STATE3D_NAMES), StampPairer())
        odom_wire = OdometryWire()

        def answer(pair) -> None:
            m, (pose, twist) = pair
            pub.publish(cmd_wire.encode(m.sec, m.nanosec, (), (), m.position))
            count[0] += 1

        def on_js(data) -> None:
            m = js_wire.decode(data)
            pair = pairer.add_a(m.sec * NS + m.nanosec, m)
            if pair is not None:
                answer(pair)

        def on_odom(data) -> None:
            sec, nanosec, pose, twist = odom_wire.decode(data)
            pair = pairer.add_b(sec * NS + nanosec, (pose, twist))
            if pair is not None:
                answer(pair)

        node.create_subscription(JointState, "/bench/ping", on_js, state_qos, raw=True)
        node.create_subscription(Odometry, "/bench/ping_odom", on_odom, state_qos, raw=True)
    else:
        node.create_subscription(JointState, "/bench/ping", on_state, state_qos, raw=raw)
    ex = make_executor()
    ex.add_node(node)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, Exception):  # noqa: BLE001 - stopped by the parent
        pass
    return {"answered": count[0]}


def worker_ping(cfg: dict[str, Any]) -> dict[str, Any]:
    """Lockstep ping-pong: publish state k, wait for the answer stamped k, publish k+1."""
    rclpy, JointState, state_qos, command_qos = _ros()
    from space_docking.nodes.common import make_executor
    n, warmup = int(cfg["round_trips"]), int(cfg["warmup"])
    node = rclpy.create_node("bench_ping")
    pub = node.create_publisher(JointState, "/bench/ping", state_qos)
    st = {"k": 0, "sent": 0.0, "t0": 0.0, "t1": 0.0, "republished": 0}
    lat: list[float] = []

    raw = bool(cfg.get("raw"))
    shape3d = cfg.get("shape") == "3d"
    if raw or shape3d:  # as the stack's nodes do it (nodes/wire.py)
        from space_docking.nodes.wire import JointStateWire, OdometryWire
        state_wire, command_wire = JointStateWire(STATE_NAMES), JointStateWire(COMMAND_NAMES)
    if shape3d:  # as the 3-D plant sends a state: joint_states, then base/odom
        from nav_msgs.msg import Odometry
        raw = True
        state_wire = command_wire = JointStateWire(STATE3D_NAMES)
        odom_wire = OdometryWire("space_robot3d", "base")
        pub_odom = node.create_publisher(Odometry, "/bench/ping_odom", state_qos)

    def send() -> None:
        if shape3d:
            k, x = st["k"], 1e-3 * st["k"]
            sec, nanosec = divmod(k * DT_NS, NS)
            st["sent"] = time.perf_counter()
            pub.publish(state_wire.encode(sec, nanosec, [x, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
                                          [0.001] * 7, [0.5] * 7))
            pub_odom.publish(odom_wire.encode(sec, nanosec, (x, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
                                                             1e-4, 0.0, 0.0, 0.0, 0.0, 1e-5)))
            return
        if raw:
            k, x = st["k"], 1e-3 * st["k"]
            sec, nanosec = divmod(k * DT_NS, NS)
            msg = state_wire.encode(sec, nanosec, [x, -x, 0.1 * x, 0.7, -1.5, 0.01],
                                    [0.001, -0.002, 0.0003, 0.01, -0.02, 0.003],
                                    [0.0, 0.0, 0.0, 1.0, -0.5, 0.01])
        else:
            msg = _state_message(JointState, st["k"], 1e-3 * st["k"])
        st["sent"] = time.perf_counter()
        pub.publish(msg)

    def on_answer(msg) -> None:
        if raw:
            m = command_wire.decode(msg)
            stamp = m.sec * NS + m.nanosec
        else:
            stamp = msg.header.stamp.sec * NS + msg.header.stamp.nanosec
        if stamp // DT_NS != st["k"]:
            return  # an answer to a re-published state
        now = time.perf_counter()
        st["k"] += 1
        if st["k"] > warmup:
            lat.append(now - st["sent"])
        if st["k"] == warmup:
            st["t0"], st["e0"], st["c0"] = now, time.time(), time.process_time()
        if st["k"] == warmup + n:
            st["t1"], st["e1"], st["c1"] = now, time.time(), time.process_time()
            return
        send()

    sub = node.create_subscription(JointState, "/bench/pong", on_answer, command_qos, raw=raw)
    ex = make_executor()
    ex.add_node(node)
    _wait_matched(ex, lambda: pub.get_subscription_count() >= 1 and
                  sub.get_publisher_count() >= 1 and
                  (not shape3d or pub_odom.get_subscription_count() >= 1),
                  30.0, "ping-pong partner")
    send()
    deadline = time.monotonic() + 120.0
    last_k, last_change = -1, time.monotonic()
    while st["t1"] == 0.0:
        ex.spin_once(timeout_sec=0.1)
        now = time.monotonic()
        if st["k"] != last_k:
            last_k, last_change = st["k"], now
        elif now - last_change > 0.2:  # lost while matching: re-publish, as the plant does
            st["republished"] += 1
            last_change = now
            send()
        if now > deadline:
            raise RuntimeError(f"ping-pong stalled at round trip {st['k']}")
    wall = st["t1"] - st["t0"]
    node.destroy_node()
    return {"round_trips": n, "warmup": warmup, "wall_s": wall, "round_trips_per_s": n / wall,
            "latency_us": percentiles(lat, 1e6), "republished": st["republished"],
            "ping_cpu_per_round_trip_us": (st["c1"] - st["c0"]) / n * 1e6,
            "window_epoch": [st["e0"], st["e1"]]}


def worker_timer(cfg: dict[str, Any]) -> dict[str, Any]:
    """A bare 1 kHz wall-clock loop that publishes a state each period; the pong answers.

    ``loop: own`` (the default) times the periods as the real-time plant does
    (``PlantSimulator.spin_loop``: a sleep to each period's start on the grid, the replies
    taken at the tick's start from a subscription nobody spins); ``loop: executor`` on an
    EventsExecutor timer, the replies in a callback (the reference until 2026-12-24)."""
    rclpy, JointState, state_qos, command_qos = _ros()
    from rclpy.clock import Clock, ClockType
    from space_docking.nodes.common import make_executor, next_period, sleep_until, take_waiting
    period, duration = float(cfg["period"]), float(cfg["duration"])
    own = cfg.get("loop", "own") == "own"
    node = rclpy.create_node("bench_timer")
    pub = node.create_publisher(JointState, "/bench/ping", state_qos)
    st = {"k": 0, "last": None, "stop": False}
    intervals: list[float] = []
    sent: dict[int, float] = {}
    replies: list[float] = []
    lag = {"0": 0, "1": 0, "2+": 0}

    def answered(sec: int, nanosec: int) -> None:
        k = (sec * NS + nanosec) // DT_NS
        t = sent.pop(k, None)
        if t is None:
            return
        replies.append(time.monotonic() - t)
        d = st["k"] - k  # periods begun since that state: 0 = answered within its period
        lag["0" if d == 0 else "1" if d == 1 else "2+"] += 1

    def tick() -> None:
        if st["stop"]:
            return
        now = time.monotonic()
        if own:
            for data, _info in take_waiting(sub):
                answered(*struct.unpack_from("<iI", data, 4))  # CDR: header, then the stamp
        if st["last"] is not None:
            intervals.append(now - st["last"])
        st["last"] = now
        st["k"] += 1
        sent[st["k"]] = now
        pub.publish(_state_message(JointState, st["k"], 1e-3 * st["k"]))
        if len(intervals) * period >= duration:
            st["stop"] = True

    sub = node.create_subscription(
        JointState, "/bench/pong",
        lambda m: answered(m.header.stamp.sec, m.header.stamp.nanosec), command_qos, raw=own)
    ex = make_executor()
    ex.add_node(node)
    _wait_matched(ex, lambda: pub.get_subscription_count() >= 1 and
                  sub.get_publisher_count() >= 1, 30.0, "timer partner")
    cpu0 = time.process_time()
    if own:
        ex.remove_node(node)  # from here on the replies wait to be taken
        due = time.monotonic() + period
        while not st["stop"]:
            sleep_until(due)
            tick()
            due = next_period(due, period, time.monotonic())
        sleep_until(time.monotonic() + 0.2)
        for data, _info in take_waiting(sub):
            answered(*struct.unpack_from("<iI", data, 4))
    else:
        node.create_timer(period, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        while not st["stop"]:
            ex.spin_once(timeout_sec=0.1)
        end = time.monotonic() + 0.2
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.02)
    missed = sum(max(0, int(round(x / period)) - 1) for x in intervals)
    node.destroy_node()
    cpu = time.process_time() - cpu0  # this process, every thread (the middleware's too)
    return {"period": period, "duration": duration, "loop": "own" if own else "executor",
            "periods": len(intervals), "missed_periods": missed,
            "cpu_per_period_us": 1e6 * cpu / max(1, len(intervals)),
            "missed_share": missed / (len(intervals) + missed) if intervals else 0.0,
            "period_jitter_ms": percentiles([abs(x - period) for x in intervals], 1e3),
            # as the plant's report measures it: off the grid it landed on (a missed
            # period counted apart, not as 1 ms of jitter)
            "period_grid_jitter_ms": percentiles(
                [abs(x - max(1, round(x / period)) * period) for x in intervals], 1e3),
            "reply_latency_ms": percentiles(replies, 1e3), "replies": len(replies),
            "reply_lag_periods": lag}


def _wait_recorder_ready(node, pubs):
    """Spin ``node`` until the bag recorder says it is ready and every publisher in ``pubs``
    has its subscription; the executor."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Bool
    from space_docking.nodes.common import make_executor
    pubs = list(pubs)
    ready = [False]
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Bool, "bag_recorder/ready", lambda m: ready.__setitem__(0, m.data),
                             latched)
    ex = make_executor()
    ex.add_node(node)
    _wait_matched(ex, lambda: ready[0] and all(p.get_subscription_count() >= 1 for p in pubs),
                  60.0, "recorder ready")
    return ex


def worker_flood(cfg: dict[str, Any]) -> dict[str, Any]:
    """Publish JointState at each rate in turn, one topic per rate, into the bag recorder."""
    rclpy, JointState, state_qos, _ = _ros()
    rates = [int(r) for r in cfg["rates"]]
    phase, gap = float(cfg["phase"]), float(cfg["gap"])
    node = rclpy.create_node("bench_flood", namespace="/bench")
    pubs = {r: node.create_publisher(JointState, f"flood_{r}", state_qos) for r in rates}
    ex = _wait_recorder_ready(node, pubs.values())
    out = {}
    msg = _state_message(JointState, 0, 0.0)
    for r in rates:
        pub, n = pubs[r], int(round(r * phase))
        t0 = time.perf_counter()
        i = 0
        while i < n:
            due = t0 + i / r
            now = time.perf_counter()
            if now < due:
                if due - now > 0.002:
                    time.sleep(0.001)
                continue
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i, NS)
            pub.publish(msg)
            i += 1
        wall = time.perf_counter() - t0
        out[str(r)] = {"sent": n, "wall_s": wall, "achieved_rate": n / wall}
        end = time.monotonic() + gap  # let the recorder catch up before the next rate
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    node.destroy_node()
    return {"phases": out}


def worker_paced(cfg: dict[str, Any]) -> dict[str, Any]:
    """``topics`` JointState topics at ``rate`` each, all in one tick (as a 1 kHz plant and
    controller publish), for ``duration`` s into the bag recorder; the window's epoch."""
    rclpy, JointState, state_qos, _ = _ros()
    rate, ticks = float(cfg["rate"]), int(round(cfg["rate"] * cfg["duration"]))
    node = rclpy.create_node("bench_paced", namespace="/bench")
    pubs = [node.create_publisher(JointState, f"paced_{k}", state_qos)
            for k in range(int(cfg["topics"]))]
    _wait_recorder_ready(node, pubs)
    msg = _state_message(JointState, 0, 0.0)
    e0, t0 = time.time(), time.perf_counter()
    for i in range(ticks):
        delay = t0 + i / rate - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(i, NS)
        for pub in pubs:
            pub.publish(msg)
    e1 = time.time()
    node.destroy_node()
    return {"sent": ticks * len(pubs), "window_epoch": [e0, e1], "wall_s": e1 - e0}


WORKERS = {"pong": worker_pong, "ping": worker_ping, "timer": worker_timer,
           "flood": worker_flood, "paced": worker_paced}


def worker_main(argv: Sequence[str]) -> int:
    if len(argv) != 3 or argv[0] != "--worker" or argv[1] not in WORKERS:
        print(f"usage: python -m space_docking.bench --worker {{{','.join(WORKERS)}}} JSON",
              file=sys.stderr)
        return 2
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    from space_docking import transport
    transport.apply()  # as every node of the stack (inherited from dds_env in a bench run)
    import rclpy
    from space_docking.nodes.common import apply_thread_priority
    cfg = json.loads(argv[2])
    # before any node: the middleware's threads inherit the policy
    priority = apply_thread_priority(int(cfg.get("thread_priority", 0)))
    rclpy.init()
    try:
        res = WORKERS[argv[1]](cfg)
        res["thread_priority"] = priority
    except Exception as err:  # noqa: BLE001 - reported to the parent
        traceback.print_exc()
        res = {"error": f"{type(err).__name__}: {err}"}
    finally:
        rclpy.try_shutdown()
    print(RESULT_PREFIX + json.dumps(res, default=_json_default), flush=True)
    return 0
