"""Reports of in-process runs (``space-docking simulate``): the figures a launch's report has.

``simulate --out DIR`` writes ``metrics.json``, ``trajectory.npz`` and ``run.json`` (the
scenario and every resolved parameter, as a bag's metadata holds them), then the same
figures :mod:`space_docking.analysis.report` draws from a bag. ``space-docking report
DIR`` on such a folder redraws them from ``run.json`` and ``trajectory.npz`` alone.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from space_docking.analysis.from_bag import RecordedRun
from space_docking.analysis.metrics import metrics_for
from space_docking.analysis.report import Report, docking_figures, generic_figures, \
    tracking_figures
from space_docking.errors import ConfigError
from space_docking.jsonfile import write_json
from space_docking.sim.config import controller_config, plant_config
from space_docking.sim.loop import Trajectory
from space_docking.tracking_run import reference_from_params

RUN_FILE = "run.json"
TRAJECTORY_FILE = "trajectory.npz"


def run_description(res, overrides: dict | None = None) -> dict[str, Any]:
    """What ``run.json`` holds about an in-process run (a :class:`~space_docking.run.RunResult`)."""
    sc = res.scenario
    ik = None
    if "ik_trajectory" in sc.nodes:
        ik = {**sc.node_params("ik_trajectory"), **(overrides or {}).get("ik_trajectory", {})}
    return {"scenario": sc.name, "scenario_path": str(sc.path), "namespace": sc.namespace,
            "controller": res.controller.name, "plant_parameters": res.plant.values,
            "controller_parameters": res.controller.values, "trajectory_parameters": ik}


def write_run_file(out: Path, res, overrides: dict | None = None) -> Path:
    path = Path(out) / RUN_FILE
    write_json(path, run_description(res, overrides))
    return path


def is_sim_folder(path: Path) -> bool:
    path = Path(path)
    return path.is_dir() and (path / RUN_FILE).is_file() and (path / TRAJECTORY_FILE).is_file()


def _reference(desc: dict, pc):
    params = desc.get("trajectory_parameters")
    if not params:
        return None
    return reference_from_params(params, pc)


def recorded_run(res, folder: Path) -> RecordedRun:
    """An in-process run as the report functions take it (a complete run: no bag flags)."""
    return RecordedRun(Path(folder), res.trajectory, res.plant, res.controller,
                       {"scenario": res.scenario.name, "controller": res.controller.name,
                        "namespace": res.scenario.namespace}, False, False, 0)


def load_sim_folder(folder: Path) -> tuple[RecordedRun, Any]:
    """``(run, reference or None)`` from a ``simulate`` output folder."""
    folder = Path(folder)
    try:
        desc = json.loads((folder / RUN_FILE).read_text())
        data = np.load(folder / TRAJECTORY_FILE)
    except (OSError, ValueError) as err:
        raise ConfigError(f"simulate folder '{folder}': cannot read {RUN_FILE} or "
                          f"{TRAJECTORY_FILE} ({err})") from None
    pc = plant_config(desc["plant_parameters"])
    cc = controller_config(desc["controller"], desc["controller_parameters"])
    info = {k[len("info_"):]: data[k] for k in data.files if k.startswith("info_")}
    traj = Trajectory(tuple(str(n) for n in data["joint_names"]),
                      tuple(pc.model.actuated_joints), data["t"], data["q"], data["v"],
                      data["tau"], info, True, "")
    meta = {"scenario": desc.get("scenario", folder.name), "controller": desc["controller"],
            "namespace": desc.get("namespace", "")}
    return RecordedRun(folder, traj, pc, cc, meta, False, False, 0), _reference(desc, pc)


def figures_for(run: RecordedRun, ref, out: Path) -> list[Path]:
    """The figures ``report`` draws for a bag of this run (docking or tracking, then joints)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    figures: list[Path] = []
    title = run.metadata.get("scenario", out.name)
    if run.controller is not None and "target.pose" in run.controller.values:
        docking_figures(run, out, figures, title)
    elif ref is not None:
        tracking_figures(run, ref, out, figures, title)
    generic_figures(run, out, figures, title)
    return figures


def report_sim_folder(folder: Path, out: Path) -> Report:
    """``metrics.json`` and figures into ``out`` from a ``simulate`` output folder."""
    run, ref = load_sim_folder(folder)
    metrics = metrics_for(run.plant, run.controller, run.trajectory, ref)
    metrics.update({"simulate_folder": str(folder), "sim_time": run.sim_time,
                    "states": int(run.trajectory.t.size)})
    figures = figures_for(run, ref, out)
    write_json(Path(out) / "metrics.json", metrics)
    return Report(Path(out), metrics, figures, [])


__all__ = ["write_run_file", "is_sim_folder", "load_sim_folder", "figures_for",
           "report_sim_folder", "recorded_run", "run_description"]
