"""The success rule of a campaign: conditions on metrics, parsed once, no code evaluated.

A rule is a mapping of metric name to one condition or a list of them (all must hold)::

    success:
      docking_time: set                 # the metric is present and not null
      min_signed_distance: "> -1e-4"    # a comparison with a number
      precontact: false                 # equality with true / false / a number
      max_error_deg: ["< 2.0", ">= 0"]

Conditions: ``set``, ``unset``, ``true``, ``false``, a number (equality), or a string
``OP NUMBER`` with OP one of ``< <= > >= == !=``. A metric may name one element of a
list-valued metric: ``peak_effort[0]``; a comparison on a whole list holds when it holds
for every element (``max_error_deg: "< 1.0"``: every joint). A comparison on a metric
that is unset (None, or missing) is false.
"""
from __future__ import annotations

import math
import operator
import re
from dataclasses import dataclass
from typing import Any, Mapping

from space_docking.errors import ConfigError

OPS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
       "==": operator.eq, "!=": operator.ne}
_COMPARISON = re.compile(r"\s*(<=|>=|==|!=|<|>)\s*(\S+)\s*\Z")
_METRIC = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?\Z")


@dataclass(frozen=True)
class Condition:
    """One condition on one metric: ``op`` in OPS, 'set', 'unset' or 'is' (bool)."""

    metric: str
    op: str
    value: Any = None

    def text(self) -> str:
        if self.op in ("set", "unset"):
            return self.op
        if self.op == "is":
            return "true" if self.value else "false"
        return f"{self.op} {self.value:g}"

    def holds(self, metrics: Mapping[str, Any]) -> bool:
        x = metric_value(metrics, self.metric)
        if self.op == "set":
            return x is not None
        if self.op == "unset":
            return x is None
        if self.op == "is":
            return isinstance(x, bool) and x is self.value
        items = x if isinstance(x, (list, tuple)) else [x]
        if not items:
            return False
        for v in items:
            if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
                return False
            if not OPS[self.op](float(v), self.value):
                return False
        return True


def metric_value(metrics: Mapping[str, Any], name: str) -> Any:
    """``metrics[name]``, or one element for ``name[i]``; None when absent."""
    m = _METRIC.match(name)
    if m is None:
        return None
    base, index = m.group(1), m.group(2)
    x = metrics.get(base)
    if index is None:
        return x
    if not isinstance(x, (list, tuple)) or int(index) >= len(x):
        return None
    return x[int(index)]


def check_metric_name(name: Any, where: str) -> str:
    if not isinstance(name, str) or _METRIC.match(name) is None:
        raise ConfigError(f"{where}: metric {name!r}: expected a metric name such as "
                          "'docking_time' or 'peak_effort[0]'")
    return name


def parse_condition(metric: str, cond: Any, where: str) -> Condition:
    """One condition from its YAML value (see the module docstring)."""
    here = f"{where}: condition {cond!r} on '{metric}'"
    if isinstance(cond, bool):
        return Condition(metric, "is", cond)
    if isinstance(cond, (int, float)):
        if not math.isfinite(cond):
            raise ConfigError(f"{here}: expected a finite number")
        return Condition(metric, "==", float(cond))
    if isinstance(cond, str):
        word = cond.strip().lower()
        if word in ("set", "unset"):
            return Condition(metric, word)
        if word in ("true", "false"):
            return Condition(metric, "is", word == "true")
        m = _COMPARISON.match(cond)
        if m:
            try:
                number = float(m.group(2))
            except ValueError:
                number = math.nan
            if math.isfinite(number):
                return Condition(metric, m.group(1), number)
    raise ConfigError(f"{here}: expected set, unset, true, false, a number or 'OP NUMBER' "
                      "with OP one of < <= > >= == !=")


def parse_rule(rule: Any, where: str = "success") -> tuple[Condition, ...]:
    """The conditions of a success rule (a mapping metric -> condition or list of them)."""
    if rule is None:
        return ()
    if not isinstance(rule, Mapping):
        raise ConfigError(f"{where}: expected a mapping of metric to condition, e.g. "
                          "{docking_time: set, min_signed_distance: '> -1e-4'}")
    out = []
    for metric, conds in rule.items():
        check_metric_name(metric, where)
        for cond in conds if isinstance(conds, list) else [conds]:
            out.append(parse_condition(metric, cond, where))
    if isinstance(rule, Mapping) and not out:
        raise ConfigError(f"{where}: expected at least one condition")
    return tuple(out)


def failed(conditions: tuple[Condition, ...], metrics: Mapping[str, Any]) -> list[str]:
    """The conditions that do not hold, each as 'metric = value, expected COND'."""
    out = []
    for c in conditions:
        if not c.holds(metrics):
            out.append(f"{c.metric} = {metric_value(metrics, c.metric)!r}, expected {c.text()}")
    return out


def rule_to_data(conditions: tuple[Condition, ...]) -> list[list[Any]]:
    """A plain form (for hashing and for shipping to workers)."""
    return [[c.metric, c.op, c.value] for c in conditions]


def rule_from_data(data) -> tuple[Condition, ...]:
    return tuple(Condition(m, op, v) for m, op, v in data)
