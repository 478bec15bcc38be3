"""A campaign against a TLS-only scheduler (the docs' advice for a real cluster): with the
client's certificate the cases run and the table is right; without one the scheduler
cannot be reached (exit 2, nothing run).

The certificates are made here with the openssl command (a CA and one leaf for
127.0.0.1 that the scheduler, the worker and the client share); everything listens on
127.0.0.1.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

SPEC = """\
scenario: space_robot_control2
set:
  plant_simulator.duration: 5.0
grid:
  apm_control2.gains.kp: [120.0, 240.0]
metrics: [min_signed_distance]
"""


def _certs(d: Path) -> dict[str, str]:
    if shutil.which("openssl") is None:
        pytest.skip("no openssl command")

    def run(*args):
        subprocess.run(["openssl", *args], cwd=d, check=True, capture_output=True, timeout=60)

    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca.key", "-out",
        "ca.pem", "-days", "1", "-subj", "/CN=space-docking test CA")
    run("req", "-newkey", "rsa:2048", "-nodes", "-keyout", "node.key", "-out", "node.csr",
        "-subj", "/CN=127.0.0.1")
    (d / "ext.cnf").write_text("subjectAltName=IP:127.0.0.1\n"
                               "extendedKeyUsage=serverAuth,clientAuth\n")
    run("x509", "-req", "-in", "node.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
        "-CAcreateserial", "-out", "node.pem", "-days", "1", "-extfile", "ext.cnf")
    return {"ca": str(d / "ca.pem"), "cert": str(d / "node.pem"), "key": str(d / "node.key")}


def _tls_args(c):
    return ["--tls-ca-file", c["ca"], "--tls-cert", c["cert"], "--tls-key", c["key"]]


def test_campaign_over_tls_and_refused_without_a_certificate(tmp_path):
    """Catches the --tls-* files not reaching the client's Security, and a TLS scheduler
    being usable without a certificate."""
    c = _certs(tmp_path)
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    sched_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
             "--protocol", "tls", "--no-dashboard", "--scheduler-file", str(sched_file),
             *_tls_args(c)], stdout=open(tmp_path / "s.log", "w"),
            stderr=subprocess.STDOUT, env=env))
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp_path / "s.log").read_text()
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tls://127.0.0.1:")
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "dask", "worker", address, "--host", "127.0.0.1",
             "--nthreads", "1", "--no-dashboard", "--death-timeout", "30", *_tls_args(c)],
            stdout=open(tmp_path / "w.log", "w"), stderr=subprocess.STDOUT, env=env))
        spec = tmp_path / "c.yaml"
        spec.write_text(SPEC)
        cmd = [sys.executable, "-m", "space_docking.cli", "campaign", str(spec), "--out"]
        bare = subprocess.run(cmd + [str(tmp_path / "bare"), "--scheduler", address,
                                     "--connect-timeout", "3"],
                              capture_output=True, text=True, timeout=120, env=env)
        assert bare.returncode == 2, bare.stderr
        assert "a tls:// address needs --tls-ca-file" in bare.stderr
        plain = subprocess.run(cmd + [str(tmp_path / "plain"), "--scheduler",
                                      address.replace("tls://", "tcp://"),
                                      "--connect-timeout", "3"],
                               capture_output=True, text=True, timeout=120, env=env)
        assert plain.returncode == 2, plain.stderr
        assert "unreachable" in plain.stderr
        for err in (bare.stderr, plain.stderr):
            assert len(err.strip().splitlines()) == 1, err
        assert not (tmp_path / "bare" / "cases").exists()
        assert not (tmp_path / "plain" / "cases").exists()
        r = subprocess.run(cmd + [str(tmp_path / "out"), "--scheduler", address,
                                  "--connect-timeout", "60", "--no-figures", *_tls_args(c)],
                           capture_output=True, text=True, timeout=300, env=env)
        assert r.returncode == 0, r.stderr + (tmp_path / "w.log").read_text()
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()
    rows = json.loads((tmp_path / "out" / "results.json").read_text())["cases"]
    assert [r["outcome"] for r in rows] == ["success", "success"]
    recs = [json.loads(p.read_text()) for p in sorted((tmp_path / "out" / "cases").glob("*"))]
    assert all(rec["worker"].startswith("tls://127.0.0.1:") for rec in recs)
