"""A :class:`~space_docking.planning.JointTable` as a ``trajectory_msgs/JointTrajectory``
carries it, and back (no ROS: the message side is duck-typed).

The ``ik_trajectory`` node, the tracking controller nodes and the in-process runs
(:mod:`space_docking.tracking_run`) convert with these functions, so the reference a
controller node interpolates over DDS and the one the in-process loop interpolates are
the same numbers:

- :func:`times_to_ns` / :func:`ns_to_times`: times [s] <-> integer nanoseconds, read
  back as ``sec + nanosec 1e-9`` the way stamps and durations convert;
- :func:`wire_table`: the table with its times through integer nanoseconds;
- :func:`table_from_message`: the table of a message (anything with ``joint_names``,
  ``header.stamp.sec/nanosec`` and ``points`` whose items have ``positions``,
  ``velocities``, ``accelerations`` and ``time_from_start.sec/nanosec``).
"""
from __future__ import annotations

import numpy as np

from space_docking.errors import ProtocolError
from space_docking.planning.table import JointTable

NS_PER_S = 1_000_000_000


def times_to_ns(times) -> np.ndarray:
    """Times [s] -> integer nanoseconds (``int64``, rounded to the nearest ns)."""
    return np.rint(np.asarray(times, dtype=float) * 1e9).astype(np.int64)


def ns_to_times(ns) -> np.ndarray:
    """Integer nanoseconds -> ``sec + nanosec 1e-9`` [s], as stamps and durations convert
    (the same arithmetic as :func:`space_docking.sim.loop.step_time`)."""
    ns = np.asarray(ns, dtype=np.int64)
    return (ns // NS_PER_S) + (ns % NS_PER_S) * 1e-9


def wire_table(table: JointTable) -> JointTable:
    """``table`` as a JointTrajectory message carries it: times through integer ns."""
    return JointTable(ns_to_times(times_to_ns(table.times)), table.positions,
                      table.velocities, table.accelerations, table.joint_names)


def table_from_message(msg, joint_names) -> JointTable:
    """The JointTable of a JointTrajectory, columns in ``joint_names`` order.

    A point's time is ``header.stamp + time_from_start`` in integer nanoseconds, converted
    as :func:`ns_to_times` does. Raises :class:`ProtocolError`
    (one line) when a joint is missing or a point lacks positions, velocities or
    accelerations for every joint.
    """
    names = list(msg.joint_names)
    missing = [n for n in joint_names if n not in names]
    if missing:
        raise ProtocolError(f"joint_trajectory has joints {names}, not {missing}: expected "
                            f"{list(joint_names)}")
    if not msg.points:
        raise ProtocolError("joint_trajectory has no points")
    idx = [names.index(n) for n in joint_names]
    width = len(names)
    for k, p in enumerate(msg.points):
        for field in ("positions", "velocities", "accelerations"):
            if len(getattr(p, field)) != width:
                raise ProtocolError(
                    f"joint_trajectory point {k} has {len(getattr(p, field))} {field} for "
                    f"{width} joints: the quintic interpolation needs positions, velocities "
                    "and accelerations of every joint")
    origin = msg.header.stamp.sec * NS_PER_S + msg.header.stamp.nanosec
    ns = np.array([p.time_from_start.sec * NS_PER_S + p.time_from_start.nanosec
                   for p in msg.points], dtype=np.int64) + origin

    def column(field):
        return np.array([getattr(p, field) for p in msg.points], dtype=float)[:, idx]

    try:
        return JointTable(ns_to_times(ns), column("positions"), column("velocities"),
                          column("accelerations"), tuple(joint_names))
    except ValueError as err:
        raise ProtocolError(f"joint_trajectory: {err}") from None
