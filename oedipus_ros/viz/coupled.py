"""The coupled two-payload scene: both payloads and the tether line, in one inertial frame. ROS-free.

Inputs per payload (the coupled core's state, :mod:`oedipus_ros.coupled.system`):
its attitude quaternion ``[x, y, z, w]`` (B -> N), modal coordinates, angular
momentum H (N m s), and its mass centre ``centre`` (m, the falling frame N,
origin at the pair's barycentre at separation: ``y[0:3]`` for the aft payload,
``y[6:9]`` for the forward one).

Drawing convention (``separation_scale`` s, in (0, 1]). The payloads drift up to
~1 km apart while the booms are metres, so the scene is compressed along the
line: each payload is drawn *at its own size* (booms x magnification as in
:mod:`.geometry`) with its mass centre at ``s * centre``; the tether is the
straight segment between the two *drawn* attachment points
``s * centre + R r_t`` (r_t: the coupled line's attachment points, see
:func:`coupled_samplers`). With s = 1 those ends are exactly the core's attachment
points ``centre + R r_t`` (:func:`oedipus_ros.coupled.kernel.line_state`,
``pa`` and ``pf``); with s < 1 the line's direction is approximately the true one
once the separation is much larger than the bodies. The factor is stated in each
payload's text marker (``line x<s>``). :data:`DEFAULT_SEPARATION_SCALE` = 0.01
draws a 958 m separation as 9.6 m, a few boom lengths (the aft booms are
2.57 m).

The tether force arrow of each payload is the line force on it (N, inertial),
``force_scale`` m per N, as in the single-payload scene.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from .geometry import GeometryOptions, payload_geometry, PayloadGeometry, PayloadSampler, tether_line
from .markers import COLORS, describe, describe_tether, LINE_STRIP, MarkerSpec, TEXT

_LINE = MarkerSpec(ns="tether", id=0, kind=LINE_STRIP, t=0.0, scale=(0.01, 0.0, 0.0), color=COLORS["tether"])

#: Default compression of the mass-centre positions (see the module docstring).
DEFAULT_SEPARATION_SCALE = 0.01


def check_separation_scale(s: float) -> float:
    """``s`` as a float if it is in (0, 1], else ParameterError naming the key and the range."""
    v = float(s)
    if not (math.isfinite(v) and 0.0 < v <= 1.0):
        raise ParameterError(f"viz.separation_scale: must be in (0, 1], got {s}")
    return v


@dataclasses.dataclass(frozen=True, kw_only=True)
class CoupledScene:
    """Both payloads' drawn geometry (mass centres at ``separation_scale`` x the true ones) and the
    tether line (2, 3) between their drawn attachment points, inertial frame, m."""

    aft: PayloadGeometry
    forward: PayloadGeometry
    line: np.ndarray
    separation_scale: float


def coupled_samplers(model, *, field: ArrayLike, options: GeometryOptions | None = None  # noqa: ANN001
                     ) -> tuple[PayloadSampler, PayloadSampler]:
    """(aft, forward) samplers of a :class:`oedipus_ros.coupled.system.CoupledModel`.

    The attachment points r_t are the coupled line's, ``config.separation.attachment_aft`` and
    ``attachment_forward`` (body frames, m), which the kernel uses; they need not equal the
    single-payload models' ``tether_attachment`` (for coupled_flight the forward one differs).
    """
    se = model.config.separation
    return tuple(PayloadSampler(pm.payload, pm.coefficients.labels, tether_attachment=r, field=field,  # type: ignore[return-value]
                                options=options)
                 for pm, r in ((model.aft, se.attachment_aft), (model.forward, se.attachment_forward)))


def coupled_scene(samplers: tuple[PayloadSampler, PayloadSampler], states: tuple[dict, dict], *, t: float,
                  separation_scale: float = DEFAULT_SEPARATION_SCALE,
                  magnification: float | None = None) -> CoupledScene:
    """The drawable coupled scene at flight time ``t`` (s).

    samplers: (aft, forward). states: (aft, forward), each a mapping with ``quat``
    [x, y, z, w], ``q`` (modal coordinates, the model's order), ``momentum`` (N m s),
    ``centre`` (m, falling frame) and optionally ``tether_force`` (N, inertial).
    """
    s = check_separation_scale(separation_scale)
    geoms = []
    for sampler, st in zip(samplers, states):
        c = np.asarray(st["centre"], dtype=float)
        if c.shape != (3,) or not np.isfinite(c).all():
            raise ParameterError(f"centre: the {sampler.name} mass centre must be a finite 3-vector, got {st['centre']!r}")
        geoms.append(payload_geometry(sampler, t=t, quat=st["quat"], q=st["q"], momentum=st["momentum"],
                                      tether_force=st.get("tether_force", (0.0, 0.0, 0.0)), origin=s * c,
                                      magnification=magnification))
    return CoupledScene(aft=geoms[0], forward=geoms[1], line=tether_line(geoms[0], geoms[1]), separation_scale=s)


def describe_coupled(scene: CoupledScene) -> tuple[MarkerSpec, ...]:
    """Markers of the coupled scene: each payload's markers (namespaces ``<name>/...``), its text
    stating the separation scale, and the tether line (namespace ``tether``)."""
    return (*describe_payload(scene.aft, scene.separation_scale),
            *describe_payload(scene.forward, scene.separation_scale), describe_tether(scene.aft, scene.forward))


def describe_payload(g: PayloadGeometry, separation_scale: float) -> tuple[MarkerSpec, ...]:
    """One payload's markers of the coupled scene (its text states the separation scale)."""
    return tuple(dataclasses.replace(m, text=f"{m.text}\nline x{separation_scale:g}") if m.kind == TEXT else m
                 for m in describe(g))


def line_marker(t: float, start: ArrayLike, end: ArrayLike) -> MarkerSpec:
    """The tether line (namespace ``tether``) between two drawn attachment points, m, inertial."""
    return dataclasses.replace(_LINE, t=float(t), points=(tuple(map(float, start)), tuple(map(float, end))))


def centres_from_state(y: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(aft, forward) mass centres, m, from a coupled state vector (line part ``y[0:3]``, ``y[6:9]``)."""
    v = np.asarray(y, dtype=float)
    return v[0:3].copy(), v[6:9].copy()
