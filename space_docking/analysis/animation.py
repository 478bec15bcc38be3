"""``motion.gif``: the run played back from the markers in its bag (what Foxglove shows).

The plant's ``~/markers`` (visualization_msgs/MarkerArray, frame ``world``) are read back
and drawn in the plane of motion at real proportions (equal axes, every shape at its
recorded size): boxes as rectangles, cylinders as bars of their diameter, spheres as
circles, line strips as lines, arrows as arrows. About :data:`PLAYBACK` seconds of playback
at :data:`FPS` frames a second, the marker messages picked evenly over the run.

The axes are drawn once and each frame's shapes over them (matplotlib's blitting), the
frames written by Pillow (a dependency of matplotlib's).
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


def _artist(o, m):
    """The matplotlib artist of one marker's outline ``o``, in its recorded colour."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle, Polygon
    col = (m.color.r, m.color.g, m.color.b, max(0.2, m.color.a))
    if o[0] == "poly":
        return Polygon(o[1], closed=True, fc=col, ec="k", lw=0.3)
    if o[0] == "circle":
        return Circle(o[1], o[2], fc=col, ec="k", lw=0.3)
    if len(o[1]):
        return Line2D(o[1][:, 0], o[1][:, 1], color=col, lw=1.2)
    return None


def _paletted(images: list[np.ndarray]) -> list:
    """The frames as Pillow images on one palette of 256 colours, the one quantized from
    every third pixel of every frame (so a colour that shows in any frame is in it): a
    palette of its own for each frame cost 40 ms a frame, mapping onto this one 1 ms."""
    from PIL import Image
    sample = Image.fromarray(np.vstack([im[::3, ::3] for im in images]))
    palette = sample.quantize(256)
    return [Image.fromarray(im).quantize(palette=palette, dither=Image.Dither.NONE)
            for im in images]


def motion_gif(bag, path: Path, title: str = "") -> tuple[Path | None, str]:
    """Write ``path`` (a GIF) from the markers in ``bag``; (path or None, how or why not)."""
    times, frames = marker_frames(bag)
    if not frames:
        return None, "no markers in the bag"
    import importlib.util
    if importlib.util.find_spec("PIL") is None:  # matplotlib's dependency: a broken install
        return None, "Pillow is not installed"
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = min(len(frames), int(PLAYBACK * FPS))
    pick = np.unique(np.linspace(0, len(frames) - 1, n).round().astype(int))
    a, b = plane_of([frames[i] for i in pick])
    names = "xyz"
    outlines = {i: [(o, m) for m in frames[i] if (o := _outline(m, a, b)) is not None]
                for i in pick}
    # the limits of the whole run, so the picture does not jump
    pts = [np.array([o[1] - o[2], o[1] + o[2]]) if o[0] == "circle" else o[1]
           for i in pick for o, _ in outlines[i]]
    allp = np.vstack([p for p in pts if len(p)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.05 * float(max(hi - lo)) + 0.1
    fig, ax = plt.subplots(figsize=SIZE, dpi=DPI)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(f"world {names[a]} [m]")
    ax.set_ylabel(f"world {names[b]} [m]")
    ax.grid(True, alpha=0.3)
    head = ax.set_title(" ", animated=True)
    # axes, ticks, labels and grid drawn once; each frame is that picture with the frame's
    # shapes and title drawn over it (a full redraw a frame spent 0.27 s on the ticks)
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    images = []
    for i in pick:
        fig.canvas.restore_region(background)
        shapes = [art for o, m in outlines[i] if (art := _artist(o, m)) is not None]
        for art in shapes:
            art.set_animated(True)
            ax.add_artist(art)
            ax.draw_artist(art)
        head.set_text(f"{title}  t = {times[i]:6.2f} s".strip())
        ax.draw_artist(head)
        images.append(np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy())
        for art in shapes:
            art.remove()
    plt.close(fig)
    path = Path(path)
    gif = _paletted(images)
    gif[0].save(path, save_all=True, append_images=gif[1:], duration=int(1000 / FPS), loop=0)
    return path, f"{len(pick)} frames at {FPS} fps"


__all__ = ["motion_gif", "marker_frames", "plane_of", "PLAYBACK", "FPS"]
