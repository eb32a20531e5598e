"""Geometry of a payload for display: hub, deflected booms, point masses, arrows.

ROS-free (plain numpy). Frames and conventions are the model's
(:mod:`oedipus_ros.dynamics`): the body frame B at the payload mass centre, the
attitude the unit quaternion ``[x, y, z, w]`` of the rotation B -> N, so a body
vector v has inertial components R v. Everything this module returns is in the
inertial frame N, in metres, relative to ``origin`` (the inertial position of the
payload's mass centre; zero for the single-payload graph).

Booms. Element ``xi`` (in [0, 1]) of a boom with root r, axis e, transverse
directions t1, t2 and length l is exactly the model's element position
(``dynamics/assembly.py``, ``tests/dynamics/test_inertia_direct.py``)

    p(xi) = r + (l xi - Delta(xi)) e + u(xi),
    u(xi) = l sum_n phi_n(xi) (q_n1 t1 + q_n2 t2),
    Delta(xi) = (l/2) int_0^xi sum_a |sum_n phi_n'(z) q_na|^2 dz
              = (l/2) sum_a q_a^T S(xi) q_a,   S_nm(xi) = int_0^xi phi_n' phi_m' dz.

S(xi) is integrated once per boom and sample point by composite Gauss-Legendre
quadrature (16 points on panels of at most 1/(2 n + 8) of the boom), which is
exact to rounding for the smooth mode-shape products, so a frame costs two small
matrix products per boom.

Magnification. Deflections are millimetres on metres booms, invisible at scale.
With magnification m the drawn shape is the model's shape at modal coordinates
m q: the deflection is m u and the foreshortening m^2 Delta, so the magnified
boom keeps (to second order) its length instead of stretching. m = 1 is the
model's geometry exactly. The default :data:`DEFAULT_MAGNIFICATION` is
justified in docs/VISUALIZATION.md by the measured tip deflection of the aft
payload (see ``measure_tip_deflection`` in ``benchmarks/bench_viz.py``).

Hub. The model's hub is only an inertia; it is drawn as the uniform solid
cylinder about body z with the payload's mass and undeformed inertia:
radius sqrt(2 C / m), height sqrt(12 A / m - 3 r^2) with A the mean transverse
inertia (aft: radius 0.30 m, height 1.79 m). If that is not real (a flat payload) the
height falls back to the radius.

Arrows (inertial, starting at ``origin`` unless stated):
- spin axis: R e_z, drawn with length ``spin_axis_length`` m;
- angular momentum H (N m s), drawn as ``momentum_scale`` m per N m s;
- magnetic field direction (unit), drawn with length ``field_length`` m;
- tether force F (N) at the attachment point R r_t, drawn as ``force_scale`` m per N,
  so its length is proportional to the tension.

Two payloads (the coupled flight: :mod:`.coupled`). Everything is
relative to ``origin``: a second payload is a second :class:`PayloadGeometry`
computed by :func:`payload_geometry` with its own model, state and ``origin``
(the mass centre from the relative motion of the two bodies), and the tether
line is a segment from one payload's :attr:`PayloadGeometry.tether_point` to the
other's (:func:`tether_line`). The marker builder (:mod:`.markers`) namespaces
each payload's markers by its name, so both payloads and the line share one
MarkerArray in the frame ``inertial``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..dynamics.beam_modes import clamped_free_shapes
from ..dynamics.boom import Boom
from ..errors import ParameterError

#: Default deflection magnification. Over the aft_tether_damped flight the aft
#: booms' tip deflection (first mode dominant) is out of the spin plane 3.5 cm at
#: most, 1.6 cm RMS, and in the plane 0.48 mm at most (measured: see
#: docs/VISUALIZATION.md): x10 draws it as 35 cm on the 2.57 m boom, clearly
#: visible while the foreshortening (~m^2) stays ~3 cm.
DEFAULT_MAGNIFICATION = 10.0

_GL_POINTS = 16


@dataclass(frozen=True, kw_only=True)
class GeometryOptions:
    """Drawing options (all validated on construction).

    magnification: deflection scale factor, [1, 1e4] (1 = true geometry).
    n_points: polyline points per boom (root to tip), [2, 500].
    momentum_scale: arrow length per unit angular momentum, m / (N m s), > 0.
    force_scale: arrow length per newton of tether force, m / N, > 0.
    spin_axis_length, field_length: arrow lengths, m, > 0.
    """

    magnification: float = DEFAULT_MAGNIFICATION
    n_points: int = 25
    momentum_scale: float = 0.08
    force_scale: float = 1.0
    spin_axis_length: float = 2.0
    field_length: float = 2.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.magnification) and 1.0 <= self.magnification <= 1e4):
            raise ParameterError(f"magnification: must be in [1, 1e4], got {self.magnification}")
        if not (isinstance(self.n_points, (int, np.integer)) and 2 <= self.n_points <= 500):
            raise ParameterError(f"n_points: must be an integer in [2, 500], got {self.n_points}")
        for key in ("momentum_scale", "force_scale", "spin_axis_length", "field_length"):
            v = getattr(self, key)
            if not (math.isfinite(v) and v > 0.0):
                raise ParameterError(f"{key}: must be a finite number > 0, got {v}")


def rotation_matrix(quat: ArrayLike) -> NDArray[np.float64]:
    """Body -> inertial rotation matrix of the quaternion ``[x, y, z, w]`` (normalised here)."""
    q = np.asarray(quat, dtype=float)
    if q.shape != (4,):
        raise ParameterError(f"quat: must be a finite non-zero [x, y, z, w], got {quat!r}")
    return _rotation_fast(q)[0]


def _unit_quat(quat: ArrayLike) -> NDArray[np.float64]:
    q = np.asarray(quat, dtype=float)
    return q / np.linalg.norm(q)


def _cumulative_kernel(xi: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """S_nm(xi_k) = int_0^xi_k phi_n' phi_m' dz for sorted ``xi`` (K,) -> (K, n, n)."""
    h_max = 1.0 / (2 * n + 8)
    x_gl, w_gl = np.polynomial.legendre.leggauss(_GL_POINTS)
    out = np.zeros((xi.size, n, n))
    acc = np.zeros((n, n))
    prev = 0.0
    for k, b in enumerate(xi):
        if b > prev:
            m = int(math.ceil((b - prev) / h_max))
            edges = np.linspace(prev, b, m + 1)
            a0, b0 = edges[:-1, None], edges[1:, None]
            x = (0.5 * (b0 - a0) * x_gl + 0.5 * (b0 + a0)).ravel()
            w = (0.5 * (b0 - a0) * w_gl).ravel()
            d1 = clamped_free_shapes(x, n, 1)
            acc = acc + (d1 * w) @ d1.T
            prev = float(b)
        out[k] = acc
    return out


class BoomSampler:
    """Precomputed mode shapes and foreshortening kernels of one boom at fixed points.

    ``xi``: sample points in [0, 1] (sorted here); the polyline's points plus the
    point masses' positions.
    """

    def __init__(self, boom: Boom, xi: ArrayLike) -> None:
        x = np.unique(np.clip(np.asarray(xi, dtype=float), 0.0, 1.0))
        self.boom = boom
        self.xi = x
        n = boom.n_modes
        self.root = np.asarray(boom.root, dtype=float)
        self.e = np.asarray(boom.axis, dtype=float)
        self.t = np.array([boom.t1, boom.t2], dtype=float)  # (2, 3)
        self.phi = clamped_free_shapes(x, n, 0) if n else np.zeros((0, x.size))  # (n, K)
        self.S = _cumulative_kernel(x, n) if n else np.zeros((x.size, 0, 0))  # (K, n, n)
        self.S_flat = self.S.transpose(1, 0, 2).reshape(n, -1) if n else np.zeros((0, 0))  # (n, K n): S_flat[n, k n' + m] = S[k, n, m]
        self.tip_row = self.index(1.0)
        self.mass_kg = tuple(p.mass for p in boom.point_masses)

    def positions(self, q_boom: ArrayLike, magnification: float = 1.0) -> NDArray[np.float64]:
        """Body-frame positions (K, 3), m, of the sample points for modal coordinates
        ``q_boom`` (2, n): row a = direction t_(a+1), column = mode; drawn at m q."""
        b = self.boom
        n = b.n_modes
        l = b.length
        base = self.root[None, :] + (l * self.xi)[:, None] * self.e[None, :]
        if n == 0:
            return base
        Q = magnification * np.asarray(q_boom, dtype=float).reshape(2, n)
        # Delta_k = (l/2) sum_a Q_a^T S_k Q_a, as two small matrix products
        QS = (Q @ self.S_flat).reshape(2, -1, n)  # (2, K, n): [a, k, m] = sum_n Q[a, n] S[k, n, m]
        delta = 0.5 * l * np.einsum("akm,am->k", QS, Q)  # (K,)
        u = l * (Q @ self.phi).T @ self.t  # (K, 3): l sum_n phi_n (q_n1 t1 + q_n2 t2)
        return base - delta[:, None] * self.e[None, :] + u

    def index(self, xi: float) -> int:
        """Row of sample point ``xi`` in :attr:`xi`."""
        return int(np.argmin(np.abs(self.xi - xi)))


@dataclass(frozen=True, kw_only=True)
class BoomShape:
    """One boom drawn in the inertial frame (m, relative to the world origin).

    points: (K, 3) polyline root -> tip. masses: (P, 3) point-mass positions
    (their masses in ``mass_kg``). tip: (3,), the element at xi = 1.
    """

    name: str
    points: NDArray[np.float64]
    masses: NDArray[np.float64]
    mass_kg: tuple[float, ...]
    tip: NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class PayloadGeometry:
    """A payload's drawable state at one flight time (inertial frame, SI).

    t: flight time, s. name: payload label (marker namespace). origin: mass
    centre, m. quat: unit attitude [x, y, z, w] (B -> N). hub_radius, hub_height: m.
    spin_axis: unit R e_z. momentum: H, N m s. field: unit field direction.
    tether_point: attachment R r_t + origin, m. tether_force: N.
    deviation, coning: rad (spin axis vs field, spin axis vs H).
    magnification: the factor the boom deflections are drawn with.
    """

    t: float
    name: str
    origin: NDArray[np.float64]
    quat: NDArray[np.float64]
    hub_radius: float
    hub_height: float
    booms: tuple[BoomShape, ...]
    spin_axis: NDArray[np.float64]
    momentum: NDArray[np.float64]
    field: NDArray[np.float64]
    tether_point: NDArray[np.float64]
    tether_force: NDArray[np.float64]
    deviation: float
    coning: float
    magnification: float
    options: GeometryOptions


def _hub_size(mass: float, inertia: NDArray[np.float64]) -> tuple[float, float]:
    if not (math.isfinite(mass) and mass > 0):
        return 0.3, 1.0
    C = float(inertia[2, 2])
    A = 0.5 * float(inertia[0, 0] + inertia[1, 1])
    r = math.sqrt(2.0 * C / mass)
    h2 = 12.0 * A / mass - 3.0 * r * r
    return r, (math.sqrt(h2) if h2 > 0 else r)


class PayloadSampler:
    """Everything of a payload that does not change during a flight, precomputed once.

    payload: :class:`oedipus_ros.dynamics.Payload`; labels: the model's modal
    labels (``model.coefficients.labels``, the order of q); tether_attachment:
    r_t, body frame, m; field: inertial field direction (normalised here).
    """

    def __init__(self, payload, labels, *, tether_attachment: ArrayLike, field: ArrayLike,  # noqa: ANN001
                 options: GeometryOptions | None = None) -> None:
        self.options = options or GeometryOptions()
        self.payload = payload
        self.name = payload.name
        xi_line = np.linspace(0.0, 1.0, self.options.n_points)
        self.samplers = []
        self.q_index = []
        pos = {(lab.boom, lab.mode, lab.direction): i for i, lab in enumerate(labels)}
        self.n_dof = len(labels)
        for boom in payload.booms:
            pm_xi = [p.xi for p in boom.point_masses]
            s = BoomSampler(boom, np.concatenate([xi_line, pm_xi]))
            try:
                idx = np.array([[pos[(boom.name, m + 1, a + 1)] for m in range(boom.n_modes)] for a in range(2)],
                               dtype=int).reshape(2, boom.n_modes)
            except KeyError as exc:
                raise ParameterError(f"labels: no modal coordinate {exc} for boom {boom.name}") from None
            self.samplers.append((s, [s.index(x) for x in xi_line], [s.index(x) for x in pm_xi]))
            self.q_index.append(idx)
        self.r_t = np.asarray(tether_attachment, dtype=float)
        f = np.asarray(field, dtype=float)
        if f.shape != (3,) or not np.isfinite(f).all() or np.linalg.norm(f) == 0:
            raise ParameterError(f"field: must be a finite non-zero 3-vector, got {field!r}")
        self.field = f / np.linalg.norm(f)
        self.hub_radius, self.hub_height = _hub_size(float(payload.mass), np.asarray(payload.undeformed_inertia))

    def body_booms(self, q: ArrayLike, magnification: float) -> list[NDArray[np.float64]]:
        """Body-frame sample positions per boom (polyline points and point masses)."""
        qq = np.asarray(q, dtype=float)
        if qq.shape != (self.n_dof,) or not np.isfinite(qq).all():
            raise ParameterError(f"q: must be {self.n_dof} finite modal coordinates, got shape {qq.shape}")
        return [s.positions(qq[idx], magnification) for (s, _, _), idx in zip(self.samplers, self.q_index)]


def _rotation_fast(quat: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(R, unit quaternion) of [x, y, z, w]: the same matrix as :func:`rotation_matrix`, written out
    (scipy's Rotation object costs ~40 us per call, most of a frame)."""
    x, y, z, w = (float(c) for c in quat)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (math.isfinite(n) and n > 1e-12):
        raise ParameterError(f"quat: must be a finite non-zero [x, y, z, w], got {quat!r}")
    x, y, z, w = x / n, y / n, z / n, w / n
    R = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    return R, np.array([x, y, z, w])


def _angle(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """Angle between two 3-vectors, rad (atan2 form, as :func:`oedipus_ros.coning.measures.angle_between`)."""
    ax, ay, az = a.tolist()
    bx, by, bz = b.tolist()
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    return math.atan2(math.sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz)


def _vec3(v: ArrayLike, name: str) -> NDArray[np.float64]:
    a = np.array(v, dtype=float)
    if a.shape != (3,) or not np.isfinite(a).all():
        raise ParameterError(f"{name}: must be a finite 3-vector, got {v!r}")
    return a


def payload_geometry(sampler: PayloadSampler, *, t: float, quat: ArrayLike, q: ArrayLike, momentum: ArrayLike,
                     tether_force: ArrayLike = (0.0, 0.0, 0.0), origin: ArrayLike = (0.0, 0.0, 0.0),
                     magnification: float | None = None) -> PayloadGeometry:
    """The drawable geometry of one payload state (see the module docstring for every formula).

    t: flight time, s. quat: attitude [x, y, z, w], B -> N. q: modal coordinates
    in the model's order. momentum: inertial H, N m s. tether_force: inertial
    force, N. origin: inertial position of the mass centre, m. magnification:
    overrides ``sampler.options.magnification`` (1 = the model's geometry).
    """
    mag = sampler.options.magnification if magnification is None else float(magnification)
    if not (math.isfinite(mag) and mag >= 1.0):
        raise ParameterError(f"magnification: must be >= 1, got {magnification}")
    R, qn = _rotation_fast(quat)
    o = _vec3(origin, "origin")
    H = _vec3(momentum, "momentum")
    F = _vec3(tether_force, "tether_force")
    shapes = []
    for (s, line_idx, pm_idx), body in zip(sampler.samplers, sampler.body_booms(q, mag)):
        pts = body @ R.T + o
        shapes.append(BoomShape(name=s.boom.name, points=pts[line_idx], masses=pts[pm_idx],
                                mass_kg=s.mass_kg, tip=pts[s.tip_row]))
    spin = R[:, 2].copy()
    return PayloadGeometry(
        t=float(t), name=sampler.name, origin=o, quat=qn, hub_radius=sampler.hub_radius,
        hub_height=sampler.hub_height, booms=tuple(shapes), spin_axis=spin, momentum=H, field=sampler.field,
        tether_point=R @ sampler.r_t + o, tether_force=F,
        deviation=_angle(spin, sampler.field), coning=_angle(spin, H),
        magnification=mag, options=sampler.options,
    )


def tether_line(a: PayloadGeometry, b: PayloadGeometry) -> NDArray[np.float64]:
    """The straight tether between two payloads' attachment points, (2, 3) m (coupled flight)."""
    return np.stack([a.tether_point, b.tether_point])
