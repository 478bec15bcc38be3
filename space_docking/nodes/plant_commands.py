"""The plant's effort_command checking (no ROS): names, lengths, finite values, effort
limits; the kinds of commands never applied and of valid ones that do not apply now; the
throttle that keeps a flood of bad commands to one log line per period per kind."""
from __future__ import annotations

import math
import operator
import time

import numpy as np

# Kinds of effort_command that are never applied (counted in the report's
# commands.rejected) and of valid ones that do not apply now (commands.ignored).
REJECT_KINDS = ("length_mismatch", "unknown_joint", "missing_joint", "duplicate_joint",
                "non_finite", "over_limit", "undecodable", "foreign_publisher")
IGNORE_KINDS = ("other_step", "off_grid_stamp", "future_step", "out_of_order", "before_start")


def check_command(names, effort, index: dict[str, int], limits: np.ndarray | None,
                  policy: str, order: list[str] | None = None,
                  limit_list: list[float] | None = None
                  ) -> tuple[str | None, str, np.ndarray | list[float] | None, bool]:
    """Validate one effort command: ``(kind, detail, tau, clamped)``.

    ``kind`` is None for a command that may be applied (``tau`` in actuated-joint order,
    clamped to ``limits`` when ``policy == 'clamp'``), else one of :data:`REJECT_KINDS`
    with ``detail`` saying what was wrong. ``order`` (``list(index)``) and ``limit_list``
    (``limits.tolist()``), when given, are what a caller with fixed joints and limits
    prepared once. A command in that order and within the limits gives ``tau`` as the list
    of its floats (the plant steps on lists), any other valid one a numpy array.
    """
    names = list(names)
    values = list(effort)
    if names == (list(index) if order is None else order) and len(values) == len(names):
        if not all(map(math.isfinite, values)):  # the usual case: in order
            return "non_finite", f"efforts {values}", None, False
        if limits is None or all(map(operator.le, map(abs, values),
                                     limits.tolist() if limit_list is None else limit_list)):
            return None, "", values, False  # within the limits (on floats: faster)
        return _check_limits(np.array(values), limits, policy)
    if len(names) != len(values):
        return "length_mismatch", f"{len(names)} names and {len(values)} efforts", None, False
    idx = []
    for name in names:
        i = index.get(name)
        if i is None:
            return "unknown_joint", f"joint {name!r} is not actuated (names {names})", \
                None, False
        idx.append(i)
    if len(set(idx)) != len(idx):
        return "duplicate_joint", f"names {names} repeat a joint", None, False
    if len(idx) != len(index):
        missing = [n for n, i in index.items() if i not in idx]
        return "missing_joint", f"no effort for {missing}", None, False
    if not all(math.isfinite(x) for x in values):
        return "non_finite", f"efforts {values}", None, False
    tau = np.empty(len(index))
    tau[idx] = values
    return _check_limits(tau, limits, policy)


def _check_limits(tau: np.ndarray, limits: np.ndarray | None, policy: str):
    if limits is not None and np.any(np.abs(tau) > limits):
        if policy == "reject":
            return "over_limit", f"efforts {tau.tolist()} beyond effort_limits " \
                f"{limits.tolist()}", None, False
        return None, "", np.clip(tau, -limits, limits), True
    return None, "", tau, False


class Throttle:
    """At most one log line per ``period`` per kind; the lines left out are counted."""

    def __init__(self, period: float):
        self.period = period
        self._last: dict[str, float] = {}
        self._held: dict[str, int] = {}

    def __call__(self, log, kind: str, text: str) -> None:
        now = time.monotonic()
        last = self._last.get(kind)
        if last is not None and now - last < self.period:
            self._held[kind] = self._held.get(kind, 0) + 1
            return
        held = self._held.pop(kind, 0)
        self._last[kind] = now
        log(text + (f" ({held} more like it in the last {now - last:.1f} s)" if held else ""))
