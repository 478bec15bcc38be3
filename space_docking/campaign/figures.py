"""Figures of a campaign's table: success rate and worst metric per parameter, and a map
over two grid parameters with the success region outlined.

The metric shown is the one the success rule compares first (``min_signed_distance``
for ``"> -1e-4"``); its worst value is the smallest for a ``>`` rule, the largest for a
``<`` rule (with no comparison: the first kept metric, smallest). Cases that stopped
(outcome ``error`` or ``invalid``) have no metric: they count as unsuccessful and are
marked with a cross on the map.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from space_docking.campaign.rules import metric_value


def focus_metric(spec, rows) -> tuple[str | None, str, float | None]:
    """(metric, 'min' or 'max' = the worst direction, the rule's threshold or None)."""
    for c in spec.success:
        if c.op in (">", ">="):
            return c.metric, "min", c.value
        if c.op in ("<", "<="):
            return c.metric, "max", c.value
    for m in spec.metrics or sorted({k for r in rows for k in r}):
        if any(_metric(r, m) is not None for r in rows):
            return m, "min", None
    return None, "min", None


def _num(x: Any) -> float | None:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return None
    return float(x) if math.isfinite(x) else None


def _metric(row: dict, name: str, worst: str = "min") -> float | None:
    """The row's value of ``name``; of a list, its worst element."""
    x = row[name] if name in row else metric_value(row, name)
    if isinstance(x, (list, tuple)):
        vals = [v for v in (_num(e) for e in x) if v is not None]
        return (min(vals) if worst == "min" else max(vals)) if vals else None
    return _num(x)


def _axis_values(rows, p) -> tuple[np.ndarray, list]:
    """Per row, the group its value of ``p`` falls in; the groups' centres (or labels)."""
    vals = [r.get(p) for r in rows]
    nums = [_num(v) for v in vals]
    distinct = sorted({repr(v) for v in vals})
    if any(n is None for n in nums) or len(distinct) <= 12:
        labels = sorted({v for v in vals}, key=lambda v: (_num(v) is None, _num(v) or 0, str(v)))
        index = {repr(v): i for i, v in enumerate(labels)}
        return np.array([index[repr(v)] for v in vals]), labels
    x = np.asarray(nums)
    edges = np.quantile(x, np.linspace(0, 1, 9))
    edges[-1] += 1e-12 * max(1.0, abs(edges[-1]))
    g = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, 7)
    centres = [float(np.mean(x[g == i])) if np.any(g == i) else float("nan") for i in range(8)]
    return g, centres


def per_parameter(rows, p: str, metric: str | None, worst: str = "min"):
    """(values or bin centres of ``p``, success rate, worst ``metric``) per group."""
    pick = np.nanmin if worst == "min" else np.nanmax
    groups, centres = _axis_values(rows, p)
    n = len(centres)
    rate = np.full(n, np.nan)
    wv = np.full(n, np.nan)
    for i in range(n):
        sel = [r for r, g in zip(rows, groups) if g == i]
        if not sel:
            continue
        rate[i] = np.mean([r["outcome"] == "success" for r in sel])
        vals = [_metric(r, metric, worst) for r in sel] if metric else []
        vals = [v for v in vals if v is not None]
        if vals:
            wv[i] = pick(vals)
    return centres, rate, wv


def campaign_figures(rows: list[dict], spec, out: Path) -> list[Path]:
    if not rows:
        return []
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = Path(out)
    metric, worst, threshold = focus_metric(spec, rows)
    pick = np.nanmin if worst == "min" else np.nanmax
    figs = []
    varied = [p for p in spec.parameters if len({repr(r.get(p)) for r in rows}) > 1]
    for p in varied:
        centres, rate, wv = per_parameter(rows, p, metric, worst)
        n = len(centres)
        numeric = all(_num(c) is not None for c in centres)
        x = np.asarray(centres, dtype=float) if numeric else np.arange(n)
        fig, axes = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
        axes[0].plot(x, 100 * rate, "o-")
        axes[0].set_ylabel("success [%]")
        axes[0].set_ylim(-5, 105)
        axes[0].grid(True, alpha=0.3)
        if metric:
            axes[1].plot(x, wv, "s-", color="C1")
            if threshold is not None:
                axes[1].axhline(threshold, color="k", lw=0.8, ls="--", label="rule")
                axes[1].legend(loc="best")
            axes[1].set_ylabel(f"{'lowest' if worst == 'min' else 'highest'} {metric}")
        axes[1].grid(True, alpha=0.3)
        axes[1].set_xlabel(p)
        if not numeric:
            axes[1].set_xticks(x, [str(c) for c in centres], rotation=20)
        fig.suptitle(f"{spec.scenario.name}: {len(rows)} cases")
        fig.tight_layout()
        path = out / f"success_{_fname(p)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        figs.append(path)
    grid_axes = [p for p in (spec.data.get("grid") or {}) if p in varied]
    if len(grid_axes) == 2 and metric:
        path = _map(rows, spec, grid_axes, metric, pick, worst, threshold, out, plt)
        if path is not None:
            figs.append(path)
    return figs


def _fname(p: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in p)


def _map(rows, spec, axes, metric, pick, worst, threshold, out: Path, plt):
    px, py = axes
    xs = sorted({r[px] for r in rows}, key=float) if all(_num(r[px]) is not None
                                                         for r in rows) else None
    ys = sorted({r[py] for r in rows}, key=float) if all(_num(r[py]) is not None
                                                         for r in rows) else None
    if xs is None or ys is None:
        return None
    Z = np.full((len(ys), len(xs)), np.nan)
    S = np.zeros((len(ys), len(xs)))
    stopped = np.zeros((len(ys), len(xs)), dtype=bool)
    for j, yv in enumerate(ys):
        for i, xv in enumerate(xs):
            sel = [r for r in rows if r[px] == xv and r[py] == yv]
            vals = [v for v in (_metric(r, metric, worst) for r in sel) if v is not None]
            if vals:
                Z[j, i] = pick(vals)
            S[j, i] = np.mean([r["outcome"] == "success" for r in sel]) if sel else np.nan
            stopped[j, i] = any(r["outcome"] in ("error", "invalid") for r in sel)
    fig, ax = plt.subplots(figsize=(6.8, 5.2))
    X, Y = np.asarray(xs, float), np.asarray(ys, float)
    mesh = ax.pcolormesh(X, Y, np.ma.masked_invalid(Z), shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label=f"{'lowest' if worst == 'min' else 'highest'} {metric}")
    if len(xs) > 1 and len(ys) > 1 and np.nanmax(S) > 0 and np.nanmin(S) < 1:
        ax.contour(X, Y, np.nan_to_num(S), levels=[0.5], colors="w", linewidths=2.0)
    ok = S >= 1.0
    gx, gy = np.meshgrid(X, Y)
    ax.plot(gx[ok], gy[ok], "o", mfc="none", mec="w", ms=5, label="success")
    if stopped.any():
        ax.plot(gx[stopped], gy[stopped], "x", color="r", ms=7, label="stopped (error)")
    ax.set_xlabel(px)
    ax.set_ylabel(py)
    rule = f" (rule: {metric} {'>' if worst == 'min' else '<'} {threshold:g})" \
        if threshold is not None else ""
    ax.set_title(f"{spec.scenario.name}: success region outlined{rule}", fontsize=9)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = out / "map.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
