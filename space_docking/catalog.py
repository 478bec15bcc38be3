"""The package's nodes and their parameter specs, in one place, without ROS.

``space-docking params NODE``, ``run NODE`` and ``--set NODE.PARAM=VALUE`` all ask
this module which nodes exist and what each one declares, so a node name or a
parameter name that is not known is refused the same way everywhere, with the
closest known name (:mod:`space_docking.names`).
"""
from __future__ import annotations

from typing import Any, Iterable, Mapping

from space_docking.control import APM_LAWS, LAWS, TRACKING_LAWS
from space_docking.errors import ConfigError
from space_docking.names import did_you_mean
from space_docking.params import ParamSpec, check

NODE_NAMES: tuple[str, ...] = ("plant_simulator",) + APM_LAWS + ("bag_recorder", "ik_trajectory") \
    + tuple(TRACKING_LAWS)
"""Every node executable of the package (the console scripts of setup.py's NODES)."""

NODE_ROLES = {
    "plant_simulator": "the plant: integrates the model, publishes the state and /clock",
    "apm_control0": "APM control 0 (no damping term; the baseline)",
    "apm_control1": "APM control 1: damping through the generalized Jacobian",
    "apm_control2": "APM control 2: a potential with a desired speed schedule",
    "bag_recorder": "records topics into a rosbag2 MCAP bag",
    "ik_trajectory": "plans a joint trajectory by inverse kinematics (elbow)",
    "pd_controller": "PD (+ gravity) trajectory tracking",
    "pd_feedforward_controller": "PD + feedforward trajectory tracking",
    "feedback_linearization_controller": "feedback linearization (computed torque)",
    "sliding_mode_controller": "sliding mode trajectory tracking",
}

# The recorder declares these itself (nodes/bag_recorder.py); they are repeated here as
# specs so that `params bag_recorder` and `--set bag_recorder.X=...` know them without ROS.
RECORDER_SPECS = (
    ParamSpec("output", "string", description="bag folder to create (metadata.yaml and "
              "<folder>_0.mcap); must not exist or be empty (launch sets it: OUT/bag)"),
    ParamSpec("topics", "string_array", description="topics to record; relative names "
              "resolve in the node's namespace (launch sets every topic of the run)"),
    ParamSpec("metadata", "string", "{}", "JSON object of string -> string, written as the "
              "MCAP metadata record space_docking"),
    ParamSpec("chunk_size", "int", 64 * 1024, "MCAP chunk size", "bytes", min=1024,
              max=1 << 30),
    ParamSpec("flush_period", "double", 1.0, "the chunk in progress is written and fsynced "
              "this often (wall time)", "s", min=0.01, max=60.0),
)


def unknown_node(node: str, known: Iterable[str] = NODE_NAMES, what: str = "node") -> ConfigError:
    known = list(known)
    return ConfigError(f"{what} {node!r} is not a node of space_docking{did_you_mean(node, known)}"
                       f"; nodes: {', '.join(known)}")


def node_specs(node: str, model_name: str = "space_robot") -> tuple[ParamSpec, ...]:
    """Every parameter node ``node`` declares, for a plant of model ``model_name``."""
    from space_docking.sim.config import controller_specs, plant_specs
    if node == "plant_simulator":
        return plant_specs(model_name)
    if node in LAWS:
        return controller_specs(node, model_name)
    if node == "ik_trajectory":
        from space_docking.tracking_run import trajectory_specs
        return trajectory_specs(model_name if model_name != "space_robot" else "elbow_2dof")
    if node == "bag_recorder":
        return RECORDER_SPECS
    raise unknown_node(node)


def command_line_value(spec: ParamSpec, value: Any) -> Any:
    """A value typed on the command line, as the parameter's type wants it.

    An integer literal for a double (``gains.kp=200``) is that double; in a list of
    doubles each integer is. Nothing else is converted: a string stays a string and a
    bool a bool. (Params files keep rcl's strictness: there ``200`` is an integer.)
    """
    def num(x):
        return float(x) if isinstance(x, int) and not isinstance(x, bool) else x
    if spec.type == "double":
        return num(value)
    if spec.type == "double_array" and isinstance(value, (list, tuple)):
        return [num(x) for x in value]
    return value


def check_overrides(scenario, overrides: Mapping[str, Mapping[str, Any]] | None,
                    extra_nodes: Iterable[str] = ()) -> dict[str, dict[str, Any]]:
    """The overrides (``--set NODE.PARAM=VALUE``) for ``scenario``, checked and typed.

    Refused, in one line naming the closest known name: a node the scenario does not
    run (the run would ignore it), a parameter the node does not declare, a value of
    the wrong type or out of range. ``extra_nodes``: nodes the caller starts beside the
    scenario's own (``bag_recorder`` when a launch records).
    """
    from space_docking.models import NAME_SPEC
    runs = list(dict.fromkeys(list(scenario.nodes) + list(extra_nodes)))
    out: dict[str, dict[str, Any]] = {}
    for node, params in (overrides or {}).items():
        params = dict(params or {})
        first = next(iter(params), "PARAM")
        if node not in runs:
            if node in LAWS:
                why = f"; to run it instead of the scenario's controller: --controller {node}"
            elif node in NODE_NAMES:
                why = "; the scenario does not start it"
            else:
                why = ""
            raise ConfigError(f"--set {node}.{first}: scenario '{scenario.name}' runs no node "
                              f"'{node}'{did_you_mean(node, runs)}; its nodes: "
                              f"{', '.join(runs)}{why}")
        model = {**scenario.node_params(node), **params}.get("model.name", NAME_SPEC.default)
        specs = {s.name: s for s in node_specs(node, model)}
        typed: dict[str, Any] = {}
        for pname, value in params.items():
            spec = specs.get(pname)
            if spec is None:
                raise ConfigError(f"--set {node}.{pname}: parameter '{pname}' of {node} is not "
                                  f"a known parameter{did_you_mean(pname, specs)}; "
                                  f"`space-docking params {node}` lists them")
            value = command_line_value(spec, value)
            try:
                check(spec, value)
            except ConfigError as err:
                raise ConfigError(f"--set {node}.{pname}: {err}") from None
            typed[pname] = value
        out[node] = typed
    return out


__all__ = ["NODE_NAMES", "NODE_ROLES", "RECORDER_SPECS", "node_specs", "check_overrides",
           "command_line_value", "unknown_node"]
