"""A campaign case over DDS (``--dds``): ``space-docking launch`` in a child process, on a
ROS domain of its own.

The worker takes a domain lease from the allocator ``launch`` uses
(:func:`space_docking.domains.allocate_domain`; a lease is an ``flock`` held for the
case, so parallel cases on this machine never share a domain, nor share one with another
launch) and runs ``space-docking launch SCENARIO --out TMP --set NODE.PARAM=VALUE ...
--domain-id N --no-figures``: the same command, the same parameter checks, the same bag
and metrics as a user's launch (``TMP/metrics.json``; no figures, the case's folder is
removed). The child is told to
stop (SIGTERM, which makes launch stop its nodes) when the worker dies
(``PR_SET_PDEATHSIG``), so a killed campaign leaves no node behind.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from space_docking.errors import ConfigError, SimulationError
from space_docking.run import child_setup  # SIGTERM when the worker dies

LAUNCH_TIMEOUT = 3600.0
"""Wall time one launched case may take before it is stopped and recorded as an error [s]."""


def allocate():
    """A domain lease for one case from the allocator ``launch`` uses, never
    ``$ROS_DOMAIN_ID`` (parallel cases need domains of their own)."""
    from space_docking.domains import allocate_domain
    return allocate_domain(None, env={})


def _value_text(v: Any) -> str:
    """A --set VALUE that YAML reads back as the same value: floats by repr (every bit),
    with a '.0' in the mantissa (YAML 1.1 reads 1e-05 as a string, 1.0e-05 as a float)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        text = repr(v)
        mant, _, exp = text.partition("e")
        if exp and "." not in mant:
            text = f"{mant}.0e{exp}"
        return text
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value_text(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return str(v)


def launch_command(scenario, overrides, controller, out: Path, domain_id: int) -> list[str]:
    cmd = [sys.executable, "-m", "space_docking.cli", "launch", str(scenario.path),
           "--out", str(out), "--domain-id", str(domain_id), "--no-figures"]
    if controller:
        cmd += ["--controller", controller]
    for node, params in sorted(overrides.items()):
        for name, value in sorted(params.items()):
            cmd += ["--set", f"{node}.{name}={_value_text(value)}"]
    return cmd


def launch_case(scenario, overrides, controller):
    """Run one case over DDS; an object with ``metrics`` like ``simulate_scenario``'s
    result. ConfigError (exit 2) and SimulationError (other failures) carry the
    command's own last error line."""
    lease = allocate()
    tmp = Path(tempfile.mkdtemp(prefix="space_docking_campaign_dds_"))
    try:
        cmd = launch_command(scenario, overrides, controller, tmp / "run", lease.domain_id)
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE=os.environ.get(
            "ROS_AUTOMATIC_DISCOVERY_RANGE") or "LOCALHOST", PYTHONUNBUFFERED="1")
        env.pop("ROS_DOMAIN_ID", None)
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, env=env,
                               stdin=subprocess.DEVNULL, timeout=LAUNCH_TIMEOUT,
                               preexec_fn=child_setup)
        except subprocess.TimeoutExpired:
            raise SimulationError(f"the launched case took longer than {LAUNCH_TIMEOUT:g} s")
        lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
        last = lines[-1] if lines else f"exit code {r.returncode}"
        last = last.removeprefix("space-docking: error: ")
        if r.returncode == 2:
            raise ConfigError(last)
        if r.returncode != 0:
            raise SimulationError(last)
        metrics = json.loads((tmp / "run" / "metrics.json").read_text())
        for key in ("bag", "plant_report"):
            metrics.pop(key, None)
        return _Result(metrics, lease.domain_id)
    finally:
        lease.release()
        shutil.rmtree(tmp, ignore_errors=True)


class _Result:
    def __init__(self, metrics: dict, domain_id: int):
        self.metrics, self.domain_id = metrics, domain_id
