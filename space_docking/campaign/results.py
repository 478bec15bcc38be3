"""The results of a campaign on disk: one file per case, the table assembled from them.

``OUT/campaign.json`` holds the spec's hash (and the spec as read); a later run with
the same ``--out`` and another spec is refused. ``OUT/cases/NNNNNN.json`` is one case's
record, written as it finishes (a temporary file renamed over, so a kill leaves either
the whole record or none). ``OUT/results.json`` and ``OUT/results.csv`` are the table:
one row per case in case order, columns case, the varied parameters, controller,
outcome, reason, the metrics kept, wall_time. Cases without a file are the ones to run.
"""
from __future__ import annotations

import csv
import io
import json
import os
import signal
import threading
from pathlib import Path
from typing import Any, Iterable

from space_docking.errors import ConfigError

FORMAT = 1
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file, sync it and rename it over ``path``; Ctrl-C and
    SIGTERM wait until the rename is done (a stop never leaves a half-written record).

    Blocking the signals for this thread is not enough: Python runs its handlers in the
    main thread whichever thread the OS delivered the signal to (Dask's threads do not
    block it), so in the main thread the handlers are swapped for ones that only note the
    signal, and the noted signal is raised again once the file is in place. Whatever still
    interrupts the write (a signal in another thread) removes the temporary file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    noted: list[int] = []
    saved = {}
    if threading.current_thread() is threading.main_thread():
        for sig in _STOP_SIGNALS:
            if signal.getsignal(sig) is not None:  # None: a handler not set from Python
                saved[sig] = signal.signal(sig, lambda n, _frame: noted.append(n))
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
        for sig, handler in saved.items():
            signal.signal(sig, handler)
        if noted:
            signal.raise_signal(noted[0])  # to the handler that was in place


def dumps(data: Any) -> str:
    return json.dumps(data, indent=1, sort_keys=True, allow_nan=False, default=str) + "\n"


class Store:
    """The folder of one campaign's results."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.cases_dir = self.out / "cases"

    # --- the spec's identity ----------------------------------------------------
    def check(self, spec_hash: str) -> None:
        """ConfigError unless the folder is new, empty, or holds results of this spec."""
        meta = self.out / "campaign.json"
        if meta.exists():
            try:
                old = json.loads(meta.read_text())
            except (OSError, ValueError):
                raise ConfigError(f"--out {self.out}: campaign.json is unreadable: remove the "
                                  "folder or choose another") from None
            if old.get("spec_hash") != spec_hash:
                raise ConfigError(
                    f"--out {self.out}: holds results of another spec (hash "
                    f"{str(old.get('spec_hash'))[:12]}, this one {spec_hash[:12]}; the "
                    "scenario's files count too): use another --out, or remove it to start "
                    "over")
            return
        if self.out.exists() and not self.out.is_dir():
            raise ConfigError(f"--out {self.out}: is a file: expected a folder")
        if self.out.exists() and any(self.out.iterdir()):
            raise ConfigError(f"--out {self.out}: exists and is not a campaign's folder "
                              "(no campaign.json): choose an empty or new folder")

    def open(self, spec_hash: str, spec_data: dict, n_cases: int, spec_name: str) -> None:
        """Create the folder, or check that it holds results of this very spec."""
        self.check(spec_hash)
        meta = self.out / "campaign.json"
        if meta.exists():
            return
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        _write_atomic(meta, dumps({"format": FORMAT, "spec_hash": spec_hash, "spec": spec_name,
                                   "cases": n_cases, "spec_data": spec_data}))

    # --- cases ------------------------------------------------------------------
    def case_path(self, index: int) -> Path:
        return self.cases_dir / f"{index:06d}.json"

    def write_case(self, record: dict) -> None:
        self.cases_dir.mkdir(parents=True, exist_ok=True)
        _write_atomic(self.case_path(record["case"]), dumps(record))

    def done(self) -> set[int]:
        """Indices of the cases with a record (leftover temporary files removed)."""
        out = set()
        if not self.cases_dir.is_dir():
            return out
        for p in self.cases_dir.iterdir():
            if p.name.endswith(".tmp"):
                p.unlink(missing_ok=True)
            elif p.suffix == ".json" and p.stem.isdigit():
                out.add(int(p.stem))
        return out

    def records(self) -> list[dict]:
        recs = []
        for i in sorted(self.done()):
            recs.append(json.loads(self.case_path(i).read_text()))
        return recs

    # --- the table --------------------------------------------------------------
    def write_table(self, parameters: list[str], metrics: list[str] | None,
                    spec_hash: str) -> list[dict]:
        recs = self.records()
        if metrics is None:
            metrics = sorted({k for r in recs for k in r["metrics"]})
        rows = [row(r, parameters, metrics) for r in recs]
        _write_atomic(self.out / "results.json", dumps({
            "spec_hash": spec_hash, "parameters": parameters, "metrics": metrics,
            "cases": rows}))
        _write_atomic(self.out / "results.csv", to_csv(rows, columns(parameters, metrics)))
        return rows


def columns(parameters: list[str], metrics: list[str]) -> list[str]:
    ctrl = [] if "controller" in parameters else ["controller"]
    return ["case", *parameters, *ctrl, "outcome", "reason", *metrics, "wall_time"]


def row(rec: dict, parameters: list[str], metrics: list[str]) -> dict:
    out = {"case": rec["case"]}
    out.update({p: rec["parameters"].get(p) for p in parameters})
    out.update({"controller": rec.get("controller"), "outcome": rec["outcome"],
                "reason": rec["reason"]})
    out.update({m: rec["metrics"].get(m) for m in metrics})
    out["wall_time"] = rec["wall_time"]
    return out


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


def to_csv(rows: Iterable[dict], cols: list[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    return buf.getvalue()
