"""Declare a node's parameters from the package's specs, read them back as a flat dict.

The specs (:class:`space_docking.params.ParamSpec`) are the single source of
names, types, defaults, units and ranges; this module only turns them into
``ParameterDescriptor``s. Values given to the node that no spec declares (a typo
in a params file) are reported, not ignored.

Two gaps of rcl are closed here as well: a params file that does not parse, or a list
that mixes types, makes ``rclpy.init`` fail with a multi-line rcl message
(:func:`precheck_params_files` says it in one line first); and when two params files give
one parameter values of different types, rcl may keep the earlier value and drop the later
one without a word (measured: ``duration: 60.0`` then ``duration: long`` leaves 60.0), so
:func:`check_file_values` checks what the files say against what the node received.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any, Iterable, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rcl_interfaces.msg import ParameterType
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterUninitializedException)
from rclpy.node import Node
from rclpy.parameter import Parameter

from space_docking.errors import ConfigError
from space_docking.params import ParamSpec, check
from space_docking.scenario import _node_sections, _read_yaml

_ROS_TYPES = {
    "double": ParameterType.PARAMETER_DOUBLE,
    "int": ParameterType.PARAMETER_INTEGER,
    "bool": ParameterType.PARAMETER_BOOL,
    "string": ParameterType.PARAMETER_STRING,
    "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY,
    "int_array": ParameterType.PARAMETER_INTEGER_ARRAY,
    "string_array": ParameterType.PARAMETER_STRING_ARRAY,
}
_PARAM_TYPES = {k: Parameter.Type(v) for k, v in _ROS_TYPES.items()}


_KIND_TEXT = {"double": "a double", "int": "an integer", "bool": "true or false",
              "string": "a string", "double_array": "a list of doubles",
              "int_array": "a list of integers", "string_array": "a list of strings"}


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    d = ParameterDescriptor(name=spec.name, type=_ROS_TYPES[spec.type],
                            description=spec.doc(), read_only=False)
    rng = spec.range_text()
    if rng:
        d.additional_constraints = rng
    # ROS ranges are inclusive and need both ends; keep exclusive/one-sided checks in check().
    if spec.type == "double" and spec.min is not None and spec.max is not None \
            and not spec.min_exclusive:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.min),
                                                     to_value=float(spec.max), step=0.0)]
    if spec.type == "int" and spec.min is not None and spec.max is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.min), to_value=int(spec.max),
                                        step=1)]
    return d


def _default(spec: ParamSpec):
    if spec.required:
        return None
    v = spec.default
    return list(v) if isinstance(v, tuple) else v


def declare(node: Node, specs: Iterable[ParamSpec]) -> dict[str, Any]:
    """Declare ``specs`` on ``node``; return the validated values (ConfigError on bad ones)."""
    out: dict[str, Any] = {}
    for spec in specs:
        if node.has_parameter(spec.name):  # declared before (a lifecycle re-configure)
            try:
                value = node.get_parameter(spec.name).value
            except ParameterUninitializedException:  # typed, declared without a value
                value = None
        else:
            try:
                if spec.required or (spec.type.endswith("_array") and not spec.default):
                    # Typed declaration without a usable default value.
                    value = node.declare_parameter(spec.name, _PARAM_TYPES[spec.type],
                                                   descriptor(spec)).value
                else:
                    value = node.declare_parameter(spec.name, _default(spec),
                                                   descriptor(spec)).value
            except InvalidParameterTypeException:
                given = node._parameter_overrides.get(spec.name)  # noqa: SLF001
                value = given.value if given is not None else None
                raise ConfigError(f"parameter '{spec.name}' = {value!r}: expected "
                                  f"{_KIND_TEXT[spec.type]}"
                                  f"{' (write 3.0, not 3)' if 'double' in spec.type else ''}"
                                  ) from None
            except InvalidParameterValueException:
                given = node._parameter_overrides.get(spec.name)  # noqa: SLF001
                value = given.value if given is not None else None
                check(spec, list(value) if spec.type.endswith("_array") else value)
                raise ConfigError(f"parameter '{spec.name}' = {value!r}: expected "
                                  f"{spec.range_text()}") from None
            except ParameterUninitializedException:
                value = None
        if value is None:
            if spec.required:
                raise ConfigError(f"parameter '{spec.name}' is missing: expected "
                                  f"{spec.doc() or spec.type}")
            value = spec.default
        if spec.type.endswith("_array") and value is not None and not isinstance(value, list):
            value = list(value)
        out[spec.name] = check(spec, value)
    return out


def reject_unknown(node: Node, declared: Iterable[str]) -> None:
    """ConfigError for parameters given to ``node`` (params file, -p) that it does not declare."""
    names = set(declared) | {"use_sim_time", "qos_overrides"}
    unknown = sorted(k for k in node._parameter_overrides  # noqa: SLF001
                     if k not in names and not k.startswith("qos_overrides."))
    if unknown:
        from space_docking.names import did_you_mean
        raise ConfigError(f"parameter '{unknown[0]}' given to {node.get_fully_qualified_name()} "
                          f"is not one it declares{did_you_mean(unknown[0], names)} "
                          f"({len(unknown)} unknown: {', '.join(unknown[:5])}); check the "
                          "spelling and the node key")


def refuse_runtime_changes(node: Node) -> None:
    """Refuse ``ros2 param set`` / ``space-docking param set`` on a node that reads its
    parameters once, at start-up: the set would succeed and change nothing."""
    from rcl_interfaces.msg import SetParametersResult
    name = node.get_name()

    def refuse(params):
        names = ", ".join(p.name for p in params)
        return SetParametersResult(
            successful=False,
            reason=f"{name} reads its parameters at start-up only ({names} would change "
                   "nothing now): give the value in a params file or with --set and restart")
    node.add_on_set_parameters_callback(refuse)


# ------------------------------------------------------------------ params files
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\Z")


def _ros_args_after(args: Sequence[str] | None, flags: tuple[str, ...]) -> list[str]:
    """The item after each of ``flags`` inside the ``--ros-args`` sections of ``args``."""
    out: list[str] = []
    inside = False
    items = list(args or ())
    for i, arg in enumerate(items):
        if arg == "--ros-args":
            inside = True
        elif arg == "--":
            inside = False
        elif inside and arg in flags and i + 1 < len(items):
            out.append(items[i + 1])
    return out


def ros_params_files(args: Sequence[str] | None) -> list[str]:
    """The ``--params-file FILE`` arguments of the ``--ros-args`` sections of ``args``."""
    return _ros_args_after(args, ("--params-file",))


def _rcl_value(value: Any) -> Any:
    """A YAML value as rcl types it: an unquoted ``1e-3`` is a double there, a str in PyYAML."""
    if isinstance(value, list):
        return [_rcl_value(v) for v in value]
    if isinstance(value, str) and _NUMBER.match(value.strip()):
        return float(value)
    return value


def _file_sections(path: Path):
    return list(_node_sections(_read_yaml(path), path))


def precheck_params_files(args: Sequence[str] | None) -> None:
    """ConfigError (one line) for a params file in ``args`` that rcl would refuse.

    Call it before ``rclpy.init``: a file that does not parse (line and column), that is
    not a mapping of node keys to ``ros__parameters``, or a list mixing types (rcl:
    "Sequence should be of same type") or nesting lists.
    """
    for name in ros_params_files(args):
        path = Path(name)
        for key, params in _file_sections(path):
            for pname, value in params.items():
                if not isinstance(value, list) or not value:
                    continue
                if any(isinstance(v, (list, dict)) for v in value):
                    raise ConfigError(f"parameter '{pname}' = {value!r} (params file '{path}', "
                                      f"key '{key}'): expected a flat list")
                kinds = {type(v).__name__ for v in _rcl_value(value)}
                if len(kinds) > 1:
                    raise ConfigError(f"parameter '{pname}' = {value!r} (params file '{path}', "
                                      f"key '{key}'): expected every element of one type, not "
                                      f"{' and '.join(sorted(kinds))} (write 3.0, not 3)")


def ros_cli_params(args: Sequence[str] | None) -> list[tuple[str | None, str, str]]:
    """``(node or None, name, value text)`` of every ``-p``/``--param`` in ``--ros-args``."""
    out: list[tuple[str | None, str, str]] = []
    for text in _ros_args_after(args, ("-p", "--param")):
        if ":=" not in text:
            continue
        name, value = text.split(":=", 1)
        node = None
        if ":" in name:
            node, name = name.rsplit(":", 1)
        out.append((node, name, value))
    return out


def _loosely_equal(a: Any, b: Any) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_loosely_equal(x, y) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    return a == b


def lost_cli_params(node_name: str, namespace: str, args: Sequence[str] | None
                    ) -> list[tuple[str, str, Any, str]]:
    """``-p`` values in ``args`` that a ``--params-file`` in ``args`` overrides for this node.

    rcl gives a params file precedence over ``-p`` whatever their order, so
    ``--params-file run.yaml -p duration:=5.0`` runs with the file's duration. Returns
    ``(name, -p text, file value, file)`` for each such value that differs from the file's.
    """
    import yaml
    from space_docking.scenario import key_matches
    cli = [(n, v) for node, n, v in ros_cli_params(args) if node in (None, node_name)]
    if not cli:
        return []
    merged: dict[str, tuple[Any, str]] = {}
    for f in ros_params_files(args):
        try:
            sections = _file_sections(Path(f))
        except ConfigError:
            continue
        for key, params in sections:
            if key_matches(key, node_name, namespace):
                merged.update({k: (v, f) for k, v in params.items()})
    lost = []
    for name, text in cli:
        if name not in merged:
            continue
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            value = text
        fvalue, f = merged[name]
        if not _loosely_equal(_rcl_value(value), _rcl_value(fvalue)):
            lost.append((name, text, fvalue, f))
    return lost


def warn_lost_cli_params(node: Node, cli_args: Sequence[str] | None = None) -> None:
    """Warn, once per parameter, about each ``-p`` value a params file overrode."""
    for args in (sys.argv, cli_args):
        for name, text, fvalue, f in lost_cli_params(node.get_name(), node.get_namespace(),
                                                     args):
            node.get_logger().warning(
                f"parameter '{name}': -p {name}:={text} is ignored, params file '{f}' gives "
                f"{fvalue!r} and rcl lets a params file win over -p; put the value in a params "
                "file loaded last (space-docking: --set NODE.PARAM=VALUE)")


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (list, tuple)) or hasattr(a, "tolist"):
        a = list(a)
        if not isinstance(b, list) or len(a) != len(b):
            return False
        return all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def check_file_values(node: Node, specs: Iterable[ParamSpec],
                      cli_args: Sequence[str] | None = None) -> None:
    """ConfigError for a params-file value that rcl dropped and that is invalid.

    The files are those of the process's ``--ros-args`` (``sys.argv``) and of the node's
    own ``cli_args``, later ones winning as rcl intends; a value the node did not receive
    is checked against its spec, so ``duration: long`` in a last file is an error naming
    it instead of a run with the earlier value.
    """
    warn_lost_cli_params(node, cli_args)
    files = ros_params_files(sys.argv) + ros_params_files(cli_args)
    if not files:
        return
    from space_docking.scenario import key_matches
    name, ns = node.get_name(), node.get_namespace()
    merged: dict[str, tuple[Any, str]] = {}
    for f in files:
        try:
            sections = _file_sections(Path(f))
        except ConfigError:
            return  # rcl read it and we cannot: nothing to compare with
        for key, params in sections:
            if key_matches(key, name, ns):
                merged.update({k: (v, f) for k, v in params.items()})
    by_name = {s.name: s for s in specs}
    overrides = node._parameter_overrides  # noqa: SLF001
    for pname, (value, f) in merged.items():
        spec = by_name.get(pname)
        if spec is None:
            continue
        value = _rcl_value(value)
        given = overrides.get(pname)
        if given is not None and _same(given.value, value):
            continue
        try:
            check(spec, value)
        except ConfigError as err:
            raise ConfigError(f"{err} (params file '{f}')") from None
