"""The Dask engine of a campaign: a LocalCluster on 127.0.0.1, or an existing scheduler.

:func:`run_campaign` checks everything first (the spec, its metrics against a two-step
run, the output folder, the scheduler), then submits the cases that have no record yet,
writes each record as its case finishes and assembles the table at the end. Ctrl-C or
SIGTERM stops it cleanly (the cluster's workers are closed; the records written so far
stay); a SIGKILL leaves the workers of a LocalCluster to Dask's own guard: each worker
process watches a pipe from its parent and exits when the parent is gone
(``distributed.process``; measured in ``test/test_campaign.py``).

Dask's protocol is unauthenticated and carries pickles: anyone who can reach the
scheduler's port can run code as its user. The LocalCluster therefore listens on
127.0.0.1 only (scheduler, nannies, workers; the dashboard off unless asked for, then on
127.0.0.1 too); for a real cluster use TLS (``--tls-ca-file/--tls-cert/--tls-key``, or
Dask's ``distributed.comm.tls`` configuration) and a ``tls://`` address.
"""
from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, TextIO

from space_docking.campaign.cases import Job, check_metrics, probe, run_case
from space_docking.campaign.results import Store
from space_docking.campaign.spec import Spec
from space_docking.errors import ConfigError, SpaceDockingError

INSTALL_HINT = ("campaigns run on Dask, which is not installed: pip install "
                "'space_docking[campaign]' (or pip install 'dask[distributed]')")
ALLOWED_FAILURES = 1
"""A case whose worker dies under it (a segfault, the OOM killer) is tried once more on a
fresh worker, then recorded as an ``error`` (Dask's KilledWorker); Dask's default is 3."""
CONNECT_TIMEOUT = 10.0
"""Seconds to reach a given scheduler before the campaign is refused [s]."""


def require_dask():
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise SpaceDockingError(INSTALL_HINT) from None
    return distributed


@dataclass
class Summary:
    cases: int
    ran: int
    resumed: int
    outcomes: dict[str, int]
    wall_time: float
    rows: list[dict]
    cases_wall: float = 0.0     # from the first submission to the last record [s]


class Progress:
    """Cases done, failures and the estimated time left: one line rewritten on a terminal,
    plain lines (at most one per ``period`` seconds, and the last) otherwise."""

    def __init__(self, total: int, done: int, stream: TextIO | None = None,
                 period: float = 2.0):
        self.total, self.done, self.start_done = total, done, done
        self.failed = 0
        self.stream = stream if stream is not None else sys.stdout
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.period = period
        self.t0 = time.monotonic()
        self.last = -1e9

    def line(self) -> str:
        ran = self.done - self.start_done
        left = self.total - self.done
        elapsed = time.monotonic() - self.t0
        eta = "estimating time left" if ran == 0 else \
            f"about {_duration(elapsed / ran * left)} left"
        if left == 0:
            eta = f"done in {_duration(elapsed)}"
        return (f"campaign: {self.done}/{self.total} cases, {self.failed} not successful, "
                f"{eta}")

    def update(self, record: dict | None = None, force: bool = False) -> None:
        if record is not None:
            self.done += 1
            self.failed += record["outcome"] != "success"
        now = time.monotonic()
        last = self.done == self.total
        if self.tty:
            self.stream.write("\r\033[K" + self.line() + ("\n" if last else ""))
            self.stream.flush()
        elif force or last or now - self.last >= self.period:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self.last = now


def _duration(s: float) -> str:
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


class _TerminationAsInterrupt:
    """SIGTERM and SIGHUP raise KeyboardInterrupt in the main thread, as Ctrl-C does."""

    def __enter__(self):
        self.old = {}
        if threading.current_thread() is threading.main_thread():
            def handler(signum, frame):
                raise KeyboardInterrupt(f"signal {signum}")
            for sig in (signal.SIGTERM, signal.SIGHUP):
                self.old[sig] = signal.signal(sig, handler)
        return self

    def __exit__(self, *exc):
        for sig, h in self.old.items():
            signal.signal(sig, h)
        return False


def security_from(ca: str | None, cert: str | None, key: str | None):
    """A Dask ``Security`` for TLS (all three files), or None."""
    given = [x for x in (ca, cert, key) if x]
    if not given:
        return None
    if len(given) != 3:
        raise ConfigError("--tls-ca-file, --tls-cert and --tls-key: expected all three or "
                          "none")
    for name, f in (("--tls-ca-file", ca), ("--tls-cert", cert), ("--tls-key", key)):
        if not Path(f).is_file():
            raise ConfigError(f"{name} {f}: not found")
    from distributed.security import Security
    return Security(tls_ca_file=ca, tls_client_cert=cert, tls_client_key=key,
                    require_encryption=True)


def _tls_configured(security) -> bool:
    from distributed.security import Security
    sec = security if security is not None else Security()
    return sec.get_connection_args("client").get("ssl_context") is not None


def connect(scheduler: str | None, workers: int | None, dashboard: str | None = None,
            security=None, timeout: float = CONNECT_TIMEOUT):
    """(client, cluster or None): a LocalCluster on 127.0.0.1, or the given scheduler."""
    require_dask()
    from distributed import Client, LocalCluster
    if scheduler is not None:
        if "://" not in scheduler:
            raise ConfigError(f"--scheduler {scheduler!r}: expected an address such as "
                              "tcp://HOST:PORT or tls://HOST:PORT")
        if scheduler.startswith("tls://") and not _tls_configured(security):
            raise ConfigError(f"--scheduler {scheduler}: a tls:// address needs "
                              "--tls-ca-file, --tls-cert and --tls-key (or Dask's "
                              "distributed.comm.tls configuration)")
        try:
            client = Client(scheduler, timeout=timeout, security=security,
                            set_as_default=False)
            client.run(warm_up)
        except (OSError, TimeoutError) as err:
            raise ConfigError(f"--scheduler {scheduler}: unreachable within "
                              f"{timeout:g} s ({type(err).__name__}: "
                              f"{str(err).splitlines()[0] if str(err) else ''})") from None
        if not client.scheduler_info().get("workers"):
            try:
                client.wait_for_workers(1, timeout=timeout)
            except (OSError, TimeoutError):
                client.close()
                raise ConfigError(f"--scheduler {scheduler}: has no workers (waited "
                                  f"{timeout:g} s)") from None
        return client, None
    n = workers or os.cpu_count() or 1
    if n < 1:
        raise ConfigError(f"--workers {n}: expected at least 1")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           host="127.0.0.1", scheduler_port=0, protocol="tcp",
                           # Dask's scheduler always serves HTTP (/health, /info, and the
                           # dashboard where bokeh is installed): unasked, on a free port of
                           # loopback, so two campaigns never fight over 8787
                           dashboard_address=dashboard or "127.0.0.1:0",
                           silence_logs=logging.CRITICAL,
                           scheduler_kwargs={"allowed_failures": ALLOWED_FAILURES})
    try:
        client = Client(cluster, set_as_default=False)
        client.run(warm_up)
    except BaseException:
        cluster.close()
        raise
    return client, cluster


def warm_up() -> None:
    """In each worker, once: import what a case needs, so the first case is not charged
    for the imports (the engine's per-case overhead is measured without them)."""
    import space_docking.campaign.cases  # noqa: F401
    import space_docking.run  # noqa: F401


def campaign_hash(spec: Spec, dds: bool = False) -> str:
    """The spec's hash; over DDS another one (results at round-off apart are not mixed)."""
    if not dds:
        return spec.hash
    import hashlib
    return hashlib.sha256((spec.hash + ":dds").encode()).hexdigest()


def prepare(spec: Spec, out: Path, dds: bool = False) -> tuple[Store, list, str]:
    """Everything checked that can be before a cluster starts: the metrics against a
    two-step run, the output folder against the spec's hash. (store, cases to run, hash)."""
    check_metrics(spec, probe(spec))
    store = Store(out)
    h = campaign_hash(spec, dds)
    store.check(h)
    done = store.done()
    todo = [c for c in spec.cases if c.index not in done]
    return store, todo, h


def run_campaign(spec: Spec, out: Path, *, workers: int | None = None,
                 scheduler: str | None = None, dashboard: str | None = None,
                 security=None, connect_timeout: float = CONNECT_TIMEOUT,
                 stream: TextIO | None = None, dds: bool = False,
                 on_record: Callable[[dict], None] | None = None) -> Summary:
    """Run the cases of ``spec`` that ``out`` has no record of; return the summary."""
    t0 = time.monotonic()
    stream = stream if stream is not None else sys.stdout
    store, todo, h = prepare(spec, Path(out), dds)
    n = len(spec.cases)
    resumed = n - len(todo)
    if resumed:
        stream.write(f"campaign: resuming in {out}: {resumed} of {n} cases done, "
                     f"{len(todo)} to run\n")
    client = cluster = None
    cases_wall = 0.0
    with _TerminationAsInterrupt():
        try:
            if todo:
                require_dask()
                client, cluster = connect(scheduler, workers, dashboard, security,
                                          connect_timeout)
            store.open(h, spec.data, n, spec.path.name if spec.path else "")
            if todo:
                where = scheduler or f"a LocalCluster of {len(cluster.workers)} workers on " \
                    "127.0.0.1"
                if cluster is not None and cluster.dashboard_link and dashboard:
                    where += f" (dashboard {cluster.dashboard_link})"
                stream.write(f"campaign: {len(todo)} cases on {where}\n")
                stream.flush()
                t_cases = time.monotonic()
                _run(client, spec, todo, store, Progress(n, resumed, stream), on_record, dds)
                cases_wall = time.monotonic() - t_cases
        finally:
            if client is not None:
                client.close()
            if cluster is not None:
                cluster.close()
    rows = store.write_table(spec.parameters, spec.metrics, h)
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["outcome"]] = counts.get(r["outcome"], 0) + 1
    return Summary(n, len(todo), resumed, counts, time.monotonic() - t0, rows, cases_wall)


def _run(client, spec: Spec, todo, store: Store, progress: Progress, on_record,
         dds: bool = False) -> None:
    from distributed import as_completed
    token = uuid.uuid4().hex[:8]
    futures = {}
    for case in todo:
        job = Job(case.index, spec.scenario, case.controller, case.overrides, case.parameters,
                  spec.metrics, spec.success, dds)
        fut = client.submit(run_case, job, key=f"campaign-case-{case.index}-{token}",
                            pure=False, retries=0)
        futures[fut] = case
    progress.update(force=True)
    for fut in as_completed(list(futures), loop=client.loop):
        case = futures.pop(fut)
        try:
            rec = fut.result()
        except Exception as err:  # noqa: BLE001 - the worker died running it, ...
            rec = {"case": case.index, "parameters": case.parameters,
                   "controller": case.controller, "outcome": "error",
                   "reason": f"{type(err).__name__}: {err}".splitlines()[0],
                   "metrics": {m: None for m in spec.metrics or []}, "wall_time": None}
        fut.release()
        store.write_case(rec)
        if on_record is not None:
            on_record(rec)
        progress.update(rec)

