"""Sample timing: the sensor samples at exact multiples of its period.

Sample k is taken at t_k = k / rate (s after separation), computed by one
division per sample, so there is no accumulated drift however long the run.
A time within 1e-6 sample periods of a grid point counts as that grid point
(so t = 0.3 s at 10 Hz is sample 3, although 0.3 * 10 = 3.0000000000000004).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from .quaternion import slerp

_GRID_TOL = 1e-6  # in sample periods


def _grid(x: float, up: bool) -> int:
    r = round(x)
    if abs(x - r) <= _GRID_TOL:
        return int(r)
    return int(np.ceil(x) if up else np.floor(x))


def _check(t0: float, t1: float, rate: float) -> None:
    if not (np.isfinite(rate) and rate > 0.0):
        raise ParameterError(f"sample_rate: must be > 0 Hz and finite, got {rate}")
    if not (np.isfinite(t0) and np.isfinite(t1)):
        raise ParameterError(f"t0, t1: must be finite, got {t0}, {t1}")
    if t1 < t0:
        raise ParameterError(f"t1: must be >= t0 ({t0} s), got {t1} s")


def sample_indices(t0: float, t1: float, rate: float, *, include_start: bool = False) -> NDArray[np.int64]:
    """Sample counters k with t0 < k / rate <= t1 (t0 <= k / rate <= t1 if ``include_start``).

    The half-open default matches the stepping protocol (a step covers
    (t, t + dt]), so consecutive steps neither repeat nor skip a sample.
    """
    _check(t0, t1, rate)
    k0 = _grid(t0 * rate, up=True) if include_start else _grid(t0 * rate, up=False) + 1
    k1 = _grid(t1 * rate, up=False)
    return np.arange(k0, max(k1 + 1, k0), dtype=np.int64)


def sample_times(t0: float, t1: float, rate: float, *, include_start: bool = False) -> NDArray[np.float64]:
    """Times k / rate (s) of :func:`sample_indices`."""
    return sample_indices(t0, t1, rate, include_start=include_start) / float(rate)


def interpolate_attitude(t: ArrayLike, quat: ArrayLike, t_new: ArrayLike) -> NDArray[np.float64]:
    """Attitude [x, y, z, w] (body -> inertial) at ``t_new`` by spherical linear interpolation
    between the samples (``t`` strictly increasing, s). Error per interval ~ dt^2/8 |d omega/dt|
    (rad): use the dynamics' own output at the sample times when that matters."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(quat, dtype=float)
    tn = np.asarray(t_new, dtype=float)
    if t.ndim != 1 or q.shape != (t.size, 4) or t.size < 2:
        raise ParameterError(f"t, quat: need shapes (N,) and (N, 4) with N >= 2, got {t.shape} and {q.shape}")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t: sample times must be strictly increasing")
    if tn.size and (tn.min() < t[0] or tn.max() > t[-1]):
        raise ParameterError(f"t_new: must lie within [{t[0]}, {t[-1]}] s, got [{tn.min()}, {tn.max()}] s")
    if np.any(np.linalg.norm(q, axis=1) == 0.0):
        raise ParameterError("quat: zero quaternion (norm 0) is not an attitude")
    out = slerp(t, q, np.atleast_1d(tn))
    return out[0] if tn.ndim == 0 else out
