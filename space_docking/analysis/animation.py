"""``motion.gif``: the run played back from the markers in its bag (what Foxglove shows).

The plant's ``~/markers`` (visualization_msgs/MarkerArray, frame ``world``) are read back
and drawn in the plane of motion at real proportions (equal axes, every shape at its
recorded size): boxes as rectangles, cylinders as bars of their diameter, spheres as
circles, line strips as lines, arrows as arrows. About :data:`PLAYBACK` seconds of playback
at :data:`FPS` frames a second, the marker messages picked evenly over the run.

Written with matplotlib's PillowWriter (Pillow comes with matplotlib); where Pillow is
missing, with ImageMagick's ``convert`` through matplotlib's ImageMagickWriter when that is
on PATH; else no GIF and :func:`motion_gif` says why.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

PLAYBACK = 10.0  # [s] of GIF
FPS = 10  # [frames/s]
SIZE = (6.4, 4.8)  # [in] at DPI: 512 x 384 pixels
DPI = 80

CUBE, SPHERE, CYLINDER, LINE_STRIP, ARROW = 1, 2, 3, 4, 0


def _rot(o) -> np.ndarray:
    x, y, z, w = o.x, o.y, o.z, o.w
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def marker_frames(bag, topic: str | None = None) -> tuple[list[float], list[list[Any]]]:
    """(sim times, marker lists) of every MarkerArray message on ``topic`` (default: the
    first topic ending in ``/markers``)."""
    if topic is None:
        cands = sorted(t for t in bag.topics if t.endswith("/markers"))
        if not cands:
            return [], []
        topic = cands[0]
    times, frames = [], []
    for _, arr in bag.messages(topic):
        if not arr.markers:
            continue
        st = arr.markers[0].header.stamp
        times.append(st.sec + st.nanosec * 1e-9)
        frames.append(list(arr.markers))
    return times, frames


def plane_of(frames) -> tuple[int, int]:
    """The two world axes the markers move in (the third has the least spread)."""
    pts = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                    for ms in frames for m in ms])
    spread = pts.max(axis=0) - pts.min(axis=0)
    drop = int(np.argmin(spread))
    a, b = [i for i in range(3) if i != drop]
    return a, b


def _outline(m, a: int, b: int):
    """What to draw for one marker: ('poly', (k, 2)) | ('circle', centre, r) | ('line', pts)."""
    p = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
    R = _rot(m.pose.orientation)
    s = np.array([m.scale.x, m.scale.y, m.scale.z])
    c = p[[a, b]]
    if m.type == SPHERE:
        return ("circle", c, 0.5 * s[0])
    if m.type == CUBE:
        inplane = np.linalg.norm(R[[a, b], :], axis=0)  # each box axis projected
        i, j = np.argsort(inplane)[::-1][:2]
        ei, ej = R[[a, b], i] * 0.5 * s[i], R[[a, b], j] * 0.5 * s[j]
        return ("poly", np.array([c + ei + ej, c - ei + ej, c - ei - ej, c + ei - ej]))
    if m.type == CYLINDER:
        ez = R[[a, b], 2] * 0.5 * s[2]
        n = np.array([-ez[1], ez[0]])
        norm = np.linalg.norm(n)
        n = n / norm * 0.5 * s[0] if norm > 1e-12 else np.zeros(2)
        return ("poly", np.array([c + ez + n, c - ez + n, c - ez - n, c + ez - n]))
    if m.type == LINE_STRIP:
        pts = np.array([[q.x, q.y, q.z] for q in m.points])
        return ("line", pts[:, [a, b]] if len(pts) else np.zeros((0, 2)))
    if m.type == ARROW:
        ex = R[[a, b], 0] * s[0]
        return ("line", np.array([c, c + ex]))
    return None


def _writer():
    from matplotlib import animation
    if animation.writers.is_available("pillow"):
        return animation.PillowWriter(fps=FPS), "pillow"
    if animation.writers.is_available("imagemagick"):
        return animation.ImageMagickWriter(fps=FPS), "imagemagick"
    return None, "neither Pillow nor ImageMagick is available"


def motion_gif(bag, path: Path, title: str = "") -> tuple[Path | None, str]:
    """Write ``path`` (a GIF) from the markers in ``bag``; (path or None, how or why not)."""
    times, frames = marker_frames(bag)
    if not frames:
        return None, "no markers in the bag"
    writer, how = _writer()
    if writer is None:
        return None, how
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    n = min(len(frames), int(PLAYBACK * FPS))
    pick = np.unique(np.linspace(0, len(frames) - 1, n).round().astype(int))
    a, b = plane_of([frames[i] for i in pick])
    names = "xyz"
    # the limits of the whole run, so the picture does not jump
    pts = []
    for i in pick:
        for m in frames[i]:
            o = _outline(m, a, b)
            if o is None:
                continue
            if o[0] == "circle":  # the circle's bounding box
                pts.append(np.array([o[1] - o[2], o[1] + o[2]]))
            else:
                pts.append(o[1])
    allp = np.vstack([p for p in pts if len(p)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.05 * float(max(hi - lo)) + 0.1
    fig, ax = plt.subplots(figsize=SIZE)
    path = Path(path)
    with writer.saving(fig, str(path), DPI):
        for i in pick:
            ax.clear()
            for m in frames[i]:
                o = _outline(m, a, b)
                if o is None:
                    continue
                col = (m.color.r, m.color.g, m.color.b, max(0.2, m.color.a))
                if o[0] == "poly":
                    ax.add_patch(Polygon(o[1], closed=True, fc=col, ec="k", lw=0.3))
                elif o[0] == "circle":
                    ax.add_patch(Circle(o[1], o[2], fc=col, ec="k", lw=0.3))
                elif len(o[1]):
                    ax.plot(o[1][:, 0], o[1][:, 1], "-", color=col, lw=1.2)
            ax.set_xlim(lo[0] - pad, hi[0] + pad)
            ax.set_ylim(lo[1] - pad, hi[1] + pad)
            ax.set_aspect("equal")
            ax.set_xlabel(f"world {names[a]} [m]")
            ax.set_ylabel(f"world {names[b]} [m]")
            ax.set_title(f"{title}  t = {times[i]:6.2f} s".strip())
            ax.grid(True, alpha=0.3)
            writer.grab_frame()
    plt.close(fig)
    return path, f"{len(pick)} frames at {FPS} fps ({how})"


__all__ = ["motion_gif", "marker_frames", "plane_of", "PLAYBACK", "FPS"]
