"""Matplotlib helpers the reports share (Agg backend): the module, axes labels, saving, and
the two docking figures the planar and the 3-D reports both draw."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _label(ax, xlabel: str, ylabel: str, title: str, fontsize=None) -> None:
    """Axes labels with units, a title, a light grid and the legend."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=fontsize)


def _save(fig, path: Path, figures: list[Path]) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    figures.append(path)


def wall_distance_figure(t, dist, what: str, title: str, path: Path,
                         figures: list[Path]) -> None:
    """Signed distance [m] of ``what`` to the wall against time, precontact shaded."""
    fig, ax = _plt().subplots(figsize=(8, 4))
    ax.plot(t, dist * 1e3, label=f"signed distance to the {what}")
    ax.axhline(0.0, color="k", lw=0.8)
    neg = dist < 0
    if neg.any():
        ax.fill_between(t, dist * 1e3, 0, where=neg, color="r", alpha=0.3,
                        label="precontact (beyond the wall)")
    _label(ax, "time [s]", "distance [mm]", title)
    _save(fig, path, figures)


def speed_distance_figure(err, speed, schedule, what: str, xlabel: str, title: str,
                          path: Path, figures: list[Path]) -> None:
    """Speed [m/s] of ``what`` against its distance to the target, with control 2's desired
    speed vd(d) when ``schedule`` is given; distance decreasing to the right."""
    fig, ax = _plt().subplots(figsize=(8, 4))
    ax.plot(err, speed, label=f"|v| of the {what}")
    if schedule is not None:
        d = np.linspace(0.0, max(float(err.max()), schedule.e_ini) * 1.02, 400)
        ax.plot(d, [schedule.speed(x) for x in d], "--", label="desired vd(d) (Eq. 35)")
    ax.invert_xaxis()
    _label(ax, xlabel, "speed [m/s]", title)
    _save(fig, path, figures)
