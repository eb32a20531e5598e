"""Marker *descriptions* of a payload's geometry: plain dataclasses, no ROS.

:func:`describe` turns one or more :class:`~.geometry.PayloadGeometry` into a
tuple of :class:`MarkerSpec`, one per ``visualization_msgs/Marker`` the
visualization node publishes (encoded by :func:`oedipus_ros.cdr.encode_marker_array`).
Everything is in the inertial frame, metres, with unit quaternions. Marker namespaces are ``<payload>/<part>`` and ids are stable
over a flight (Foxglove and RViz replace a marker of the same ns and id), so a
second payload (the coupled flight) only adds its own namespace, and the tether
line between the two is one more LINE_STRIP in the namespace ``tether``.

Kinds follow ``visualization_msgs/Marker`` (``ARROW`` = 0, ``SPHERE`` = 2,
``CYLINDER`` = 3, ``LINE_STRIP`` = 4, ``TEXT_VIEW_FACING`` = 9). Arrows are given
by two points (start, end): scale x = shaft diameter, y = head diameter,
z = head length, m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .geometry import PayloadGeometry

ARROW, SPHERE, CYLINDER, LINE_STRIP, TEXT = 0, 2, 3, 4, 9

Vec = tuple[float, float, float]
RGBA = tuple[float, float, float, float]

_IDENTITY = (0.0, 0.0, 0.0, 1.0)
COLORS: dict[str, RGBA] = {
    "hub": (0.62, 0.66, 0.72, 0.85),
    "boom": (0.95, 0.65, 0.15, 1.0),
    "mass": (0.85, 0.2, 0.2, 1.0),
    "spin_axis": (0.2, 0.45, 1.0, 1.0),
    "momentum": (0.15, 0.8, 0.3, 1.0),
    "field": (0.75, 0.3, 0.9, 1.0),
    "tether": (0.9, 0.9, 0.2, 1.0),
    "text": (1.0, 1.0, 1.0, 1.0),
}


@dataclass(frozen=True, kw_only=True)
class MarkerSpec:
    """One marker: ns and id (its identity), kind, pose, scale (m), colour and points or text.

    position: m, inertial. orientation: unit quaternion [x, y, z, w]. points:
    for LINE_STRIP (the polyline) and ARROW (start, end). t: the stamp, flight time s.
    """

    ns: str
    id: int
    kind: int
    t: float
    position: Vec = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = _IDENTITY
    scale: Vec = (1.0, 1.0, 1.0)
    color: RGBA = (1.0, 1.0, 1.0, 1.0)
    points: tuple[Vec, ...] = field(default_factory=tuple)
    text: str = ""


def _v(a) -> Vec:  # noqa: ANN001
    if isinstance(a, np.ndarray):
        return tuple(a.tolist())  # type: ignore[return-value]
    return (float(a[0]), float(a[1]), float(a[2]))


def _arrow(ns: str, id_: int, t: float, start, end, color: RGBA, shaft: float = 0.04) -> MarkerSpec:  # noqa: ANN001
    length = float(np.linalg.norm(np.asarray(end) - np.asarray(start)))
    head = min(0.25, 0.3 * length) if length > 0 else 0.0
    return MarkerSpec(ns=ns, id=id_, kind=ARROW, t=t, scale=(shaft, 2.5 * shaft, max(head, 1e-6)), color=color,
                      points=(_v(start), _v(end)))


def text_label(g: PayloadGeometry) -> str:
    """The text marker's content: flight time, deviation, coning, magnification."""
    return (f"{g.name}  T+{g.t:.1f} s\ndeviation {math.degrees(g.deviation):.2f} deg\n"
            f"coning {math.degrees(g.coning):.2f} deg\nbooms x{g.magnification:g}")


def describe(g: PayloadGeometry) -> tuple[MarkerSpec, ...]:
    """Markers of one payload: hub, booms, point masses, four arrows and a text label."""
    o = g.options
    ns = g.name
    t = g.t
    out = [MarkerSpec(ns=f"{ns}/hub", id=0, kind=CYLINDER, t=t, position=_v(g.origin),
                      orientation=tuple(float(x) for x in g.quat),  # type: ignore[arg-type]
                      scale=(2 * g.hub_radius, 2 * g.hub_radius, g.hub_height), color=COLORS["hub"])]
    k = 0
    for i, b in enumerate(g.booms):  # noqa: B007
        out.append(MarkerSpec(ns=f"{ns}/booms", id=i, kind=LINE_STRIP, t=t, scale=(0.03, 0.0, 0.0),
                              color=COLORS["boom"], points=tuple(map(tuple, b.points.tolist()))))
        for p, m in zip(b.masses.tolist(), b.mass_kg):
            d = max(0.06, 0.25 * m ** (1.0 / 3.0))  # visible, growing with the mass
            out.append(MarkerSpec(ns=f"{ns}/masses", id=k, kind=SPHERE, t=t, position=_v(p), scale=(d, d, d),
                                  color=COLORS["mass"]))
            k += 1
    c = g.origin
    out.append(_arrow(f"{ns}/spin_axis", 0, t, c, c + o.spin_axis_length * g.spin_axis, COLORS["spin_axis"]))
    out.append(_arrow(f"{ns}/momentum", 0, t, c, c + o.momentum_scale * g.momentum, COLORS["momentum"]))
    out.append(_arrow(f"{ns}/field", 0, t, c, c + o.field_length * g.field, COLORS["field"], shaft=0.025))
    out.append(_arrow(f"{ns}/tether_force", 0, t, g.tether_point, g.tether_point + o.force_scale * g.tether_force,
                      COLORS["tether"], shaft=0.03))
    top = c + (0.5 * g.hub_height + 0.6) * np.array([0.0, 0.0, 1.0])
    out.append(MarkerSpec(ns=f"{ns}/text", id=0, kind=TEXT, t=t, position=_v(top), scale=(0.0, 0.0, 0.18),
                          color=COLORS["text"], text=text_label(g)))
    return tuple(out)


def describe_tether(a: PayloadGeometry, b: PayloadGeometry) -> MarkerSpec:
    """The tether line between two payloads (coupled flight): one LINE_STRIP."""
    return MarkerSpec(ns="tether", id=0, kind=LINE_STRIP, t=a.t, scale=(0.01, 0.0, 0.0), color=COLORS["tether"],
                      points=(_v(a.tether_point), _v(b.tether_point)))
