"""Magnetometer configuration: field, mounting, error model and sampling.

Frames
------
- inertial N: the frame the field is fixed in (default field along +Z);
- body B: the payload body frame of :mod:`oedipus_ros.dynamics` (z = spin axis);
- sensor S: the magnetometer's own axes. ``mount`` is the orientation of S in
  B as a unit quaternion [x, y, z, w] that maps sensor components to body
  components (v_B = R(mount) v_S), the same convention as the attitude
  quaternion (body -> inertial) and as a ROS ``tf`` transform with parent
  ``body`` and child ``sensor``.

Units: tesla for every field quantity (REP 103 / REP 145), Hz for rates.
The defaults describe an *ideal* sensor (no bias, unit scale, no cross-axis
coupling, no noise, no saturation, no quantisation) sampling at 20 Hz.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError

#: |B| near Andoya (69 N, auroral zone), about 53 microtesla.
DEFAULT_FIELD_STRENGTH = 5.3e-5
#: Largest accepted |off-diagonal| cross-axis coupling (dimensionless; ~5.7 deg non-orthogonality).
MAX_MISALIGNMENT = 0.1
#: Accepted scale-factor range (dimensionless, 1 = ideal).
SCALE_FACTOR_RANGE = (0.5, 2.0)
#: Highest accepted sample rate, Hz.
MAX_SAMPLE_RATE = 1.0e4
#: Largest accepted field strength, T.
MAX_FIELD_STRENGTH = 1.0


def _vector3(value: ArrayLike, name: str, *, allow_scalar: bool) -> tuple[float, float, float]:
    a = np.asarray(value, dtype=float)
    if a.ndim == 0 and allow_scalar:
        a = np.full(3, float(a))
    if a.shape != (3,):
        what = "a scalar or a 3-vector" if allow_scalar else "a 3-vector"
        raise ParameterError(f"{name}: must be {what}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(f"{name}: components must be finite, got {a.tolist()}")
    return (float(a[0]), float(a[1]), float(a[2]))


def noise_std_from_density(density: float, sample_rate: float) -> float:
    """Per-sample 1-sigma white noise (T) of a one-sided noise density (T/sqrt(Hz))
    sampled at ``sample_rate`` (Hz) with a Nyquist-limited bandwidth: sigma = density sqrt(rate / 2)."""
    if not (np.isfinite(density) and density >= 0.0):
        raise ParameterError(f"noise_density: must be >= 0 T/sqrt(Hz), got {density}")
    if not (np.isfinite(sample_rate) and 0.0 < sample_rate <= MAX_SAMPLE_RATE):
        raise ParameterError(f"sample_rate: must be in (0, {MAX_SAMPLE_RATE:g}] Hz, got {sample_rate}")
    return float(density) * float(np.sqrt(sample_rate / 2.0))


@dataclass(frozen=True, kw_only=True)
class MagnetometerConfig:
    """Three-axis magnetometer model parameters.

    Attributes
    ----------
    field_inertial:
        Direction of the (inertially fixed) field, inertial components; any
        non-zero 3-vector, stored normalised. Default +Z (SPEC section 2).
    field_strength:
        |B|, T, in (0, 1]. Default 5.3e-5 T (Andoya).
    mount:
        Sensor orientation in the body frame, unit quaternion [x, y, z, w]
        (sensor -> body components); norm within 1e-3 of 1, stored normalised.
    bias:
        Additive offset per sensor axis, T (a scalar applies to every axis).
    scale_factor:
        Gain per sensor axis, dimensionless, in [0.5, 2]; 1 = ideal.
    misalignment:
        3x3 cross-axis coupling M, dimensionless: sensor axis i responds to
        e_i + sum_j M_ij e_j. Zero diagonal, |M_ij| <= 0.1.
    noise_std:
        1-sigma white noise per sample and axis, T, >= 0 (see
        :func:`noise_std_from_density` for a density in T/sqrt(Hz)).
    saturation:
        Symmetric full-scale limit, T, > 0 (``inf`` = none); outputs stay in
        [-saturation, +saturation].
    lsb:
        Quantisation step, T, >= 0 (0 = no quantisation); must not exceed
        ``saturation``.
    sample_rate:
        Samples per second, Hz, in (0, 1e4]. Sample k is taken at t = k / rate.
    seed:
        Noise seed, integer >= 0. The noise of sample k depends on (seed, k) only.
    """

    field_inertial: tuple[float, float, float] = (0.0, 0.0, 1.0)
    field_strength: float = DEFAULT_FIELD_STRENGTH
    mount: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)
    bias: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale_factor: tuple[float, float, float] = (1.0, 1.0, 1.0)
    misalignment: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0),) * 3
    noise_std: tuple[float, float, float] = (0.0, 0.0, 0.0)
    saturation: float = float("inf")
    lsb: float = 0.0
    sample_rate: float = 20.0
    seed: int = 0

    def __post_init__(self) -> None:
        set_ = lambda k, v: object.__setattr__(self, k, v)  # noqa: E731
        f = np.array(_vector3(self.field_inertial, "field_inertial", allow_scalar=False))
        nf = float(np.linalg.norm(f))
        if not nf > 0.0:
            raise ParameterError("field_inertial: must be a non-zero 3-vector (a direction), got (0, 0, 0)")
        set_("field_inertial", tuple(float(x) for x in f / nf))

        b = _finite_float(self.field_strength, "field_strength")
        if not (0.0 < b <= MAX_FIELD_STRENGTH):
            raise ParameterError(f"field_strength: must be in (0, {MAX_FIELD_STRENGTH:g}] T, got {b}")
        set_("field_strength", b)

        q = np.asarray(self.mount, dtype=float)
        if q.shape != (4,) or not np.all(np.isfinite(q)):
            raise ParameterError(f"mount: must be a finite quaternion [x, y, z, w], got {self.mount!r}")
        nq = float(np.linalg.norm(q))
        if abs(nq - 1.0) > 1e-3:
            raise ParameterError(f"mount: quaternion norm must be within 1e-3 of 1, got {nq:.6g}")
        set_("mount", tuple(float(x) for x in q / nq))

        set_("bias", _vector3(self.bias, "bias", allow_scalar=True))

        s = _vector3(self.scale_factor, "scale_factor", allow_scalar=True)
        lo, hi = SCALE_FACTOR_RANGE
        if not all(lo <= x <= hi for x in s):
            raise ParameterError(f"scale_factor: each component must be in [{lo:g}, {hi:g}] (1 = ideal), got {list(s)}")
        set_("scale_factor", s)

        m = np.asarray(self.misalignment, dtype=float)
        if m.shape != (3, 3) or not np.all(np.isfinite(m)):
            raise ParameterError(f"misalignment: must be a finite 3x3 matrix, got shape {m.shape}")
        if np.any(np.diag(m) != 0.0):
            raise ParameterError(
                f"misalignment: diagonal must be 0 (per-axis gain belongs in scale_factor), got {np.diag(m).tolist()}"
            )
        if np.abs(m).max() > MAX_MISALIGNMENT:
            raise ParameterError(
                f"misalignment: off-diagonal entries must be in [-{MAX_MISALIGNMENT:g}, {MAX_MISALIGNMENT:g}], "
                f"got max |M_ij| = {np.abs(m).max():.4g}"
            )
        set_("misalignment", tuple(tuple(float(x) for x in row) for row in m))

        n = _vector3(self.noise_std, "noise_std", allow_scalar=True)
        if not all(x >= 0.0 for x in n):
            raise ParameterError(f"noise_std: each component must be >= 0 T, got {list(n)}")
        set_("noise_std", n)

        sat = float(self.saturation)
        if np.isnan(sat) or not sat > 0.0:
            raise ParameterError(f"saturation: must be > 0 T (inf = no saturation), got {self.saturation}")
        set_("saturation", sat)

        lsb = _finite_float(self.lsb, "lsb")
        if lsb < 0.0:
            raise ParameterError(f"lsb: must be >= 0 T (0 = no quantisation), got {lsb}")
        if lsb > sat:
            raise ParameterError(f"lsb: must not exceed saturation ({sat:g} T), got {lsb:g} T")
        set_("lsb", lsb)

        rate = _finite_float(self.sample_rate, "sample_rate")
        if not (0.0 < rate <= MAX_SAMPLE_RATE):
            raise ParameterError(f"sample_rate: must be in (0, {MAX_SAMPLE_RATE:g}] Hz, got {rate}")
        set_("sample_rate", rate)

        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ParameterError(f"seed: must be an integer >= 0, got {self.seed!r}")
        set_("seed", int(self.seed))

    # Array views (computed once; the dataclass is immutable).
    @cached_property
    def field_vector(self) -> NDArray[np.float64]:
        """Field in inertial components, T (3,)."""
        return self.field_strength * np.asarray(self.field_inertial)

    @cached_property
    def gain_matrix(self) -> NDArray[np.float64]:
        """diag(scale_factor) (I + misalignment): sensor-frame field -> sensor output, (3, 3)."""
        return np.diag(self.scale_factor) @ (np.eye(3) + np.asarray(self.misalignment))

    @cached_property
    def max_code(self) -> float:
        """Largest quantiser code magnitude, floor(saturation / lsb) (inf if either is off)."""
        if self.lsb == 0.0 or np.isinf(self.saturation):
            return float("inf")
        return float(np.floor(self.saturation / self.lsb * (1.0 + 1e-12)))


def _finite_float(value: object, name: str) -> float:
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name}: must be a number, got {value!r}") from None
    if not np.isfinite(x):
        raise ParameterError(f"{name}: must be finite, got {value!r}")
    return x
