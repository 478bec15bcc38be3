"""Parameter schemas, declared once, validated the same way in and out of ROS.

Each parameter is a :class:`ParamSpec`: name (dotted, as rclpy flattens nested
YAML), type, default (``REQUIRED`` when there is none), unit, range and
description. Nodes declare them with ROS descriptors built from the same specs
(:mod:`space_docking.nodes.params`); the in-process ``simulate`` path reads the
same YAML files and checks values with :func:`resolve`. Type rules follow
rclpy's: an integer is not accepted where a double is expected (write ``3.0``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

from space_docking.errors import ConfigError

REQUIRED = object()
"""Default of a parameter that has none: it must be given."""

TYPES = ("double", "int", "bool", "string", "double_array", "int_array", "string_array")


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: ``name`` (dotted), ``type`` (one of :data:`TYPES`), ``default``.

    ``min``/``max`` bound a number or every element of an array (inclusive unless
    ``min_exclusive``); ``length`` fixes an array's length; ``choices`` lists the
    allowed strings.
    """

    name: str
    type: str
    default: Any = REQUIRED
    description: str = ""
    unit: str = ""
    min: float | None = None
    max: float | None = None
    min_exclusive: bool = False
    length: int | None = None
    choices: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.type not in TYPES:
            raise ValueError(f"ParamSpec {self.name}: unknown type {self.type!r}")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def doc(self) -> str:
        """Description with unit and range, as shown by ``ros2 param describe``."""
        parts = [self.description]
        if self.unit:
            parts.append(f"[{self.unit}]")
        rng = self.range_text()
        if rng:
            parts.append(f"({rng})")
        return " ".join(p for p in parts if p)

    def range_text(self) -> str:
        bits = []
        if self.min is not None:
            bits.append(f"{'>' if self.min_exclusive else '>='} {self.min:g}")
        if self.max is not None:
            bits.append(f"<= {self.max:g}")
        if self.length is not None:
            bits.append(f"length {self.length}")
        if self.choices:
            bits.append("one of " + ", ".join(self.choices))
        return ", ".join(bits)


def _fmt(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def fail(name: str, value: Any, expected: str) -> ConfigError:
    """The one-line error for a bad parameter: name, value, what was expected."""
    return ConfigError(f"parameter '{name}' = {_fmt(value)}: expected {expected}")


def _check_scalar(spec: ParamSpec, name: str, value: Any, kind: str) -> Any:
    if kind == "double":
        if isinstance(value, bool) or not isinstance(value, float):
            if isinstance(value, int) and not isinstance(value, bool):
                raise fail(name, value, f"a double (write {value}.0), {spec.doc()}".rstrip(", "))
            raise fail(name, value, f"a double, {spec.doc()}".rstrip(", "))
        if not math.isfinite(value):
            raise fail(name, value, "a finite number")
    elif kind == "int":
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail(name, value, f"an integer, {spec.doc()}".rstrip(", "))
    elif kind == "bool":
        if not isinstance(value, bool):
            raise fail(name, value, "true or false")
    elif kind == "string":
        if not isinstance(value, str):
            raise fail(name, value, "a string")
        if spec.choices and value not in spec.choices:
            from space_docking.names import did_you_mean
            raise fail(name, value, "one of " + ", ".join(spec.choices)
                       + did_you_mean(value, spec.choices))
        return value
    if kind in ("double", "int"):
        if spec.min is not None:
            bad = value <= spec.min if spec.min_exclusive else value < spec.min
            if bad:
                raise fail(name, value, f"{'>' if spec.min_exclusive else '>='} {spec.min:g} "
                           f"{('[' + spec.unit + ']') if spec.unit else ''}".rstrip())
        if spec.max is not None and value > spec.max:
            raise fail(name, value, f"<= {spec.max:g} {('[' + spec.unit + ']') if spec.unit else ''}".rstrip())
    return value


def check(spec: ParamSpec, value: Any) -> Any:
    """Validate one value against its spec; return it (arrays as tuples)."""
    if spec.type.endswith("_array"):
        kind = spec.type[: -len("_array")]
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            if hasattr(value, "tolist"):
                value = value.tolist()
            else:
                raise fail(spec.name, value, f"a list of {kind}s")
        if spec.length is not None and len(value) != spec.length:
            raise fail(spec.name, value, f"a list of {spec.length} {kind}s, got {len(value)}")
        out = []
        for i, item in enumerate(value):
            try:
                out.append(_check_scalar(spec, spec.name, item, kind))
            except ConfigError as err:
                raise ConfigError(str(err).replace(f"'{spec.name}' =",
                                                   f"'{spec.name}'[{i}] =", 1)) from None
        return tuple(out)
    return _check_scalar(spec, spec.name, value, spec.type)


def resolve(specs: Iterable[ParamSpec], given: Mapping[str, Any], *,
            where: str = "", allow_unknown: Iterable[str] = ()) -> dict[str, Any]:
    """Values for ``specs`` from ``given`` (dotted names), defaults filled in.

    Raises :class:`ConfigError` for a missing required value, a bad value, or a
    given name that no spec declares (unless it starts with a prefix in
    ``allow_unknown``): unknown keys are typos, never silently ignored.
    """
    specs = list(specs)
    names = {s.name for s in specs}
    prefixes = tuple(allow_unknown)
    for key in given:
        if key not in names and not (prefixes and key.startswith(prefixes)):
            from space_docking.names import did_you_mean
            hint = did_you_mean(key, names)
            raise ConfigError(f"parameter '{key}'{' of ' + where if where else ''} is not a "
                              f"known parameter{hint}; known: {', '.join(sorted(names))}")
    out: dict[str, Any] = {}
    for spec in specs:
        if spec.name in given:
            out[spec.name] = check(spec, given[spec.name])
        elif spec.required:
            raise ConfigError(f"parameter '{spec.name}'{' of ' + where if where else ''} "
                              f"is missing: expected {spec.doc() or spec.type}")
        else:
            out[spec.name] = spec.default
    return out


def subtree(params: Mapping[str, Any], prefix: str) -> dict[str, Any]:
    """The entries under ``prefix.`` with the prefix removed."""
    p = prefix + "."
    return {k[len(p):]: v for k, v in params.items() if k.startswith(p)}


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested YAML mapping -> dotted names, as rclpy flattens parameter files."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        name = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping):
            out.update(flatten(value, name))
        else:
            out[name] = value
    return out
