"""Campaign specs: a typed schema, validated before any case runs, and the cases it gives.

A spec (YAML) names a scenario, the parameters to vary and what to keep::

    scenario: space_robot_control2        # a name in config/ or a path (relative to the spec)
    controller: apm_control1              # optional: as --controller
    set:                                  # every case, as --set NODE.PARAM=VALUE
      plant_simulator.duration: 40.0
    grid:                                 # every combination (last parameter fastest)
      apm_control2.gains.kp: [90.0, 180.0]
      plant_simulator.initial_positions[3]: {linspace: [0.70, 0.90, 5]}
      apm_control2.model.base.mass: {values: [0.8, 1.2], relative: true}
    monte_carlo:                          # draws, the same set for every grid point
      seed: 7
      draws: 20
      parameters:
        apm_control2.gains.k1: {normal: [180.0, 20.0], bounds: [100.0, 260.0]}
        apm_control2.model.arm.mass: {uniform: [0.8, 1.2], relative: true}
    metrics: [docking_time, min_signed_distance]
    success: {docking_time: set, min_signed_distance: "> -1e-4"}

``NODE.PARAM`` names a parameter the way ``--set`` does (and a value is typed and checked
as ``--set`` does it: ``90`` for a double is 90.0); ``NODE.PARAM[i]`` one element of an
array parameter. ``relative: true``: the value (or the draw) multiplies the
scenario's own value. A grid key ``controller`` varies the law (a list of controller
names); a law's parameters then apply to the cases that run that law. Values are checked
against the node's parameter specs exactly as the nodes check them; a distribution on a
parameter with a range must have ``bounds`` inside it. Unknown keys are errors.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import yaml

from space_docking.campaign.rules import Condition, check_metric_name, parse_rule, rule_to_data
from space_docking.errors import ConfigError
from space_docking.params import ParamSpec, check

SPEC_KEYS = ("scenario", "description", "controller", "set", "grid", "monte_carlo", "metrics",
             "success")
MC_KEYS = ("seed", "draws", "parameters")
GRID_KEYS = ("values", "linspace", "relative")
DIST_KEYS = ("uniform", "normal", "bounds", "relative")
CONTROLLER_KEY = "controller"
_NAME = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_.]*?)(?:\[(\d+)\])?\Z")
MAX_REJECTIONS = 10_000
"""Tries per draw of a truncated normal before the bounds are called too narrow."""


@dataclass(frozen=True)
class Target:
    """Where a varied value goes: ``node``'s parameter ``param`` (element ``index``)."""

    name: str                   # as written: NODE.PARAM or NODE.PARAM[i]
    node: str
    param: str
    index: int | None
    spec: ParamSpec
    base: Any                   # the scenario's value (after ``set``), None when unset

    @property
    def base_scalar(self):
        if self.index is None:
            return self.base
        return None if self.base is None else self.base[self.index]

    def kind(self) -> str:
        return self.spec.type[:-len("_array")] if self.index is not None else self.spec.type

    def value_from(self, factor_or_value: Any, relative: bool) -> Any:
        if not relative:
            return factor_or_value
        return float(self.base_scalar) * float(factor_or_value)

    def check(self, value: Any) -> Any:
        """``value`` as ``--set`` takes it (an integer for a double is that double; see
        :func:`space_docking.catalog.command_line_value`), checked against the node's
        spec; ConfigError otherwise."""
        from space_docking.catalog import command_line_value
        if self.index is None:
            return check(self.spec, command_line_value(self.spec, value))
        arr = list(self.base)
        arr[self.index] = value
        return check(self.spec, command_line_value(self.spec, arr))[self.index]


@dataclass(frozen=True)
class Case:
    """One run of the campaign: its index, varied values (by name) and overrides."""

    index: int
    parameters: dict[str, Any]
    controller: str | None
    overrides: dict[str, dict[str, Any]]


@dataclass
class Spec:
    """A validated spec: the scenario, the cases it gives, what to keep and the rule."""

    path: Path | None
    scenario: Any                           # space_docking.scenario.Scenario
    controller: str | None
    description: str
    fixed: dict[str, dict[str, Any]]        # the ``set`` overrides
    parameters: list[str]                   # the varied names, in table order
    cases: list[Case]
    metrics: list[str] | None               # None: every metric the run gives
    success: tuple[Condition, ...]
    controllers: list[str] = field(default_factory=list)   # the laws the cases run
    data: dict[str, Any] = field(default_factory=dict)     # the spec as read

    @property
    def hash(self) -> str:
        """sha256 of what decides the results: scenario files, cases, metrics and rule."""
        h = hashlib.sha256()
        for f in self.scenario.files:
            h.update(Path(f).name.encode() + b"\0" + Path(f).read_bytes() + b"\0")
        h.update(json.dumps({
            "controller": self.controller,
            "cases": [[c.parameters, c.controller, c.overrides] for c in self.cases],
            "metrics": self.metrics, "success": rule_to_data(self.success),
        }, sort_keys=True, default=_plain).encode())
        return h.hexdigest()


def _plain(x):
    if isinstance(x, tuple):
        return list(x)
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    raise TypeError(type(x).__name__)


class _Where:
    def __init__(self, path: Path | None):
        self.path = path

    def __call__(self, msg: str) -> ConfigError:
        name = f"'{self.path.name}'" if self.path is not None else "(text)"
        return ConfigError(f"campaign spec {name}: {msg}")


def _keys(data: Mapping, allowed: Sequence[str], what: str, err: _Where) -> None:
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise err(f"{what}: unknown key '{unknown[0]}'; expected "
                  + ", ".join(allowed))


def spec_path(name: str | Path) -> Path:
    """A spec by path, or by name in the package's ``config/campaigns`` folder."""
    p = Path(name)
    if p.is_file() or p.is_absolute() or len(p.parts) > 1:
        return p
    try:
        from space_docking.scenario import config_dir
        for cand in (config_dir() / "campaigns" / p, config_dir() / "campaigns" / f"{p}.yaml"):
            if cand.is_file():
                return cand
    except ConfigError:
        pass
    return p


def shipped_specs() -> list[Path]:
    """The specs in the package's ``config/campaigns`` folder."""
    from space_docking.scenario import config_dir
    d = config_dir() / "campaigns"
    return sorted(d.glob("*.yaml")) if d.is_dir() else []


def read_spec(path: str | Path) -> Spec:
    """Read and validate a spec file, by path or by name in ``config/campaigns`` (a
    ConfigError with one line on any problem)."""
    path = spec_path(path)
    err = _Where(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise err(f"cannot be read ({e.strerror}; a shipped spec is named without .yaml: "
                  + ", ".join(p.stem for p in shipped_specs()) + ")") from None
    return parse_spec(text, path)


def parse_spec(text: str, path: Path | None = None) -> Spec:
    err = _Where(path)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise err(f"does not parse{where}: {getattr(e, 'problem', None) or e}") from None
    if not isinstance(data, Mapping):
        raise err("expected a mapping with scenario, grid and/or monte_carlo, metrics, success")
    _keys(data, SPEC_KEYS, "top level", err)
    if "scenario" not in data:
        raise err("'scenario' is missing: expected a scenario name or file")
    if not isinstance(data["scenario"], str):
        raise err(f"scenario {data['scenario']!r}: expected a scenario name or file")
    if "grid" not in data and "monte_carlo" not in data:
        raise err("expected 'grid' and/or 'monte_carlo' (the parameters to vary)")

    from space_docking.control import LAWS
    from space_docking.scenario import load_scenario
    base = path.parent if path is not None else None
    name = data["scenario"]
    if base is not None and not Path(name).is_absolute() and (base / name).is_file():
        name = str(base / name)
    try:
        sc = load_scenario(name)
    except ConfigError as e:
        raise err(f"scenario: {e}") from None
    controller = data.get("controller")
    if controller is not None:
        if controller not in LAWS:
            raise err(f"controller {controller!r}: expected one of {', '.join(LAWS)}")
        sc_ctrl = sc.with_controller(controller)
    else:
        sc_ctrl = sc

    grid = data.get("grid", {})
    if "grid" in data and (grid is None or grid == {}):  # varies nothing: surely a mistake
        raise err("grid is empty: expected at least one NODE.PARAM with a list of values "
                  "(or no 'grid' key, with 'monte_carlo')")
    if not isinstance(grid, Mapping):
        raise err("grid: expected a mapping of NODE.PARAM to a list of values")
    laws = [sc_ctrl.controller] if sc_ctrl.controller else []
    if CONTROLLER_KEY in grid:
        laws = grid[CONTROLLER_KEY]
        if not isinstance(laws, list) or not laws:
            raise err(f"grid 'controller' = {laws!r}: expected a non-empty list of controller "
                      "names")
        for law in laws:
            if law not in LAWS:
                raise err(f"grid 'controller': {law!r} is not a controller; expected one of "
                          + ", ".join(LAWS))
    nodes = [n for n in sc_ctrl.nodes if n not in LAWS] + list(laws)

    fixed: dict[str, dict[str, Any]] = {}
    targets: dict[str, Target] = {}

    def target(key: Any, what: str) -> Target:
        if key in targets:
            return targets[key]
        t = _target(key, sc_ctrl, nodes, fixed, what, err)
        return t

    sets = data.get("set") or {}
    if not isinstance(sets, Mapping):
        raise err("set: expected a mapping of NODE.PARAM to a value")
    for key, value in sets.items():
        t = _target(key, sc_ctrl, nodes, fixed, "set", err)
        try:
            v = t.check(value)
        except ConfigError as e:
            raise err(f"set '{key}': {e}") from None
        _assign(fixed, t, v)

    # grid axes: (name, [values]) in order
    axes: list[tuple[str, list[Any]]] = []
    for key, entry in grid.items():
        if key == CONTROLLER_KEY:
            axes.append((CONTROLLER_KEY, list(laws)))
            continue
        t = target(key, "grid")
        targets[key] = t
        axes.append((key, _grid_values(t, entry, err)))

    # Monte Carlo draws: one list of {name: value}, the same for every grid point
    draws: list[dict[str, Any]] = [{}]
    mc = data.get("monte_carlo")
    if mc is not None:
        draws = _draws(mc, target, targets, err)

    metrics = data.get("metrics")
    if metrics is not None:
        if not isinstance(metrics, list) or not metrics:
            raise err("metrics: expected a non-empty list of metric names")
        metrics = [check_metric_name(m, "campaign spec metrics") for m in metrics]
    try:
        success = parse_rule(data.get("success"), "success")
    except ConfigError as e:
        raise err(str(e)) from None
    description = data.get("description", "")
    if not isinstance(description, str):
        raise err("description: expected a string")

    names = [a[0] for a in axes] + [k for k in (draws[0] if draws else {}) if k not in grid]
    cases = []
    for combo in itertools.product(*(vals for _, vals in axes)):
        point = dict(zip((a[0] for a in axes), combo))
        for draw in draws:
            values = {**point, **draw}
            law = values.get(CONTROLLER_KEY, controller or sc.controller)
            ov = copy.deepcopy(fixed)
            for key, v in values.items():
                if key != CONTROLLER_KEY:
                    _assign(ov, targets[key], v)
            for node in [n for n in ov if n in LAWS and n != law]:
                del ov[node]  # another law's parameters: not this case's nodes
            cases.append(Case(len(cases), {k: values[k] for k in names}, law, ov))
    return Spec(path, sc, controller, description, fixed, names, cases, metrics, success,
                list(laws), dict(data))


def _target(key: Any, sc, nodes: list[str], fixed, what: str, err: _Where) -> Target:
    from space_docking.control import LAWS
    m = _NAME.match(key) if isinstance(key, str) else None
    if m is None:
        raise err(f"{what} {key!r}: expected NODE.PARAM or NODE.PARAM[i], e.g. "
                  "plant_simulator.duration")
    node, param, index = m.group(1), m.group(2), m.group(3)
    if node not in nodes:
        raise err(f"{what} '{key}': node '{node}' is not a node of scenario "
                  f"'{sc.name}' (nodes: {', '.join(nodes)})")
    specs = _node_specs(node, sc, LAWS)
    if specs is None:
        raise err(f"{what} '{key}': node '{node}' has no parameters a campaign can vary")
    by_name = {s.name: s for s in specs}
    if param not in by_name:
        near = sorted(n for n in by_name if n.split(".")[-1] == param.split(".")[-1])
        hint = f" (did you mean '{node}.{near[0]}'?)" if near else ""
        raise err(f"{what} '{key}': '{param}' is not a parameter of {node}{hint}; "
                  f"`space-docking params {node}` lists them")
    spec = by_name[param]
    base = {**sc.node_params(node), **fixed.get(node, {})}.get(param, spec.default)
    if base is not None and not isinstance(base, (list, tuple, str, bool, int, float)):
        base = None  # REQUIRED
    if index is not None:
        if not spec.type.endswith("_array"):
            raise err(f"{what} '{key}': parameter '{param}' of {node} is a {spec.type}, not "
                      "an array: write it without [i]")
        if not isinstance(base, (list, tuple)) or int(index) >= len(base):
            n = len(base) if isinstance(base, (list, tuple)) else 0
            raise err(f"{what} '{key}': index {index} is out of range: scenario "
                      f"'{sc.name}' gives {node}.{param} {n} values")
        base = list(base)
    return Target(key, node, param, None if index is None else int(index), spec, base)


def _node_specs(node: str, sc, laws) -> tuple[ParamSpec, ...] | None:
    """The node's specs, from the catalogue ``--set`` uses; None for a node a campaign
    does not vary (the recorder)."""
    from space_docking.catalog import node_specs
    from space_docking.models import NAME_SPEC
    if node == "bag_recorder":
        return None
    model = sc.node_params(node).get("model.name", NAME_SPEC.default)
    try:
        return node_specs(node, model)
    except ConfigError:
        return None


def _assign(ov: dict[str, dict[str, Any]], t: Target, value: Any) -> None:
    node = ov.setdefault(t.node, {})
    if t.index is None:
        node[t.param] = value
    else:
        arr = list(node.get(t.param, t.base))
        arr[t.index] = value
        node[t.param] = arr


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _relative(t: Target, entry: Mapping, what: str, err: _Where) -> bool:
    rel = entry.get("relative", False)
    if not isinstance(rel, bool):
        raise err(f"{what} '{t.name}': relative = {rel!r}: expected true or false")
    if rel:
        if t.kind() != "double":
            raise err(f"{what} '{t.name}': relative values need a double parameter; "
                      f"{t.node}.{t.param} is a {t.spec.type}")
        if not _is_number(t.base_scalar):
            raise err(f"{what} '{t.name}': relative values need the scenario's own value, "
                      "and it sets none")
    return rel


def _grid_values(t: Target, entry: Any, err: _Where) -> list[Any]:
    rel = False
    if isinstance(entry, Mapping):
        _keys(entry, GRID_KEYS, f"grid '{t.name}'", err)
        rel = _relative(t, entry, "grid", err)
        if ("values" in entry) == ("linspace" in entry):
            raise err(f"grid '{t.name}': expected one of 'values' (a list) or 'linspace' "
                      "([first, last, count])")
        if "linspace" in entry:
            ls = entry["linspace"]
            if not (isinstance(ls, list) and len(ls) == 3 and _is_number(ls[0])
                    and _is_number(ls[1]) and isinstance(ls[2], int)
                    and not isinstance(ls[2], bool) and ls[2] >= 1):
                raise err(f"grid '{t.name}': linspace = {ls!r}: expected [first, last, count] "
                          "with count an integer >= 1")
            if t.kind() != "double":
                raise err(f"grid '{t.name}': linspace needs a double parameter; "
                          f"{t.node}.{t.param} is a {t.spec.type}")
            values = [float(x) for x in np.linspace(float(ls[0]), float(ls[1]), ls[2])]
        else:
            values = entry["values"]
    else:
        values = entry
    if not isinstance(values, list):
        raise err(f"grid '{t.name}': expected a list of values, got {values!r}")
    if not values:
        raise err(f"grid '{t.name}': the list of values is empty")
    out = []
    for v in values:
        if rel and not _is_number(v):
            raise err(f"grid '{t.name}': relative value {v!r}: expected a number (a factor)")
        try:
            out.append(t.check(t.value_from(v, rel)))
        except ConfigError as e:
            raise err(f"grid '{t.name}': {e}") from None
    if len(set(map(repr, out))) != len(out):
        raise err(f"grid '{t.name}': the values repeat ({out!r})")
    return out


@dataclass(frozen=True)
class _Dist:
    target: Target
    kind: str                # uniform | normal
    a: float                 # lo | mean  (a factor when relative)
    b: float                 # hi | std
    bounds: tuple[float, float] | None
    relative: bool

    def sample(self, rng: np.random.Generator, err: _Where) -> float:
        if self.kind == "uniform":
            x = float(rng.uniform(self.a, self.b))
        else:
            for _ in range(MAX_REJECTIONS):
                x = float(rng.normal(self.a, self.b))
                if self.bounds is None or self.bounds[0] <= x <= self.bounds[1]:
                    break
            else:
                raise err(f"monte_carlo '{self.target.name}': bounds {list(self.bounds)} "
                          f"hold almost none of normal({self.a:g}, {self.b:g})")
        return float(self.target.value_from(x, self.relative))


def _draws(mc: Any, target, targets: dict[str, Target], err: _Where) -> list[dict[str, Any]]:
    if not isinstance(mc, Mapping):
        raise err("monte_carlo: expected a mapping with seed, draws and parameters")
    _keys(mc, MC_KEYS, "monte_carlo", err)
    for k in MC_KEYS:
        if k not in mc:
            raise err(f"monte_carlo: '{k}' is missing")
    seed, n = mc["seed"], mc["draws"]
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise err(f"monte_carlo seed = {seed!r}: expected an integer >= 0")
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise err(f"monte_carlo draws = {n!r}: expected an integer >= 1")
    params = mc["parameters"]
    if not isinstance(params, Mapping) or not params:
        raise err("monte_carlo parameters: expected a mapping of NODE.PARAM to a "
                  "distribution, e.g. {uniform: [0.8, 1.2], relative: true}")
    dists = []
    for key, entry in params.items():
        if key in targets:
            raise err(f"monte_carlo '{key}': also in the grid; vary it in one place")
        t = target(key, "monte_carlo")
        targets[key] = t
        dists.append(_dist(t, entry, err))
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        draw = {}
        for d in dists:
            draw[d.target.name] = d.sample(rng, err)
        out.append(draw)
    return out


def _pair(x) -> bool:
    return isinstance(x, list) and len(x) == 2 and all(_is_number(v) for v in x)


def _dist(t: Target, entry: Any, err: _Where) -> _Dist:
    what = f"monte_carlo '{t.name}'"
    if not isinstance(entry, Mapping):
        raise err(f"{what}: expected a distribution, e.g. {{uniform: [lo, hi]}} or "
                  "{normal: [mean, std], bounds: [lo, hi]}")
    _keys(entry, DIST_KEYS, what, err)
    if t.kind() != "double":
        raise err(f"{what}: a distribution needs a double parameter; {t.node}.{t.param} "
                  f"is a {t.spec.type}")
    rel = _relative(t, entry, "monte_carlo", err)
    kinds = [k for k in ("uniform", "normal") if k in entry]
    if len(kinds) != 1:
        raise err(f"{what}: expected one of 'uniform' ([lo, hi]) or 'normal' ([mean, std])")
    kind = kinds[0]
    ab = entry[kind]
    if not _pair(ab):
        raise err(f"{what}: {kind} = {ab!r}: expected two numbers "
                  + ("[lo, hi]" if kind == "uniform" else "[mean, std]"))
    a, b = float(ab[0]), float(ab[1])
    bounds = None
    if kind == "uniform":
        if not a < b:
            raise err(f"{what}: uniform [{a:g}, {b:g}]: expected lo < hi")
        if "bounds" in entry:
            raise err(f"{what}: a uniform distribution takes no bounds (its [lo, hi] are)")
        lo, hi = a, b
    else:
        if not b > 0:
            raise err(f"{what}: normal std = {b:g}: expected > 0")
        if "bounds" in entry:
            bd = entry["bounds"]
            if not _pair(bd) or not bd[0] < bd[1]:
                raise err(f"{what}: bounds = {bd!r}: expected [lo, hi] with lo < hi")
            bounds = (float(bd[0]), float(bd[1]))
        elif t.spec.min is not None or t.spec.max is not None:
            raise err(f"{what}: {t.node}.{t.param} has a range ({t.spec.range_text()}): "
                      "a normal distribution on it needs bounds: [lo, hi] inside it")
        lo, hi = bounds if bounds else (None, None)
    if lo is not None:
        for end in (lo, hi):
            try:
                t.check(t.value_from(end, rel))
            except ConfigError as e:
                raise err(f"{what}: the distribution reaches {end:g}"
                          + (" (relative)" if rel else "") + f", outside the range: {e}") \
                    from None
    return _Dist(t, kind, a, b, bounds, rel)


__all__ = ["Spec", "Case", "read_spec", "parse_spec"]
