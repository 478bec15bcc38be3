"""Network namespaces made by a test: veth pairs, addresses of the test's own, faults.

Only what a test needs to stand in for other hosts on this machine:

- :class:`Net` makes namespaces and veth pairs, each end with a /30 address from
  10.213.7.0/24 (the tests' own), loopback up in each namespace, and (when nft is
  installed) a rule in each namespace that drops any multicast leaving it, so no
  test can multicast off loopback even by mistake;
- :meth:`Net.popen` starts a process inside a namespace; :meth:`Net.close` (also on
  every exit path through the ``netns`` fixture in the test modules) kills every
  process left in the namespaces, deletes the namespaces and the host end of a
  veth: nothing survives a test;
- faults on a veth end: loss by nftables' ``numgen random mod 100 < N drop`` (this
  kernel has no netem), a bandwidth cap by ``tc tbf``, a cut by ``ip link set down``.

Names carry the test process's pid, so two suites on one machine never collide.
"""
from __future__ import annotations

import itertools
import os
import shutil
import signal
import subprocess
import time
from typing import Sequence

_ids = itertools.count()


def unavailable() -> str | None:
    """Why network namespaces cannot be made here, or None."""
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add)"
    if shutil.which("ip") is None:
        return "the 'ip' command (iproute2) is not installed"
    name = f"sdk{os.getpid()}probe"
    r = subprocess.run(["ip", "netns", "add", name], capture_output=True, text=True)
    if r.returncode != 0:
        return f"ip netns add failed: {r.stderr.strip() or r.returncode}"
    subprocess.run(["ip", "netns", "del", name], capture_output=True)
    return None


def nft_missing() -> str | None:
    return None if shutil.which("nft") else \
        "nft is not installed (apt-get install nftables; make venv does it as root)"


def _run(cmd: Sequence[str], check: bool = True) -> subprocess.CompletedProcess:
    r = subprocess.run(list(cmd), capture_output=True, text=True, timeout=20)
    if check and r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: {r.stderr.strip()}")
    return r


class Net:
    """Namespaces and veth pairs of one test; ``HOST`` is the test's own namespace."""

    HOST = None

    def __init__(self) -> None:
        self.tag = f"sdk{os.getpid() % 100000}x{next(_ids)}"
        self.namespaces: list[str] = []
        self.host_links: list[str] = []
        self.procs: list[subprocess.Popen] = []
        self._subnet = itertools.count(next(_ids) % 60)

    # ------------------------------------------------------------------ building
    def namespace(self, label: str) -> str:
        name = f"{self.tag}{label}"
        _run(["ip", "netns", "add", name])
        self.namespaces.append(name)
        self.ip(name, "link", "set", "lo", "up")
        if shutil.which("nft"):
            _run(self.wrap(name, ["nft", "add table ip sdk_guard; "
                                  "add chain ip sdk_guard out { type filter hook output "
                                  "priority 0; policy accept; }; "
                                  "add rule ip sdk_guard out ip daddr 224.0.0.0/4 counter "
                                  "drop"]))
        return name

    def veth(self, a: str | None, b: str | None) -> tuple[tuple[str, str], tuple[str, str]]:
        """A veth pair between namespaces ``a`` and ``b`` (None: the test's own).

        Returns ``((dev_a, addr_a), (dev_b, addr_b))``, the two ends of a /30 of the
        tests' own."""
        k = next(self._subnet)
        base = 4 * (k % 64)
        addr_a, addr_b = f"10.213.7.{base + 1}", f"10.213.7.{base + 2}"
        dev_a, dev_b = f"{self.tag}a{k}"[:15], f"{self.tag}b{k}"[:15]
        _run(["ip", "link", "add", dev_a, "type", "veth", "peer", "name", dev_b])
        self.host_links.append(dev_a)
        for dev, ns, addr in ((dev_a, a, addr_a), (dev_b, b, addr_b)):
            if ns is not None:
                _run(["ip", "link", "set", dev, "netns", ns])
            self.ip(ns, "addr", "add", f"{addr}/30", "dev", dev)
            self.ip(ns, "link", "set", dev, "up")
        return (dev_a, addr_a), (dev_b, addr_b)

    # ------------------------------------------------------------------ running
    @staticmethod
    def wrap(ns: str | None, cmd: Sequence[str]) -> list[str]:
        return list(cmd) if ns is None else ["ip", "netns", "exec", ns, *cmd]

    def ip(self, ns: str | None, *args: str, check: bool = True):
        return _run(self.wrap(ns, ["ip", *args]), check)

    def popen(self, ns: str | None, cmd: Sequence[str], **kw) -> subprocess.Popen:
        p = subprocess.Popen(self.wrap(ns, cmd), start_new_session=True, **kw)
        self.procs.append(p)
        return p

    # ------------------------------------------------------------------ faults
    def loss(self, ns: str | None, dev: str, percent: int) -> None:
        """Drop ``percent`` % of the packets leaving ``dev`` (nft numgen; no netem here)."""
        table = f"sdk_loss_{dev}".replace("-", "_")
        _run(self.wrap(ns, ["nft", f"add table ip {table}; "
                            f"add chain ip {table} out {{ type filter hook output priority 0; "
                            "policy accept; }; "
                            f"add rule ip {table} out oifname \"{dev}\" numgen random mod 100 "
                            f"< {int(percent)} counter drop"]))
        if ns is None:
            self._host_tables = getattr(self, "_host_tables", []) + [table]

    def loss_counter(self, ns: str | None, dev: str) -> int:
        table = f"sdk_loss_{dev}".replace("-", "_")
        out = _run(self.wrap(ns, ["nft", "list", "table", "ip", table])).stdout
        for word, nxt in zip(out.split(), out.split()[1:]):
            if word == "packets":
                return int(nxt)
        return 0

    def bandwidth(self, ns: str | None, dev: str, rate: str) -> None:
        """Cap what leaves ``dev`` at ``rate`` (tc tbf, e.g. "1mbit")."""
        _run(self.wrap(ns, ["tc", "qdisc", "replace", "dev", dev, "root", "tbf", "rate", rate,
                            "burst", "32kbit", "latency", "50ms"]))

    def link(self, ns: str | None, dev: str, up: bool) -> None:
        self.ip(ns, "link", "set", dev, "up" if up else "down")

    # ------------------------------------------------------------------ cleanup
    def close(self) -> None:
        """Kill what runs in the namespaces, delete them and the host ends of the veths."""
        for p in self.procs:
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
        for ns in self.namespaces:
            pids = _run(["ip", "netns", "pids", ns], check=False).stdout.split()
            for pid in pids:
                try:
                    os.kill(int(pid), signal.SIGKILL)
                except (ProcessLookupError, ValueError):
                    pass
        for p in self.procs:
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                pass
        for table in getattr(self, "_host_tables", []):
            _run(["nft", "delete", "table", "ip", table], check=False)
        for dev in self.host_links:
            _run(["ip", "link", "del", dev], check=False)
        for ns in self.namespaces:
            for _ in range(10):
                if _run(["ip", "netns", "del", ns], check=False).returncode == 0:
                    break
                time.sleep(0.2)
        self.namespaces.clear()
        self.host_links.clear()

    def leftovers(self) -> list[str]:
        """Namespaces of this test still present (for the tests' own check)."""
        listed = _run(["ip", "netns", "list"], check=False).stdout.split()
        return [n for n in listed if n.startswith(self.tag)]
