"""Run summary of a recorded flight: what the paper reads off its Figs. 3, 5, 7, 8 and 9.

All inputs in SI and radians (as on the wire); every output angle in degrees.

Definitions
-----------
Timeline
    Separation start / end and end of data: the scenario parameters
    ``flight.separation_start``, ``flight.separation_end``, ``flight.end`` from the
    bag's manifest; else the ``/flight/phase`` announcements; else the first / last
    sample (start, end) and T+450 s (separation end, the paper's value).
Tip-off, values, maxima
    :func:`oedipus_ros.analysis.metrics.coning_metrics` on each series: the tip-off
    is the coning half-angle of the first (finite) sample, i.e. at separation; the
    three measures at T+450 and T+800 by linear interpolation (NaN outside the
    data); maxima with their flight time. "true" = ``<ns>/coning/true``;
    "magnetometer" = magnetometer only: deviation per sample from
    ``<ns>/coning/measured`` x, coning half-angle and momentum offset from the window
    fits ``<ns>/coning/window`` (stamped at the window centre, interpolated onto the
    magnetometer samples; NaN outside the first..last window centre), or
    ``coning/measured`` y/z when no window topic was recorded.
Growth time constant (:func:`fit_growth`)
    Least-squares straight line through ln theta(t) over a span: theta =
    theta_0 exp((t - t_0) / tau). A log-linear fit weights relative errors equally
    and is exact for an exact exponential. Samples that are not finite or <= 0 are
    dropped. Reported: rate 1/tau (1/s; negative = decaying), tau (s; None if the
    rate is 0), fitted theta at the span ends, growth factor, r^2 of the log fit.
    Default span: the whole run; also fitted separately over the separation
    phase (tether torque) and after it (energy sink only).
Deviation period (:func:`dominant_period`)
    Over the separation phase by default: deviation resampled on a uniform grid,
    linear trend removed, Hann-windowed periodogram (``scipy.signal.periodogram``,
    zero-padded x16); the highest peak among periods in [``min_period_s``, span
    length] (default 30 s: the payload's own nutation -- coning of the spin axis
    about H, 8.8 s aft, 14 s forward -- is also in the deviation, and with
    comparable power; the "strongest" period over the whole spectrum is reported
    too), refined by parabolic interpolation of log power, then by a least-squares
    sinusoid (+ offset + trend) whose frequency is optimised within one
    resolution bin of the peak. Cross-check: the mean spacing of zero crossings of
    the detrended deviation after a zero-phase 4th-order Butterworth low-pass at
    1 / ``min_period_s`` (period = 2 x mean spacing of all crossings; needs >= 3).
Momentum precession (:func:`momentum_precession`)
    H unit vector h in a frame whose third axis is the field (``field.direction``,
    default inertial Z; first axis the inertial X projected normal to it). Angle
    swept = change of the unwrapped azimuth of h about the field over the
    separation phase; azimuth rate = least-squares slope of the azimuth over that
    phase and after it; path rate = great-circle length of h's path / duration
    (robust when h is close to the field, where the azimuth is ill-defined).
    "Stops after separation" = path rate after <= ``stop_ratio`` (5 %) of the
    path rate during separation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import optimize, signal

from .bagdata import ConingSeries, MomentumSeries, RunData
from .metrics import REPORT_TIMES, ConingMetrics, coning_metrics, value_at

DEFAULT_SEPARATION_END = 450.0
DEFAULT_MIN_PERIOD_S = 30.0
DEFAULT_STOP_RATIO = 0.05


def _f(x: Any) -> float | None:
    """float, or None for NaN / None (JSON has no NaN)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _clean(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.generic):
        return _clean(obj.item())
    return obj


# =========================================================================== timeline


@dataclass(frozen=True)
class Timeline:
    """Flight times (s after launch) of separation start / end and the end of the data."""

    separation_start_s: float
    separation_end_s: float
    end_s: float
    sources: dict[str, str] = field(default_factory=dict)  # each: manifest | phase | data | default

    def to_dict(self) -> dict:
        return asdict(self)


def timeline(run: RunData) -> Timeline:
    phases = {p: t for p, t in run.phases if math.isfinite(t)}
    spans = [a.t for a in run.topics.values() if a.t_source == "header" and len(a)]
    first = min((float(s[0]) for s in spans), default=math.nan)
    last = max((float(s[-1]) for s in spans), default=math.nan)
    out: dict[str, float] = {}
    src: dict[str, str] = {}
    for key, param, phase, fallback in (
        ("separation_start_s", "flight.separation_start", "separation", (first, "data")),
        ("separation_end_s", "flight.separation_end", "separation_complete", (DEFAULT_SEPARATION_END, "default")),
        ("end_s", "flight.end", None, (last, "data")),
    ):
        v = run.parameter(param)
        try:
            v = float(v) if v is not None else None
        except (TypeError, ValueError):
            v = None
        if v is not None and math.isfinite(v):
            out[key], src[key] = v, "manifest"
        elif phase and phase in phases:
            out[key], src[key] = phases[phase], "phase"
        else:
            out[key], src[key] = fallback
    return Timeline(out["separation_start_s"], out["separation_end_s"], out["end_s"], src)


# =========================================================================== growth


@dataclass(frozen=True)
class GrowthFit:
    """theta(t) = theta_start exp((t - t_start) / tau), fitted in log space over [t_start, t_end]."""

    t_start_s: float
    t_end_s: float
    n_samples: int
    rate_per_s: float
    time_constant_s: float | None
    theta_start_deg: float
    theta_end_deg: float
    growth_factor: float
    r_squared: float | None

    def to_dict(self) -> dict:
        return _clean(asdict(self))


def fit_growth(t: ArrayLike, theta: ArrayLike, span: tuple[float, float] | None = None) -> GrowthFit | None:
    """Exponential fit of an angle series (rad) over ``span`` (flight times, s); None if < 3 usable samples."""
    t = np.asarray(t, dtype=float)
    theta = np.asarray(theta, dtype=float)
    m = np.isfinite(t) & np.isfinite(theta) & (theta > 0)
    if span is not None:
        m &= (t >= span[0] - 1e-9) & (t <= span[1] + 1e-9)
    if m.sum() < 3:
        return None
    tt, y = t[m], np.log(theta[m])
    t0, t1 = float(tt[0]), float(tt[-1])
    if not t1 > t0:
        return None
    x = tt - t0
    A = np.column_stack([np.ones_like(x), x])
    (c, rate), *_ = np.linalg.lstsq(A, y, rcond=None)
    resid = y - (c + rate * x)
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(resid**2)) / ss if ss > 0 else None
    return GrowthFit(
        t_start_s=t0, t_end_s=t1, n_samples=int(m.sum()), rate_per_s=float(rate),
        time_constant_s=(1.0 / float(rate)) if rate != 0 else None,
        theta_start_deg=float(np.degrees(np.exp(c))), theta_end_deg=float(np.degrees(np.exp(c + rate * (t1 - t0)))),
        growth_factor=float(np.exp(rate * (t1 - t0))), r_squared=r2,
    )


# =========================================================================== period


@dataclass(frozen=True)
class PeriodEstimate:
    """Dominant period of an oscillation over [t_start, t_end] (see the module docstring)."""

    t_start_s: float
    t_end_s: float
    n_samples: int
    period_s: float
    periodogram_period_s: float
    zero_crossing_period_s: float | None
    amplitude_deg: float
    n_cycles: float
    band_power_fraction: float
    strongest_period_s: float
    min_period_s: float | None
    max_period_s: float

    def to_dict(self) -> dict:
        return _clean(asdict(self))


def _parabolic(p: NDArray[np.float64], k: int) -> float:
    """Sub-bin offset of a peak at index k from the log power of its neighbours."""
    if k <= 0 or k >= len(p) - 1 or min(p[k - 1], p[k], p[k + 1]) <= 0:
        return 0.0
    a, b, c = np.log(p[k - 1]), np.log(p[k]), np.log(p[k + 1])
    den = a - 2 * b + c
    return float(0.5 * (a - c) / den) if den < 0 else 0.0


def _zero_crossing_period(t: NDArray[np.float64], y: NDArray[np.float64], fs: float, cutoff: float | None) -> float | None:
    if cutoff is not None and cutoff < 0.5 * fs:
        sos = signal.butter(4, cutoff, btype="low", fs=fs, output="sos")
        try:
            y = signal.sosfiltfilt(sos, y)
        except ValueError:  # too short for the filter's padding
            return None
        y = signal.detrend(y)
    s = np.sign(y)
    i = np.flatnonzero(s[:-1] * s[1:] < 0)
    if len(i) < 3:
        return None
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return float(2.0 * (tc[-1] - tc[0]) / (len(tc) - 1))


def dominant_period(t: ArrayLike, x: ArrayLike, span: tuple[float, float] | None = None, *,
                    min_period_s: float | None = DEFAULT_MIN_PERIOD_S, max_period_s: float | None = None,
                    oversample: int = 16) -> PeriodEstimate | None:
    """Dominant period of x(t) over ``span`` with periods in [min_period_s, max_period_s (default:
    the span length)]; None with fewer than 16 samples or no frequency in the band."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    m = np.isfinite(t) & np.isfinite(x)
    if span is not None:
        m &= (t >= span[0] - 1e-9) & (t <= span[1] + 1e-9)
    t, x = t[m], x[m]
    if len(t) < 16:
        return None
    dt = float(np.median(np.diff(t)))
    duration = float(t[-1] - t[0])
    if not (dt > 0 and duration > 0):
        return None
    n = int(round(duration / dt)) + 1
    tu = t[0] + dt * np.arange(n)
    y = signal.detrend(np.interp(tu, t, x))
    fs = 1.0 / dt
    nfft = max(256, 1 << int(math.ceil(math.log2(oversample * n))))
    f, p = signal.periodogram(y, fs=fs, window="hann", nfft=nfft, detrend=False)
    max_p = float(max_period_s) if max_period_s else duration
    pos = f > 0
    band = pos & (f >= 1.0 / max_p - 1e-15)
    if min_period_s:
        band &= f <= 1.0 / min_period_s
    if not band.any() or not np.any(p[band] > 0):
        return None
    idx = np.flatnonzero(band)
    k = int(idx[np.argmax(p[idx])])
    df = f[1] - f[0]
    f_pg = float(f[k] + _parabolic(p, k) * df)
    k_all = int(np.flatnonzero(pos)[np.argmax(p[pos])])
    f_all = float(f[k_all] + _parabolic(p, k_all) * df)

    tt = tu - tu[0]

    def resid(freq: float) -> tuple[float, NDArray[np.float64]]:
        w = 2 * np.pi * freq * tt
        A = np.column_stack([np.cos(w), np.sin(w), np.ones_like(tt), tt])
        coef, *_ = np.linalg.lstsq(A, y, rcond=None)
        return float(np.sum((y - A @ coef) ** 2)), coef

    lo = max(f_pg - 1.0 / duration, 0.25 * f_pg)
    hi = min(f_pg + 1.0 / duration, 0.5 * fs)
    f_fit = f_pg
    if hi > lo:
        res = optimize.minimize_scalar(lambda q: resid(q)[0], bounds=(lo, hi), method="bounded",
                                       options={"xatol": 1e-9 * f_pg})
        if res.success and res.fun <= resid(f_pg)[0]:
            f_fit = float(res.x)
    coef = resid(f_fit)[1]
    total = float(np.sum(p[pos]))
    return PeriodEstimate(
        t_start_s=float(t[0]), t_end_s=float(t[-1]), n_samples=int(len(t)),
        period_s=1.0 / f_fit, periodogram_period_s=1.0 / f_pg,
        zero_crossing_period_s=_zero_crossing_period(tu, y, fs, 1.0 / min_period_s if min_period_s else None),
        amplitude_deg=float(np.degrees(np.hypot(coef[0], coef[1]))), n_cycles=duration * f_fit,
        band_power_fraction=float(np.sum(p[band]) / total) if total > 0 else math.nan,
        strongest_period_s=1.0 / f_all, min_period_s=min_period_s, max_period_s=max_p,
    )


# =========================================================================== precession


def _basis(field_direction: ArrayLike) -> NDArray[np.float64]:
    b = np.asarray(field_direction, dtype=float).reshape(3)
    b = b / np.linalg.norm(b)
    e1 = np.array([1.0, 0.0, 0.0]) - b[0] * b
    if np.linalg.norm(e1) < 1e-6:
        e1 = np.array([0.0, 1.0, 0.0]) - b[1] * b
    e1 /= np.linalg.norm(e1)
    return np.vstack([e1, np.cross(b, e1), b])


def momentum_path(ms: MomentumSeries, field_direction: ArrayLike = (0.0, 0.0, 1.0)
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(t, offset from the field rad, unwrapped azimuth about the field rad, h in the field frame (N, 3))."""
    h = ms.unit
    ok = np.all(np.isfinite(h), axis=1)
    t, h = ms.t[ok], h[ok] @ _basis(field_direction).T
    offset = np.arccos(np.clip(h[:, 2], -1.0, 1.0))
    az = np.unwrap(np.arctan2(h[:, 1], h[:, 0])) if len(h) else np.zeros(0)
    return t, offset, az, h


@dataclass(frozen=True)
class Precession:
    """Motion of the angular momentum direction about the field, during and after separation."""

    field_direction: list[float]
    separation_start_s: float
    separation_end_s: float
    swept_deg: float | None
    azimuth_rate_during_deg_s: float | None
    azimuth_rate_after_deg_s: float | None
    path_rate_during_deg_s: float | None
    path_rate_after_deg_s: float | None
    offset_at_start_deg: float | None
    offset_at_separation_end_deg: float | None
    offset_at_end_deg: float | None
    stops_after_separation: bool | None
    stop_ratio: float

    def to_dict(self) -> dict:
        return _clean(asdict(self))


def _phase_motion(t: NDArray, az: NDArray, h: NDArray, lo: float, hi: float) -> tuple[float, float, float] | None:
    m = (t >= lo - 1e-9) & (t <= hi + 1e-9)
    if m.sum() < 2 or not t[m][-1] > t[m][0]:
        return None
    tt, a, hh = t[m], az[m], h[m]
    swept = float(a[-1] - a[0])
    rate = float(np.polyfit(tt - tt[0], a, 1)[0])
    step = np.arctan2(np.linalg.norm(np.cross(hh[:-1], hh[1:]), axis=1), np.sum(hh[:-1] * hh[1:], axis=1))
    return swept, rate, float(step.sum() / (tt[-1] - tt[0]))


def momentum_precession(ms: MomentumSeries, separation_start_s: float, separation_end_s: float, *,
                        field_direction: ArrayLike = (0.0, 0.0, 1.0), end_s: float | None = None,
                        stop_ratio: float = DEFAULT_STOP_RATIO) -> Precession | None:
    t, offset, az, h = momentum_path(ms, field_direction)
    if len(t) < 2:
        return None
    end = float(end_s) if end_s is not None else float(t[-1])
    during = _phase_motion(t, az, h, separation_start_s, separation_end_s)
    after = _phase_motion(t, az, h, separation_end_s, end)
    stops = None
    if during is not None and after is not None and during[2] > 0:
        stops = bool(after[2] <= stop_ratio * during[2])
    deg = math.degrees
    return Precession(
        field_direction=[float(v) for v in np.asarray(field_direction, dtype=float)],
        separation_start_s=float(separation_start_s), separation_end_s=float(separation_end_s),
        swept_deg=deg(during[0]) if during else None,
        azimuth_rate_during_deg_s=deg(during[1]) if during else None,
        azimuth_rate_after_deg_s=deg(after[1]) if after else None,
        path_rate_during_deg_s=deg(during[2]) if during else None,
        path_rate_after_deg_s=deg(after[2]) if after else None,
        offset_at_start_deg=_f(np.degrees(value_at(t, offset, separation_start_s))),
        offset_at_separation_end_deg=_f(np.degrees(value_at(t, offset, separation_end_s))),
        offset_at_end_deg=_f(np.degrees(offset[-1])),
        stops_after_separation=stops, stop_ratio=float(stop_ratio),
    )


# =========================================================================== per series and run


@dataclass(frozen=True)
class SeriesSummary:
    """One set of coning measures (true, or magnetometer only) of a run."""

    source: str  # "true" | "magnetometer"
    topic: str
    n_samples: int
    t_start_s: float | None
    t_end_s: float | None
    metrics: ConingMetrics
    tipoff_flight_time_s: float | None
    growth: GrowthFit | None
    growth_phases: dict[str, GrowthFit | None]
    deviation_period: PeriodEstimate | None

    def to_dict(self) -> dict:
        return _clean({
            "source": self.source, "topic": self.topic, "n_samples": self.n_samples,
            "t_start_s": self.t_start_s, "t_end_s": self.t_end_s,
            **self.metrics.to_dict(), "tipoff_flight_time_s": self.tipoff_flight_time_s,
            "growth": self.growth.to_dict() if self.growth else None,
            "growth_phases": {k: v.to_dict() if v else None for k, v in self.growth_phases.items()},
            "deviation_period": self.deviation_period.to_dict() if self.deviation_period else None,
        })


@dataclass(frozen=True)
class RunSummary:
    file: str
    label: str
    scenario: str | None
    namespace: str | None
    timeline: Timeline
    true: SeriesSummary | None
    magnetometer: SeriesSummary | None
    precession: Precession | None
    warnings: list[str]
    topics: dict[str, dict[str, Any]]

    def to_dict(self) -> dict:
        return _clean({
            "file": self.file, "label": self.label, "scenario": self.scenario, "namespace": self.namespace,
            "timeline": self.timeline.to_dict(),
            "true": self.true.to_dict() if self.true else None,
            "magnetometer": self.magnetometer.to_dict() if self.magnetometer else None,
            "precession": self.precession.to_dict() if self.precession else None,
            "warnings": list(self.warnings), "topics": self.topics,
        })


def _series_summary(source: str, topic: str, cs: ConingSeries, tl: Timeline, *,
                    growth_t: NDArray | None = None, growth_theta: NDArray | None = None,
                    growth_span: tuple[float, float] | None, period_span: tuple[float, float] | None,
                    min_period_s: float | None, report_times: Sequence[float]) -> SeriesSummary:
    t = cs.t
    metrics = coning_metrics(t, cs.deviation, cs.coning, cs.momentum_offset, report_times=tuple(report_times))
    finite = np.flatnonzero(np.isfinite(cs.coning))
    gt = t if growth_t is None else growth_t
    gth = cs.coning if growth_theta is None else growth_theta
    span = growth_span or (tl.separation_start_s, tl.end_s)
    return SeriesSummary(
        source=source, topic=topic, n_samples=int(len(t)),
        t_start_s=_f(t[0]) if len(t) else None, t_end_s=_f(t[-1]) if len(t) else None,
        metrics=metrics, tipoff_flight_time_s=_f(t[finite[0]]) if finite.size else None,
        growth=fit_growth(gt, gth, span),
        growth_phases={
            "separation": fit_growth(gt, gth, (tl.separation_start_s, tl.separation_end_s)),
            "after_separation": fit_growth(gt, gth, (tl.separation_end_s, tl.end_s)),
        },
        deviation_period=dominant_period(t, cs.deviation, period_span or (tl.separation_start_s, tl.separation_end_s),
                                         min_period_s=min_period_s),
    )


def run_field_direction(run: RunData) -> list[float]:
    """The run's field direction (inertial unit vector, the manifest's ``field.direction``); inertial Z if
    the manifest has none usable."""
    v = run.parameter("field.direction")
    try:
        d = np.asarray(v, dtype=float).reshape(3)
        if np.all(np.isfinite(d)) and np.linalg.norm(d) > 0:
            return [float(x) for x in d / np.linalg.norm(d)]
    except (TypeError, ValueError):
        pass
    return [0.0, 0.0, 1.0]


def summarize(run: RunData, *, growth_span: tuple[float, float] | None = None,
              period_span: tuple[float, float] | None = None, min_period_s: float | None = DEFAULT_MIN_PERIOD_S,
              field_direction: ArrayLike | None = None, stop_ratio: float = DEFAULT_STOP_RATIO,
              report_times: Sequence[float] = REPORT_TIMES) -> RunSummary:
    """Summary of a loaded run; series whose topics were not recorded (or not loaded) are None."""
    tl = timeline(run)
    kw = dict(growth_span=growth_span, period_span=period_span, min_period_s=min_period_s, report_times=report_times)
    true = None
    if (ct := run.coning_true) is not None and len(ct.t):
        true = _series_summary("true", run.resolve("coning_true"), ct, tl, **kw)
    mag = None
    cm, cw = run.coning_measured, run.coning_window
    if cm is not None and len(cm.t):
        coning, offset = cm.coning, cm.momentum_offset
        gt = gth = None
        if cw is not None and len(cw.t):
            inside = (cm.t >= cw.t[0] - 1e-9) & (cm.t <= cw.t[-1] + 1e-9)
            coning = np.where(inside, np.interp(cm.t, cw.t, cw.coning), np.nan)
            offset = np.where(inside, np.interp(cm.t, cw.t, cw.momentum_offset), np.nan)
            gt, gth = cw.t, cw.coning
        mag = _series_summary("magnetometer", run.resolve("coning_measured"),
                              ConingSeries(cm.t, cm.deviation, coning, offset), tl, growth_t=gt, growth_theta=gth, **kw)
    prec = None
    if (ms := run.angular_momentum) is not None and len(ms.t) >= 2:
        fd = list(field_direction) if field_direction is not None else run_field_direction(run)
        prec = momentum_precession(ms, tl.separation_start_s, tl.separation_end_s, field_direction=fd,
                                   end_s=tl.end_s, stop_ratio=stop_ratio)
    topics = {n: {"type": ty, "messages": c, "loaded": n in run.topics} for n, (ty, c) in sorted(run.available.items())}
    return RunSummary(str(run.path), run.label, run.scenario, run.namespace, tl, true, mag, prec,
                      list(run.warnings), topics)
