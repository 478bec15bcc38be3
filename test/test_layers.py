"""The package's layers: no module imports a layer above it (read from the source, no import).

Every module under ``space_docking/`` is parsed with :mod:`ast`; every import it makes,
at the top or inside a function (a lazy import cannot hide a cycle), relative or absolute,
is mapped to its layer. A module may import its own group and any group of a lower rank;
never a group of the same rank (siblings stay apart) or a higher one. The order, lowest
first (also stated in ``space_docking/__init__.py``):

====  ==========================================================================
rank  groups
====  ==========================================================================
0     core: ``space_docking`` itself, ``errors``, ``params``, ``cpu_awake``, ``jsonfile``,
      ``names``, ``domains``, ``se3``, ``progress``, ``transport``
1     ``bag`` (rosbag2 files) | ``control`` (the laws)
2     ``scenario`` (scenario and params YAML files)
3     ``models`` (plant models)
4     ``planning`` (trajectories, IK, the JointTable and its message conversion)
5     ``sim`` (integration, the loop, plant and controller configurations)
6     ``tracking_run`` (the elbow runs' reference and metrics) | ``preflight`` (inspect)
7     ``analysis`` (metrics, bags read back, reports, the sweep) | ``nodes`` (ROS nodes) |
      ``catalog`` (the configuration catalogue) | ``rostools`` (topic and param verbs)
8     ``run`` (a scenario in process or as node processes)
9     ``demo`` | ``loopprofile`` | ``paramdoc`` (parameters page) | ``campaign`` |
      ``launch_file`` (ROS 2 launch files from a scenario)
10    ``bench`` | ``cli``
====  ==========================================================================

Catches: a numerical module reaching into ``nodes/`` (as ``tracking_run`` once imported
``table_from_message`` from ``nodes/tracking_controllers.py``), ``analysis/`` and
``run.py`` importing each other (``metrics_for``, ``write_json``, ``configs`` once lived in
``run.py``), a lazy import inside a function that closes a cycle, a new module no layer
names, and the numerical layers importing rclpy or ROS message packages at all.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "space_docking"

LAYERS: list[tuple[int, str, tuple[str, ...]]] = [
    (0, "core", ("space_docking", "space_docking.errors", "space_docking.params",
                 "space_docking.cpu_awake", "space_docking.jsonfile", "space_docking.names",
                 "space_docking.domains", "space_docking.se3", "space_docking.progress",
                 "space_docking.transport")),
    (1, "bag", ("space_docking.bag",)),
    (1, "control", ("space_docking.control",)),
    (2, "scenario", ("space_docking.scenario",)),
    (3, "models", ("space_docking.models",)),
    (4, "planning", ("space_docking.planning",)),
    (5, "sim", ("space_docking.sim",)),
    (6, "tracking_run", ("space_docking.tracking_run",)),
    (6, "preflight", ("space_docking.preflight",)),
    (7, "analysis", ("space_docking.analysis",)),
    (7, "nodes", ("space_docking.nodes",)),
    (7, "catalog", ("space_docking.catalog",)),
    (7, "rostools", ("space_docking.rostools",)),
    (8, "run", ("space_docking.run",)),
    (9, "demo", ("space_docking.demo",)),
    (9, "loopprofile", ("space_docking.loopprofile",)),
    (9, "paramdoc", ("space_docking.paramdoc",)),
    (9, "campaign", ("space_docking.campaign",)),
    (9, "launch_file", ("space_docking.launch_file",)),
    (10, "bench", ("space_docking.bench",)),
    (10, "cli", ("space_docking.cli",)),
]
NUMERICAL = ("core", "control", "scenario", "models", "planning", "sim", "tracking_run",
             "preflight")
ROS_PACKAGES = ("rclpy", "builtin_interfaces", "sensor_msgs", "geometry_msgs", "nav_msgs",
                "std_msgs", "trajectory_msgs", "rosgraph_msgs", "rosbag2_py")


def layer_of(module: str) -> tuple[int, str] | None:
    """(rank, group) of a ``space_docking`` module: the longest prefix a layer names."""
    best = None
    for rank, group, prefixes in LAYERS:
        for prefix in prefixes:
            exact = prefix == "space_docking"
            if module == prefix or (not exact and module.startswith(prefix + ".")):
                if best is None or len(prefix) > best[0]:
                    best = (len(prefix), rank, group)
    return None if best is None else best[1:]


def module_name(path: Path, root: Path = PACKAGE) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, root: Path = PACKAGE) -> list[tuple[int, str]]:
    """(line, module) of every import in ``path``, top level or not; for ``from X import
    name`` also ``X.name`` (``from space_docking import bench`` imports the bench)."""
    mod = module_name(path, root)
    package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.append((node.lineno, target))
            out += [(node.lineno, f"{target}.{a.name}") for a in node.names if a.name != "*"]
    return out


def violations(root: Path = PACKAGE) -> list[str]:
    bad: dict[tuple[str, int, str], str] = {}  # one line per (module, line, layer)
    for path in sorted(root.rglob("*.py")):
        mod = module_name(path, root)
        own = layer_of(mod)
        if own is None:
            bad[(mod, 0, "")] = f"{mod}: in no layer (add it to LAYERS)"
            continue
        rank, group = own
        for line, target in imports_of(path, root):
            top = target.split(".")[0]
            if group in NUMERICAL and top in ROS_PACKAGES:
                bad[(mod, line, top)] = f"{mod}:{line}: numerical layer {group} imports {target}"
            if top != "space_docking":
                continue
            other = layer_of(target)
            if other is None or other[1] == group:
                continue
            if other[0] >= rank:
                bad.setdefault((mod, line, other[1]), f"{mod}:{line} ({group}, rank {rank}) imports "
                               f"{target} ({other[1]}, rank {other[0]})")
    return list(bad.values())


def test_every_module_is_in_a_layer_and_imports_only_below_it():
    assert violations() == []


def test_the_check_sees_an_upward_import_even_inside_a_function(tmp_path):
    """The check itself: a copy of two modules with an upward lazy import is caught."""
    pkg = tmp_path / "space_docking"
    (pkg / "sim").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sim" / "__init__.py").write_text("")
    (pkg / "sim" / "loop.py").write_text(
        "def f():\n    from ..nodes.common import spin_node\n    return spin_node\n")
    (pkg / "run.py").write_text("from space_docking.sim import loop\n")
    found = violations(pkg)
    assert len(found) == 1 and "space_docking.sim.loop:2" in found[0] \
        and "space_docking.nodes.common" in found[0], found


@pytest.mark.parametrize("module, layer", [
    ("space_docking.tracking_run", "tracking_run"), ("space_docking.nodes.wire", "nodes"),
    ("space_docking", "core"), ("space_docking.bench.workers", "bench"),
    ("space_docking.planning.messages", "planning")])
def test_layer_of(module, layer):
    assert layer_of(module)[1] == layer
