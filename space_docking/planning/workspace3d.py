"""The six-joint arm's reachable workspace: the image of Table 10's position ranges under
the task frame's forward kinematics, as a 3-D point cloud and its sections (pure numpy;
the model is passed in, Matplotlib only to draw).

The cloud: ``samples`` configurations drawn uniformly (fixed ``seed``) inside the
position limits, each mapped to the task frame's position (the wind-tunnel model's
centre) [m]. Sections: the points within ``half_width`` of the plane ``x = x0`` (the
vertical plane of the arm at torso yaw 0) and of ``z = z0`` (the height of the home pose's
centre).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Cloud:
    """Reachable positions ``points`` ``(N, 3)`` [m] of the configurations ``q`` ``(N, n)``."""

    points: np.ndarray
    q: np.ndarray

    @property
    def extent(self) -> np.ndarray:
        """``(3, 2)``: min and max of x, y, z [m]."""
        return np.stack([self.points.min(axis=0), self.points.max(axis=0)], -1)

    def section(self, axis: int, value: float, half_width: float) -> np.ndarray:
        """The points within ``half_width`` [m] of the plane ``x_axis = value``."""
        return self.points[np.abs(self.points[:, axis] - value) <= half_width]


def reachable_cloud(model, samples: int = 20000, seed: int = 0) -> Cloud:
    """The task frame's positions over ``samples`` uniform configurations inside the
    model's position limits."""
    lim = np.asarray(model.position_limits, dtype=float)
    rng = np.random.default_rng(seed)
    q = rng.uniform(lim[:, 0], lim[:, 1], (samples, lim.shape[0]))
    pts = np.array([model.pose(qk)[:3] for qk in q])
    return Cloud(pts, q)


def workspace3d_figure(model, cloud: Cloud, *, center=None, half_width: float = 0.05):
    """A Figure (Agg canvas): the cloud in 3-D (every 4th point), its x = x0 and z = z0
    sections, ``center`` (the home pose's centre) marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    c = np.zeros(3) if center is None else np.asarray(center, dtype=float)
    fig = Figure(figsize=(13.0, 4.8), constrained_layout=True)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    p = cloud.points[::4]
    ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=0.5, alpha=0.3)
    ax.scatter([c[0]], [c[1]], [c[2]], c="r", s=20)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{len(cloud.points)} configurations inside Table 10's ranges", fontsize=9)
    for k, (axis, (i, j), name) in enumerate(((0, (1, 2), "x"), (2, (0, 1), "z"))):
        a = fig.add_subplot(1, 3, 2 + k)
        s = cloud.section(axis, c[axis], half_width)
        a.plot(s[:, i], s[:, j], ".", ms=1.5, alpha=0.5)
        a.plot([c[i]], [c[j]], "r+", ms=10, label="home centre")
        a.set_xlabel("xyz"[i] + " [m]")
        a.set_ylabel("xyz"[j] + " [m]")
        a.set_aspect("equal")
        a.grid(True, alpha=0.3)
        a.set_title(f"section {name} = {c[axis]:.3f} m (+- {half_width:g} m): {len(s)} points",
                    fontsize=9)
        a.legend(fontsize=8)
    fig.suptitle("Reachable workspace of the six-joint arm's wind-tunnel model centre",
                 fontsize=11)
    return fig
