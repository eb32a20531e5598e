"""The paper's flight facts F0..F7 measured on a coupled run, and the case's score.

Each estimator measures what the paper measured (Tyc & Han; docs/reconstruction/RESEARCH.md, section 1):

- **F0** thrust phase: shut-off time minus the start of separation (s).
- **F1** braking tension "just below 1 N" after the initial spike, "nearly 2 N" at the end, "determined"
  from the spool's shaft encoder: the line's pull on the spool T_s (the tension the spool equation
  J sigma_dot = r T_s - tau_b gives from the spool's deceleration), averaged over
  :data:`TENSION_WINDOW_S` s from 1 s after the shut-off (F1a) and up to 1 s before the first spool
  stop (F1b); the average removes the modulation an off-axis end puts on it at the spin frequency.
- **F2** (reported, not scored: the calibration's targets) the first spool stop's flight time and
  deployed length, and the mass-centre distance there ("958 m" is a "separation distance").
- **F3** (reported, not scored: the paper's own model, not data) the recoil (first slack after the stop,
  largest closing speed of the attachments), the mean pull and the slack fraction from 50 s after the
  stop, and the length paid out after the stop (the paper: the configuration "is maintained").
- **F4** the line between the payloads (the aft camera saw the forward beacon): the angle of the
  mass-centre line aft -> forward from the field, time-averaged from the stop to the end (the reading
  "following payload separation" = after its completion; the mean over the separation is reported).
- **F5** the forward payload's deviation (spin axis from the field, the magnetometer's measure), low-passed
  (4th-order Butterworth, forward-backward, cut-off :data:`SLOW_CUTOFF_HZ`) to remove the ~15-19 s nutation:
  F5a the period of its slow (~100 s) cycle up to T+450 s (the Lomb-Scargle peak over 40..400 s; the periods
  between its first and last maxima are reported as the change of the period over the separation),
  F5b its mean over T+S+20..T+450, F5c its largest distance from 7 deg over T+450..T+800 ("approximately
  7 deg which varied only slightly (i.e., several degrees)": within 4 deg).
- **F6** the aft deviation's envelope "towards the end of the flight": its largest value over
  T+750..T+800 (the deviation oscillates between |theta - beta| and theta + beta over a nutation cycle,
  ~9 s for the aft payload; Fig. 3 plots the deviation; the half-angle at T+800 is reported).
- **F7** the aft angular momentum "nearly fixed" after the separation: the largest angle between its
  direction at T+460 and at any time up to T+800 (the sweep before T+450 is reported, not scored).

Tolerances (docs/reconstruction/RESEARCH.md, section 1.2): the bands of F0, F1, F5, F6 and F7's 2 deg are
interpretations of the paper's words ("approximately", "just below", "nearly", "several", "towards
the end", "nearly fixed"); F4's 5..10 deg is the paper's own (7-8 +- 2 deg). Each scored fact is a
band [lo, hi] (or a bound); its residual is the distance from the band's centre in half-widths, so
|residual| <= 1 is a pass; the case's score is the largest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.signal import butter, find_peaks, lombscargle, sosfiltfilt

TENSION_WINDOW_S = 10.0
SLOW_CUTOFF_HZ = 1.0 / 40.0
#: The forward deviation's reference level for F5c (deg) and its allowance ("several degrees").
FORWARD_LEVEL_DEG, FORWARD_SEVERAL_DEG = 7.0, 4.0


@dataclass(frozen=True)
class Fact:
    """A scored sub-fact: its column, the band [lo, hi] (hi only: a bound 0..hi), the group (F0..F7), what the
    paper says, and whose tolerance it is (``paper`` or ``interpretation``)."""

    column: str
    lo: float
    hi: float
    group: str
    text: str
    whose: str

    @property
    def centre(self) -> float:
        return 0.5 * (self.lo + self.hi)

    @property
    def half_width(self) -> float:
        return 0.5 * (self.hi - self.lo)

    def residual(self, value: float) -> float:
        """(value - centre) / half-width: |r| <= 1 passes; NaN when the value could not be measured."""
        return (value - self.centre) / self.half_width if math.isfinite(value) else math.nan


FACTS = (
    Fact("F0_thrust_s", 12.0, 18.0, "F0", "thrusters fired for approximately 15 s", "interpretation"),
    Fact("F1a_tension_after_spike_N", 0.8, 1.0, "F1", "tension just below 1 N after the initial spike",
         "interpretation"),
    Fact("F1b_tension_before_end_N", 1.7, 2.0, "F1", "tension nearly 2 N before the end of separation",
         "interpretation"),
    Fact("F4_line_angle_deg", 5.0, 10.0, "F4", "line 7-8 deg (+- 2 deg) from the field", "paper"),
    Fact("F5a_forward_period_s", 85.0, 105.0, "F5", "forward deviation cycling with a period of nearly 100 s",
         "interpretation"),
    Fact("F5b_forward_mean_deg", 5.0, 9.0, "F5", "forward mean deviation ~7 deg during the separation",
         "interpretation"),
    Fact("F5c_forward_late_excursion_deg", -FORWARD_SEVERAL_DEG, FORWARD_SEVERAL_DEG, "F5",
         "forward ~7 deg, varying only by several degrees to the end", "interpretation"),
    Fact("F6_aft_envelope_T800_deg", 30.0, 45.0, "F6", "aft coning approached 40 deg towards the end of the flight",
         "interpretation"),
    Fact("F7_aft_H_motion_deg", -2.0, 2.0, "F7", "aft momentum nearly fixed after T+450 s (<= 2 deg over T+460..800)",
         "interpretation"),
)
SCORED = tuple(f.column for f in FACTS)
#: Every column :func:`measure` returns, in order.
MEASURED = ("F0_thrust_s", "F1a_tension_after_spike_N", "F1b_tension_before_end_N", "F1_tension_max_braking_N",
            "F2_stop_T_s", "F2_stop_length_m", "F2_stop_mass_centre_distance_m", "F3_first_slack_T_s",
            "F3_recoil_speed_m_s", "F3_tension_mean_after_N", "F3_slack_fraction_after", "F3_length_paid_after_stop_m",
            "F4_line_angle_deg", "F4_line_angle_during_deg", "F5a_forward_period_s", "F5a_period_first_s",
            "F5a_period_last_s", "F5b_forward_mean_deg", "F5c_forward_late_excursion_deg", "F6_aft_envelope_T800_deg",
            "F6_aft_coning_T800_deg", "F7_aft_H_motion_deg", "F7_aft_H_sweep_before_deg")
FACT_GROUPS = ("F0", "F1", "F4", "F5", "F6", "F7")


@dataclass(frozen=True, eq=False)
class FactInputs:
    """What the estimators read, on one time grid T (s of flight time, uniform): both payloads' deviation
    (rad), the aft coning half-angle (rad), their inertial angular momenta (n, 3), the mass centres (n, 3
    each, m), the deployed length (m), the line's pull on the spool (N), the attachment distance (m), the
    field (unit), the start of separation (s), the thrust shut-off and first spool stop (flight times s or None)."""

    T: NDArray[np.float64]
    aft_deviation: NDArray[np.float64]
    aft_coning: NDArray[np.float64]
    forward_deviation: NDArray[np.float64]
    aft_H: NDArray[np.float64]
    r_aft: NDArray[np.float64]
    r_forward: NDArray[np.float64]
    length: NDArray[np.float64]
    spool_pull: NDArray[np.float64]
    distance: NDArray[np.float64]
    field: NDArray[np.float64]
    start: float
    thrust_off: float | None
    stop: float | None


def _mean(T: NDArray[np.float64], x: NDArray[np.float64], a: float, b: float) -> float:
    k = (T >= a) & (T <= b)
    if k.sum() < 2:
        return math.nan
    return float(np.trapezoid(x[k], T[k]) / (T[k][-1] - T[k][0]))


def _max(T: NDArray[np.float64], x: NDArray[np.float64], a: float, b: float) -> float:
    k = (T >= a) & (T <= b)
    return float(x[k].max()) if k.any() else math.nan


def _angle_deg(u: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    u = u / np.linalg.norm(u, axis=-1, keepdims=True)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(u * v, -1), -1.0, 1.0)))


def low_passed(T: NDArray[np.float64], x: NDArray[np.float64], cutoff_hz: float = SLOW_CUTOFF_HZ) -> NDArray[np.float64]:
    """x with its content above ``cutoff_hz`` removed (4th-order Butterworth, forward and backward; T uniform)."""
    dt = float(np.median(np.diff(T)))
    sos = butter(4, cutoff_hz, fs=1.0 / dt, output="sos")
    return sosfiltfilt(sos, x)


def slow_period(T: NDArray[np.float64], x: NDArray[np.float64], *, lo_s: float = 40.0, hi_s: float = 400.0) -> float:
    """The period (s) of the largest Lomb-Scargle peak of x (mean removed) between ``lo_s`` and ``hi_s``."""
    if T.size < 16 or T[-1] - T[0] < lo_s:
        return math.nan
    periods = np.geomspace(lo_s, hi_s, 600)
    power = lombscargle(T, x - x.mean(), 2.0 * np.pi / periods, precenter=False)
    return float(periods[int(np.argmax(power))])


def measure(f: FactInputs) -> dict[str, Any]:
    """Every fact's value (the scored columns of :data:`FACTS` and the reported ones), by column name."""
    T, out = f.T, {}
    end = float(T[-1])
    off, stop = f.thrust_off, f.stop
    out["F0_thrust_s"] = off - f.start if off is not None else math.nan
    out["F1a_tension_after_spike_N"] = _mean(T, f.spool_pull, off + 1.0, off + 1.0 + TENSION_WINDOW_S) \
        if off is not None else math.nan
    out["F1b_tension_before_end_N"] = _mean(T, f.spool_pull, stop - 1.0 - TENSION_WINDOW_S, stop - 1.0) \
        if stop is not None else math.nan
    out["F1_tension_max_braking_N"] = _max(T, f.spool_pull, off + 1.0, stop - 1.0) \
        if off is not None and stop is not None else math.nan
    out["F2_stop_T_s"] = stop if stop is not None else math.nan
    out["F2_stop_length_m"] = float(np.interp(stop, T, f.length)) if stop is not None else math.nan
    d_cm = np.linalg.norm(f.r_forward - f.r_aft, axis=1)
    out["F2_stop_mass_centre_distance_m"] = float(np.interp(stop, T, d_cm)) if stop is not None else math.nan
    if stop is not None:
        after = T > stop
        slack = after & (f.spool_pull <= 0.0)
        out["F3_first_slack_T_s"] = float(T[slack][0]) if slack.any() else math.nan
        out["F3_recoil_speed_m_s"] = float(-np.min(np.gradient(f.distance[after], T[after]))) if after.sum() > 2 \
            else math.nan
        late = T >= stop + 50.0
        out["F3_tension_mean_after_N"] = _mean(T, f.spool_pull, stop + 50.0, end)
        out["F3_slack_fraction_after"] = float(np.mean(f.spool_pull[late] <= 0.0)) if late.any() else math.nan
        out["F3_length_paid_after_stop_m"] = float(f.length[-1] - np.interp(stop, T, f.length))
    else:
        for k in ("F3_first_slack_T_s", "F3_recoil_speed_m_s", "F3_tension_mean_after_N", "F3_slack_fraction_after",
                  "F3_length_paid_after_stop_m"):
            out[k] = math.nan
    line = _angle_deg(f.r_forward - f.r_aft, f.field[None, :])
    out["F4_line_angle_deg"] = _mean(T, line, stop, end) if stop is not None else math.nan
    out["F4_line_angle_during_deg"] = _mean(T, line, f.start + 20.0, stop if stop is not None else end)
    fwd = np.degrees(low_passed(T, f.forward_deviation))
    k = (T >= f.start + 20.0) & (T <= 450.0)
    out["F5a_forward_period_s"] = slow_period(T[k], fwd[k])
    peaks, _ = find_peaks(fwd[k], prominence=0.2)
    tp = T[k][peaks]
    out["F5a_period_first_s"] = float(tp[1] - tp[0]) if tp.size >= 2 else math.nan
    out["F5a_period_last_s"] = float(tp[-1] - tp[-2]) if tp.size >= 3 else math.nan
    out["F5b_forward_mean_deg"] = _mean(T, fwd, f.start + 20.0, 450.0)
    late = (T >= 450.0) & (T <= 800.0)
    exc = fwd[late] - FORWARD_LEVEL_DEG
    out["F5c_forward_late_excursion_deg"] = float(exc[int(np.argmax(np.abs(exc)))]) if late.any() else math.nan
    dev = np.degrees(f.aft_deviation)
    out["F6_aft_envelope_T800_deg"] = _max(T, dev, 750.0, 800.0)
    out["F6_aft_coning_T800_deg"] = float(np.degrees(np.interp(800.0, T, f.aft_coning))) if end >= 800.0 else math.nan
    if end >= 460.0:
        h460 = np.array([np.interp(460.0, T, f.aft_H[:, i]) for i in range(3)])
        k = (T >= 460.0) & (T <= 800.0)
        out["F7_aft_H_motion_deg"] = float(_angle_deg(f.aft_H[k], h460[None, :]).max())
    else:
        out["F7_aft_H_motion_deg"] = math.nan
    k = (T >= f.start) & (T <= 450.0)
    out["F7_aft_H_sweep_before_deg"] = float(_angle_deg(f.aft_H[k], f.aft_H[k][0][None, :]).max()) if k.any() else math.nan
    return out


def score(values: dict[str, Any]) -> dict[str, Any]:
    """Each scored fact's residual (``r_<column>``), each group's pass (``pass_F0`` .. ``pass_F7``: every
    sub-fact |r| <= 1), the case's ``score`` (the largest |r|, inf if a fact could not be measured) and
    ``pass_all``."""
    out: dict[str, Any] = {}
    worst = 0.0
    for fact in FACTS:
        r = fact.residual(float(values.get(fact.column, math.nan)))
        out[f"r_{fact.column}"] = r
        worst = max(worst, abs(r)) if math.isfinite(r) else math.inf
    for g in FACT_GROUPS:
        rs = [out[f"r_{f.column}"] for f in FACTS if f.group == g]
        out[f"pass_{g}"] = bool(all(math.isfinite(r) and abs(r) <= 1.0 for r in rs))
    out["score"] = worst
    out["pass_all"] = bool(all(out[f"pass_{g}"] for g in FACT_GROUPS))
    return out
