"""``space-docking launch-file``: the generated ROS 2 launch file against a stand-in of the
launch API (launch and launch_ros are not installable here).

The file is executed with small fake ``launch``, ``launch_ros``, ``ament_index_python`` and
``lifecycle_msgs`` modules that record every action; the recorded nodes must be what
``space-docking launch`` starts (run.launch_plan and run.node_command): the same
executables in the same order, namespace, node names, params files in load order and
overrides. Controllers are LifecycleNodes; those started at once get a configure event and an
activate handler on configuring -> inactive, a switch's later controller none. Catches a
launch file that drifts from what launch runs, and shipped files left stale.
"""
import ast
import sys
import types
from pathlib import Path

import pytest

from space_docking.launch_file import REFERENCE_SCENARIOS, launch_file_text
from space_docking.run import launch_plan, node_command
from space_docking.scenario import config_dir, load_scenario
from space_docking.sim.config import configs

ROOT = Path(__file__).resolve().parent.parent


class Rec:
    """A recorded action: its kind and keyword arguments."""

    def __init__(self, kind, *args, **kwargs):
        self.kind, self.args, self.kwargs = kind, args, kwargs


def _stand_in(share: Path):
    def cls(kind):
        return lambda *a, **k: Rec(kind, *a, **k)
    mods = {
        "launch": {"LaunchDescription": lambda actions: Rec("LaunchDescription", actions)},
        "launch.actions": {k: cls(k) for k in ("DeclareLaunchArgument", "EmitEvent",
                                               "RegisterEventHandler")},
        "launch.events": {"matches_action": lambda node: ("matches", node)},
        "launch.substitutions": {"LaunchConfiguration": lambda name: ("config", name)},
        "launch_ros.actions": {"Node": cls("Node"), "LifecycleNode": cls("LifecycleNode")},
        "launch_ros.event_handlers": {"OnStateTransition": cls("OnStateTransition")},
        "launch_ros.events.lifecycle": {"ChangeState": cls("ChangeState")},
        "ament_index_python.packages": {"get_package_share_directory":
                                        lambda pkg: str(share)},
    }
    out = {}
    for name, attrs in mods.items():
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        out[name] = m
    for parent in ("launch_ros", "launch_ros.events", "ament_index_python"):
        out.setdefault(parent, types.ModuleType(parent))
    return out


@pytest.fixture
def run_launch_file(monkeypatch, tmp_path):
    share = tmp_path / "share"
    (share).mkdir()
    (share / "config").symlink_to(config_dir())

    def run(text):
        for name, mod in _stand_in(share).items():
            monkeypatch.setitem(sys.modules, name, mod)
        scope = {"__name__": "launch_file_under_test"}
        exec(compile(text, "generated.launch.py", "exec"), scope)
        return scope["generate_launch_description"]()
    return run


@pytest.mark.parametrize("name", ["space_robot_control2", "elbow_step",
                                  "space_robot_control2_hold"])
def test_launch_file_starts_what_launch_starts(name, run_launch_file):
    text = launch_file_text(name)
    ast.parse(text)
    desc = run_launch_file(text)
    actions = desc.args[0]
    nodes = [a for a in actions if a.kind in ("Node", "LifecycleNode")]
    sc = load_scenario(name)
    pc, cc = configs(sc)
    plan = launch_plan(sc, pc, cc, None, True)
    assert [n.kwargs["executable"] for n in nodes] == plan.order
    for n in nodes:
        k = n.kwargs
        assert k["package"] == "space_docking" and k["name"] == k["executable"]
        assert k["namespace"] == sc.namespace
        if k["name"] == "bag_recorder":
            (params,) = k["parameters"]
            assert params["output"] == ("config", "bag")
            assert params["topics"] == plan.recorder["topics"]
            continue
        # the params files launch passes, in order, then its overrides
        cmd = node_command(sc, k["name"])
        files = [cmd[i + 1] for i, a in enumerate(cmd) if a == "--params-file"]
        *given, ov = k["parameters"]
        assert [Path(f).resolve() for f in given] == [Path(f).resolve() for f in files]
        expected = dict(plan.overrides.get(k["name"], {}))
        if k["name"] in plan.lifecycle and k["name"] not in sc.settings.get("switch.activate",
                                                                               ()):
            expected["autostart"] = False
        assert ov == expected
        assert n.kind == ("LifecycleNode" if k["name"] in plan.lifecycle else "Node")
    # lifecycle events: configure + activate-on-inactive for each controller started at once
    managed = [n for n in nodes if n.kind == "LifecycleNode"
               and n.kwargs["name"] not in sc.settings.get("switch.activate", ())]
    events = [a for a in actions if a.kind == "EmitEvent"]
    handlers = [a for a in actions if a.kind == "RegisterEventHandler"]
    assert len(events) == len(handlers) == len(managed)
    for node, ev, h in zip(managed, events, handlers):
        change = ev.kwargs["event"]
        assert change.kwargs["lifecycle_node_matcher"] == ("matches", node)
        assert change.kwargs["transition_id"] == 1  # TRANSITION_CONFIGURE
        on = h.args[0]
        assert on.kwargs["target_lifecycle_node"] is node
        assert (on.kwargs["start_state"], on.kwargs["goal_state"]) == ("configuring", "inactive")
        assert on.kwargs["entities"][0].kwargs["event"].kwargs["transition_id"] == 3  # ACTIVATE


def test_shipped_launch_files_are_current():
    for name in REFERENCE_SCENARIOS:
        shipped = (ROOT / "launch" / f"{name}.launch.py").read_text()
        assert shipped == launch_file_text(name), f"launch/{name}.launch.py is stale: run " \
            f"space-docking launch-file {name} --out launch/{name}.launch.py"
