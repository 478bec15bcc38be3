"""Scenario files: ROS 2 parameter files with a ``scenario`` section (no ROS needed to read).

A scenario is an ordinary params file, so every node of it can be started by
hand with ``ros2 run space_docking NODE --ros-args --params-file FILE``. Its
``scenario`` key (a node name no node has, so ROS ignores it) says how to run it::

    scenario:
      ros__parameters:
        description: "Control 1, reference docking case (Fig. 4)"
        namespace: space_robot
        include: [space_robot.yaml]       # params files loaded before this one
        nodes: [plant_simulator, apm_control1]
    /**/plant_simulator:
      ros__parameters: {dt: 0.01, ...}

Parameters reach a node the way rcl resolves them: keys ``/**``, ``/**/name``,
``/ns/name`` (and ``*`` wildcards) match the node's full name; files and keys
later in order override earlier ones. Unknown scenario keys, node keys that match
no node of the scenario and values a node does not declare are errors.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import yaml

from space_docking.control import LAWS
from space_docking.errors import ConfigError
from space_docking.params import ParamSpec, flatten, resolve

SCENARIO_KEY = "scenario"

SCENARIO_SPECS = (
    ParamSpec("description", "string", "", "what the scenario shows"),
    ParamSpec("namespace", "string", "", "namespace of every node of the scenario"),
    ParamSpec("include", "string_array", (), "params files loaded first (relative to this file)"),
    ParamSpec("nodes", "string_array", description="executables to start (plant_simulator "
              "first, then controllers and other nodes)"),
    ParamSpec("record", "bool", True, "record a bag of every topic the nodes publish"),
    ParamSpec("expect", "string", "", "what the run is expected to show (for the report)"),
)


def _read_yaml(path: Path) -> dict:
    try:
        text = path.read_text()
    except OSError as err:
        raise ConfigError(f"params file '{path}': cannot be read ({err.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ConfigError(f"params file '{path}' does not parse{where}: {problem}") from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"params file '{path}': expected a mapping of node names to "
                          "'ros__parameters', got a " + type(data).__name__)
    return data


def _node_sections(data: Mapping[str, Any], path: Path, prefix: str = ""):
    """(key, flat params) for every ``ros__parameters`` section, nested namespaces joined."""
    for key, value in data.items():
        name = f"{prefix}/{key}".replace("//", "/") if prefix else str(key)
        if not isinstance(value, Mapping):
            raise ConfigError(f"params file '{path}': key '{name}' should hold "
                              "'ros__parameters' (a mapping), got a value")
        if "ros__parameters" in value:
            extra = set(value) - {"ros__parameters"}
            if extra:
                raise ConfigError(f"params file '{path}': node key '{name}' has "
                                  f"{sorted(extra)} beside 'ros__parameters'")
            params = value["ros__parameters"] or {}
            if not isinstance(params, Mapping):
                raise ConfigError(f"params file '{path}': '{name}.ros__parameters' must be a "
                                  "mapping")
            yield name, flatten(params)
        else:
            yield from _node_sections(value, path, name)


def _pattern(key: str) -> re.Pattern:
    key = key if key.startswith("/") else "/" + key
    out = ""
    for part in re.split(r"(/\*\*|\*)", key):
        if part == "/**":
            out += r"(/[^/]+)*"
        elif part == "*":
            out += r"[^/]*"
        else:
            out += re.escape(part)
    return re.compile(out + r"\Z")


def fqn(node: str, namespace: str = "") -> str:
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    return f"{ns}/{node}"


def key_matches(key: str, node: str, namespace: str = "") -> bool:
    """Whether params-file key ``key`` applies to node ``node`` in ``namespace`` (rcl rules)."""
    return bool(_pattern(key).match(fqn(node, namespace)))


def _check_yaml_values(params: Mapping[str, Any], path: Path, key: str) -> None:
    for name, value in params.items():
        if isinstance(value, list) and value:
            kinds = {type(v).__name__ for v in value}
            if len(kinds) > 1:
                raise ConfigError(f"params file '{path}': parameter '{name}' of '{key}' mixes "
                                  f"{' and '.join(sorted(kinds))} in one list (rcl rejects it): "
                                  "write every element alike, e.g. 3.0 not 3")
            if isinstance(value[0], (list, dict)):
                raise ConfigError(f"params file '{path}': parameter '{name}' of '{key}' is a "
                                  "nested list: expected a flat list")


@dataclass
class Scenario:
    """A scenario: its files in load order, namespace, nodes and scenario settings."""

    path: Path
    files: list[Path]
    namespace: str
    nodes: list[str]
    settings: dict[str, Any]
    sections: list[tuple[Path, str, dict[str, Any]]] = field(default_factory=list)
    swapped_from: str | None = None
    """The scenario's own controller when :meth:`with_controller` replaced it."""
    carried: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per node, values carried over from the replaced controller (the task: target,
    model, common settings); a launch passes them in its overrides file."""

    @property
    def name(self) -> str:
        """The file's stem; with the controller swapped, ``STEM+CONTROLLER``."""
        if self.swapped_from and self.controller:
            return f"{self.path.stem}+{self.controller}"
        return self.path.stem

    @property
    def plant(self) -> str:
        return "plant_simulator"

    @property
    def controller(self) -> str | None:
        for node in self.nodes:
            if node in LAWS:
                return node
        return None

    def node_params(self, node: str) -> dict[str, Any]:
        """The flat parameters node ``node`` receives, later files and keys overriding."""
        out: dict[str, Any] = {}
        for _, key, params in self.sections:
            if key_matches(key, node, self.namespace):
                out.update(params)
        return out

    def with_controller(self, controller: str) -> "Scenario":
        """The same scenario with its controller node replaced by ``controller``."""
        if controller not in LAWS:
            from space_docking.names import did_you_mean
            raise ConfigError(f"--controller {controller!r}: not a controller"
                              f"{did_you_mean(controller, LAWS)}; expected one of "
                              f"{', '.join(LAWS)}")
        old = self.controller
        from space_docking.control import uses_trajectory
        if old is not None and uses_trajectory(old) != uses_trajectory(controller):
            kind = ("a tracking law (it follows ik_trajectory's joint_trajectory)"
                    if uses_trajectory(controller) else "a docking law (it needs target.pose)")
            fit = [law for law in LAWS if uses_trajectory(law) == uses_trajectory(old)]
            raise ConfigError(f"--controller {controller!r}: {kind}, but scenario "
                              f"'{self.path.stem}' is made for {old}; expected one of "
                              f"{', '.join(fit)}")
        nodes = [controller if n in LAWS else n for n in self.nodes]
        if controller not in nodes:
            nodes.append(controller)
        if old is None or old == controller:
            return Scenario(self.path, self.files, self.namespace, nodes, self.settings,
                            self.sections, self.swapped_from, self.carried)
        carried = self._task_of(old, controller)
        sections = list(self.sections)
        if carried:
            sections.append((self.path, fqn(controller, self.namespace), carried))
        return Scenario(self.path, self.files, self.namespace, nodes, self.settings,
                        sections, self.swapped_from or old,
                        {**self.carried, controller: carried} if carried else self.carried)

    def _task_of(self, old: str, new: str) -> dict[str, Any]:
        """What the scenario gives controller ``old`` alone that means the same to ``new``.

        The task (``target.*``, declared by both laws), the controller's own model
        (``model.*``, a mismatch study) and the settings every controller has
        (``publish_internals``, ...: no law's own) carry over; gains and schedules do not (``gains.kp`` is a stiffness in control 1 and a
        schedule gain in control 2), so ``new`` runs with its own defaults for them.
        Values a section gives ``new`` itself stay as they are.
        """
        from space_docking.control import law_specs
        mine: dict[str, Any] = {}
        theirs: set[str] = set()
        for _, key, params in self.sections:
            to_old = key_matches(key, old, self.namespace)
            to_new = key_matches(key, new, self.namespace)
            if to_old and not to_new:
                mine.update(params)
            elif to_new and not to_old:
                theirs.update(params)
        own_old = {sp.name for sp in law_specs(old)}  # the old law's own: gains, target, ...
        own_new = {sp.name for sp in law_specs(new)}
        # carried: what both laws declare (target.pose), and what is no law's own (the
        # model, publish_internals, state_timeout, model_mismatch: every controller has it)
        return {k: v for k, v in mine.items()
                if (k in own_new or k not in own_old) and k not in theirs
                and not k.startswith(("gains.", "schedule."))}


def _expand(path: Path, seen: tuple[Path, ...] = ()) -> list[Path]:
    """``path`` preceded by the files its scenario section includes, recursively."""
    path = path.resolve()
    if path in seen:
        raise ConfigError(f"params file '{path}': includes itself")
    data = _read_yaml(path)
    files: list[Path] = []
    sec = data.get(SCENARIO_KEY)
    if isinstance(sec, Mapping) and isinstance(sec.get("ros__parameters"), Mapping):
        inc = sec["ros__parameters"].get("include", []) or []
        if not isinstance(inc, list) or not all(isinstance(i, str) for i in inc):
            raise ConfigError(f"parameter 'include' = {inc!r} of scenario '{path}': expected a "
                              "list of file names")
        for name in inc:
            files += _expand(resolve_config_path(name, path.parent), seen + (path,))
    return files + [path]


def config_dir() -> Path:
    """The package's config folder: the installed share/ copy, else the source tree's."""
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory("space_docking")) / "config"
        if share.is_dir():
            return share
    except Exception:  # noqa: BLE001 - ament index absent or package not indexed
        pass
    import sys
    for base in (Path(sys.prefix) / "share" / "space_docking" / "config",
                 Path(__file__).resolve().parent.parent / "config"):
        if base.is_dir():
            return base
    raise ConfigError("cannot find the space_docking config folder")


def resolve_config_path(name: str | os.PathLike, base: Path | None = None) -> Path:
    """A scenario or params file by path, or by name in the package's config folder."""
    p = Path(name)
    candidates = [p] if p.is_absolute() else [Path.cwd() / p]
    if base is not None and not p.is_absolute():
        candidates.insert(0, base / p)
    if not p.is_absolute():
        try:
            cdir = config_dir()
            candidates += [cdir / p, cdir / f"{p}.yaml"]
        except ConfigError:
            pass
    for c in candidates:
        if c.is_file():
            return c
    folders = list(dict.fromkeys(str(c.parent) for c in candidates))
    hint = ""
    try:
        from space_docking.names import did_you_mean
        hint = did_you_mean(p.stem, sorted(f.stem for f in config_dir().glob("*.yaml")))
    except ConfigError:
        pass
    raise ConfigError(f"scenario or params file '{name}': not found{hint} (looked in "
                      + ", ".join(folders) + "; `space-docking scenarios` lists the shipped "
                      "ones)")


def load_files(files: Iterable[Path]) -> list[tuple[Path, str, dict[str, Any]]]:
    sections = []
    for path in files:
        data = _read_yaml(path)
        for key, params in _node_sections(data, path):
            _check_yaml_values(params, path, key)
            sections.append((path, key, params))
    return sections


def load_scenario(name: str | os.PathLike) -> Scenario:
    """Read a scenario by path or by name (``space_robot_control1``) from the config folder."""
    path = resolve_config_path(name).resolve()
    files = _expand(path)
    sections = load_files(files)
    given: dict[str, Any] = {}
    for _, key, params in sections:
        if key.lstrip("/") == SCENARIO_KEY:
            given.update(params)
    if not given:
        raise ConfigError(f"scenario '{path}': has no 'scenario:' section (ros__parameters "
                          "with nodes, namespace, include)")
    settings = resolve(SCENARIO_SPECS, given, where=f"scenario '{path.name}'")
    nodes = list(settings["nodes"])
    if "plant_simulator" not in nodes:
        raise ConfigError(f"parameter 'nodes' = {nodes} of scenario '{path.name}': expected "
                          "plant_simulator among them")
    ns = settings["namespace"]
    scen = Scenario(path, files, ns, nodes, settings,
                    [s for s in sections if s[1].lstrip("/") != SCENARIO_KEY])
    known = set(nodes) | {"bag_recorder"}
    for fpath, key, _ in scen.sections:
        if not any(key_matches(key, n, ns) for n in known | set(LAWS)):
            from space_docking.names import did_you_mean
            last = key.rstrip("/").rsplit("/", 1)[-1]
            near = did_you_mean(last, sorted(known))
            near = near.replace("did you mean '", "did you mean '/**/") if near else ""
            raise ConfigError(f"params file '{fpath.name}': node key '{key}' matches no node of "
                              f"scenario '{path.name}'{near} (nodes "
                              f"{', '.join(fqn(n, ns) for n in nodes)}); in a namespace write "
                              "'/**/NODE:'")
    return scen


def node_params_from_files(files: Iterable[str | os.PathLike], node: str,
                           namespace: str | None = None) -> dict[str, Any]:
    """Flat parameters ``node`` gets from params files (scenario includes followed)."""
    paths: list[Path] = []
    for f in files:
        paths += _expand(resolve_config_path(f))
    sections = load_files(paths)
    if namespace is None:
        namespace = ""
        for _, key, params in sections:
            if key.lstrip("/") == SCENARIO_KEY and "namespace" in params:
                namespace = params["namespace"]
    out: dict[str, Any] = {}
    for _, key, params in sections:
        if key.lstrip("/") != SCENARIO_KEY and key_matches(key, node, namespace):
            out.update(params)
    return out


__all__ = ["Scenario", "load_scenario", "node_params_from_files", "key_matches",
           "resolve_config_path", "config_dir"]
