"""One case of a campaign, run where a Dask worker runs it (or anywhere): a pure function.

:func:`run_case` takes a :class:`Job` (the scenario as read, with its parameters, so a
worker needs no files) and returns the case's record: its parameters, the metrics kept,
the outcome and why, the wall time. Nothing a case does stops the campaign:

- ``success`` / ``failure``: the run ended and the success rule held / did not (the
  reason lists the conditions that failed);
- ``error``: the run stopped (a divergence, a slant leaving its stroke: a
  :class:`SimulationError`, or any other exception), the reason is its message;
- ``invalid``: this combination of parameters is refused by the node's configure step
  (each value alone passed the spec's checks).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from typing import Any, Mapping

from space_docking.campaign.rules import Condition, failed, metric_value
from space_docking.errors import ConfigError, SimulationError

OUTCOMES = ("success", "failure", "error", "invalid")


@dataclass(frozen=True)
class Job:
    """What a worker needs for one case (picklable, no file paths needed)."""

    index: int
    scenario: Any                        # space_docking.scenario.Scenario
    controller: str | None
    overrides: dict[str, dict[str, Any]]
    parameters: dict[str, Any]
    metrics: list[str] | None
    success: tuple[Condition, ...]
    dds: bool = False                    # over DDS (space-docking launch), else in process


def _clean(x: Any) -> Any:
    """JSON-ready: numpy scalars to floats, tuples to lists, non-finite floats to None."""
    if hasattr(x, "tolist") and not isinstance(x, (list, tuple)):
        x = x.tolist()
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def keep(metrics: Mapping[str, Any], names: list[str] | None) -> dict[str, Any]:
    if names is None:
        return {k: _clean(v) for k, v in metrics.items()}
    return {n: _clean(metric_value(metrics, n)) for n in names}


def simulate_case(scenario, overrides, controller):
    """The in-process run, as ``space-docking simulate --set ...`` does it."""
    from space_docking.run import simulate_scenario
    return simulate_scenario(scenario, overrides, controller)


def run_case(job: Job) -> dict[str, Any]:
    """Run one case; every outcome is a record, never an exception."""
    t0, c0 = time.perf_counter(), time.process_time()
    metrics: dict[str, Any] = {}
    outcome, reason, domain = "error", "", None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # overflow on the way to a blow-up
            if job.dds:
                from space_docking.campaign.dds import launch_case
                res = launch_case(job.scenario, job.overrides, job.controller)
                domain = res.domain_id
            else:
                res = simulate_case(job.scenario, job.overrides, job.controller)
        metrics = res.metrics
        bad = failed(job.success, metrics)
        outcome = "failure" if bad else "success"
        reason = "; ".join(bad)
    except ConfigError as err:
        outcome, reason = "invalid", str(err)
    except SimulationError as err:
        outcome, reason = "error", str(err)
    except Exception as err:  # noqa: BLE001 - a case's crash is its outcome
        outcome, reason = "error", f"{type(err).__name__}: {err}"
    return {
        "case": job.index,
        "parameters": _clean(job.parameters),
        "controller": job.controller,
        "outcome": outcome,
        "reason": reason,
        "metrics": keep(metrics, job.metrics) if metrics else
        ({n: None for n in job.metrics} if job.metrics else {}),
        "wall_time": time.perf_counter() - t0,
        "cpu_time": time.process_time() - c0,
        "worker": _worker_address(),
        **({"domain_id": domain} if job.dds else {}),
    }


def _worker_address() -> str | None:
    """The Dask worker running this (its address), None outside a worker."""
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return None


def probe(spec) -> dict[str, list[str]]:
    """Run the base scenario (with ``set``) for two steps per controller: the metric names
    it gives, so ``metrics`` and ``success`` can be checked before any case runs.

    Raises ConfigError when the base itself does not configure.
    """
    from space_docking.sim.config import configs
    out = {}
    for law in spec.controllers or [spec.controller]:
        sc = spec.scenario.with_controller(law) if law else spec.scenario
        pc, _ = configs(sc, spec.fixed)
        ov = {k: dict(v) for k, v in spec.fixed.items()}
        ov.setdefault("plant_simulator", {})["duration"] = 2 * pc.dt
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                res = simulate_case(sc, ov, law)
        except SimulationError:
            continue
        out[law] = sorted(res.metrics)
    return out


def check_metrics(spec, names_by_law: Mapping[str, list[str]]) -> None:
    """Every kept metric and every metric of the rule is one the runs give."""
    if not names_by_law:
        return
    known = set.intersection(*(set(v) for v in names_by_law.values()))
    wanted = [(m, "metrics") for m in spec.metrics or []] + \
        [(c.metric, "success") for c in spec.success]
    for name, where in wanted:
        base = name.split("[", 1)[0]
        if base not in known:
            where_file = f"'{spec.path.name}'" if spec.path else "(text)"
            raise ConfigError(f"campaign spec {where_file}: {where}: metric '{name}' is not "
                              f"one the runs give; they give {', '.join(sorted(known))}")
