"""Matplotlib helpers the reports share (Agg backend): the module, axes labels, saving."""
from __future__ import annotations

from pathlib import Path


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
