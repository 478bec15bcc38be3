"""``space-docking workspace``: the elbow arm's reachable workspace as a figure (Fig. 21).

The workspace is the tip's image of Table 10's position ranges of elbow pitch and
wrist pitch (:func:`space_docking.planning.reachable_workspace`); Eq. (89)'s path is
drawn on it. The model (link lengths, limits) comes from a params file, by default
``config/elbow_2dof.yaml``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from space_docking.errors import ConfigError
from space_docking.planning.limits import JointLimits
from space_docking.planning.trajectories import Sinusoid
from space_docking.planning.workspace import plot_workspace, reachable_workspace

DEFAULT_PARAMS = "elbow_2dof.yaml"


def workspace_figure(model, *, path=None, samples: int = 81):
    """A matplotlib Figure (Agg canvas) of the workspace of ``model`` with ``path``
    ``(N, 2)`` [m] (default: Eq. 89 over one period)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    lengths = (float(model.l1), float(model.l2))
    limits = JointLimits.from_model(model)
    if path is None:
        path = Sinusoid().sample(np.linspace(0.0, 1.0, 401))[0]
    fig = Figure(figsize=(8.0, 6.5), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    plot_workspace(ax, lengths, limits, path=path, samples=samples,
                   path_kw={"label": "Eq. (89) path"})
    ax.plot([0.0], [0.0], "ks", ms=6, label="joint 1 (elbow pitch)")
    deg = math.degrees
    ax.set_title("Reachable workspace of the 2-DOF elbow arm over Table 10 position limits\n"
                 f"elbow pitch [{deg(limits.lower[0]):.1f}, {deg(limits.upper[0]):.1f}] deg, "
                 f"wrist pitch [{deg(limits.lower[1]):.1f}, {deg(limits.upper[1]):.1f}] deg; "
                 f"l1 = {lengths[0]:g} m, l2 = {lengths[1]:g} m", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8)
    return fig


def cmd_workspace(args) -> int:
    """``space-docking workspace [--out FILE.png] [--params FILE]``."""
    from space_docking.models import load_model
    from space_docking.scenario import resolve_config_path

    params = resolve_config_path(args.params or DEFAULT_PARAMS)
    model = load_model(str(params))
    if getattr(model, "task_dim", 3) == 6 and hasattr(model, "pose"):
        return _workspace3d(model, Path(args.out))
    if not (hasattr(model, "l1") and hasattr(model, "l2")):
        raise ConfigError(f"params file '{params}': describes a {type(model).__name__}; the "
                          "workspace is drawn for the elbow_2dof and mta6 models")
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise ConfigError(f"--out {str(out)!r}: expected a .png file")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig = workspace_figure(model)
    fig.savefig(out, dpi=130)
    ws = reachable_workspace((model.l1, model.l2), JointLimits.from_model(model), samples=81)
    ymin, ymax, zmin, zmax = ws.extent
    print(f"workspace: y in [{ymin:.3f}, {ymax:.3f}] m, z in [{zmin:.3f}, {zmax:.3f}] m; "
          f"wrote {out}")
    return 0


def _workspace3d(model, out: Path) -> int:
    """The six-joint arm's cloud and sections (:mod:`space_docking.planning.workspace3d`),
    centred on the home pose of ``trajectory.attitude_sweep.home``'s default."""
    from space_docking.planning.config import TRAJECTORY_SPECS
    from space_docking.planning.workspace3d import reachable_cloud, workspace3d_figure

    if out.suffix.lower() != ".png":
        raise ConfigError(f"--out {str(out)!r}: expected a .png file")
    home = next(s.default for s in TRAJECTORY_SPECS
                if s.name == "trajectory.attitude_sweep.home")
    center = None
    if len(home) == len(model.actuated_joints):
        center = model.pose(np.radians(home))[:3]
    cloud = reachable_cloud(model)
    out.parent.mkdir(parents=True, exist_ok=True)
    workspace3d_figure(model, cloud, center=center).savefig(out, dpi=110)
    e = cloud.extent
    print(f"workspace: x in [{e[0, 0]:.3f}, {e[0, 1]:.3f}] m, y in [{e[1, 0]:.3f}, "
          f"{e[1, 1]:.3f}] m, z in [{e[2, 0]:.3f}, {e[2, 1]:.3f}] m "
          f"({len(cloud.points)} configurations); wrote {out}")
    return 0
