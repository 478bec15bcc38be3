"""A Dask worker in another network namespace (standing in for another host) joined to a
scheduler on this one gives the same table as the cases run alone.

The test makes its own namespace and veth pair with addresses of its own
(10.213.N.1/30 here, 10.213.N.2/30 there); the scheduler listens on the veth's host
side only, the worker on its namespace side; traffic goes between those two addresses.
Processes and the namespace are removed on every exit path (try/finally, the namespace
deleted with its veth end). Needs root and ``ip netns``; skipped otherwise.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from space_docking.run import simulate_scenario  # noqa: E402

SPEC = """\
scenario: space_robot_control2
set:
  plant_simulator.duration: 10.0
grid:
  apm_control2.gains.kp: [120.0, 180.0, 240.0]
metrics: [min_signed_distance, final_distance, peak_speed]
success: {min_signed_distance: "> -1e-4"}
"""


def _ip(*args, check=True):
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10,
                          check=check)


@pytest.fixture
def netns():
    """(namespace, host address, namespace address); everything removed afterwards."""
    if os.geteuid() != 0:
        pytest.skip("needs root for ip netns")
    n = os.getpid() % 250 + 1
    ns, host_if, ns_if = f"sdcamp{n}", f"sdca{n}", f"sdcb{n}"
    host_ip, ns_ip = f"10.213.{n}.1", f"10.213.{n}.2"
    _ip("netns", "del", ns, check=False)
    _ip("link", "del", host_if, check=False)
    try:
        try:
            _ip("netns", "add", ns)
        except subprocess.CalledProcessError as err:
            pytest.skip(f"ip netns add failed: {err.stderr.strip()}")
        _ip("link", "add", host_if, "type", "veth", "peer", "name", ns_if)
        _ip("link", "set", ns_if, "netns", ns)
        _ip("addr", "add", f"{host_ip}/30", "dev", host_if)
        _ip("link", "set", host_if, "up")
        _ip("-n", ns, "addr", "add", f"{ns_ip}/30", "dev", ns_if)
        _ip("-n", ns, "link", "set", ns_if, "up")
        _ip("-n", ns, "link", "set", "lo", "up")
        yield ns, host_ip, ns_ip
    finally:
        _ip("netns", "del", ns, check=False)
        _ip("link", "del", host_if, check=False)


def _stop(p: subprocess.Popen) -> None:
    if p.poll() is None:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(5)


def test_worker_in_another_namespace_gives_the_same_table(tmp_path, netns):
    """Catches a case that depends on the client's files or process (the scenario must
    travel with the job), and parameters lost on the way: every case runs on the worker
    over there (its address in each record) and the table equals the runs made alone."""
    ns, host_ip, ns_ip = netns
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    procs = []
    try:
        sched = subprocess.Popen(
            [sys.executable, "-m", "dask", "scheduler", "--host", host_ip, "--port", "0",
             "--no-dashboard", "--scheduler-file", str(sched_file)],
            stdout=open(tmp_path / "scheduler.log", "w"), stderr=subprocess.STDOUT, env=env)
        procs.append(sched)
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            assert sched.poll() is None, (tmp_path / "scheduler.log").read_text()
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith(f"tcp://{host_ip}:")
        worker = subprocess.Popen(
            ["ip", "netns", "exec", ns, sys.executable, "-m", "dask", "worker", address,
             "--host", ns_ip, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
             "--death-timeout", "30"],
            stdout=open(tmp_path / "worker.log", "w"), stderr=subprocess.STDOUT, env=env)
        procs.append(worker)
        spec = tmp_path / "c.yaml"
        spec.write_text(SPEC)
        out = tmp_path / "out"
        r = subprocess.run([sys.executable, "-m", "space_docking.cli", "campaign", str(spec),
                            "--out", str(out), "--scheduler", address, "--connect-timeout",
                            "60", "--no-figures"], capture_output=True, text=True,
                           timeout=300, env=env)
        assert r.returncode == 0, r.stderr + (tmp_path / "worker.log").read_text()
    finally:
        for p in reversed(procs):
            _stop(p)
    records = [json.loads(p.read_text()) for p in sorted((out / "cases").glob("*.json"))]
    assert len(records) == 3
    assert all(rec["worker"].startswith(f"tcp://{ns_ip}:") for rec in records), \
        [rec["worker"] for rec in records]
    table = json.loads((out / "results.json").read_text())["cases"]
    for row in table:
        alone = simulate_scenario("space_robot_control2", {
            "plant_simulator": {"duration": 10.0},
            "apm_control2": {"gains.kp": row["apm_control2.gains.kp"]}}).metrics
        for m in ("min_signed_distance", "final_distance", "peak_speed"):
            assert row[m] == alone[m], m
