"""Tether-tension profile in the non-rotating (inertial) frame, the paper's Eq. 11.

The tether pulls the payload with magnitude F_t(t) along the inertial unit vector
(sin th cos ph, sin th sin ph, cos th), ph(t) = ph0 + phdot t, with t the time
after separation (s). The tension is ``tension`` during separation, i.e. for
0 <= t < ``separation_duration`` (T+121 s to T+450 s in flight), then
``residual_tension`` (0, or ~0.13 N from gravity gradient). Angles in radians.
With a ``history`` (:class:`~oedipus_ros.tether.history.TensionHistory`, from
``tether.history_csv``) the magnitude follows that history instead, held over lock steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from .history import TensionHistory


@dataclass(frozen=True)
class TetherSegment:
    """A time interval over which the tension magnitude is constant.

    ``params`` = [F (N), theta (rad), phi0 (rad), phi_rate (rad/s)], the
    arguments the right-hand side takes.
    """

    t_start: float
    t_end: float
    params: NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class TetherProfile:
    """Piecewise-constant tension with a slowly rotating direction.

    Attributes
    ----------
    tension: N, during separation.
    theta: rad, angle of the force from inertial Z (constant).
    phi0: rad, azimuth at separation.
    phi_rate: rad/s, azimuth rate.
    separation_duration: s, separation phase length after separation start.
    residual_tension: N, after separation completes.
    history: a tension history replacing tension / residual_tension (None: the two levels).
    """

    tension: float = 0.0
    theta: float = 0.0
    phi0: float = 0.0
    phi_rate: float = 0.0
    separation_duration: float = 329.0
    residual_tension: float = 0.0
    history: TensionHistory | None = None

    def __post_init__(self) -> None:
        for key in ("tension", "residual_tension", "separation_duration"):
            v = getattr(self, key)
            if not (np.isfinite(v) and v >= 0.0):
                raise ParameterError(f"TetherProfile.{key} must be finite and >= 0, got {v}")
        for key, unit in (("theta", "rad"), ("phi0", "rad"), ("phi_rate", "rad/s")):
            if not np.isfinite(getattr(self, key)):
                raise ParameterError(f"TetherProfile.{key} ({unit}) must be finite, got {getattr(self, key)}")

    def magnitude(self, t: ArrayLike) -> NDArray[np.float64]:
        """Tension magnitude (N) at times ``t`` after separation (s)."""
        t = np.asarray(t, dtype=float)
        if self.history is not None:
            return self.history.magnitude(t)
        return np.where(t < self.separation_duration, self.tension, self.residual_tension)

    def direction(self, t: ArrayLike) -> NDArray[np.float64]:
        """Inertial unit vector of the force at times ``t``; shape (..., 3)."""
        ph = self.phi0 + self.phi_rate * np.asarray(t, dtype=float)
        st = np.sin(self.theta)
        return np.stack([st * np.cos(ph), st * np.sin(ph), np.cos(self.theta) * np.ones_like(ph)], axis=-1)

    def force(self, t: ArrayLike) -> NDArray[np.float64]:
        """Inertial force vector (N) at times ``t``; shape (..., 3)."""
        return self.magnitude(t)[..., None] * self.direction(t)

    def segments(self, t_start: float, t_end: float) -> list[TetherSegment]:
        """Split [t_start, t_end] at the tension discontinuity (integrate each piece separately);
        with a history, into the lock steps over which the graph holds the force."""
        if self.history is not None:
            return [TetherSegment(a, b, np.array([F, self.theta, self.phi0, self.phi_rate]))
                    for a, b, F in self.history.held_segments(t_start, t_end)]
        cuts = [t_start]
        if t_start < self.separation_duration < t_end:
            cuts.append(self.separation_duration)
        cuts.append(t_end)
        out = []
        for a, b in zip(cuts[:-1], cuts[1:]):
            F = float(self.magnitude(0.5 * (a + b)))
            out.append(TetherSegment(a, b, np.array([F, self.theta, self.phi0, self.phi_rate])))
        return out


NO_TETHER = TetherProfile()


def held_force_params(force_inertial: ArrayLike) -> NDArray[np.float64]:
    """RHS tether parameters for a constant inertial force vector (N)."""
    f = np.asarray(force_inertial, dtype=float)
    if f.shape != (3,) or not np.all(np.isfinite(f)):
        raise ParameterError(f"tether force must be a finite 3-vector in N (inertial frame), got {force_inertial!r}")
    F = float(np.linalg.norm(f))
    if F == 0.0:
        return np.zeros(4)
    return np.array([F, np.arccos(np.clip(f[2] / F, -1.0, 1.0)), np.arctan2(f[1], f[0]), 0.0])
