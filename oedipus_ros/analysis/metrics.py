"""Summary metrics of a coning history, as the paper reports them.

Inputs are arrays over samples: flight time T (s), and the three coning
measures in radians (see :mod:`oedipus_ros.coning.measures`). Outputs are in
degrees, since they are for reports.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Flight times at which the paper compares (separation complete, end of data), s.
REPORT_TIMES = (450.0, 800.0)


def value_at(t: ArrayLike, x: ArrayLike, t_query: float) -> float:
    """Linear interpolation of x(t) at t_query; NaN outside the sampled span."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.size == 0 or t_query < t[0] - 1e-9 or t_query > t[-1] + 1e-9:
        return float("nan")
    return float(np.interp(t_query, t, x))


def non_finite_series(series: dict[str, ArrayLike]) -> list[str]:
    """The names of the ``series`` that hold a NaN or infinite sample (in the given order).

    The commands that write metrics call it on the true (attitude) measures before writing:
    a run whose state went non-finite must not end with exit 0 and NaN in its summary.
    """
    return [name for name, v in series.items() if not np.all(np.isfinite(np.asarray(v, dtype=float)))]


@dataclass(frozen=True)
class ConingMetrics:
    """Degrees unless stated; ``at`` maps 'T+450' / 'T+800' to the three measures there."""

    tipoff_coning_deg: float
    at: dict[str, dict[str, float]]
    max: dict[str, dict[str, float]]

    def to_dict(self) -> dict:
        return asdict(self)


def coning_metrics(
    flight_time: NDArray[np.float64],
    deviation: NDArray[np.float64],
    coning: NDArray[np.float64],
    momentum_offset: NDArray[np.float64],
    *,
    report_times: tuple[float, ...] = REPORT_TIMES,
) -> ConingMetrics:
    """Tip-off coning, the three measures at ``report_times`` and their maxima (with times).

    NaN samples (e.g. a magnetometer-only estimate before its first window) are skipped:
    the tip-off is the first finite coning sample, maxima ignore NaN (NaN if all are).
    """
    series = {"deviation_deg": deviation, "coning_deg": coning, "momentum_offset_deg": momentum_offset}
    at = {
        f"T+{tq:g}": {k: float(np.degrees(value_at(flight_time, v, tq))) for k, v in series.items()}
        for tq in report_times
    }
    mx = {}
    for k, v in series.items():
        v = np.asarray(v, dtype=float)
        if np.isfinite(v).any():
            i = int(np.nanargmax(v))
            mx[k] = {"value": float(np.degrees(v[i])), "flight_time_s": float(flight_time[i])}
        else:
            mx[k] = {"value": float("nan"), "flight_time_s": float("nan")}
    finite = np.flatnonzero(np.isfinite(np.asarray(coning, dtype=float)))
    tipoff = float(np.degrees(coning[finite[0]])) if finite.size else float("nan")
    return ConingMetrics(tipoff, at, mx)
