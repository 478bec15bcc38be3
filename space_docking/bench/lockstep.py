"""(b) lockstep: the docking loop over DDS; and the lockstep loop's profile."""
from __future__ import annotations

import json
import re
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Sequence

from space_docking.bench.common import SCENARIO
from space_docking.errors import ConfigError
from space_docking.bench.processes import ChildCpu, Workers


_COMPLETE = re.compile(r"run complete: t = ([\d.e+-]+) s, (\d+) steps.*?; (\d+) steps/s wall")
_PROGRESS = re.compile(r"\[(\d+\.\d+)\] \[[^\]]*plant_simulator\]: progress: t = ([\d.]+) /")


def plant_log_rates(text: str, dt: float) -> dict[str, Any]:
    """Steps per second from a plant log: its ``run complete`` line (first state to last)
    and the span between its first and last progress lines (steady state; ``window``:
    their wall-clock times and the steps between them)."""
    out: dict[str, Any] = {}
    m = _COMPLETE.search(text)
    if m:
        out["steps"] = int(m.group(2))
        out["steps_per_s"] = float(m.group(3))
    prog = [(float(a), float(b)) for a, b in _PROGRESS.findall(text)]
    if len(prog) >= 2 and prog[-1][0] > prog[0][0]:
        (w0, t0), (w1, t1) = prog[0], prog[-1]
        steps = round((t1 - t0) / dt)
        out["steady_steps_per_s"] = steps / (w1 - w0)
        out["window"] = {"epoch": [w0, w1], "steps": steps}
    return out


def _cpu_per_step(cpu: ChildCpu, rates: dict[str, Any], nodes: Sequence[str]
                  ) -> dict[str, float | None]:
    """CPU [us] each node's process used per step over the plant's steady window."""
    win = rates.get("window")
    if not win:
        return {}
    (t0, t1), steps = win["epoch"], win["steps"]
    return {node: cpu.per_event(node, t0, t1, steps) for node in nodes}


SCENARIO_3D = "space_robot3d_control2"  # issue 15: the Panda free flyer's loop


def bench_lockstep(w: Workers, s: dict[str, Any], record: bool,
                   aux_every: int | None = None, scenario: str = SCENARIO,
                   controller: str = "apm_control1", tag: str = "") -> dict[str, Any]:
    """The docking loop of ``scenario`` (its nodes the plant and ``controller``) as
    launched; ``aux_every``: the plant's ``publish.aux_every`` (None: the scenario's, every
    state; 0: joint_states only); ``tag``: a suffix of its working folder."""
    from space_docking.run import launch_scenario
    name = ("lockstep_recorded" if record else "lockstep") + (
        f"_aux{aux_every}" if aux_every is not None else "") + (
        f"_{scenario}" if scenario != SCENARIO else "") + tag
    duration = s["lockstep_duration"]
    plant = {"duration": duration}
    if aux_every is not None:
        plant["publish.aux_every"] = aux_every
    t0 = time.monotonic()
    with ChildCpu() as cpu:
        res = launch_scenario(scenario, w.workdir / name, overrides={"plant_simulator": plant},
                              record=record, domain_id=w.domain_id, timeout=600.0)
    wall = time.monotonic() - t0
    text = res.logs["plant_simulator"].read_text()
    if not res.ok:
        raise RuntimeError(f"the plant exited with {res.returncodes}: "
                           + " | ".join(text.strip().splitlines()[-3:]))
    out = {"scenario": scenario, "duration": duration, "dt": 0.01, "record": record,
           "aux_every": 1 if aux_every is None else aux_every,
           "launch_wall_time": wall, **plant_log_rates(text, 0.01)}
    out["cpu_per_step_us"] = _cpu_per_step(
        cpu, out, ["plant_simulator", controller] + (["bag_recorder"] if record else []))
    if "steps_per_s" not in out:
        raise RuntimeError("no 'run complete ... steps/s wall' line in the plant's log")
    if record and res.bag is not None:
        from space_docking.bag import read_bag
        bag = read_bag(res.bag)
        js = [t for t in bag.topics if t.endswith("/joint_states")]
        out["bag_joint_states"] = bag.topics[js[0]].message_count if js else 0
        cmd = [t for t in bag.topics if t.endswith("/effort_command")]
        out["bag_effort_commands"] = bag.topics[cmd[0]].message_count if cmd else 0
        out["bag_messages"] = bag.message_count
    return out


def bench_lockstep3d(w: Workers, s: dict[str, Any]) -> dict[str, Any]:
    """The 3-D loop (:data:`SCENARIO_3D`) against the JointState ping-pong of (a) in
    ``lockstep3d_rounds`` pairs run back to back (ping-pong, then the loop): each pair's
    ratio sees the machine in one state, and their median is the figure (issue 15 asks
    >= 0.8). On this VM one ping-pong and one loop a few minutes apart each moved by up to
    a third between runs. The loop's other figures are its first round's.

    Each side's rate leaves out its start alike: the ping-pong's its ``lockstep3d_warmup``
    round trips (a tenth), the loop's its steps before the plant's first progress line (a
    twentieth of the run: the loop's ``steady_steps_per_s``). The whole run's ratio (first
    state to last against the same ping-pong) is kept beside it, ``ratio_whole_run``."""
    from space_docking.bench.transport import bench_transport
    n = int(s["lockstep3d_rounds"])
    pp = dict(s, pingpong_round_trips=s["lockstep3d_round_trips"],
              pingpong_warmup=s["lockstep3d_warmup"])
    pairs, out = [], None
    for k in range(n):
        a = bench_transport(w, pp, f"pair3d_{k}")
        b = bench_lockstep(w, s, False, scenario=SCENARIO_3D, controller="apm_control2",
                           tag=f"_{k}")
        out = out or b
        if "steady_steps_per_s" not in b:
            raise RuntimeError("the 3-D loop's log has fewer than two progress lines: no "
                               "steady rate to set against the ping-pong's")
        rt = a["round_trips_per_s"]
        pairs.append({"round_trips_per_s": rt, "steps_per_s": b["steps_per_s"],
                      "steady_steps_per_s": b["steady_steps_per_s"],
                      "ratio": b["steady_steps_per_s"] / rt,
                      "ratio_whole_run": b["steps_per_s"] / rt})
    out = dict(out)
    ratios = sorted(p["ratio"] for p in pairs)
    out.update(pairs=pairs, ratio_median=statistics.median(ratios), ratio_min=ratios[0],
               ratio_max=ratios[-1], pair_round_trips=pp["pingpong_round_trips"],
               ratio_whole_run_median=statistics.median(p["ratio_whole_run"] for p in pairs))
    return out


PROFILED_LAWS = ("apm_control0", "apm_control1", "apm_control2")  # what loopprofile wraps


def profile_loop(workdir: Path, domain_id: int, duration: float = 40.0,
                 scenario: str = SCENARIO) -> list[dict[str, Any]]:
    """The lockstep docking loop of ``scenario`` (a plant and one APM controller: the
    planar one by default, ``space_robot3d_control2`` for the free flyer) with both nodes
    under :mod:`space_docking.loopprofile`: CPU time per call of each side's hot functions
    (``--profile-loop [SCENARIO]``)."""
    from space_docking.loopprofile import PREFIX
    from space_docking.run import dds_env, node_command, overrides_file, stop_processes
    from space_docking.scenario import load_scenario
    sc = load_scenario(scenario)
    laws = [n for n in sc.nodes if n != "plant_simulator"]
    if "plant_simulator" not in sc.nodes or len(laws) != 1 or laws[0] not in PROFILED_LAWS:
        raise ConfigError(f"--profile-loop {scenario}: the scenario runs {list(sc.nodes)}; "
                          f"expected plant_simulator and one of {', '.join(PROFILED_LAWS)}")
    workdir.mkdir(parents=True, exist_ok=True)
    extra = [overrides_file(workdir / "overrides.yaml", sc,
                            {"plant_simulator": {"duration": duration}})]
    env = dds_env(domain_id)
    procs: dict[str, subprocess.Popen] = {}
    logs = {n: workdir / f"profile_{n}.log" for n in (laws[0], "plant_simulator")}
    try:
        for node in logs:
            cmd = node_command(sc, node, extra)
            cmd = [sys.executable, "-m", "space_docking.loopprofile", node] + cmd[1:]
            procs[node] = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL,
                                           stderr=open(logs[node], "w"),
                                           stdin=subprocess.DEVNULL, start_new_session=True)
        if procs["plant_simulator"].wait(timeout=300) != 0:
            raise RuntimeError("the profiled plant failed: "
                               + logs["plant_simulator"].read_text()[-500:])
    finally:
        stop_processes(procs)
    rows = []
    for node, log in logs.items():
        rows += [json.loads(ln[len(PREFIX):]) for ln in log.read_text().splitlines()
                 if ln.startswith(PREFIX)]
    rate = plant_log_rates(logs["plant_simulator"].read_text(),
                           float(sc.node_params("plant_simulator").get("dt", 0.01)))
    rows.append({"name": "loop: steps per second", "calls": rate.get("steps", 0),
                 "steps_per_s": rate.get("steps_per_s")})
    return rows


def format_profile(rows: list[dict[str, Any]]) -> str:
    out = ["where the lockstep loop's time goes (CPU per call, in the running nodes):"]
    for r in rows:
        if "cpu_us_per_call" in r:
            out.append(f"  {r['name']:<62} {r['cpu_us_per_call']:8.1f} us  x {r['calls']}")
        else:
            out.append(f"  {r['name']:<62} {r.get('steps_per_s') or float('nan'):8.0f}")
    return "\n".join(out)
