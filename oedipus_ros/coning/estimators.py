"""Coning estimators from the magnetometer alone (no attitude, no angular momentum).

Inputs are body-frame field samples b_k (any unit, e.g. the calibrated output
of :meth:`oedipus_ros.magnetometer.Magnetometer.calibrate`), or sensor-frame
samples with the sensor ``mount`` quaternion [x, y, z, w] (sensor -> body).
Only the direction of b_k is used. The field is assumed inertially fixed.
Angles in radians, rates in rad/s, times in s. See ``docs/ESTIMATORS.md``.

- :func:`field_deviation`: per sample, the angle between body z (spin axis) and
  the field: the flight-data quantity of the paper's Fig. 3.
- :func:`deviation_envelope`: per window, max and min of the deviation. For
  torque-free coning they are theta + beta and |theta - beta| (theta coning
  half-angle, beta momentum offset), which gives the two angles *without*
  telling which is which.
- :func:`windowed_cone_fit` / :func:`fit_cone`: per window, a least-squares fit
  of the torque-free axisymmetric motion to the body-frame field direction,
  giving theta and beta separately, their standard errors and the fit residual.
- :func:`windowed_truth`: the window means of the true measures (from attitude
  and H, :mod:`.measures`) on the same windows, for comparison.
- :class:`ConeFitStream`: the windowed fit fed sample by sample (a ROS node);
  it yields exactly the windows and values of the batch function.

The fitted model (Euler 3-1-3 angles about H: precession phi,
nutation theta, spin psi, with H at angle beta from the field):

    b(t) = Rz(-psi(t)) Rx(-theta(t)) Rz(-phi(t)) (sin beta(t), 0, cos beta(t)),
    phi = phi0 + phidot tau,  psi = psi0 + psidot tau,
    theta = theta0 + thetadot tau,  beta = beta0 + betadot tau,  tau = t - tc,

which with thetadot = betadot = 0 is the exact body-frame field of a
torque-free axisymmetric body (phidot = |H|/A, psidot = (A - C)/A w_z); the
drift terms follow slow coning growth and tether precession of H. Assumes
H . z > 0 (spin about +z), hence phidot >= 0, which is what separates theta
from beta. Reported theta, beta are the window-centre values.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import leastsq, minimize_scalar
from scipy.spatial.transform import Rotation

from . import _kernels
from ..errors import ParameterError
from .measures import angle_between

#: Sample-time tolerance on window boundaries, s.
_EPS_T = 1e-9
#: Floor of the residual standard deviation (rad) in the standard errors.
_SIGMA_FLOOR = 1e-6
#: A start whose RMS misfit is within this factor of the best one (or within the floor, rad)
#: is a solution the data cannot reject.
_COMPARABLE_RATIO = 10.0
_COMPARABLE_FLOOR = 5e-4
#: An angle below this many standard errors is indistinguishable from 0 (see _Candidate).
_OBSERVABLE_SIGMAS = 5.0
#: Fit parameters: theta, beta, phi0, phidot, psi0, psidot, thetadot, betadot.
_NP = 8


# ----------------------------------------------------------------------------------------------
# Configuration
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True, kw_only=True)
class WindowConfig:
    """Analysis windows: [origin + i step, origin + i step + window), i integer.

    Windows sit on an absolute grid (``origin`` in s after separation), so the
    batch functions and :class:`ConeFitStream` agree whatever the data chunking.
    A window is analysed when the data span it completely and it holds at
    least ``min_samples`` samples.

    Attributes
    ----------
    window: s, > 0. Cover at least ~2 precession periods 2 pi A / |H|
        (aft payload: ~8.6 s, so the default 20 s).
    step: s, in (0, window]; ``None`` = window (adjacent, non-overlapping).
    origin: s, finite.
    min_samples: >= 12 (the fit has 8 parameters, 2 equations per sample).
    """

    window: float = 20.0
    step: float | None = None
    origin: float = 0.0
    min_samples: int = 24

    def __post_init__(self) -> None:
        if not (np.isfinite(self.window) and self.window > 0.0):
            raise ParameterError(f"window: must be > 0 s and finite, got {self.window}")
        step = self.window if self.step is None else self.step
        if not (np.isfinite(step) and 0.0 < step <= self.window):
            raise ParameterError(f"step: must be in (0, window = {self.window}] s, got {self.step}")
        object.__setattr__(self, "step", float(step))
        if not np.isfinite(self.origin):
            raise ParameterError(f"origin: must be finite, got {self.origin}")
        if isinstance(self.min_samples, bool) or not isinstance(self.min_samples, (int, np.integer)) or self.min_samples < 12:
            raise ParameterError(f"min_samples: must be an integer >= 12, got {self.min_samples!r}")

    def bounds(self, i: int) -> tuple[float, float]:
        """Start and end (s) of window i."""
        start = self.origin + i * float(self.step)  # type: ignore[operator]
        return start, start + self.window

    def members(self, t: NDArray[np.float64], i: int) -> NDArray[np.bool_]:
        """Mask of the samples of window i: start - eps <= t < end - eps."""
        a, b = self.bounds(i)
        return (t >= a - _EPS_T) & (t < b - _EPS_T)

    def first(self, t_first: float) -> int:
        """First window starting at or after ``t_first``."""
        i0 = int(np.ceil((t_first - self.origin) / float(self.step))) - 1  # type: ignore[arg-type]
        while self.bounds(i0)[0] < t_first - _EPS_T:
            i0 += 1
        return i0

    def covered(self, t_first: float, t_last: float) -> range:
        """Windows that start at or after ``t_first`` and end at or before ``t_last``."""
        step = float(self.step)  # type: ignore[arg-type]
        i0 = self.first(t_first)
        i1 = int(np.floor((t_last - self.origin - self.window) / step)) + 1
        while self.bounds(i1)[1] > t_last + _EPS_T:
            i1 -= 1
        return range(i0, max(i1 + 1, i0))


@dataclass(frozen=True, kw_only=True)
class SpinPrior:
    """Optional dynamics knowledge that labels theta and beta when the field data cannot.

    When one of the two angles is zero (or within noise of it) the body-frame
    field of "coning theta about an H along the field" and of "spin about a
    body axis tilted beta from the field" are the same signal: a field at a
    constant angle rotating in the body frame at one rate nu. Dynamics tells
    them apart: coning gives nu = (1 - C/A) w_z (the body nutation rate),
    pure tilt gives nu = w_z.

    Attributes
    ----------
    spin_rate: w_z at small coning, rad/s, > 0 (OEDIPUS-A: 2 pi 0.71).
    inertia_ratio: C / A, axial over transverse moment of inertia, in (0, 2],
        != 1 (aft payload: 5.88 / 37.9 = 0.155).
    tolerance: relative uncertainty of the predicted rates, in (0, 1)
        (boom flexibility, |H| drift, transverse asymmetry).
    """

    spin_rate: float
    inertia_ratio: float
    tolerance: float = 0.1

    def __post_init__(self) -> None:
        if not (np.isfinite(self.spin_rate) and self.spin_rate > 0.0):
            raise ParameterError(f"spin_rate: must be > 0 rad/s, got {self.spin_rate}")
        if not (np.isfinite(self.inertia_ratio) and 0.0 < self.inertia_ratio <= 2.0) or abs(self.inertia_ratio - 1.0) < 1e-3:
            raise ParameterError(f"inertia_ratio: C/A must be in (0, 2] and not 1, got {self.inertia_ratio}")
        if not (np.isfinite(self.tolerance) and 0.0 < self.tolerance < 1.0):
            raise ParameterError(f"tolerance: must be in (0, 1), got {self.tolerance}")

    def field_rate(self, theta: float, beta: float) -> float:
        """Predicted mean rotation rate of the field about body z, rad/s (signed)."""
        psidot = (1.0 - self.inertia_ratio) * self.spin_rate * np.cos(theta)
        phidot = self.inertia_ratio * self.spin_rate
        return -psidot if abs(theta) >= abs(beta) else -(psidot + phidot)


# ----------------------------------------------------------------------------------------------
# Results
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConeFit:
    """Cone fit of one window.

    t_center, t_start, t_end: s. coning: theta, angle between body z and H, rad.
    momentum_offset: beta, angle between H and the field, rad. coning_std,
    momentum_offset_std: standard errors from the fit (white-noise model), rad.
    precession_rate: phidot = |H|/A, rad/s (NaN when beta ~ 0 or theta ~ 0:
    not observable). body_rate: psidot, rad/s, the rate H circles body z (NaN
    when theta ~ 0). residual_rms: RMS angular misfit per sample, rad.
    coning_rate, momentum_offset_rate: the fitted linear drift of theta and
    beta across the window, rad/s (coning growth, tether precession).
    ambiguous: the swapped labelling (theta <-> beta) fits as well, so the
    labels came from the :class:`SpinPrior` (or, without one, from the residual
    alone and are unreliable). n_samples: samples in the window.
    """

    t_center: float
    t_start: float
    t_end: float
    coning: float
    momentum_offset: float
    coning_std: float
    momentum_offset_std: float
    precession_rate: float
    body_rate: float
    residual_rms: float
    ambiguous: bool
    n_samples: int
    coning_rate: float = 0.0
    momentum_offset_rate: float = 0.0


@dataclass(frozen=True)
class ConeFitSeries:
    """:class:`ConeFit` fields as arrays over windows (``t`` = window centres, s)."""

    t: NDArray[np.float64]
    t_start: NDArray[np.float64]
    t_end: NDArray[np.float64]
    coning: NDArray[np.float64]
    momentum_offset: NDArray[np.float64]
    coning_std: NDArray[np.float64]
    momentum_offset_std: NDArray[np.float64]
    precession_rate: NDArray[np.float64]
    body_rate: NDArray[np.float64]
    residual_rms: NDArray[np.float64]
    ambiguous: NDArray[np.bool_]
    n_samples: NDArray[np.int64]
    coning_rate: NDArray[np.float64]
    momentum_offset_rate: NDArray[np.float64]
    fits: tuple[ConeFit, ...] = field(repr=False, default=())

    @classmethod
    def from_fits(cls, fits: list[ConeFit]) -> "ConeFitSeries":
        col = lambda name, dt=float: np.array([getattr(f, name) for f in fits], dtype=dt)  # noqa: E731
        return cls(
            col("t_center"), col("t_start"), col("t_end"), col("coning"), col("momentum_offset"), col("coning_std"),
            col("momentum_offset_std"), col("precession_rate"), col("body_rate"), col("residual_rms"),
            col("ambiguous", bool), col("n_samples", np.int64), col("coning_rate"), col("momentum_offset_rate"),
            tuple(fits),
        )


@dataclass(frozen=True)
class DeviationEnvelope:
    """Per window: max and min deviation (rad) and what they give without a fit.

    larger = (max + min) / 2 and smaller = (max - min) / 2 are max(theta, beta)
    and min(theta, beta) for torque-free coning over whole precession cycles;
    which one is the coning half-angle is not determined. Noise biases max up
    and min down (by ~2-3 sigma of the per-sample angle noise).
    """

    t: NDArray[np.float64]
    maximum: NDArray[np.float64]
    minimum: NDArray[np.float64]
    larger: NDArray[np.float64]
    smaller: NDArray[np.float64]
    n_samples: NDArray[np.int64]


@dataclass(frozen=True)
class TrueConingSeries:
    """Window means (and extremes) of the true measures, rad; ``t`` = window centres, s."""

    t: NDArray[np.float64]
    coning: NDArray[np.float64]
    coning_min: NDArray[np.float64]
    coning_max: NDArray[np.float64]
    momentum_offset: NDArray[np.float64]
    n_samples: NDArray[np.int64]


# ----------------------------------------------------------------------------------------------
# Per-sample deviation
# ----------------------------------------------------------------------------------------------
def _body_directions(field: ArrayLike, mount: ArrayLike | None, name: str = "field") -> NDArray[np.float64]:
    b = np.asarray(field, dtype=float)
    if b.ndim == 1:
        b = b[None, :]
    if b.ndim != 2 or b.shape[1] != 3:
        raise ParameterError(f"{name}: must have shape (N, 3), got {b.shape}")
    if not np.all(np.isfinite(b)):
        raise ParameterError(f"{name}: samples must be finite")
    n = np.linalg.norm(b, axis=1)
    if b.shape[0] and n.min() <= 0.0:
        raise ParameterError(f"{name}: sample {int(np.argmin(n))} is the zero vector (no direction)")
    if mount is not None and b.shape[0]:
        q = np.asarray(mount, dtype=float)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or abs(np.linalg.norm(q) - 1.0) > 1e-3:
            raise ParameterError(f"mount: must be a unit quaternion [x, y, z, w] (sensor -> body), got {mount!r}")
        b = Rotation.from_quat(q).apply(b).reshape(-1, 3)
    return b / np.linalg.norm(b, axis=1, keepdims=True) if b.shape[0] else b


def field_deviation(field: ArrayLike, *, mount: ArrayLike | None = None) -> NDArray[np.float64]:
    """Angle between the spin axis (body z) and the measured field, rad (N,).

    ``field``: (N, 3) body components, or sensor components with ``mount``
    (sensor -> body quaternion). With an inertially fixed field this is the
    true deviation of :func:`.measures.deviation` up to the sensor errors.
    """
    u = _body_directions(field, mount)
    return angle_between(u, np.broadcast_to([0.0, 0.0, 1.0], u.shape))


def _times(t: ArrayLike, n: int) -> NDArray[np.float64]:
    tt = np.asarray(t, dtype=float)
    if tt.shape != (n,):
        raise ParameterError(f"t: must have shape ({n},) to match the samples, got {tt.shape}")
    if not np.all(np.isfinite(tt)) or np.any(np.diff(tt) <= 0.0):
        raise ParameterError("t: sample times must be finite and strictly increasing")
    return tt


def _windows(t: NDArray[np.float64], config: WindowConfig) -> Iterator[tuple[int, NDArray[np.bool_]]]:
    if t.size == 0:
        return
    for i in config.covered(float(t[0]), float(t[-1])):
        m = config.members(t, i)
        if int(m.sum()) >= config.min_samples:
            yield i, m


def deviation_envelope(t: ArrayLike, deviation: ArrayLike, config: WindowConfig = WindowConfig()) -> DeviationEnvelope:
    """Max / min of the deviation (rad) per window of ``config``."""
    d = np.asarray(deviation, dtype=float)
    if d.ndim != 1:
        raise ParameterError(f"deviation: must have shape (N,), got {d.shape}")
    tt = _times(t, d.size)
    rows = []
    for i, m in _windows(tt, config):
        a, b = config.bounds(i)
        hi, lo = float(d[m].max()), float(d[m].min())
        rows.append((0.5 * (a + b), hi, lo, 0.5 * (hi + lo), 0.5 * (hi - lo), int(m.sum())))
    cols = list(zip(*rows)) if rows else [()] * 6
    return DeviationEnvelope(*(np.array(c, dtype=float) for c in cols[:5]), np.array(cols[5], dtype=np.int64))


def windowed_truth(
    t: ArrayLike, coning: ArrayLike, momentum_offset: ArrayLike, config: WindowConfig = WindowConfig()
) -> TrueConingSeries:
    """Window means of true coning half-angle and momentum offset (rad), e.g. ``Trajectory.coning``
    and ``Trajectory.momentum_offset``, on the windows :func:`windowed_cone_fit` uses."""
    c = np.asarray(coning, dtype=float)
    o = np.asarray(momentum_offset, dtype=float)
    if c.ndim != 1 or o.shape != c.shape:
        raise ParameterError(f"coning, momentum_offset: must both have shape (N,), got {c.shape} and {o.shape}")
    tt = _times(t, c.size)
    rows = []
    for i, m in _windows(tt, config):
        a, b = config.bounds(i)
        rows.append((0.5 * (a + b), c[m].mean(), c[m].min(), c[m].max(), o[m].mean(), int(m.sum())))
    cols = list(zip(*rows)) if rows else [()] * 6
    return TrueConingSeries(*(np.array(x, dtype=float) for x in cols[:5]), np.array(cols[5], dtype=np.int64))


# ----------------------------------------------------------------------------------------------
# The cone fit
# ----------------------------------------------------------------------------------------------
#: Rows of the angle table: theta, beta, phi, psi = p[_ANGLE_AT] + p[_ANGLE_RATE] tau.
_ANGLE_AT = np.array([0, 1, 2, 4])
_ANGLE_RATE = np.array([6, 7, 3, 5])


class _ConeEval(NamedTuple):
    """The cone at one parameter vector: the sines and cosines of theta, beta, phi, psi (rows of
    ``sin``, ``cos``, (4, N)) and the model field ``m`` (N, 3)."""

    sin: NDArray[np.float64]
    cos: NDArray[np.float64]
    m: NDArray[np.float64]


def _cone(p: NDArray[np.float64], tau: NDArray[np.float64]) -> _ConeEval:
    """The model field of :func:`_model` and the trigonometry it was built from (kept for the
    Jacobian at the same point: the fit asks for it where it last evaluated the field). The four
    angles go through one ``np.sin`` and one ``np.cos`` call as rows of one array (the same
    elementwise operations as one call per angle, so the same bits), the rest through the
    compiled loop of :mod:`._kernels`."""
    ang = p[_ANGLE_AT, None] + p[_ANGLE_RATE, None] * tau
    S, C = np.sin(ang), np.cos(ang)
    return _ConeEval(S, C, _kernels.cone_field(S, C))


def _cone_jacobian(e: _ConeEval, tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Jacobian (N, 3, 8) of the model field at ``e`` with respect to p (see :func:`_model`)."""
    return _kernels.cone_jacobian(e.sin, e.cos, e.m, np.ascontiguousarray(tau, dtype=np.float64))


def _model(p: NDArray[np.float64], tau: NDArray[np.float64], jac: bool = False):
    """Body-frame unit field (N, 3) of the cone, and its Jacobian (N, 3, 8).

    p = [theta, beta, phi0, phidot, psi0, psidot, thetadot, betadot]; theta and beta
    drift linearly about their window-centre values (slow coning growth, tether precession).
    The fit evaluates this ~50 times per start and window: the elementwise algebra runs in
    compiled loops (:mod:`._kernels`, the same bits as the numpy expressions).
    """
    e = _cone(p, tau)
    return (e.m, _cone_jacobian(e, tau)) if jac else e.m


def _peak_rate(tau: NDArray[np.float64], s: NDArray[np.complex128], lo: float, hi: float) -> float:
    """Angular frequency in [lo, hi] maximising the Hann-tapered periodogram of s(tau), rad/s."""
    span = tau[-1] - tau[0]
    taper = np.sin(np.pi * (tau - tau[0]) / span) ** 2
    sw = s * taper
    power = lambda w: -float(np.abs(np.exp(-1j * w * tau) @ sw))  # noqa: E731
    dt = np.diff(tau)
    if np.all(np.abs(dt - dt.mean()) <= 1e-6 * dt.mean()):
        # Uniform sampling: zero-padded FFT, 4 bins per 2 pi / span.
        nfft = 4 * tau.size
        grid = 2.0 * np.pi * np.fft.fftfreq(nfft, d=float(dt.mean()))
        P = np.abs(np.fft.fft(sw, nfft))
        inside = (grid >= lo) & (grid <= hi)
        if not inside.any():
            return 0.5 * (lo + hi)
        grid, P = grid[inside], P[inside]
        dw = 2.0 * np.pi / (nfft * float(dt.mean()))
    else:
        dw = 2.0 * np.pi / span / 4.0
        grid = np.arange(lo, hi + dw, dw)
        if grid.size == 0:
            return 0.5 * (lo + hi)
        P = np.abs(np.exp(-1j * np.outer(grid, tau)) @ sw)
    k = int(np.argmax(P))
    a, b = max(lo, grid[k] - dw), min(hi, grid[k] + dw)
    return float(minimize_scalar(power, bounds=(a, b), method="bounded", options={"xatol": 1e-6}).x) if b > a else float(grid[k])


def _starts(tau: NDArray[np.float64], u: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Initial parameter vectors for both labellings and three candidate body rates."""
    dev = np.arccos(np.clip(u[:, 2], -1.0, 1.0))
    hi, lo = float(dev.max()), float(dev.min())
    big, small = 0.5 * (hi + lo), 0.5 * (hi - lo)
    span = float(tau[-1] - tau[0])
    w_nyq = np.pi / float(np.median(np.diff(tau)))
    # Precession rate: the deviation oscillates at phidot.
    uz = u[:, 2] - u[:, 2].mean()
    phd = _peak_rate(tau, uz.astype(complex), np.pi / span, w_nyq)
    # Phase of that oscillation: u_z = a + A sin(phi0 + phd tau).
    X = np.stack([np.ones_like(tau), np.sin(phd * tau), np.cos(phd * tau)], axis=1)
    _, bs, bc = np.linalg.lstsq(X, u[:, 2], rcond=None)[0]
    ph0 = float(np.arctan2(bc, bs))
    # Field rotation rate in the body frame.
    nu = _peak_rate(tau, u[:, 0] + 1j * u[:, 1], -w_nyq, w_nyq)
    k0 = int(np.argmin(np.abs(tau)))
    alpha0 = float(np.arctan2(u[k0, 1], u[k0, 0]))
    starts = []
    for th0, be0 in ((big, small), (small, big)):
        m0 = _model(np.array([th0, be0, ph0, phd, 0.0, 0.0, 0.0, 0.0]), np.array([tau[k0]]))[0]
        ps0 = float(np.arctan2(m0[1], m0[0])) - alpha0
        for psd in (-nu, -nu - phd, -nu + phd):
            starts.append(np.array([th0, be0, ph0, phd, ps0 - psd * tau[k0], psd, 0.0, 0.0]))
    return starts


@dataclass(frozen=True)
class _Solution:
    x: NDArray[np.float64]
    cost: float
    jac: NDArray[np.float64]


def _solve(tau: NDArray[np.float64], u: NDArray[np.float64], p0: NDArray[np.float64]) -> _Solution:
    """Levenberg-Marquardt (MINPACK ``lmder``) from ``p0``; phidot = rho^2 keeps it >= 0.

    MINPACK's own QR is used rather than an SVD-based trust region: it needs
    no threaded BLAS, which on a loaded machine made the SVDs 50x slower.
    Called through ``scipy.optimize.leastsq`` (the same ``lmder`` call with the same
    tolerances, ``factor`` and ``diag`` as ``least_squares(method="lm", x_scale="jac")``, hence
    the same iterates, without that wrapper's per-call bookkeeping). The Jacobian reuses the
    trigonometry of the field evaluated at the same point (MINPACK asks for it where it last
    evaluated the residuals).
    """

    def to_p(y: NDArray[np.float64]) -> NDArray[np.float64]:
        p = y.copy()
        p[3] = y[3] ** 2
        return p

    last: list = [None, None]  # y bytes, its _ConeEval

    def evaluate(y: NDArray[np.float64]) -> _ConeEval:
        key = y.tobytes()
        if last[0] != key:
            last[0], last[1] = key, _cone(to_p(y), tau)
        return last[1]

    def fun(y: NDArray[np.float64]) -> NDArray[np.float64]:
        return (evaluate(y).m - u).ravel()

    def jac(y: NDArray[np.float64]) -> NDArray[np.float64]:
        J = _cone_jacobian(evaluate(y), tau).reshape(-1, _NP)
        J[:, 3] *= 2.0 * y[3]
        return J

    y0 = p0.copy()
    y0[3] = np.sqrt(max(p0[3], 1e-12))
    y = leastsq(fun, y0, Dfun=jac, full_output=True, ftol=1e-12, xtol=1e-12, gtol=1e-12, maxfev=400)[0]
    p = to_p(y)
    e = evaluate(y)
    res = (e.m - u).ravel()
    return _Solution(p, float(0.5 * np.einsum("i,i->", res, res)), _cone_jacobian(e, tau).reshape(-1, _NP))


def _wrap_angles(p: NDArray[np.float64]) -> tuple[float, float]:
    """(theta, beta) in [0, pi] from the signed fit parameters."""
    return float(abs(np.arctan2(np.sin(p[0]), np.cos(p[0])))), float(abs(np.arctan2(np.sin(p[1]), np.cos(p[1]))))


@dataclass(frozen=True)
class _Candidate:
    """One converged start: parameters, cost, (theta, beta) in [0, pi], covariance, RMS misfit."""

    x: NDArray[np.float64]
    cost: float
    theta: float
    beta: float
    cov: NDArray[np.float64]
    rms: float

    @classmethod
    def of(cls, sol, n: int) -> "_Candidate":
        sigma2 = max(2.0 * sol.cost / max(2 * n - _NP, 1), _SIGMA_FLOOR**2)
        J = sol.jac
        JtJ = np.einsum("ki,kj->ij", J, J)  # no threaded BLAS (see _solve)
        th, be = _wrap_angles(sol.x)
        return cls(sol.x.copy(), float(sol.cost), th, be, sigma2 * np.linalg.pinv(JtJ), float(np.sqrt(2.0 * sol.cost / n)))

    @property
    def std(self) -> NDArray[np.float64]:
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))

    # An angle is "observed" above 5 standard errors: the fit searches the rates, so a noise-only
    # angle is the largest of ~N Rayleigh draws (~3.5 sigma for N = 400), not one draw.
    @property
    def theta_observable(self) -> bool:
        return self.theta > _OBSERVABLE_SIGMAS * self.std[0] + 1e-6

    @property
    def beta_observable(self) -> bool:
        return self.beta > _OBSERVABLE_SIGMAS * self.std[1] + 1e-6

    def prior_misfit(self, prior: SpinPrior) -> float:
        """Chi-square-like disagreement of the fitted rates with the prior's: the field rate about
        body z always, the precession rate |H|/A = (C/A) w_z when both angles make it observable.
        Each term is scaled by the fit's standard error and the prior's tolerance."""
        coning_labelled = self.theta >= self.beta
        g = np.zeros(_NP)
        g[5] = -1.0
        if not coning_labelled:
            g[3] = -1.0
        nu, var_nu = float(g @ self.x), float(g @ self.cov @ g)
        scale = prior.tolerance * prior.spin_rate
        miss = (nu - prior.field_rate(self.theta, self.beta)) ** 2 / (max(var_nu, 0.0) + scale**2)
        if self.theta_observable and self.beta_observable:
            phd = prior.inertia_ratio * prior.spin_rate
            miss += (self.x[3] - phd) ** 2 / (max(self.cov[3, 3], 0.0) + (prior.tolerance * phd) ** 2)
        return float(miss)


def fit_cone(
    t: ArrayLike, field: ArrayLike, *, mount: ArrayLike | None = None, prior: SpinPrior | None = None,
    t_start: float | None = None, t_end: float | None = None,
) -> ConeFit:
    """Fit the torque-free cone to one window of field samples (all of ``t``, ``field``).

    ``field``: (N, 3), body frame or sensor frame with ``mount``. ``prior``
    labels the angles when the data cannot (see :class:`SpinPrior`).
    ``t_start``, ``t_end``: the window bounds to report (default: first and last sample).
    """
    u = _body_directions(field, mount)
    tt = _times(t, u.shape[0])
    if u.shape[0] < 12:
        raise ParameterError(f"field: a cone fit needs >= 12 samples, got {u.shape[0]}")
    a = float(tt[0]) if t_start is None else float(t_start)
    b = float(tt[-1]) if t_end is None else float(t_end)
    tc = 0.5 * (a + b)
    tau = tt - tc
    sols = [_solve(tau, u, p0) for p0 in _starts(tau, u)]
    sols = [s for s in sols if np.all(np.isfinite(s.x))]
    if not sols:
        raise ParameterError("field: the cone fit did not converge for any start (data not cone-like?)")
    n = u.shape[0]
    cands = [_Candidate.of(s, n) for s in sols]
    best = min(cands, key=lambda c: c.cost)
    # Solutions the data cannot reject against the best one: the asymmetric or flexible
    # body's departure from the axisymmetric model makes the best residual a poor yardstick,
    # hence a ratio, plus a floor for noise-free data.
    limit = max(_COMPARABLE_RATIO * best.rms, best.rms + _COMPARABLE_FLOOR)
    comparable = [c for c in cands if c.rms <= limit]
    tol = 3.0 * max(best.std[0], best.std[1]) + 1e-6
    ambiguous = any(max(abs(c.theta - best.theta), abs(c.beta - best.beta)) > tol for c in comparable)
    chosen = best
    if ambiguous and prior is not None:
        chosen = min(comparable, key=lambda c: (c.prior_misfit(prior), c.cost))
    theta, beta, std = chosen.theta, chosen.beta, chosen.std
    # Rates the data do not determine: phidot when beta ~ 0 (the field lies on the precession
    # axis), phidot and psidot separately when theta ~ 0 (only their sum is seen).
    phidot, psidot = float(chosen.x[3]), float(chosen.x[5])
    if not chosen.beta_observable:
        phidot = float("nan")
    if not chosen.theta_observable:
        phidot = psidot = float("nan")
    return ConeFit(
        t_center=tc, t_start=a, t_end=b, coning=theta, momentum_offset=beta,
        coning_std=float(std[0]), momentum_offset_std=float(std[1]),
        precession_rate=phidot, body_rate=psidot,
        residual_rms=chosen.rms, ambiguous=bool(ambiguous), n_samples=n,
        coning_rate=float(chosen.x[6] * np.sign(np.sin(chosen.x[0]))),
        momentum_offset_rate=float(chosen.x[7] * np.sign(np.sin(chosen.x[1]))),
    )


def windowed_cone_fit(
    t: ArrayLike, field: ArrayLike, config: WindowConfig = WindowConfig(), *,
    mount: ArrayLike | None = None, prior: SpinPrior | None = None,
) -> ConeFitSeries:
    """:func:`fit_cone` on every window of ``config`` covered by the samples."""
    u = _body_directions(field, mount)
    tt = _times(t, u.shape[0])
    fits = []
    for i, m in _windows(tt, config):
        a, b = config.bounds(i)
        fits.append(fit_cone(tt[m], u[m], prior=prior, t_start=a, t_end=b))
    return ConeFitSeries.from_fits(fits)


class ConeFitStream:
    """:func:`windowed_cone_fit` fed incrementally: :meth:`push` samples in time order and
    collect the fits of the windows they complete. Identical windows and values to the
    batch function on the concatenated samples, whatever the chunking."""

    def __init__(self, config: WindowConfig = WindowConfig(), *, mount: ArrayLike | None = None,
                 prior: SpinPrior | None = None) -> None:
        self.config = config
        self._mount = None if mount is None else np.asarray(mount, dtype=float)
        self._prior = prior
        self._t = np.empty(0)
        self._u = np.empty((0, 3))
        self._t_first: float | None = None
        self._t_last: float | None = None
        self._next_window: int | None = None

    def push(self, t: ArrayLike, field: ArrayLike) -> list[ConeFit]:
        """Add samples (t (N,) s, field (N, 3)); return the fits of the windows now complete."""
        u = _body_directions(field, self._mount)
        tt = _times(np.atleast_1d(np.asarray(t, dtype=float)), u.shape[0])
        if tt.size == 0:
            return []
        if self._t_last is not None and tt[0] <= self._t_last:
            raise ParameterError(f"t: samples must arrive in time order; got {tt[0]} s after {self._t_last} s")
        self._t_last = float(tt[-1])
        if self._t_first is None:
            self._t_first = float(tt[0])
            self._next_window = self.config.first(self._t_first)
        self._t = np.concatenate([self._t, tt])
        self._u = np.concatenate([self._u, u])
        out = []
        assert self._next_window is not None
        done = self.config.covered(self._t_first, self._t_last)
        for i in range(self._next_window, done.stop):
            m = self.config.members(self._t, i)
            if int(m.sum()) >= self.config.min_samples:
                a, b = self.config.bounds(i)
                out.append(fit_cone(self._t[m], self._u[m], prior=self._prior, t_start=a, t_end=b))
            self._next_window = i + 1
        keep = self._t >= self.config.bounds(self._next_window)[0] - _EPS_T
        self._t, self._u = self._t[keep], self._u[keep]
        return out
