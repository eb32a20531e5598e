"""A GIF of a payload over the flight, drawn with matplotlib (ROS-free).

Each frame is one :class:`~oedipus_ros.viz.geometry.PayloadGeometry` in the inertial frame,
seen from a fixed viewpoint: the hub cylinder (outline), the deflected booms
(magnified, as in the markers), the point masses, the spin axis, H, the field
and the tether force arrows, and a caption with the flight time, deviation,
coning and magnification. Written by matplotlib's ``PillowWriter`` (pillow comes
with matplotlib), with a tqdm progress bar. :func:`aft_payload_gif` is the reproduction's
animation of a recorded aft payload.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Iterable, Sequence

from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.figure import Figure
import numpy as np
from tqdm import tqdm

from ..errors import ParameterError
from ..viz.from_bag import geometries, load_states
from ..viz.geometry import PayloadGeometry, rotation_matrix
from ..viz.markers import COLORS


def _hub_outline(g: PayloadGeometry, n: int = 24) -> np.ndarray:
    """Polyline (bottom circle, up, top circle) of the hub cylinder, inertial, m."""
    R = rotation_matrix(g.quat)
    a = np.linspace(0.0, 2 * math.pi, n + 1)
    r, h = g.hub_radius, 0.5 * g.hub_height
    bottom = np.stack([r * np.cos(a), r * np.sin(a), -h * np.ones_like(a)], axis=1)
    top = bottom * np.array([1.0, 1.0, -1.0])
    pts = np.concatenate([bottom, top[:1], top])
    return pts @ R.T + g.origin


def animate(frames: Sequence[PayloadGeometry] | Iterable[PayloadGeometry], out: str | Path, *, fps: float = 10.0,
            size_px: int = 420, extent_m: float = 3.0, progress: bool = True) -> Path:
    """Write the frames as a GIF to ``out`` (a ``.gif`` path); returns the path.

    fps: frames per second of the GIF, (0, 50]. size_px: width = height, [100, 2000].
    extent_m: half-width of the drawn cube, m, > 0.
    """
    out = Path(out)
    if out.suffix.lower() != ".gif":
        raise ParameterError(f"{out}: the animation is written as GIF; the file name must end in .gif")
    if not (0 < fps <= 50):
        raise ParameterError(f"fps: must be in (0, 50], got {fps}")
    if not (100 <= size_px <= 2000):
        raise ParameterError(f"size_px: must be in [100, 2000], got {size_px}")
    frames = list(frames)
    if not frames:
        raise ParameterError(f"{out}: no frames to draw")
    dpi = 100
    fig = Figure(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
    ax = fig.add_subplot(projection="3d")
    ax.set_xlim(-extent_m, extent_m)
    ax.set_ylim(-extent_m, extent_m)
    ax.set_zlim(-extent_m, extent_m)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("X (m)")
    ax.set_ylabel("Y (m)")
    ax.set_zlabel("Z (m)")
    ax.view_init(elev=18, azim=-60)
    g0 = frames[0]
    hub, = ax.plot([], [], [], color="0.35", lw=1.2)
    booms = [ax.plot([], [], [], color=COLORS["boom"][:3], lw=2.0)[0] for _ in g0.booms]
    masses, = ax.plot([], [], [], "o", color=COLORS["mass"][:3], ms=4)
    arrows = {k: ax.plot([], [], [], color=COLORS[k][:3], lw=2.0, label=label)[0]
              for k, label in (("spin_axis", "spin axis"), ("momentum", "H"), ("field", "field"),
                               ("tether", "tether force"))}
    ax.legend(loc="upper left", fontsize=7, frameon=False)
    caption = fig.text(0.02, 0.02, "", fontsize=8, family="monospace")
    o = g0.options

    def seg(line, a, b) -> None:  # noqa: ANN001
        p = np.stack([a, b])
        line.set_data_3d(p[:, 0], p[:, 1], p[:, 2])

    def draw(i: int):  # noqa: ANN202
        g = frames[i]
        h = _hub_outline(g)
        hub.set_data_3d(h[:, 0], h[:, 1], h[:, 2])
        for line, b in zip(booms, g.booms):
            line.set_data_3d(b.points[:, 0], b.points[:, 1], b.points[:, 2])
        m = np.concatenate([b.masses for b in g.booms]) if g.booms else np.zeros((0, 3))
        masses.set_data_3d(m[:, 0], m[:, 1], m[:, 2])
        c = g.origin
        seg(arrows["spin_axis"], c, c + o.spin_axis_length * g.spin_axis)
        seg(arrows["momentum"], c, c + o.momentum_scale * g.momentum)
        seg(arrows["field"], c, c + o.field_length * g.field)
        seg(arrows["tether"], g.tether_point, g.tether_point + o.force_scale * g.tether_force)
        caption.set_text(f"{g.name}  T+{g.t:6.1f} s   booms x{g.magnification:g}\n"
                         f"deviation {math.degrees(g.deviation):5.2f} deg   coning {math.degrees(g.coning):5.2f} deg")
        return [hub, *booms, masses, *arrows.values(), caption]

    anim = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    bar = tqdm(total=len(frames), desc=f"animating {out.name}", unit="frame", disable=not progress)
    try:
        anim.save(str(out), writer=PillowWriter(fps=fps), dpi=dpi,
                  progress_callback=lambda i, n: bar.update(1))
    finally:
        bar.close()
    return out


#: Frames per second of flight time of docs/figures/aft_payload.gif (679 s of flight -> 170 frames).
ANIMATION_RATE_HZ = 0.25


def aft_payload_gif(bag: Path, figures_dir: Path) -> Path:
    """The payload of a recorded bag over its flight as ``figures_dir/aft_payload.gif``, one frame per
    1 / :data:`ANIMATION_RATE_HZ` s of flight time."""
    return animate(list(geometries(load_states(bag), ANIMATION_RATE_HZ)), figures_dir / "aft_payload.gif")
