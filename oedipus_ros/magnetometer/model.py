"""Three-axis magnetometer measurement model (no ROS).

Measurement chain, in this order, for sample k with attitude q_k
(unit quaternion [x, y, z, w], body -> inertial):

1. true body field      b_B = |B| R(q_k)^T f_N             (f_N the unit field direction)
2. sensor frame         b_S = R(mount)^T b_B               (mount: sensor -> body)
3. gain                 g   = diag(scale_factor) (I + M) b_S (per-axis scale, cross-axis coupling)
4. bias                 g  += bias
5. white noise          g  += noise_std * z_k,  z_k ~ N(0, I3) from the counter stream (seed, k)
6. saturation           g   = clip(g, -saturation, +saturation)
7. quantisation         m   = lsb * clip(round_half_away(g / lsb), -max_code, +max_code)

Steps 3-4 are the sensor's deterministic errors in its own axes; noise is
added at the output (it is what the electronics add), then the ADC clips and
quantises. Quantisation rounds half away from zero, so q(-x) = -q(x) and zero-
mean input stays zero-mean (NASA 42's ``(long)(x/Q + 0.5)`` truncates toward
zero and so maps (-1.5, 0.5) LSB to code 0: a dead band and a +LSB/2 bias on
negative inputs). Codes are limited to +/- floor(saturation / lsb) so every
output lies within +/- saturation.

Noise stream: z_k uses 64-bit outputs 3k, 3k+1, 3k+2 of ``PCG64(seed)``
(reached with ``PCG64.advance``) turned into normals by the inverse normal CDF.
The noise of sample k is therefore a function of (seed, k) alone: results do
not depend on how sample requests are chunked or ordered, or on the process.
"""

from __future__ import annotations

import numpy as np
from numpy.random import PCG64
from numpy.typing import ArrayLike, NDArray
from scipy.special import ndtri

from . import quaternion
from ..errors import ParameterError
from .config import MagnetometerConfig
from .timing import sample_indices, sample_times

_TWO_M53 = 2.0**-53


def quantise(x: ArrayLike, lsb: float, *, max_code: float = np.inf) -> NDArray[np.float64]:
    """Symmetric mid-tread quantiser: lsb * round_half_away_from_zero(x / lsb), codes limited to
    +/- ``max_code``. ``lsb`` = 0 returns ``x`` unchanged. Odd: quantise(-x) == -quantise(x)."""
    a = np.asarray(x, dtype=float)
    if lsb == 0.0:
        return a.copy()
    if not (np.isfinite(lsb) and lsb > 0.0):
        raise ParameterError(f"lsb: must be >= 0 T and finite, got {lsb}")
    codes = np.sign(a) * np.floor(np.abs(a) / lsb + 0.5)
    if np.isfinite(max_code):
        codes = np.clip(codes, -max_code, max_code)
    return codes * lsb + 0.0  # + 0.0 turns -0.0 into 0.0


def standard_normals(seed: int, index: ArrayLike) -> NDArray[np.float64]:
    """Standard normal triples (N, 3) for sample counters ``index`` (N,) of stream ``seed``.

    Sample k uses the 64-bit outputs 3k .. 3k+2 of PCG64(seed); each output's
    top 53 bits give u = (m + 1/2) 2^-53 in (0, 1) and z = Phi^-1(u).
    """
    k = _as_index(index)
    out = np.empty((k.size, 3))
    if k.size == 0:
        return out
    bg = PCG64(seed)
    state0 = bg.state
    # Contiguous runs of counters are drawn with one advance each.
    cuts = np.flatnonzero(np.diff(k) != 1) + 1
    for run in np.split(np.arange(k.size), cuts):
        bg.state = state0
        bg.advance(3 * int(k[run[0]]))
        raw = bg.random_raw(3 * run.size)
        u = ((raw >> np.uint64(11)).astype(np.float64) + 0.5) * _TWO_M53
        out[run] = ndtri(u).reshape(run.size, 3)
    return out


def _as_index(index: ArrayLike) -> NDArray[np.int64]:
    k = np.asarray(index)
    if k.ndim == 0:
        k = k[None]
    if k.ndim != 1 or (k.size and not np.issubdtype(k.dtype, np.integer)):
        raise ParameterError(f"index: must be integer sample counters of shape (N,), got dtype {k.dtype}, shape {k.shape}")
    if k.size and k.min() < 0:
        raise ParameterError(f"index: sample counters must be >= 0, got {int(k.min())}")
    return k.astype(np.int64)


def _as_quat(quat: ArrayLike) -> NDArray[np.float64]:
    q = np.asarray(quat, dtype=float)
    if q.ndim == 1:
        q = q[None, :]
    if q.ndim != 2 or q.shape[1] != 4:
        raise ParameterError(f"quat: must be quaternions [x, y, z, w] of shape (N, 4), got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ParameterError("quat: quaternions must be finite")
    n = np.linalg.norm(q, axis=1)
    if q.shape[0] and n.min() < 1e-9:
        raise ParameterError("quat: zero quaternion (norm < 1e-9) is not an attitude")
    return q


class Magnetometer:
    """A magnetometer on a payload, sampling the inertially fixed field.

    Arrays are indexed by sample; fields in tesla; ``quat`` is body ->
    inertial [x, y, z, w], (N, 4) (normalised here). Sample counters k are the
    integers with t_k = k / sample_rate (see :meth:`sample_indices`).

    Calls with ``index=None`` use an internal counter that starts at 0 and
    advances by the number of samples measured, so requesting samples in
    order, in chunks of any size, gives the same values as one call.
    """

    def __init__(self, config: MagnetometerConfig = MagnetometerConfig()) -> None:
        if not isinstance(config, MagnetometerConfig):
            raise ParameterError(f"config: must be a MagnetometerConfig, got {type(config).__name__}")
        self._config = config
        self._mount_quat = quaternion.normalized(np.asarray(config.mount, dtype=np.float64)[None, :])  # (1, 4)
        self._mount_inv_quat = quaternion.inverse(self._mount_quat)
        self._field = np.asarray(config.field_vector, dtype=np.float64)[None, :]
        self._gain = config.gain_matrix
        self._gain_inv = np.linalg.inv(self._gain)
        self._next = 0

    @property
    def config(self) -> MagnetometerConfig:
        return self._config

    @property
    def next_index(self) -> int:
        """Counter of the next sample when ``index`` is not given."""
        return self._next

    def reset(self, index: int = 0) -> None:
        """Set the internal sample counter (e.g. to ``sample_indices(...)[0]`` of a replay)."""
        self._next = int(_as_index(index)[0])

    # -- truth ------------------------------------------------------------------------------
    def body_field(self, quat: ArrayLike) -> NDArray[np.float64]:
        """True field in body components, T (N, 3)."""
        q = _as_quat(quat)
        if q.shape[0] == 0:
            return np.empty((0, 3))
        return quaternion.apply(quaternion.inverse(quaternion.normalized(q)), self._field)

    def ideal(self, quat: ArrayLike) -> NDArray[np.float64]:
        """True field in sensor components (steps 1-2 of the chain, no errors), T (N, 3)."""
        b = self.body_field(quat)
        if not b.shape[0]:
            return b
        return quaternion.apply(self._mount_inv_quat, b)

    # -- measurement -----------------------------------------------------------------------
    def noise(self, index: ArrayLike) -> NDArray[np.float64]:
        """White noise added to samples ``index`` (step 5), T (N, 3)."""
        return standard_normals(self._config.seed, index) * np.asarray(self._config.noise_std)

    def measure(self, quat: ArrayLike, *, index: ArrayLike | None = None) -> NDArray[np.float64]:
        """Sensor output for attitudes ``quat`` (N, 4): the full chain, T (N, 3), sensor frame.

        ``index``: sample counters (N,) of these samples; ``None`` takes the
        next N counters of the internal counter (and advances it). An explicit
        ``index`` leaves the internal counter unchanged.
        """
        c = self._config
        b = self.ideal(quat)
        if index is None:
            k = np.arange(self._next, self._next + b.shape[0], dtype=np.int64)
            self._next += b.shape[0]
        else:
            k = _as_index(index)
            if k.size != b.shape[0]:
                raise ParameterError(f"index: need one counter per attitude ({b.shape[0]}), got {k.size}")
        g = b @ self._gain.T + np.asarray(c.bias)
        if any(s > 0.0 for s in c.noise_std):
            g = g + self.noise(k)
        if np.isfinite(c.saturation):
            g = np.clip(g, -c.saturation, c.saturation)
        return quantise(g, c.lsb, max_code=c.max_code)

    def calibrate(self, measured: ArrayLike) -> NDArray[np.float64]:
        """Body-frame field estimate from sensor output, T (N, 3): the known deterministic errors
        (bias, scale, misalignment, mount) undone; noise, saturation and quantisation remain."""
        m = np.asarray(measured, dtype=float)
        if m.ndim == 1:
            m = m[None, :]
        if m.ndim != 2 or m.shape[1] != 3:
            raise ParameterError(f"measured: must have shape (N, 3), got {m.shape}")
        s = (m - np.asarray(self._config.bias)) @ self._gain_inv.T
        if not s.shape[0]:
            return s
        return quaternion.apply(self._mount_quat, s)

    # -- REP 145 ---------------------------------------------------------------------------
    def covariance(self) -> NDArray[np.float64]:
        """Measurement covariance in the sensor frame, T^2 (3, 3): diag(noise_std^2 + lsb^2 / 12).

        White noise and the (uniform) quantisation error are independent per
        axis. Bias, scale and misalignment are deterministic and saturation is
        a limit, so none enters. An ideal sensor gives zeros, which
        ``sensor_msgs/MagneticField`` reads as "unknown".
        """
        c = self._config
        return np.diag(np.asarray(c.noise_std) ** 2 + c.lsb**2 / 12.0)

    def covariance_row_major(self) -> tuple[float, ...]:
        """:meth:`covariance` as the 9 row-major floats of ``magnetic_field_covariance``."""
        return tuple(float(x) for x in self.covariance().ravel())

    # -- timing ----------------------------------------------------------------------------
    def sample_indices(self, t0: float, t1: float, *, include_start: bool = False) -> NDArray[np.int64]:
        """Counters k of samples with t0 < k / rate <= t1 (t0 <= ... with ``include_start``)."""
        return sample_indices(t0, t1, self._config.sample_rate, include_start=include_start)

    def sample_times(self, t0: float, t1: float, *, include_start: bool = False) -> NDArray[np.float64]:
        """Times k / rate (s) of :meth:`sample_indices`."""
        return sample_times(t0, t1, self._config.sample_rate, include_start=include_start)
