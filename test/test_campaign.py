"""Campaigns on Dask: the table against runs made alone, a diverging case as an outcome,
SIGKILL / SIGTERM of the command (no worker left, resume runs only what is missing).

Each case is a short docking run (seconds of simulated time, well under 1 s of wall).
"""
from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("distributed")
psutil = pytest.importorskip("psutil")

from space_docking.campaign.engine import run_campaign  # noqa: E402
from space_docking.campaign.spec import read_spec  # noqa: E402
from space_docking.errors import SimulationError  # noqa: E402
from space_docking.run import simulate_scenario  # noqa: E402
from space_docking.scenario import load_scenario  # noqa: E402

DIVERGING = """\
scenario: space_robot_control1
set:
  plant_simulator.duration: 8.0
grid:
  plant_simulator.dt: [0.01, 0.1]          # 0.1 s hold: diverges within 2.5 s
  plant_simulator.initial_positions[3]: [0.75, 0.80]
metrics: [min_signed_distance, final_distance, docking_time, peak_effort]
success: {min_signed_distance: "> 0.5"}
"""


def test_table_equals_each_case_run_alone_and_a_divergence_is_an_outcome(tmp_path):
    """Catches a parameter applied to the wrong node or array element, rows mixed up
    between cases, metrics lost on the way back from the workers, a float rounded in the
    CSV, and a diverging case that stops the campaign instead of being recorded.

    The reference runs are built here by hand from the row's values (not from the spec's
    cases): the scenario's initial_positions with element 3 replaced."""
    f = tmp_path / "c.yaml"
    f.write_text(DIVERGING)
    out = tmp_path / "out"
    summary = run_campaign(read_spec(f), out, workers=2, stream=io.StringIO())
    assert summary.cases == 4 and summary.ran == 4
    table = json.loads((out / "results.json").read_text())["cases"]
    assert [r["case"] for r in table] == [0, 1, 2, 3]
    q0 = list(load_scenario("space_robot_control1").node_params("plant_simulator")
              ["initial_positions"])
    for r in table:
        dt, q3 = r["plant_simulator.dt"], r["plant_simulator.initial_positions[3]"]
        ov = {"plant_simulator": {"duration": 8.0, "dt": dt,
                                  "initial_positions": q0[:3] + [q3] + q0[4:]}}
        if dt == 0.1:
            assert r["outcome"] == "error"
            assert "non-finite" in r["reason"] and "dt = 0.1 s" in r["reason"]
            assert r["min_signed_distance"] is None
            with pytest.raises(SimulationError):
                simulate_scenario("space_robot_control1", ov)
            continue
        alone = simulate_scenario("space_robot_control1", ov).metrics
        for m in ("min_signed_distance", "final_distance", "docking_time", "peak_effort"):
            assert r[m] == alone[m], m
        assert r["outcome"] == ("success" if alone["min_signed_distance"] > 0.5
                                else "failure")
    assert {r["outcome"] for r in table} >= {"error"}
    # the CSV holds the same numbers to the last bit
    rows = list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))
    for r, c in zip(table, rows):
        if r["min_signed_distance"] is not None:
            assert float(c["min_signed_distance"]) == r["min_signed_distance"]
        assert json.loads(c["peak_effort"] or "null") == r["peak_effort"]


SLOW = """\
scenario: space_robot_control2
set:
  plant_simulator.duration: 20.0
grid:
  apm_control2.gains.kp: {linspace: [120.0, 240.0, 8]}
metrics: [docking_time, min_signed_distance, final_distance]
success: {min_signed_distance: "> -1e-4"}
"""


def _start(spec: Path, out: Path, log: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "space_docking.cli", "campaign", str(spec),
                             "--out", str(out), "--workers", "2", "--no-figures"],
                            stdout=open(log, "w"), stderr=subprocess.STDOUT, env=env)


def _wait_records(out: Path, n: int, proc: subprocess.Popen, timeout: float = 120.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if len(list((out / "cases").glob("*.json"))) >= n if (out / "cases").is_dir() \
                else False:
            return
        assert proc.poll() is None, "the campaign ended before it could be stopped"
        time.sleep(0.05)
    raise AssertionError(f"no {n} records within {timeout} s")


def _all_gone(procs, timeout: float) -> list:
    deadline = time.monotonic() + timeout
    alive = procs
    while time.monotonic() < deadline:
        alive = [p for p in procs if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
        if not alive:
            return []
        time.sleep(0.1)
    return alive


def _table_without_wall(out: Path):
    rows = json.loads((out / "results.json").read_text())["cases"]
    for r in rows:
        r.pop("wall_time")
    return rows


def test_sigkill_mid_way_leaves_no_worker_and_resume_runs_only_the_missing(tmp_path):
    """SIGKILL of the command: the LocalCluster's worker processes (children of the
    command) exit by themselves (Dask's parent-alive pipe), within seconds. Run again with
    the same --out: only the cases without a record run (the records kept are the same
    bytes: their wall times too, so none ran twice) and the table is what each case run
    alone gives (as an uninterrupted campaign's is, by the test above), wall times aside.
    Then a changed spec is refused, exit 2."""
    f = tmp_path / "c.yaml"
    f.write_text(SLOW)
    out = tmp_path / "out"
    p = _start(f, out, tmp_path / "1.log")
    try:
        _wait_records(out, 2, p)
        children = psutil.Process(p.pid).children(recursive=True)
        assert len(children) >= 2
        p.send_signal(signal.SIGKILL)
        p.wait(10)
    finally:
        if p.poll() is None:
            p.kill()
    alive = _all_gone(children, 20.0)
    assert not alive, f"left behind after SIGKILL: {[c.pid for c in alive]}"
    kept = {q.name: q.read_bytes() for q in (out / "cases").glob("*.json")}
    assert 2 <= len(kept) < 8, "stopped too late to test a resume"

    r = subprocess.run([sys.executable, "-m", "space_docking.cli", "campaign", str(f),
                        "--out", str(out), "--workers", "2", "--no-figures"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{len(kept)} of 8 cases done, {8 - len(kept)} to run" in r.stdout
    for name, data in kept.items():
        assert (out / "cases" / name).read_bytes() == data, f"{name} ran again"
    assert len(list((out / "cases").glob("*.json"))) == 8

    table = _table_without_wall(out)
    assert [r["case"] for r in table] == list(range(8))
    for r in table:
        kp = r["apm_control2.gains.kp"]
        assert kp == pytest.approx(120.0 + 120.0 * r["case"] / 7, rel=1e-15)
        alone = simulate_scenario("space_robot_control2", {
            "plant_simulator": {"duration": 20.0}, "apm_control2": {"gains.kp": kp}}).metrics
        want = {m: alone[m] for m in ("docking_time", "min_signed_distance",
                                      "final_distance")}
        assert {m: r[m] for m in want} == want
        assert r["outcome"] == ("success" if alone["min_signed_distance"] > -1e-4
                                else "failure")

    f.write_text(SLOW.replace("8]}", "9]}"))
    r = subprocess.run([sys.executable, "-m", "space_docking.cli", "campaign", str(f),
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert "holds results of another spec" in r.stderr
    assert len(list((out / "cases").glob("*.json"))) == 8


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_sigterm_and_sigint_stop_the_cluster(tmp_path, sig):
    """SIGTERM or Ctrl-C: the command closes its cluster and exits 130; no worker
    process outlives it; every record written is whole JSON."""
    f = tmp_path / "c.yaml"
    # 120 s cases: the signal lands while cases still run however fast the machine is (with
    # SLOW's 20 s, a fast VM once finished all 8 in 3 s, before it; exit 0)
    f.write_text(SLOW.replace("duration: 20.0", "duration: 120.0"))
    out = tmp_path / "out"
    p = _start(f, out, tmp_path / "1.log")
    try:
        _wait_records(out, 1, p)
        children = psutil.Process(p.pid).children(recursive=True)
        p.send_signal(sig)
        rc = p.wait(60)
    finally:
        if p.poll() is None:
            p.kill()
    assert rc == 130, (tmp_path / "1.log").read_text()
    assert not _all_gone(children, 10.0)
    for q in (out / "cases").glob("*.json"):
        assert json.loads(q.read_text())["outcome"] in ("success", "failure")
    assert not list((out / "cases").glob("*.tmp"))


def _end_unless_in(pid: int):
    """Unpickled in another process (a Dask worker): end that process, as a segfault
    would; in the test's own process (the scheduler in it loads and dumps the task again)
    stay what it was."""
    if os.getpid() != pid:
        os._exit(3)
    return _KillsItsWorker()


class _KillsItsWorker:
    def __reduce__(self):
        return (_end_unless_in, (os.getpid(),))


def test_a_case_that_kills_its_worker_is_an_error_outcome(tmp_path, monkeypatch):
    """A worker dying under a case (here: on receiving it) is retried once on a new worker
    and then recorded as that case's error (KilledWorker); the campaign ends normally."""
    from space_docking.campaign import engine
    from space_docking.campaign.cases import Job
    f = tmp_path / "c.yaml"
    f.write_text(SLOW.replace("{linspace: [120.0, 240.0, 8]}", "[180.0]"))
    spec = read_spec(f)
    monkeypatch.setattr(engine, "Job", lambda index, scenario, *rest:
                        Job(index, _KillsItsWorker(), *rest))
    out = tmp_path / "out"
    t0 = time.monotonic()
    summary = run_campaign(spec, out, workers=1, stream=io.StringIO())
    rec = json.loads((out / "cases" / "000000.json").read_text())
    assert rec["outcome"] == "error" and "KilledWorker" in rec["reason"], rec
    assert summary.outcomes == {"error": 1}
    assert time.monotonic() - t0 < 120


def test_the_local_cluster_listens_on_loopback_only_and_not_on_8787():
    """Every listening socket the local cluster opens (scheduler, its HTTP status pages,
    nannies, workers) is on 127.0.0.1; unasked, the HTTP pages are on a free port, not
    Dask's 8787 (two campaigns at once would fight over it)."""
    import urllib.request

    from space_docking.campaign.engine import connect
    before = {c.laddr for c in psutil.net_connections("inet") if c.status == "LISTEN"}
    client, cluster = connect(None, 1)
    try:
        link = cluster.dashboard_link
        assert link.startswith("http://127.0.0.1:") and ":8787/" not in link, link
        assert urllib.request.urlopen(link.replace("/status", "/health"), timeout=10).read() \
            == b"ok"
        new = {c.laddr for c in psutil.net_connections("inet") if c.status == "LISTEN"} - before
        assert len(new) >= 4 and {a.ip for a in new} == {"127.0.0.1"}, new
    finally:
        client.close()
        cluster.close()
