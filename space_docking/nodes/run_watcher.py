"""Waits for the end of a run whose plant is on another host (``launch --only`` without it).

Subscribes to ``plant_simulator/run_report`` (reliable, transient local, as the plant
publishes it) in the scenario's namespace and exits when the report arrives: 0 for a
complete run, 1 for a run the plant ended with an error (its line on stderr). A plant
seen once that leaves the graph without a report also ends it with 1, after
``--grace`` seconds (a cut link looks the same: the plant's side has the last word).
After the report it waits (at most ``--grace``) for the plant to leave: the plant
leaves once every subscriber acknowledged all it sent, so a recorder on this side then
holds every state, and the launcher may stop it. Publishes ``~/ready`` (Bool, latched)
once it knows the plant, which a split launch's plant waits for (``start.wait_for_watcher``).

    python -m space_docking.nodes.run_watcher [--grace S] --ros-args -r __ns:=/space_robot
"""
from __future__ import annotations

import json
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, String

from space_docking import transport

REPORT = "plant_simulator/run_report"
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    grace = 30.0
    if "--grace" in argv:
        i = argv.index("--grace")
        try:
            grace = float(argv[i + 1])
        except (IndexError, ValueError):
            print("run_watcher: error: --grace: expected seconds, e.g. --grace 30",
                  file=sys.stderr)
            return 2
        del argv[i:i + 2]
    import faulthandler
    import signal
    faulthandler.register(signal.SIGUSR1)  # a stuck watcher can be asked where it is
    transport.apply()
    rclpy.init(args=["run_watcher", *argv])
    node = rclpy.create_node("run_watcher")
    got: list[dict] = []
    node.create_subscription(String, REPORT, lambda m: got.append(json.loads(m.data)),
                             LATCHED_QOS)
    # The plant starts only once a watcher says it knows it (start.wait_for_watcher): the
    # discovery of participants across hosts is not symmetric in time, and a short run
    # could end before this side had heard of the plant at all (seen: 1 run in 3).
    ready = node.create_publisher(Bool, "~/ready", LATCHED_QOS)
    said_ready = False
    # Not the EventsExecutor: with no timer of its own, its spin_once(timeout_sec) was seen
    # to block for good in this node (1 run in 3, faulthandler's dump on SIGUSR1); the
    # SingleThreadedExecutor honours the timeout, and this node's speed does not matter.
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    seen_at = None
    gone_since = None
    try:
        while not got:
            ex.spin_once(timeout_sec=0.2)
            here = node.count_publishers(REPORT) > 0
            if here:
                seen_at, gone_since = time.monotonic(), None
                if not said_ready:
                    ready.publish(Bool(data=True))
                    said_ready = True
            elif seen_at is not None:
                gone_since = gone_since or time.monotonic()
                if time.monotonic() - gone_since > grace:
                    print("run_watcher: error: the plant left without a run report",
                          file=sys.stderr)
                    return 1
        report = got[0]
        # The plant leaves once every subscriber has acknowledged what it sent (or its
        # ack budget ran out): only then has this side's recorder all of it.
        leave_by = time.monotonic() + grace
        while node.count_publishers(REPORT) > 0 and time.monotonic() < leave_by:
            ex.spin_once(timeout_sec=0.2)
        print(f"run_watcher: run report: outcome {report.get('outcome')}, "
              f"steps {report.get('steps')}", flush=True)
        if report.get("outcome") != "complete":
            print(f"run_watcher: error: {report.get('error')}", file=sys.stderr)
            return 1
        return 0
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
