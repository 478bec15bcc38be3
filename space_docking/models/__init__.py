"""Plant models: kinematics and dynamics in pure numpy (no ROS).

Stable API (scripts, benchmarks and tests use these two):

- :func:`build_model` ``(name, params)``: the model from the dotted parameter
  names and values the plant node receives (the ``model.*`` entries are used;
  other plant parameters are ignored here, unknown ``model.*`` names raise).
- :func:`load_model` ``(params_file)``: the model a params file describes for
  ``plant_simulator``.

Every model has ``joint_names``, ``actuated_joints``, ``mass_matrix(q, t)``,
``bias(q, v, t)``, ``forward_dynamics(q, v, tau, t)``, ``end_effector(q, t)``,
``task_jacobian(q, t)``; free-floating ones also ``momentum(q, v)``.
"""
from __future__ import annotations

import importlib
from typing import Any, Mapping

from space_docking.errors import ConfigError
from space_docking.params import ParamSpec, resolve, subtree
from space_docking.scenario import node_params_from_files

# name -> module with SPECS (relative names) and build(values)
REGISTRY = {
    "space_robot": "space_docking.models.space_robot",
    "elbow_2dof": "space_docking.models.elbow",
    "vgt_truss": "space_docking.models.truss",
    "urdf": "space_docking.models.urdf",
}

NAME_SPEC = ParamSpec("model.name", "string", "space_robot", "plant model",
                      choices=tuple(REGISTRY))


def model_module(name: str):
    """The module of model ``name``; ConfigError naming the choices when unknown."""
    if name not in REGISTRY:
        raise ConfigError(f"parameter 'model.name' = {name!r}: expected one of "
                          + ", ".join(REGISTRY))
    try:
        return importlib.import_module(REGISTRY[name])
    except ModuleNotFoundError as err:
        raise ConfigError(f"parameter 'model.name' = {name!r}: this model is not "
                          f"available in this version ({err})") from None


def model_specs(name: str) -> tuple[ParamSpec, ...]:
    """The model's parameter specs with their full dotted names (``model.*``)."""
    mod = model_module(name)
    return (NAME_SPEC,) + tuple(
        ParamSpec(**{**spec.__dict__, "name": f"model.{spec.name}"}) for spec in mod.SPECS)


def build_model(name: str, params: Mapping[str, Any] | None = None):
    """Model ``name`` from parameters (dotted names; ``model.`` prefix optional)."""
    params = dict(params or {})
    given = {k: v for k, v in params.items() if k.startswith("model.")}
    if not given:  # plain names, as a script would write them
        given = {f"model.{k}": v for k, v in params.items()}
    given.setdefault("model.name", name)
    if given["model.name"] != name:
        raise ConfigError(f"parameter 'model.name' = {given['model.name']!r} disagrees "
                          f"with the model asked for, {name!r}")
    values = resolve(model_specs(name), given, where=f"model {name}")
    return model_module(name).build(subtree(values, "model"))


def load_model(params_file: str, node: str = "plant_simulator"):
    """The model that ``params_file`` (a ROS 2 params or scenario file) gives ``node``."""
    params = node_params_from_files([params_file], node)
    return build_model(params.get("model.name", NAME_SPEC.default), params)
