"""Node health read back from a bag's ``/diagnostics`` (diagnostic_msgs/DiagnosticArray).

:func:`health_events` lists every status that is not OK, with the sim time it is stamped
with (the time the node last saw, see :mod:`space_docking.nodes.diagnostics`) and the wall
time it was recorded; :func:`health_summary` counts statuses by node and level.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

LEVEL_NAMES = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
TOPIC = "/diagnostics"


def _level(raw) -> int:
    if isinstance(raw, (bytes, bytearray)):
        return raw[0] if raw else 0
    return int(raw)


def health_events(bag, levels: tuple[str, ...] = ("WARN", "ERROR")) -> list[dict[str, Any]]:
    """Statuses of ``levels`` in ``bag`` (a path or a read bag), in recording order."""
    if isinstance(bag, (str, Path)):
        from space_docking.bag import read_bag
        bag = read_bag(bag)
    if TOPIC not in bag.topics:
        return []
    out = []
    t0 = None
    for t_log, arr in bag.messages(TOPIC):
        t0 = t_log if t0 is None else t0
        t = arr.header.stamp.sec + arr.header.stamp.nanosec * 1e-9
        for st in arr.status:
            name = LEVEL_NAMES.get(_level(st.level), str(_level(st.level)))
            if name in levels:
                out.append({"t": t, "wall": (t_log - t0) * 1e-9, "level": name,
                            "name": st.name, "hardware_id": st.hardware_id,
                            "message": st.message,
                            "values": {kv.key: kv.value for kv in st.values}})
    return out


def health_summary(bag) -> dict[str, dict[str, int]]:
    """``{status name: {level: count}}`` over every status in ``bag``."""
    out: dict[str, dict[str, int]] = {}
    for ev in health_events(bag, tuple(LEVEL_NAMES.values())):
        by = out.setdefault(ev["name"], {})
        by[ev["level"]] = by.get(ev["level"], 0) + 1
    return out


def event_line(ev: dict[str, Any]) -> str:
    """One line for a listing: ``t = 12.34 s  WARN  plant_simulator: simulation: ...``."""
    return f"t = {ev['t']:.2f} s  {ev['level']:<5} {ev['name']}: {ev['message']}"


__all__ = ["health_events", "health_summary", "event_line"]
