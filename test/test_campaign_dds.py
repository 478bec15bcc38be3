"""``campaign --dds``: each case launched over DDS (``space-docking launch``) on a domain
of its own gives the in-process numbers, bit for bit (lockstep over DDS reproduces
``sim`` exactly, DESIGN.md), and the domains come from the allocator, never the
environment's ROS_DOMAIN_ID (two parallel cases on one domain would hear each other).
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

pytest.importorskip("distributed")

from space_docking.run import simulate_scenario  # noqa: E402

SPEC = """\
scenario: space_robot_control2
set:
  plant_simulator.duration: 2.0
grid:
  apm_control2.gains.kp: [120.0, 240.0]
metrics: [min_signed_distance, final_distance, peak_speed, peak_effort]
success: {min_signed_distance: "> -1e-4"}
"""


@pytest.mark.slow
def test_dds_cases_on_their_own_domains_equal_in_process(tmp_path, ros_env):
    """Catches a --set value that loses bits or type on its way through the command line
    (1e-05 is a string to YAML 1.1), cases sharing the environment's domain, and metrics
    read from the wrong run."""
    f = tmp_path / "c.yaml"
    f.write_text(SPEC)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "space_docking.cli", "campaign", str(f),
                        "--out", str(out), "--workers", "2", "--dds", "--no-figures"],
                       capture_output=True, text=True, timeout=600, env=ros_env)
    assert r.returncode == 0, r.stderr[-3000:]
    records = [json.loads(p.read_text()) for p in sorted((out / "cases").glob("*.json"))]
    assert [rec["outcome"] for rec in records] == ["success", "success"], records
    domains = [rec["domain_id"] for rec in records]
    assert all(10 <= d <= 99 for d in domains) and str(ros_env["ROS_DOMAIN_ID"]) not in \
        map(str, domains)
    for rec in records:
        kp = rec["parameters"]["apm_control2.gains.kp"]
        alone = simulate_scenario("space_robot_control2", {
            "plant_simulator": {"duration": 2.0}, "apm_control2": {"gains.kp": kp}}).metrics
        for m in ("min_signed_distance", "final_distance", "peak_speed", "peak_effort"):
            assert rec["metrics"][m] == alone[m], m


def test_set_values_read_back_as_the_same_values():
    """The --set text of every value kind reads back (as cli's YAML does) to the value."""
    import yaml
    from space_docking.campaign.dds import _value_text
    for v in (1e-05, 0.1, -1.5707963267948966, [0.0, 1e-300, 3.0], True, "pd", 5, 1e22):
        assert yaml.safe_load(_value_text(v)) == v
        assert type(yaml.safe_load(_value_text(v))) is type(v)


@pytest.mark.slow
def _cmdline(c) -> list[str]:
    """A psutil process's command line, [] if it has exited meanwhile."""
    import psutil
    try:
        return c.cmdline()
    except (psutil.NoSuchProcess, psutil.ZombieProcess):
        return []


def test_sigkill_of_a_dds_campaign_leaves_no_node(tmp_path, ros_env):
    """SIGKILL of the command while launched cases run: the workers exit (their parent is
    gone), each launch gets SIGTERM from the kernel (PR_SET_PDEATHSIG) and stops its
    nodes; no process of the campaign's tree is left."""
    import signal
    import time
    psutil = pytest.importorskip("psutil")
    f = tmp_path / "c.yaml"
    f.write_text(SPEC.replace("duration: 2.0", "duration: 60.0"))
    p = subprocess.Popen([sys.executable, "-m", "space_docking.cli", "campaign", str(f),
                          "--out", str(tmp_path / "out"), "--workers", "2", "--dds"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ros_env)
    try:
        deadline = time.monotonic() + 180
        tree = []
        while time.monotonic() < deadline:
            tree = psutil.Process(p.pid).children(recursive=True)
            plants = [c for c in tree
                      if any(a.endswith("/plant_simulator") for a in _cmdline(c))]
            if len(plants) >= 2:  # the node processes of both cases
                break
            assert p.poll() is None
            time.sleep(0.2)
        else:
            raise AssertionError("the launched cases did not start")
        time.sleep(1.0)
        tree = psutil.Process(p.pid).children(recursive=True)
        nodes = [c for c in tree if any(a.endswith(("/plant_simulator", "/apm_control2"))
                                        for a in _cmdline(c))]
        assert len(nodes) >= 4, [" ".join(_cmdline(c))[:80] for c in tree]
        print("tree before SIGKILL:", len(tree), "processes,", len(nodes), "nodes")
        p.send_signal(signal.SIGKILL)
        p.wait(10)
    finally:
        if p.poll() is None:
            p.kill()
    deadline = time.monotonic() + 30
    alive = tree
    def running(c) -> bool:  # a process may exit between two questions about it
        try:
            return c.is_running() and c.status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False

    while alive and time.monotonic() < deadline:
        alive = [c for c in tree if running(c)]
        time.sleep(0.2)
    assert not alive, [f"pid {c.pid}" for c in alive]
