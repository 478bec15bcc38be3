"""Tracking error against trajectory frequency: the four elbow controllers, matched and nominal.

``space-docking sweep --out DIR`` runs Eq. (89) at 20 frequencies from 0.1 to 2 Hz for
each tracking controller with the matched model (the controller knows the time-varying
payload) and the nominal one (payload frozen at its constant part), 160 cases of 25 s at
1 kHz, and writes ``sweep.csv``, ``sweep.png`` and ``sweep.json`` (settings, timings).

Every case is the ``elbow_sine`` scenario with overrides (frequency, duration, the
controller and its ``model_mismatch``), configured by the same functions as
``space-docking simulate``, so one case can be reproduced on its own::

    space-docking simulate elbow_sine --controller sliding_mode_controller \\
        --set ik_trajectory.trajectory.sinusoid.frequency=0.5 \\
        --set ik_trajectory.planning.duration=25.0 --set plant_simulator.duration=25.0 ...

Definitions:

- steady-state error of a joint: ``max |q - qd|`` over the control instants with
  ``t >= steady_after`` (5 s of 25 s: the start from rest, off the path in velocity, has
  died out for every stable case by then); also its RMS over the same samples;
- the rate policy is ``ignore``: above 0.385 Hz the reference exceeds Table 10's rate
  limits (the sweep shows the controllers, not the planner's refusal); the CSV and the
  figure say so;
- a case whose state stops being finite is ``diverged`` (its errors are NaN).

:func:`run_sweep` runs the cases either batched (default: all cases advance together,
one law call per controller and step on ``(cases, 2)`` arrays, the plant integrated for
every case at once) or case by case (the in-process ``simulate`` loop of each case); the
two give the same numbers (to round-off). :func:`benchmark` times both.

``space-docking sweep --scenario mta6_alpha_sweep`` (a six-joint arm scenario) runs the
arm's own grid instead: :mod:`space_docking.analysis.sweep_arm`.
"""
from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from space_docking.control import TRACKING_LAWS, law_specs, tracking
from space_docking.errors import ConfigError, SimulationError
from space_docking.planning import interpolate
from space_docking.sim.integrate import rk4_step
from space_docking.sim.config import configs
from space_docking.sim.loop import apply_limits, simulate, step_time
from space_docking.tracking_run import reference_from_params

SCENARIO = "elbow_sine"
FREQUENCIES = tuple(float(f) for f in np.round(np.linspace(0.1, 2.0, 20), 10))  # [Hz]
CONTROLLERS = tuple(TRACKING_LAWS)  # pd, pd_feedforward, feedback_linearization, sliding_mode
MODELS = ("matched", "nominal")
DURATION = 25.0      # [s] per case
DT = 1e-3            # [s] control period (1 kHz), also the look-up table's period
STEADY_AFTER = 5.0   # [s] steady state: samples with t >= 5 s
RATE_POLICY = "ignore"

QUICK = dict(frequencies=(0.1, 0.3, 0.5, 1.0, 2.0), duration=8.0, steady_after=STEADY_AFTER)
"""``--quick``: 5 frequencies, 8 s per case (40 cases)."""

_SHORT = {"pd_controller": "PD", "pd_feedforward_controller": "PD+FF",
          "feedback_linearization_controller": "FL", "sliding_mode_controller": "SMC"}


# ------------------------------------------------------------------ cases
@dataclass
class SweepCase:
    """One run: ``frequency`` [Hz], ``controller`` (executable name), ``model``
    (``matched``/``nominal``) and its validated configuration."""

    frequency: float
    controller: str
    model: str
    plant: Any       # PlantConfig
    control: Any     # ControllerConfig
    reference: Any   # TrackingReference
    ik_params: dict = field(default_factory=dict)  # the ik_trajectory node's parameters


def _controller_name(name: str) -> str:
    if name in TRACKING_LAWS:
        return name
    for exe, law in TRACKING_LAWS.items():
        if name.lower() in (law, _SHORT[exe].lower()):
            return exe
    raise ConfigError(f"sweep controller {name!r}: expected one of {', '.join(TRACKING_LAWS)}")


def sweep_cases(frequencies: Sequence[float] = FREQUENCIES,
                controllers: Sequence[str] = CONTROLLERS, models: Sequence[str] = MODELS,
                duration: float = DURATION, dt: float = DT,
                scenario: str = SCENARIO) -> list[SweepCase]:
    """The cases of a sweep, frequency-major, from ``scenario`` with overrides."""
    from space_docking.scenario import load_scenario

    base = load_scenario(scenario)
    refs: dict[float, Any] = {}
    cases = []
    for f in frequencies:
        f = float(f)
        for ctrl in controllers:
            ctrl = _controller_name(ctrl)
            sc = base.with_controller(ctrl)
            for m in models:
                if m not in MODELS:
                    raise ConfigError(f"sweep model {m!r}: expected one of {', '.join(MODELS)}")
                ik = {"trajectory.type": "sinusoid", "trajectory.sinusoid.frequency": f,
                      "planning.duration": float(duration), "planning.dt": float(dt),
                      "planning.rate_policy": RATE_POLICY}
                overrides = {"plant_simulator": {"duration": float(duration), "dt": float(dt)},
                             "ik_trajectory": ik, ctrl: {"model_mismatch": m}}
                pc, cc = configs(sc, overrides)
                params = {**sc.node_params("ik_trajectory"), **ik}
                if f not in refs:  # one plan per frequency, shared by its cases
                    refs[f] = reference_from_params(params, pc)
                cases.append(SweepCase(f, ctrl, m, pc, cc, refs[f], params))
    return cases


# ------------------------------------------------------------------ results
@dataclass
class CaseResult:
    """Steady-state numbers of one case, per joint [deg, deg, N m]."""

    max_error_deg: np.ndarray
    rms_error_deg: np.ndarray
    peak_effort: np.ndarray
    diverged: bool


@dataclass
class SweepResult:
    """Results on the grid ``frequencies x controllers x models``; arrays of shape
    ``(F, C, M, 2)`` (per joint) or ``(F, C, M)``."""

    frequencies: tuple
    controllers: tuple
    models: tuple
    joints: tuple
    max_error_deg: np.ndarray
    rms_error_deg: np.ndarray
    peak_effort: np.ndarray
    diverged: np.ndarray
    settings: dict = field(default_factory=dict)
    wall_time: float = 0.0
    batched: bool = True

    def rows(self) -> list[dict[str, Any]]:
        """One dict per case (the CSV's rows)."""
        out = []
        j0, j1 = self.joints
        f_max = self.settings.get("max_frequency")
        for i, f in enumerate(self.frequencies):
            for c, ctrl in enumerate(self.controllers):
                for m, model in enumerate(self.models):
                    e, r, p = (self.max_error_deg[i, c, m], self.rms_error_deg[i, c, m],
                               self.peak_effort[i, c, m])
                    out.append({
                        "frequency_hz": f, "controller": ctrl, "model": model,
                        "max_error_deg": float(np.max(e)),
                        f"max_error_{j0}_deg": float(e[0]), f"max_error_{j1}_deg": float(e[1]),
                        f"rms_error_{j0}_deg": float(r[0]), f"rms_error_{j1}_deg": float(r[1]),
                        f"peak_effort_{j0}_nm": float(p[0]), f"peak_effort_{j1}_nm": float(p[1]),
                        "diverged": bool(self.diverged[i, c, m]),
                        "within_rate_limits": bool(f_max is None or f <= f_max),
                        "rate_policy": self.settings.get("rate_policy", RATE_POLICY),
                        "steady_state_after_s": self.settings.get("steady_after"),
                        "duration_s": self.settings.get("duration"),
                        "dt_s": self.settings.get("dt"),
                    })
        return out


def _window_metrics(t, err, tau, steady_after) -> CaseResult:
    win = np.asarray(t) >= steady_after
    e = np.abs(err[win])
    return CaseResult(np.degrees(e.max(axis=0)), np.degrees(np.sqrt(np.mean(err[win] ** 2,
                                                                             axis=0))),
                      np.abs(tau).max(axis=0), False)


def _nan_result(n: int = 2) -> CaseResult:
    nan = np.full(n, np.nan)
    return CaseResult(nan, nan.copy(), nan.copy(), True)


# ------------------------------------------------------------------ case by case
def run_case(case: SweepCase, steady_after: float = STEADY_AFTER) -> CaseResult:
    """One case with the in-process loop (:func:`space_docking.sim.loop.simulate`)."""
    pc, cc = case.plant, case.control
    try:
        traj = simulate(pc.model, cc.law, pc.q0, pc.v0, pc.dt, pc.steps * pc.dt, pc.substeps,
                        ref=case.reference, effort_limits=pc.effort_limits)
    except SimulationError:
        return _nan_result()
    return _window_metrics(traj.t, traj.info["error"], traj.tau, steady_after)


# ------------------------------------------------------------------ batched
class _CaseModels:
    """The controller models of a batch, evaluated together.

    Each case's model is one of a few distinct ones (``matched``, ``nominal``); at a time
    ``t`` their lumped parameters (:meth:`ElbowArm.dyn_params`) are computed once and
    spread to the cases, so ``mass_matrix``, ``coriolis``, ``coriolis_matrix`` and
    ``gravity`` (what the tracking laws call) run on ``(cases, 2)`` arrays with each case
    seeing exactly its own model's numbers.
    """

    def __init__(self, models: Sequence[Any], keys: Sequence[Any]):
        unique: dict[Any, int] = {}
        self.models = []
        index = []
        for m, k in zip(models, keys):
            if k not in unique:
                unique[k] = len(self.models)
                self.models.append(m)
            index.append(unique[k])
        self.index = np.asarray(index)
        # a constant payload gives the same parameters at every time (x + 0 sin = x)
        self._constant = [m.dyn_params(0.0) if m.payload.is_constant else None
                          for m in self.models]
        self._t = None
        self._p = None

    def params(self, t):
        if self._t is None or self._t != t:
            ps = [c if c is not None else m.dyn_params(t)
                  for m, c in zip(self.models, self._constant)]
            self._p = type(ps[0])(*(np.asarray([getattr(p, f) for p in ps],
                                               dtype=float)[self.index]
                                    for f in ps[0]._fields))
            self._t = t
        return self._p

    def view(self, sl: slice) -> "_GroupModel":
        return _GroupModel(self, sl)


class _GroupModel:
    """The models of a contiguous slice of the batch (one controller's cases)."""

    def __init__(self, models: _CaseModels, sl: slice):
        from space_docking.models import elbow
        self._elbow = elbow
        self._models, self._sl = models, sl
        self._t, self._p = None, None

    def _params(self, t):
        if self._t is None or self._t != t:
            p = self._models.params(t)
            self._p = type(p)(*(x[self._sl] for x in p))
            self._t = t
        return self._p

    def mass_matrix(self, q, t=0.0):
        return self._elbow.mass_matrix_of(self._params(t), q)

    def coriolis(self, q, v, t=0.0):
        return self._elbow.coriolis_of(self._params(t), q, v)

    def coriolis_matrix(self, q, v, t=0.0):
        return self._elbow.coriolis_matrix_of(self._params(t), q, v)

    def gravity(self, q, t=0.0):
        return self._elbow.gravity_of(self._params(t), q)


def _model_key(cc) -> tuple:
    return tuple(sorted((k, v) for k, v in cc.values.items()
                        if k.startswith("model.") or k == "model_mismatch"))


def _gains_key(cc) -> tuple:
    return (cc.name,) + tuple((s.name, cc.values[s.name]) for s in law_specs(cc.name))


def _cached_plant(model):
    """The plant with its lumped parameters cached per time (the four RK4 stages call
    them eight times at three distinct times); the same numbers, fewer evaluations."""
    from space_docking.models.elbow import ElbowArm
    if type(model) is not ElbowArm:
        return model

    class CachedElbow(ElbowArm):
        _cache_t, _cache_p = None, None

        def dyn_params(self, t=0.0):
            if isinstance(t, float) and self._cache_t == t:
                return self._cache_p
            p = super().dyn_params(t)
            if isinstance(t, float):
                self._cache_t, self._cache_p = t, p
            return p

    return CachedElbow(**model._init_kwargs)  # noqa: SLF001 - same constructor arguments


def run_batched(cases: Sequence[SweepCase], steady_after: float = STEADY_AFTER,
                progress: Callable[[float], None] | None = None) -> list[CaseResult]:
    """Every case at once: same plant configuration required, controllers and their
    models (and references) may differ per case. ``progress(t)`` is called with the sim
    time [s] reached, every hundredth of the run and at its end."""
    if not cases:
        return []
    pc0 = cases[0].plant
    for c in cases:
        pc = c.plant
        if (pc.dt_ns, pc.steps, pc.substeps) != (pc0.dt_ns, pc0.steps, pc0.substeps) or \
                pc.values != pc0.values:
            raise ConfigError("run_batched: every case needs the same plant configuration "
                              f"(case {c.frequency} Hz {c.controller} {c.model} differs)")
    # contiguous groups: one law call per controller (and gains) and step
    keyed = sorted(range(len(cases)), key=lambda i: _gains_key(cases[i].control))
    order = np.asarray(keyed)
    sorted_cases = [cases[i] for i in keyed]
    models = _CaseModels([c.control.model for c in sorted_cases],
                         [_model_key(c.control) for c in sorted_cases])
    groups = []
    start = 0
    for i in range(1, len(sorted_cases) + 1):
        if i == len(sorted_cases) or _gains_key(sorted_cases[i].control) != \
                _gains_key(sorted_cases[start].control):
            sl = slice(start, i)
            cc = sorted_cases[start].control
            gains = {s.name: cc.values[s.name] for s in law_specs(cc.name)}
            groups.append((sl, tracking.build_law(TRACKING_LAWS[cc.name], gains,
                                                  models.view(sl))))
            start = i
    # references: every table interpolated at every control instant, once
    dt_ns, steps, substeps = pc0.dt_ns, pc0.steps, pc0.substeps
    T = np.array([step_time(k, dt_ns) for k in range(steps + 1)])
    tables, tab_index = [], []
    for c in sorted_cases:
        ids = [id(t) for t in tables]
        if id(c.reference.table) not in ids:
            tables.append(c.reference.table)
            ids.append(id(c.reference.table))
        tab_index.append(ids.index(id(c.reference.table)))
    tab_index = np.asarray(tab_index)
    R = [np.stack(arrs, axis=1) for arrs in zip(*(interpolate(tab, T) for tab in tables))]
    # R[i]: (K + 1, tables, 2) for positions, velocities, accelerations

    plant = _cached_plant(pc0.model)
    B = len(sorted_cases)
    Q = np.array([c.plant.q0 for c in sorted_cases], dtype=float)
    V = np.array([c.plant.v0 for c in sorted_cases], dtype=float)
    TAU = np.zeros((B, 2))
    E = np.zeros((B, 2))
    emax, esq = np.zeros((B, 2)), np.zeros((B, 2))
    n_win = 0
    peak = np.zeros((B, 2))
    h = dt_ns * 1e-9 / substeps
    lim = pc0.effort_limits
    every = max(1, steps // 100)
    with np.errstate(all="ignore"):
        for k in range(steps + 1):
            t = float(T[k])
            if progress is not None and (k % every == 0 or k == steps):
                progress(t)
            rq, rv, ra = (r[k][tab_index] for r in R)
            for sl, law in groups:
                tau, info = law(t, Q[sl], V[sl], (rq[sl], rv[sl], ra[sl]))
                TAU[sl] = tau
                E[sl] = info["error"]
            if t >= steady_after:
                emax = np.maximum(emax, np.abs(E))
                esq += E * E
                n_win += 1
            np.maximum(peak, np.abs(TAU), out=peak)
            if k == steps:
                break
            tau = apply_limits(TAU, lim)
            for i in range(substeps):
                Q, V = rk4_step(plant, t + i * h, Q, V, tau, h)
    # a state that stopped being finite stays so (NaN propagates): checking at the end
    # finds the cases the case-by-case loop stops with a SimulationError
    diverged = ~(np.isfinite(Q).all(axis=1) & np.isfinite(V).all(axis=1))
    results: list[CaseResult | None] = [None] * B
    for j, i in enumerate(order):
        if diverged[j]:
            results[i] = _nan_result()
        else:
            results[i] = CaseResult(np.degrees(emax[j]),
                                    np.degrees(np.sqrt(esq[j] / max(n_win, 1))),
                                    peak[j].copy(), False)
    return results  # type: ignore[return-value]


# ------------------------------------------------------------------ the sweep
def run_sweep(frequencies: Sequence[float] = FREQUENCIES,
              controllers: Sequence[str] = CONTROLLERS, models: Sequence[str] = MODELS,
              duration: float = DURATION, dt: float = DT, batched: bool = True,
              steady_after: float = STEADY_AFTER, scenario: str = SCENARIO,
              progress: Callable[[float], None] | None = None) -> SweepResult:
    """Max and RMS steady-state tracking error on Eq. (89) for every
    ``frequency x controller x model`` (module docstring for the definitions).
    ``progress(t)``: the sim time [s] reached (batched), or ``duration`` times the share of
    cases done (case by case)."""
    t0 = time.perf_counter()
    controllers = tuple(_controller_name(c) for c in controllers)
    cases = sweep_cases(frequencies, controllers, models, duration, dt, scenario)
    t_setup = time.perf_counter() - t0
    if not 0.0 <= steady_after < duration:
        raise ConfigError(f"steady_after = {steady_after:g} s: expected within [0, duration "
                          f"= {duration:g} s)")
    if batched:
        results = run_batched(cases, steady_after, progress)
    else:
        results = []
        for i, c in enumerate(cases):
            results.append(run_case(c, steady_after))
            if progress is not None:
                progress(duration * (i + 1) / len(cases))
    F, C, M = len(frequencies), len(controllers), len(models)
    shape = (F, C, M)
    max_e, rms_e, peak = (np.empty(shape + (2,)) for _ in range(3))
    div = np.zeros(shape, dtype=bool)
    for idx, (case, res) in enumerate(zip(cases, results)):
        i, rest = divmod(idx, C * M)
        c, m = divmod(rest, M)
        max_e[i, c, m], rms_e[i, c, m], peak[i, c, m] = (res.max_error_deg, res.rms_error_deg,
                                                         res.peak_effort)
        div[i, c, m] = res.diverged
    settings = {"scenario": scenario, "duration": float(duration), "dt": float(dt),
                "steady_after": float(steady_after), "rate_policy": RATE_POLICY,
                "max_frequency": _max_frequency(cases),
                "cases": len(cases), "setup_time": t_setup}
    return SweepResult(tuple(float(f) for f in frequencies), controllers, tuple(models),
                       tuple(cases[0].plant.model.actuated_joints), max_e, rms_e, peak, div,
                       settings, time.perf_counter() - t0, batched)


def _max_frequency(cases) -> float | None:
    """The largest Eq. (89) frequency within Table 10's rate limits [Hz].

    On the same path, joint velocities scale with ``f`` and accelerations with ``f^2``,
    so the unclamped factor ``k = max(peak_v / v_max, sqrt(peak_a / a_max))`` of a plan
    over one whole period gives ``f_max = f / k`` (a plan's own ``max_frequency`` is only
    that when ``k >= 1``: below, its required scale is clamped at 1).
    """

    c = cases[0]
    period = 1.0 / c.frequency
    p = reference_from_params({**c.ik_params, "planning.duration": period}).plan
    lim = p.limits
    k = max(float(np.max(p.peak_velocity / lim.velocity)),
            float(np.max(np.sqrt(p.peak_acceleration / lim.acceleration))))
    return float(p.frequency / k) if k > 0 else None


# ------------------------------------------------------------------ output
def write_csv(result, path: Path) -> Path:
    """``result.rows()`` (a list of dicts, one per case) as CSV, floats to 6 digits."""
    rows = result.rows()
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    return path


def plot_sweep(result: SweepResult, path: Path) -> Path:
    """Max steady-state error (worst joint) against frequency, one panel per model."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    s = result.settings
    fig = Figure(figsize=(11, 4.8), constrained_layout=True)
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(result.models), sharey=True, squeeze=False)[0]
    f = np.asarray(result.frequencies)
    for m, (ax, model) in enumerate(zip(axes, result.models)):
        for c, ctrl in enumerate(result.controllers):
            e = np.max(result.max_error_deg[:, c, m], axis=-1)
            ax.semilogy(f, e, marker="o", ms=3, label=_SHORT.get(ctrl, ctrl))
            bad = result.diverged[:, c, m]
            if bad.any():
                ax.plot(f[bad], np.full(bad.sum(), ax.get_ylim()[1]), "x", color="k")
        if s.get("max_frequency"):
            ax.axvline(s["max_frequency"], color="0.4", ls="--", lw=1)
            ax.text(s["max_frequency"], 0.02, " Table 10 rate limit", rotation=90,
                    transform=ax.get_xaxis_transform(), va="bottom", fontsize=8, color="0.3")
        ax.set_title(f"controller model: {model}"
                     + (" (time-varying payload known)" if model == "matched"
                        else " (payload's constant part)"))
        ax.set_xlabel("trajectory frequency f [Hz]")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("max steady-state error, worst joint [deg]")
    axes[-1].legend(loc="lower right")
    fig.suptitle("Elbow arm on Eq. (89): max steady-state tracking error against frequency\n"
                 f"{s['duration']:g} s per case at {1.0 / s['dt']:g} Hz, steady state = "
                 f"t >= {s['steady_after']:g} s; rate_policy {s['rate_policy']}: beyond the "
                 "dashed line the reference exceeds Table 10's rate limits", fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path


def write_outputs(result: SweepResult, out: Path) -> dict[str, Path]:
    out = Path(out)
    files = {"csv": write_csv(result, out / "sweep.csv"),
             "figure": plot_sweep(result, out / "sweep.png")}
    meta = {"settings": result.settings, "wall_time": result.wall_time,
            "batched": result.batched, "frequencies": list(result.frequencies),
            "controllers": list(result.controllers), "models": list(result.models),
            "joints": list(result.joints)}
    (out / "sweep.json").write_text(json.dumps(meta, indent=2) + "\n")
    files["json"] = out / "sweep.json"
    return files


# ------------------------------------------------------------------ benchmark
def benchmark(quick: bool = False, loop_cases: int = 4, loop_duration: float = 2.0
              ) -> dict[str, Any]:
    """Wall and CPU times [s] of the batched sweep and of the case-by-case loop
    (``loop_cases`` cases of ``loop_duration`` s, extrapolated to the same sweep)."""
    cfg = dict(QUICK) if quick else {}
    freqs = cfg.get("frequencies", FREQUENCIES)
    duration = cfg.get("duration", DURATION)
    c0 = time.process_time()
    res = run_sweep(freqs, duration=duration,
                    steady_after=cfg.get("steady_after", STEADY_AFTER))
    cpu = time.process_time() - c0
    n_cases = len(freqs) * len(CONTROLLERS) * len(MODELS)
    steps = int(round(duration / DT))
    some = sweep_cases(freqs[:1], CONTROLLERS[:loop_cases], MODELS[:1], loop_duration, DT)
    c0, t0 = time.process_time(), time.perf_counter()
    for c in some:
        run_case(c, steady_after=0.0)
    loop, loop_cpu = time.perf_counter() - t0, time.process_time() - c0
    n_loop = len(some) * int(round(loop_duration / DT))
    return {"cases": n_cases, "duration": duration, "steps_per_case": steps,
            "batched_wall_time": res.wall_time, "batched_cpu_time": cpu,
            "batched_setup_time": res.settings["setup_time"],
            "batched_per_case_step_us": 1e6 * res.wall_time / (n_cases * steps),
            "loop_cases_timed": len(some), "loop_duration": loop_duration,
            "loop_wall_time": loop, "loop_cpu_time": loop_cpu,
            "loop_per_case_step_us": 1e6 * loop / n_loop,
            "loop_extrapolated_wall_time": loop / n_loop * n_cases * steps,
            "loop_extrapolated_cpu_time": loop_cpu / n_loop * n_cases * steps,
            "speedup_wall": (loop / n_loop * n_cases * steps) / res.wall_time,
            "speedup_cpu": (loop_cpu / n_loop * n_cases * steps) / cpu}


# ------------------------------------------------------------------ command
def cmd_sweep(args) -> int:
    """``space-docking sweep --out DIR [--quick] [--scenario NAME]``: the elbow's frequency
    sweep on ``elbow_sine`` (the default), or a six-joint arm scenario's payload sweep
    (:mod:`space_docking.analysis.sweep_arm`)."""
    from space_docking.analysis import sweep_arm
    from space_docking.scenario import load_scenario

    scenario = getattr(args, "scenario", None) or SCENARIO
    if scenario != SCENARIO:
        sc = load_scenario(scenario)
        if not sweep_arm.is_arm_scenario(sc):
            raise ConfigError(f"sweep --scenario {scenario!r}: expected {SCENARIO} (the elbow's "
                              "frequency sweep) or a six-joint arm scenario whose ik_trajectory "
                              "plans an attitude_sweep (mta6_alpha_sweep, mta6_beta_sweep)")
        return sweep_arm.cmd_arm_sweep(scenario, Path(args.out), getattr(args, "quick", False))
    from space_docking.progress import Progress
    cfg = dict(QUICK) if getattr(args, "quick", False) else {}
    duration = cfg.get("duration", DURATION)
    bar = Progress(duration, "sweep", "s of sim time")  # stderr: a bar on a terminal
    res = run_sweep(cfg.get("frequencies", FREQUENCIES), duration=duration,
                    steady_after=cfg.get("steady_after", STEADY_AFTER), progress=bar.update)
    bar.close()
    files = write_outputs(res, Path(args.out))
    print(f"{res.settings['cases']} cases, {res.settings['duration']:g} s each at "
          f"{1.0 / res.settings['dt']:g} Hz, batched: {res.wall_time:.1f} s wall")
    for c, ctrl in enumerate(res.controllers):
        for m, model in enumerate(res.models):
            e = np.max(res.max_error_deg[:, c, m], axis=-1)
            print(f"  {_SHORT.get(ctrl, ctrl):6s} {model:8s} max error "
                  + " ".join(f"{x:.3g}" for x in e) + " deg")
    print("wrote " + ", ".join(str(p) for p in files.values()))
    return 0


__all__ = ["CONTROLLERS", "DURATION", "DT", "FREQUENCIES", "MODELS", "STEADY_AFTER",
           "SweepCase", "SweepResult", "benchmark", "cmd_sweep", "plot_sweep", "run_batched",
           "run_case", "run_sweep", "sweep_cases", "write_csv", "write_outputs"]
