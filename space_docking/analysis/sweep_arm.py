"""The six-joint arm's sweep: tracking on a pose path against the payload's variation.

``space-docking sweep --scenario mta6_alpha_sweep --out DIR [--quick]`` runs a scenario of
the six-joint arm (its ``ik_trajectory`` plans an ``attitude_sweep``) on the grid

- payload amplitude scale ``s`` (:data:`SCALES`: 0, 0.25, 0.5, 0.75, 1): every amplitude of
  the wind-tunnel model's variation (Table 9: mass, mass centre, inertia, offset angle)
  times ``s``, in the plant and in the controller's model, so ``s = 0`` is a constant
  payload and ``s = 1`` Table 9's; above 1.038 the mass would turn negative (refused);
- the four tracking controllers;
- the controller's model: ``nominal`` (the payload frozen at its constant part, the
  scenario's default) and ``matched`` (it knows the payload at every time).

40 cases of the scenario's 4 s at 1 kHz (``--quick``: s = 0 and 1, nominal, 1 s: 8 cases).
Each case is the in-process run of ``space-docking simulate`` with ``--set`` overrides,
through the same functions (``configs``, the ``ik_trajectory`` plan, ``sim.loop.simulate``,
``metrics_for``); the plan (kinematics only: the payload does not enter it) is made once
and shared. Each row of ``sweep.csv`` carries the ``simulate`` command that reproduces it,
and ``sweep.json`` each case's whole metrics (those of that command's ``metrics.json``).

Numbers per case (after the error window's start, 0.5 s, as ``simulate``'s metrics): the
worst joint's max error and the RMS of the joint error's norm ``sqrt(sum_j rms_j^2)``
[deg], the model's attitude and centre errors (max and RMS) [deg, mm], peak efforts per
joint [N m], the smallest position margin [deg], velocity and acceleration margins and the
samples beyond a limit. A case whose state stops being finite is ``diverged`` (its message
kept, its numbers NaN).
"""
from __future__ import annotations

import math
import shlex
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from space_docking.analysis.metrics import metrics_for
from space_docking.analysis.sweep import write_csv  # rows() of any sweep result
from space_docking.control import TRACKING_LAWS
from space_docking.errors import ConfigError, SimulationError
from space_docking.sim.config import configs
from space_docking.sim.loop import simulate

SCALES = (0.0, 0.25, 0.5, 0.75, 1.0)
CONTROLLERS = tuple(TRACKING_LAWS)  # pd, pd_feedforward, feedback_linearization, sliding_mode
MODELS = ("nominal", "matched")
AMPLITUDES = ("mass_amplitude", "com_amplitude", "inertia_amplitude", "offset_angle_amplitude")
"""The ``model.payload.*`` amplitudes the scale multiplies."""

QUICK = dict(scales=(0.0, 1.0), models=("nominal",), duration=1.0)
"""``--quick``: constant and Table 9 payload, nominal model, 1 s per case (8 cases)."""

_SHORT = {"pd_controller": "PD", "pd_feedforward_controller": "PD+FF",
          "feedback_linearization_controller": "FL", "sliding_mode_controller": "SMC"}


def is_arm_scenario(scenario) -> bool:
    """Whether ``scenario`` (a Scenario) is one of the six-joint arm's pose sweeps."""
    return ("ik_trajectory" in scenario.nodes and scenario.node_params("ik_trajectory").get(
        "trajectory.type") == "attitude_sweep")


@dataclass
class ArmCase:
    """One cell: payload amplitude ``scale``, ``controller`` (executable), ``model``
    (``nominal``/``matched``) and the ``--set`` overrides of ``simulate`` that make it."""

    scale: float
    controller: str
    model: str
    overrides: dict[str, dict[str, Any]]
    scenario: str

    def command(self) -> str:
        """The ``space-docking simulate`` command line of this case alone."""
        sets = [f"{node}.{k}={v!r}" if isinstance(v, float) else f"{node}.{k}={v}"
                for node, params in self.overrides.items() for k, v in params.items()]
        argv = ["space-docking", "simulate", self.scenario, "--controller", self.controller]
        for s in sets:
            argv += ["--set", s]
        return shlex.join(argv)


@dataclass
class ArmSweepResult:
    """Each case with its metrics (``None`` for a diverged case) and its row."""

    scenario: str
    scales: tuple
    controllers: tuple
    models: tuple
    joints: tuple
    cases: list
    metrics: list
    errors: list
    settings: dict = field(default_factory=dict)
    wall_time: float = 0.0

    def rows(self) -> list[dict[str, Any]]:
        return [_row(c, m, e, self.joints, self.settings)
                for c, m, e in zip(self.cases, self.metrics, self.errors)]

    def grid(self, key: str) -> np.ndarray:
        """The rows' number ``key`` on the grid ``(scales, controllers, models)``."""
        out = np.full((len(self.scales), len(self.controllers), len(self.models)), np.nan)
        for r in self.rows():
            out[self.scales.index(r["payload_scale"]), self.controllers.index(r["controller"]),
                self.models.index(r["model"])] = r[key]
        return out


def _controller_name(name: str) -> str:
    if name in TRACKING_LAWS:
        return name
    for exe, law in TRACKING_LAWS.items():
        if name.lower() in (law, _SHORT[exe].lower()):
            return exe
    raise ConfigError(f"sweep controller {name!r}: expected one of {', '.join(TRACKING_LAWS)}")


def arm_cases(scenario: str, scales: Sequence[float] = SCALES,
              controllers: Sequence[str] = CONTROLLERS, models: Sequence[str] = MODELS,
              duration: float | None = None) -> list[ArmCase]:
    """The cases, scale-major, then controller, then model; ``duration`` [s] (None: the
    scenario's) sets the plant's and the plan's duration."""
    from space_docking.scenario import load_scenario

    sc = load_scenario(scenario)
    if not is_arm_scenario(sc):
        raise ConfigError(f"sweep --scenario {scenario!r}: not a six-joint arm scenario "
                          "(its ik_trajectory has no trajectory.type attitude_sweep)")
    pc, _ = configs(sc)
    base = {a: float(pc.values[f"model.payload.{a}"]) for a in AMPLITUDES}
    cases = []
    for s in scales:
        s = float(s)
        if not (math.isfinite(s) and s >= 0.0):
            raise ConfigError(f"sweep payload scale {s!r}: expected a finite number >= 0")
        for ctrl in controllers:
            ctrl = _controller_name(ctrl)
            for m in models:
                if m not in MODELS:
                    raise ConfigError(f"sweep model {m!r}: expected one of {', '.join(MODELS)}")
                plant: dict[str, Any] = {}
                over: dict[str, dict[str, Any]] = {"plant_simulator": plant}
                if duration is not None:
                    plant["duration"] = float(duration)
                    over["ik_trajectory"] = {"planning.duration": float(duration)}
                ctl: dict[str, Any] = {"model_mismatch": m}
                if s != 1.0:
                    pay = {f"model.payload.{a}": s * v for a, v in base.items()}
                    plant.update(pay)
                    ctl.update(pay)
                over[ctrl] = ctl
                cases.append(ArmCase(s, ctrl, m, over, sc.name))
    return cases


def run_arm_case(case: ArmCase, reference=None):
    """``(metrics, None)`` of one case run as ``space-docking simulate`` runs it, or
    ``(None, message)`` when it diverged. ``reference``: the plan, when already made."""
    from space_docking.scenario import load_scenario
    from space_docking.tracking_run import reference_from_params

    sc = load_scenario(case.scenario).with_controller(case.controller)
    pc, cc = configs(sc, case.overrides)
    if reference is None:
        reference = reference_from_params({**sc.node_params("ik_trajectory"),
                                           **case.overrides.get("ik_trajectory", {})}, pc)
    try:
        traj = simulate(pc.model, cc.law, pc.q0, pc.v0, pc.dt, pc.steps * pc.dt, pc.substeps,
                        ref=reference, effort_limits=pc.effort_limits)
    except SimulationError as err:
        return None, str(err)
    return metrics_for(pc, cc, traj, reference), None


def run_arm_sweep(scenario: str, scales: Sequence[float] = SCALES,
                  controllers: Sequence[str] = CONTROLLERS, models: Sequence[str] = MODELS,
                  duration: float | None = None, progress=None) -> ArmSweepResult:
    """Every case of :func:`arm_cases` (module docstring for the numbers)."""
    from space_docking.scenario import load_scenario
    from space_docking.tracking_run import reference_from_params

    t0 = time.perf_counter()
    cases = arm_cases(scenario, scales, controllers, models, duration)
    sc = load_scenario(scenario)
    pc, _ = configs(sc, cases[0].overrides)
    reference = reference_from_params({**sc.node_params("ik_trajectory"),
                                       **cases[0].overrides.get("ik_trajectory", {})}, pc)
    metrics, errors = [], []
    for i, c in enumerate(cases):
        m, e = run_arm_case(c, reference)
        metrics.append(m)
        errors.append(e)
        if progress is not None:
            progress(i + 1, len(cases), c, m, e)
    settings = {"scenario": sc.name, "duration": pc.steps * pc.dt, "dt": pc.dt,
                "cases": len(cases), "amplitudes_scaled": [f"model.payload.{a}"
                                                           for a in AMPLITUDES],
                "plan_shared": True}
    return ArmSweepResult(sc.name, tuple(float(s) for s in scales),
                          tuple(_controller_name(c) for c in controllers), tuple(models),
                          tuple(pc.model.actuated_joints), cases, metrics, errors, settings,
                          time.perf_counter() - t0)


def _row(case: ArmCase, m: dict | None, err: str | None, joints, settings) -> dict[str, Any]:
    nan = float("nan")
    r: dict[str, Any] = {"payload_scale": case.scale, "controller": case.controller,
                         "model": case.model, "diverged": m is None}
    if m is None:
        r.update({k: nan for k in ("max_error_deg", "rms_error_norm_deg",
                                   "attitude_error_max_deg", "attitude_error_rms_deg",
                                   "centre_error_max_mm", "centre_error_rms_mm",
                                   "position_margin_min_deg", "velocity_margin_min",
                                   "acceleration_margin_min")})
        r.update({f"peak_effort_{j}_nm": nan for j in joints})
        r["limit_violation_samples"] = -1
    else:
        r["max_error_deg"] = float(max(m["max_error_deg"]))
        r["rms_error_norm_deg"] = float(math.sqrt(sum(x * x for x in m["rms_error_deg"])))
        r["attitude_error_max_deg"], r["attitude_error_rms_deg"] = m["attitude_error_deg"]
        r["centre_error_max_mm"], r["centre_error_rms_mm"] = m["position_error_mm"]
        r.update({f"peak_effort_{j}_nm": float(p) for j, p in zip(joints, m["peak_effort"])})
        r["position_margin_min_deg"] = float(min(m["position_margin_deg"]))
        r["velocity_margin_min"] = float(min(m["velocity_margin"]))
        r["acceleration_margin_min"] = float(min(m["acceleration_margin"]))
        r["limit_violation_samples"] = int(sum(sum(v) for v in m["limit_violations"].values()))
    r["duration_s"] = settings.get("duration")
    r["error"] = err or ""
    r["command"] = case.command()
    return r


# ------------------------------------------------------------------ output
def plot_arm_sweep(result: ArmSweepResult, path: Path) -> Path:
    """Joint error (RMS of the norm), attitude error and centre error (max) against the
    payload amplitude scale; one colour per controller, solid nominal, dashed matched."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 4.4), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3)
    s = np.asarray(result.scales)
    panels = (("rms_error_norm_deg", "joint error, RMS of the norm [deg]"),
              ("attitude_error_max_deg", "model attitude error, max [deg]"),
              ("centre_error_max_mm", "model centre error, max [mm]"))
    colours = [f"C{i}" for i in range(len(result.controllers))]
    for ax, (key, label) in zip(axes, panels):
        g = result.grid(key)
        for c, ctrl in enumerate(result.controllers):
            for m, model in enumerate(result.models):
                y = g[:, c, m]
                ax.plot(s, y, marker="o", ms=3, color=colours[c],
                        ls="-" if model == "nominal" else "--",
                        label=f"{_SHORT.get(ctrl, ctrl)} {model}")
        if np.nanmin(g) > 0:
            ax.set_yscale("log")
        ax.set_xlabel("payload amplitude scale (1 = Table 9)")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[-1].legend(fontsize=8, loc="best")
    st = result.settings
    fig.suptitle(f"Six-joint arm, {result.scenario}: tracking against the payload's variation "
                 f"({st['duration']:g} s per case at {1.0 / st['dt']:g} Hz, errors after 0.5 s)",
                 fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def write_outputs(result: ArmSweepResult, out: Path) -> dict[str, Path]:
    out = Path(out)
    files = {"csv": write_csv(result, out / "sweep.csv"),
             "figure": plot_arm_sweep(result, out / "sweep.png")}
    meta = {"settings": result.settings, "wall_time": result.wall_time,
            "scenario": result.scenario, "scales": list(result.scales),
            "controllers": list(result.controllers), "models": list(result.models),
            "joints": list(result.joints),
            "cases": [{"payload_scale": c.scale, "controller": c.controller, "model": c.model,
                       "command": c.command(), "error": e, "metrics": m}
                      for c, m, e in zip(result.cases, result.metrics, result.errors)]}
    from space_docking.jsonfile import write_json
    write_json(out / "sweep.json", meta)
    files["json"] = out / "sweep.json"
    return files


def cmd_arm_sweep(scenario: str, out: Path, quick: bool = False) -> int:
    from space_docking.progress import Progress
    cfg = dict(QUICK) if quick else {}
    bar: list[Progress] = []  # stderr: a bar on a terminal, a line per tenth otherwise

    def progress(i, n, c, m, e):
        if not bar:
            bar.append(Progress(n, "sweep", "cases", integer=True))
        state = "diverged" if m is None else f"attitude {m['attitude_error_deg'][0]:.3g} deg max"
        print(f"  [{i}/{n}] s = {c.scale:g} {_SHORT.get(c.controller, c.controller):5s} "
              f"{c.model:8s} {state}", flush=True)
        bar[0].update(i)

    res = run_arm_sweep(scenario, cfg.get("scales", SCALES), CONTROLLERS,
                        cfg.get("models", MODELS), cfg.get("duration"), progress=progress)
    if bar:
        bar[0].close()
    files = write_outputs(res, out)
    st = res.settings
    print(f"{st['cases']} case{'' if st['cases'] == 1 else 's'} of {res.scenario}, "
          f"{st['duration']:g} s each at "
          f"{1.0 / st['dt']:g} Hz, in process: {res.wall_time:.1f} s wall")
    print("wrote " + ", ".join(str(p) for p in files.values()))
    return 0


__all__ = ["AMPLITUDES", "ArmCase", "ArmSweepResult", "CONTROLLERS", "MODELS", "QUICK",
           "SCALES", "arm_cases", "cmd_arm_sweep", "is_arm_scenario", "plot_arm_sweep",
           "run_arm_case", "run_arm_sweep", "write_csv", "write_outputs"]
