"""Keep every CPU out of idle while a real-time run lasts: the user-space equivalent of
booting with ``idle=poll``.

On a virtual machine an idle vCPU halts, and waking it for a timer or a message costs a
trip through the hypervisor: measured here (2 vCPUs, plant and controller under
SCHED_FIFO at 1 kHz) the period jitter p99 was 0.23-0.39 ms with the machine otherwise
idle and 0.05 ms with both cores kept busy by low-priority work. :class:`KeepCpusAwake`
runs one spinning process per CPU under ``SCHED_IDLE`` (the lowest class: it gets a CPU
only when nothing else wants it, and any other thread preempts it at once), so the cores
never halt. It costs every core at 100 % for the run; use it for real-time runs only.
"""
from __future__ import annotations

import os
import subprocess
import sys

SPIN = """
import os
ppid = os.getppid()
try:
    os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
except (AttributeError, OSError):
    os.nice(19)
while os.getppid() == ppid:  # the launcher gone: stop
    for _ in range(200000):
        pass
"""


class KeepCpusAwake:
    """``with KeepCpusAwake():`` one ``SCHED_IDLE`` spinner per CPU, all stopped on exit."""

    def __init__(self, n: int | None = None):
        self.n = n if n is not None else (os.cpu_count() or 1)
        self.procs: list[subprocess.Popen] = []

    def __enter__(self) -> "KeepCpusAwake":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def start(self) -> None:
        for _ in range(self.n):
            self.procs.append(subprocess.Popen([sys.executable, "-c", SPIN],
                                               stdin=subprocess.DEVNULL,
                                               stdout=subprocess.DEVNULL,
                                               start_new_session=True))

    def stop(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
        for p in self.procs:
            p.wait()
        self.procs.clear()

    @property
    def pids(self) -> list[int]:
        return [p.pid for p in self.procs]
