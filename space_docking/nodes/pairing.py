"""Pairing two streams by stamp: a free flyer's ``joint_states`` and ``base/odom``.

A free-floating URDF plant publishes its arm joints in ``joint_states`` and its base pose
and twist in ``base/odom``, both stamped with the state's time. A controller needs both
halves of one state: :class:`StampPairer` keeps the latest few of each by stamp and hands
out a pair as soon as both halves of one stamp have arrived, in whichever order. Lockstep
gives one state at a time (re-published while the plant waits: duplicates are harmless),
so the buffers stay tiny; older unmatched halves are dropped once a newer pair is out.
No ROS import: messages are whatever the caller decoded.
"""
from __future__ import annotations

from typing import Any


class StampPairer:
    """Match ``a`` and ``b`` halves by integer stamp [ns]; ``depth`` bounds each buffer."""

    def __init__(self, depth: int = 64):
        self.depth = depth
        self._a: dict[int, Any] = {}
        self._b: dict[int, Any] = {}
        self._last = -1  # the newest stamp paired so far
        self.dropped = 0

    def add_a(self, stamp: int, data: Any):
        """A first half; returns ``(a, b)`` when its other half is already here, else None."""
        return self._add(stamp, data, self._a, self._b, True)

    def add_b(self, stamp: int, data: Any):
        """A second half; returns ``(a, b)`` when its other half is already here, else None."""
        return self._add(stamp, data, self._b, self._a, False)

    def waiting_a(self) -> bool:
        """Whether a first half newer than the last pair waits for its second."""
        return any(k > self._last for k in self._a)

    def _add(self, stamp: int, data: Any, mine: dict, other: dict, first: bool):
        if stamp < self._last:
            return None  # older than a state already paired
        mine[stamp] = data
        if stamp not in other:
            if len(mine) > self.depth:
                del mine[min(mine)]
                self.dropped += 1
            return None
        self._last = stamp
        for buf in (self._a, self._b):  # both halves of this stamp stay: a duplicate re-pairs
            for k in [k for k in buf if k < stamp]:
                del buf[k]
        peer = other[stamp]
        return (data, peer) if first else (peer, data)
