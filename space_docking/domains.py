"""ROS domain ids for runs: one of its own for every run on this machine, unless one is given.

:func:`allocate_domain` is the one allocator: ``launch``, the demo and anything that
starts many runs at once (a campaign) take a :class:`DomainLease` from it and hold it
for the run. A lease is an exclusive ``flock`` on a small file per domain id under the
temporary folder, so two launchers on this machine (or two workers of one campaign)
never get the same id, and a crashed one frees its id with its process (the kernel
drops the lock). A given id (``--domain-id``, or ``$ROS_DOMAIN_ID`` when set) is used as
it is: the user chose it, e.g. to watch the run from another shell.
"""
from __future__ import annotations

import fcntl
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from space_docking.errors import ConfigError, SpaceDockingError

DOMAIN_MIN = 10
DOMAIN_MAX = 99
"""Ids the allocator hands out (inclusive). Below the tests' 120-219 (test/conftest.py) and
within 0-101, the range in which Fast DDS's ports stay clear of Linux's ephemeral ports."""

ROS_DOMAIN_MAX = 232
"""The largest id Fast DDS accepts (its port formula overflows 65535 above it)."""


@dataclass
class DomainLease:
    """A domain id held for one run; ``release()`` (or leaving the ``with``) gives it back."""

    domain_id: int
    source: str  # "allocated", "--domain-id" or "ROS_DOMAIN_ID"
    _fd: int | None = None

    def release(self) -> None:
        if self._fd is not None:
            try:
                os.close(self._fd)  # closing drops the flock
            finally:
                self._fd = None

    def __del__(self) -> None:  # a lease dropped without release() still frees its id
        self.release()

    def __enter__(self) -> "DomainLease":
        return self

    def __exit__(self, *exc) -> bool:
        self.release()
        return False

    def describe(self) -> str:
        how = {"allocated": "a domain of its own",
               "--domain-id": "given by --domain-id",
               "ROS_DOMAIN_ID": "from $ROS_DOMAIN_ID"}.get(self.source, self.source)
        return f"ROS_DOMAIN_ID={self.domain_id} ({how})"


def lock_dir() -> Path:
    d = Path(tempfile.gettempdir()) / f"space_docking-domains-{os.getuid()}"
    d.mkdir(mode=0o700, exist_ok=True)
    return d


def _check_id(value, what: str) -> int:
    try:
        did = int(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{what} = {value!r}: expected an integer 0..{ROS_DOMAIN_MAX}") from None
    if not 0 <= did <= ROS_DOMAIN_MAX:
        raise ConfigError(f"{what} = {did}: expected an integer 0..{ROS_DOMAIN_MAX}")
    return did


def allocate_domain(given: int | None = None, *, env: dict | None = None,
                    lo: int = DOMAIN_MIN, hi: int = DOMAIN_MAX) -> DomainLease:
    """A :class:`DomainLease`: ``given`` if not None, else ``$ROS_DOMAIN_ID`` if set, else the
    first id in ``lo..hi`` (starting at one derived from the process id) no other lease on
    this machine holds. SpaceDockingError when every id is taken."""
    env = os.environ if env is None else env
    if given is not None:
        return DomainLease(_check_id(given, "--domain-id"), "--domain-id")
    if str(env.get("ROS_DOMAIN_ID") or "").strip():
        return DomainLease(_check_id(env["ROS_DOMAIN_ID"], "ROS_DOMAIN_ID"), "ROS_DOMAIN_ID")
    d = lock_dir()
    n = hi - lo + 1
    start = os.getpid() % n
    for i in range(n):
        did = lo + (start + i) % n
        fd = os.open(d / f"{did}.lock", os.O_RDWR | os.O_CREAT, 0o600)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        return DomainLease(did, "allocated", fd)
    raise SpaceDockingError(f"every ROS domain id {lo}..{hi} is held by another run on this "
                            "machine; give one with --domain-id")


__all__ = ["DomainLease", "allocate_domain", "DOMAIN_MIN", "DOMAIN_MAX"]
