"""Names a user types (scenario, node, parameter): the closest known one when a name is unknown.

One rule everywhere, so a typo gets the same kind of answer whether it is a scenario
(``space_robot_contrl1``), a node (``plant_simulatr``) or a parameter (``gains.kp1``).
"""
from __future__ import annotations

import difflib
from typing import Iterable


def closest(name: str, known: Iterable[str]) -> str | None:
    """The known name nearest to ``name`` (difflib ratio >= 0.6), or None.

    For dotted parameter names a match on the last part counts too, so
    ``kp`` finds ``gains.kp``.
    """
    known = [str(k) for k in known]
    if not known or not name:
        return None
    hit = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    if hit:
        return hit[0]
    lower = {k.lower(): k for k in known}
    if name.lower() in lower:
        return lower[name.lower()]
    tail = name.rsplit(".", 1)[-1]
    tails = [k for k in known if k.rsplit(".", 1)[-1] == tail]
    if tails:
        return sorted(tails)[0]
    hit = difflib.get_close_matches(name, known, n=1, cutoff=0.45)
    return hit[0] if hit else None


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """`` (did you mean 'X'?)`` for the closest known name, or an empty string."""
    near = closest(name, known)
    return f" (did you mean '{near}'?)" if near and near != name else ""


__all__ = ["closest", "did_you_mean"]
