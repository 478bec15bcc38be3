"""The bench's helper processes seen from the parent: start, collect, stop, CPU time."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from space_docking.bench.common import RESULT_PREFIX


class Workers:
    """The bench's helper processes: one domain, logs in ``workdir``, all stopped at the end."""

    def __init__(self, workdir: Path, domain_id: int):
        from space_docking.run import dds_env
        self.workdir = workdir
        self.domain_id = domain_id
        self.env = dds_env(domain_id)
        self.procs: dict[str, subprocess.Popen] = {}
        self._files: list[Any] = []

    def start(self, name: str, cmd: list[str]) -> subprocess.Popen:
        log = open(self.workdir / f"{name}.log", "w")
        self._files.append(log)
        p = subprocess.Popen(cmd, env=self.env, stdout=subprocess.PIPE, stderr=log,
                             stdin=subprocess.DEVNULL, text=True, start_new_session=True)
        self.procs[name] = p
        return p

    def worker(self, name: str, role: str, cfg: dict[str, Any]) -> subprocess.Popen:
        return self.start(name, [sys.executable, "-m", "space_docking.bench", "--worker", role,
                                 json.dumps(cfg)])

    def result(self, name: str, timeout: float) -> dict[str, Any]:
        """Wait for worker ``name`` and return the JSON it printed."""
        p = self.procs[name]
        try:
            out, _ = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.stop(name)
            raise RuntimeError(f"worker {name} took longer than {timeout:g} s; "
                               f"log: {self._tail(name)}") from None
        for line in reversed(out.splitlines()):
            if line.startswith(RESULT_PREFIX):
                res = json.loads(line[len(RESULT_PREFIX):])
                if "error" in res:
                    raise RuntimeError(f"worker {name}: {res['error']}")
                return res
        raise RuntimeError(f"worker {name} exited with code {p.returncode} and no result; "
                           f"log: {self._tail(name)}")

    def _tail(self, name: str) -> str:
        try:
            lines = (self.workdir / f"{name}.log").read_text().strip().splitlines()
        except OSError:
            return ""
        return " | ".join(lines[-3:])

    def stop(self, *names: str) -> None:
        from space_docking.run import stop_processes
        stop_processes({n: self.procs[n] for n in (names or list(self.procs))
                        if n in self.procs}, timeout=5.0)

    def close(self) -> None:
        self.stop()
        for f in self._files:
            f.close()


def _bench_domain() -> int:
    """``$ROS_DOMAIN_ID`` when set, else one of the bench's own (10..99 by pid)."""
    env = os.environ.get("ROS_DOMAIN_ID")
    return int(env) if env else os.getpid() % 90 + 10


class ChildCpu:
    """CPU time of this process's children over time, read from ``/proc`` by a thread every
    ``period`` s while the context is open (Linux; empty elsewhere).

    ``cpu_between(name, t0, t1)``: CPU seconds the child ``name`` (see :meth:`_name`) used
    between wall-clock (epoch) times ``t0`` and ``t1``; ``per_event``: the same per event
    [us]; ``cores``: as a share of one core.
    """

    def __init__(self, period: float = 0.1):
        import threading
        self.period = period
        self.samples: dict[int, list[tuple[float, float]]] = {}
        self.names: dict[int, str] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

    def __enter__(self) -> "ChildCpu":
        if Path("/proc/self/stat").exists():
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)

    def _run(self) -> None:
        me = os.getpid()
        others: set[int] = set()  # processes seen not to be children: not read again
        scans = 0
        while not self._stop.is_set():
            now = time.time()
            scans += 1
            if scans % 50 == 0:
                others.clear()  # a pid may have been reused by a new child
            for entry in os.scandir("/proc"):
                if not entry.name.isdigit() or int(entry.name) in others:
                    continue
                pid = int(entry.name)
                try:
                    stat = Path(f"/proc/{pid}/stat").read_text()
                    fields = stat[stat.rindex(")") + 2:].split()
                    if int(fields[1]) != me:  # ppid
                        others.add(pid)
                        continue
                    cpu = (int(fields[11]) + int(fields[12])) / self._tick  # utime + stime
                    # read each time: a child seen between fork and exec has our command
                    # line; an exited one (a zombie) has none
                    name = self._name(Path(f"/proc/{pid}/cmdline").read_bytes())
                    if name:
                        self.names[pid] = name
                except (OSError, ValueError, IndexError):
                    continue
                self.samples.setdefault(pid, []).append((now, cpu))
            self._stop.wait(self.period)

    @staticmethod
    def _name(cmdline: bytes) -> str:
        """A child's name: its executable (a console script run by python: the script), or
        ``worker:ROLE`` for this module's workers."""
        argv = [a.decode(errors="replace") for a in cmdline.split(b"\0") if a]
        if "--worker" in argv and argv.index("--worker") + 1 < len(argv):
            return "worker:" + argv[argv.index("--worker") + 1]
        names = [os.path.basename(a) for a in argv[:2]]
        if len(names) > 1 and names[0].startswith("python"):
            return names[1]
        return names[0] if names else ""

    def _cpu_at(self, pid: int, t: float) -> float:
        pts = self.samples[pid]
        return float(np.interp(t, [p[0] for p in pts], [p[1] for p in pts]))

    def cpu_between(self, name: str, t0: float, t1: float) -> float | None:
        pids = [p for p, n in self.names.items() if n == name and len(self.samples[p]) > 1]
        if not pids or t1 <= t0:
            return None
        pid = max(pids, key=lambda p: self.samples[p][-1][1])
        pts = self.samples[pid]
        if pts[0][0] > t0 or pts[-1][0] < t1 - 2 * self.period:
            return None  # the window is not covered by the samples
        return self._cpu_at(pid, t1) - self._cpu_at(pid, t0)

    def per_event(self, name: str, t0: float, t1: float, events: float) -> float | None:
        """CPU per event [us] of child ``name`` between epoch times ``t0`` and ``t1``."""
        cpu = self.cpu_between(name, t0, t1)
        return None if cpu is None or events <= 0 else cpu / events * 1e6

    def cores(self, name: str, t0: float, t1: float) -> float | None:
        cpu = self.cpu_between(name, t0, t1)
        return None if cpu is None else cpu / (t1 - t0)
