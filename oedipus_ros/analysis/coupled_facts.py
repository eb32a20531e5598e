"""The coupled flight's facts from a bag recorded through the coupled graph, and their comparison
with the paper's flight facts and the prescribed model (no rclpy, no plotting).

Reads ``/tether/spool`` (deployed length, its rate, tension), ``/tether/line`` (tension,
attachment distance, spool rate), ``/tether/direction``, ``/aft/tether/force_profile`` (the force
on the aft payload at each step start) and both payloads' ``coning/true`` and
``angular_momentum``. Event times come from the samples (20 Hz): the thrust shut-off is the
spool-rate maximum, the end of separation the first sample after it with the spool stopped
(spool rate exactly 0: the brake holding). The definitions are the core-run summary's
(:mod:`oedipus_ros.analysis.coupled_summary`, which uses the helpers below) so the two can be compared.
Flight time T in s, angles in degrees, forces in N, lengths in m.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

# ---------------------------------------------------------------------------- helpers (also the core run's summary)


def time_mean(t: NDArray[np.float64], x: NDArray[np.float64], mask: NDArray[np.bool_]) -> float | None:
    """Time average of x over the samples ``mask`` (trapezoidal), None with fewer than 2 samples."""
    if mask.sum() < 2:
        return None
    return float(np.trapezoid(x[mask], t[mask]) / (t[mask][-1] - t[mask][0]))


def direction_steps_deg(H: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angle (deg) between the directions of consecutive vectors of ``H`` (N, 3): N - 1 steps."""
    h = H / np.linalg.norm(H, axis=1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(h[1:] * h[:-1], 1), -1.0, 1.0)))


def fft_period(t: NDArray[np.float64], x: NDArray[np.float64]) -> float:
    """Period (s) of the largest non-zero-frequency peak of x's spectrum (mean removed; uniform samples
    at the median spacing of ``t``)."""
    x = x - x.mean()
    f = np.fft.rfftfreq(x.size, float(np.median(np.diff(t))))
    spec = np.abs(np.fft.rfft(x))
    return float(1.0 / f[1 + int(np.argmax(spec[1:]))])


def recoil_speed(t: NDArray[np.float64], distance: NDArray[np.float64], mask: NDArray[np.bool_]) -> float | None:
    """Largest approach speed of the two attachments (m/s: minus the least rate of their distance) over the
    samples ``mask``; None with fewer than 3."""
    return float(-np.min(np.gradient(distance[mask], t[mask]))) if mask.sum() > 2 else None


@dataclass(frozen=True)
class ForceAngles:
    """The tether force on a payload as the paper's Eq. 11 angles at the samples ``t`` (s): ``theta_deg``
    from the field, ``phi_deg`` its azimuth about the inertial Z axis (unwrapped)."""

    t: NDArray[np.float64]
    theta_deg: NDArray[np.float64]
    phi_deg: NDArray[np.float64]

    @property
    def theta_stats(self) -> dict[str, float]:
        return {"mean": float(self.theta_deg.mean()), "min": float(self.theta_deg.min()),
                "max": float(self.theta_deg.max())}

    @property
    def phi_rate_deg_s(self) -> float:
        """Least-squares slope of the azimuth, deg/s."""
        return float(np.polyfit(self.t, self.phi_deg, 1)[0])

    @property
    def phi_span_deg(self) -> float:
        return float(self.phi_deg.max() - self.phi_deg.min())


def force_angles(t: NDArray[np.float64], F: NDArray[np.float64], field: NDArray[np.float64], t_from: float,
                 t_to: float, *, min_force_N: float = 0.05) -> ForceAngles:
    """:class:`ForceAngles` of the forces ``F`` (N, 3; inertial, N) at ``t`` strictly inside (t_from, t_to)
    and above ``min_force_N`` (the azimuth of a slack line's zero force is undefined); ``field``: unit vector."""
    n = np.linalg.norm(F, axis=1)
    k = (t > t_from) & (t < t_to) & (n > min_force_N)
    th = np.degrees(np.arccos(np.clip(F[k] @ field / n[k], -1.0, 1.0)))
    ph = np.degrees(np.unwrap(np.arctan2(F[k, 1], F[k, 0])))
    return ForceAngles(t[k], th, ph)


# ---------------------------------------------------------------------------- facts of a recorded coupled run


@dataclass(frozen=True)
class PayloadFacts:
    """One payload of a coupled run (deg, deg/s, s): mean path rate of its H direction up to the end of
    separation and after it (None with too few samples after), deviation and coning at T+800 s, mean
    deviation over separation (from 20 s after its start) and after it, the dominant periods of its
    momentum offset and deviation over separation."""

    precession_during_deg_s: float
    precession_after_deg_s: float | None
    coning_T800_deg: float
    deviation_T800_deg: float
    mean_deviation_separation_deg: float | None
    mean_deviation_after_deg: float | None
    momentum_offset_period_s: float
    deviation_period_s: float


@dataclass(frozen=True)
class CoupledFacts:
    """Facts of a coupled run from its bag (T in s of flight time, N, m, deg). Braking: from 1 s after
    the thrust shut-off to the end of separation; "after": after the end of separation; ``tension_at_T``:
    'T+130' .. 'T+440' -> N. The series drawn with them: ``t``, ``tension``, ``length`` (spool samples),
    ``force`` (the aft force's angles)."""

    thrust_off_T_s: float
    separation_end_T_s: float
    deployed_length_at_end_m: float
    deployed_length_final_m: float
    tension_just_after_thrust_off_N: float
    tension_mean_braking_N: float | None
    tension_min_braking_N: float
    tension_max_braking_N: float
    tension_1s_before_end_N: float
    tension_at_T: dict[str, float]
    tension_max_N: float
    recoil_speed_max_m_s: float | None
    first_slack_after_end_T_s: float | None
    tension_mean_after_end_plus_50s_N: float | None
    slack_fraction_after_end_plus_50s: float | None
    line_angle_mean_after_end_deg: float | None
    line_angle_min_max_after_end_deg: tuple[float, float] | None
    aft: PayloadFacts
    forward: PayloadFacts
    aft_force: ForceAngles
    t: NDArray[np.float64]
    tension: NDArray[np.float64]
    length: NDArray[np.float64]
    line_angle: NDArray[np.float64]


def _path_rate(t: np.ndarray, H: np.ndarray, m: np.ndarray) -> float:
    """Mean path rate of the direction of H over the samples ``m``, deg/s."""
    return float(direction_steps_deg(H[m]).sum() / (t[m][-1] - t[m][0]))


def _payload_facts(run: Any, ns: str, t_stop: float) -> PayloadFacts:  # noqa: ANN401
    H = run[f"/{ns}/angular_momentum"]
    Hv = np.stack([H["x"], H["y"], H["z"]], 1)
    ct = run[f"/{ns}/coning/true"]
    sep = (ct.t >= ct.t[0] + 20.0) & (ct.t <= t_stop)
    return PayloadFacts(
        precession_during_deg_s=_path_rate(H.t, Hv, H.t <= t_stop),
        precession_after_deg_s=_path_rate(H.t, Hv, H.t >= t_stop) if (H.t > t_stop).sum() > 2 else None,
        coning_T800_deg=float(np.degrees(np.interp(800.0, ct.t, ct["y"]))),
        deviation_T800_deg=float(np.degrees(np.interp(800.0, ct.t, ct["x"]))),
        mean_deviation_separation_deg=time_mean(ct.t, np.degrees(ct["x"]), sep),
        mean_deviation_after_deg=time_mean(ct.t, np.degrees(ct["x"]), ct.t >= t_stop),
        momentum_offset_period_s=fft_period(ct.t[sep], ct["z"][sep]),
        deviation_period_s=fft_period(ct.t[sep], np.degrees(ct["x"][sep])),
    )


def coupled_facts(run: Any, *, field: np.ndarray = np.array([0.0, 0.0, 1.0])) -> CoupledFacts:  # noqa: ANN401
    """Facts of a coupled run from its bag (:func:`oedipus_ros.analysis.load_run` result); ``field``: the
    field's inertial unit vector."""
    sp, ln, dr = run["/tether/spool"], run["/tether/line"], run["/tether/direction"]
    t = sp.t
    ell, T = sp["position"][:, 0], sp["effort"][:, 0]
    L, sigma = ln["y"], ln["z"]
    d = np.stack([dr["x"], dr["y"], dr["z"]], 1)
    ang = np.degrees(np.arccos(np.clip(d @ field, -1.0, 1.0)))
    i_off = int(np.argmax(sigma))
    t_off = float(t[i_off])
    stopped = np.nonzero((np.arange(t.size) > i_off) & (sigma == 0.0))[0]
    i_stop = int(stopped[0]) if stopped.size else t.size - 1
    t_stop = float(t[i_stop])
    brake = (t > t_off + 1.0) & (t < t_stop)
    after = t > t_stop
    slack = np.nonzero(after & (T == 0.0))[0]
    late = t > t_stop + 50.0
    pr = run["/aft/tether/force_profile"]
    F = np.stack([pr["points[0].positions"][:, i] for i in range(3)], 1)
    return CoupledFacts(
        thrust_off_T_s=t_off, separation_end_T_s=t_stop,
        deployed_length_at_end_m=float(ell[i_stop]), deployed_length_final_m=float(ell[-1]),
        tension_just_after_thrust_off_N=float(np.interp(t_off + 1.0, t, T)),
        tension_mean_braking_N=time_mean(t, T, brake),
        tension_min_braking_N=float(T[brake].min()),
        tension_max_braking_N=float(T[brake].max()),
        tension_1s_before_end_N=float(np.interp(t_stop - 1.0, t, T)),
        tension_at_T={f"T+{x:g}": float(np.interp(x, t, T)) for x in (130, 150, 200, 250, 300, 350, 400, 440)},
        tension_max_N=float(T.max()),
        recoil_speed_max_m_s=recoil_speed(t, L, after),
        first_slack_after_end_T_s=float(t[slack[0]]) if slack.size else None,
        tension_mean_after_end_plus_50s_N=time_mean(t, T, late),
        slack_fraction_after_end_plus_50s=float(np.mean(T[late] == 0.0)) if late.any() else None,
        line_angle_mean_after_end_deg=time_mean(t, ang, after),
        line_angle_min_max_after_end_deg=(float(ang[after].min()), float(ang[after].max())) if after.any() else None,
        aft=_payload_facts(run, "aft", t_stop), forward=_payload_facts(run, "forward", t_stop),
        aft_force=force_angles(pr.t, F, field, t_off, t_stop),
        t=t, tension=T, length=ell, line_angle=ang,
    )


# ---------------------------------------------------------------------------- against the paper and the prescribed model


@dataclass(frozen=True)
class DeploymentArithmetic:
    """Relative motion of reduced mass ``mu`` (kg) covering ``length`` (m) in ``duration`` (s) and ending at
    rest: with a constant tension, ``mean_tension_N`` = 2 mu length / duration^2, starting at
    ``initial_speed_m_s`` = 2 length / duration; with a tension rising linearly 1 -> 2 N (start speed
    1.5 N duration / mu), the length covered, ``length_if_1_to_2_N_m`` = (5/6) (1 N) duration^2 / mu."""

    mu: float
    length: float
    duration: float
    mean_tension_N: float
    initial_speed_m_s: float
    length_if_1_to_2_N_m: float


def deployment_arithmetic(mu: float, length: float, duration: float) -> DeploymentArithmetic:
    """:class:`DeploymentArithmetic` of reduced mass ``mu`` (kg), ``length`` (m), ``duration`` (s)."""
    return DeploymentArithmetic(mu, length, duration, 2.0 * mu * length / duration**2, 2.0 * length / duration,
                                (5.0 / 6.0) * 1.0 * duration**2 / mu)


@dataclass(frozen=True)
class PrescribedTether:
    """The prescribed model's tether (the aft_tether scenario): tension during separation (N), its angle
    from the field (deg) and azimuth rate (deg/s), the attachment distance a_t (m), the tension after
    separation (N) and the end of separation (flight time, s)."""

    tension_N: float
    theta_deg: float
    phi_rate_deg_s: float
    attachment_m: float
    residual_tension_N: float
    separation_end_T_s: float


#: The paper's flight facts the coupled run is compared with (its text): the deployed length (m) and the
#: spool stop (T, s); the tension after separation (N); the line's angle from the field after separation
#: (7-8 deg, +- 2 deg: the band accepted, deg); the forward payload's cycle (s) and mean deviation (deg).
FLIGHT_DEPLOYED_M, FLIGHT_STOP_T_S = 958.0, 448.0
FLIGHT_RESIDUAL_TENSION_N = 0.13
FLIGHT_LINE_ANGLE_BAND_DEG = (5.0, 10.0)
FLIGHT_FORWARD_PERIOD_S, FLIGHT_FORWARD_DEVIATION_DEG = 100.0, 7.0
#: Tolerances of the verdicts: the braking tension "rises to nearly 2 N" if its maximum reaches 1.7 N; the
#: residual tension agrees within 0.05 N; "fixed after" = the precession at most half as fast after; the
#: forward period within 20 s, its mean deviation within 1 deg; the force's theta within 2 deg of the
#: prescribed; its azimuth rate "contradicts" below half the prescribed.
RISE_TO_2N_MIN_N = 1.7
RESIDUAL_TENSION_TOLERANCE_N = 0.05
PRECESSION_SLOWDOWN = 0.5
FORWARD_PERIOD_TOLERANCE_S, FORWARD_DEVIATION_TOLERANCE_DEG = 20.0, 1.0
FORCE_THETA_TOLERANCE_DEG = 2.0
PHI_RATE_FRACTION = 0.5


@dataclass(frozen=True)
class CoupledComparison:
    """The coupled run's facts next to the paper's flight facts and the prescribed model, with the verdicts
    (each True when the coupled run agrees with the flight fact, see the tolerances above; ``phi_rate_contradicts``
    True when the line does not turn at the prescribed rate). ``arithmetic``: the deployment a constant or
    rising tension would need for these masses (kg) over the flight's deployment time (s)."""

    facts: CoupledFacts
    prescribed: PrescribedTether
    aft_mass_kg: float
    forward_mass_kg: float
    arithmetic: DeploymentArithmetic
    tension_rises_to_2N: bool
    recoils: bool
    residual_tension_agrees: bool
    line_angle_agrees: bool
    precession_slows_after: bool
    forward_period_agrees: bool
    forward_mean_deviation_agrees: bool
    force_theta_agrees: bool
    phi_rate_contradicts: bool
    #: the run's start of separation (s of flight time)
    separation_start_T_s: float

    @property
    def force_theta_offset_deg(self) -> float:
        """|mean angle of the aft force from the field - the prescribed theta|, deg."""
        return abs(self.facts.aft_force.theta_stats["mean"] - self.prescribed.theta_deg)

    @property
    def precession_slowdown(self) -> float | None:
        """Aft precession rate during separation over the rate after it."""
        a = self.facts.aft
        return a.precession_during_deg_s / a.precession_after_deg_s if a.precession_after_deg_s else None


def compare_coupled(facts: CoupledFacts, prescribed: PrescribedTether, *, aft_mass_kg: float, forward_mass_kg: float,
                    separation_start_T_s: float) -> CoupledComparison:
    """The :class:`CoupledComparison` of ``facts`` (masses in kg, the start of separation in s of flight time)."""
    f, a, fw = facts, facts.aft, facts.forward
    mu = aft_mass_kg * forward_mass_kg / (aft_mass_kg + forward_mass_kg)
    mean50, angle = f.tension_mean_after_end_plus_50s_N, f.line_angle_mean_after_end_deg
    lo, hi = FLIGHT_LINE_ANGLE_BAND_DEG
    return CoupledComparison(
        facts, prescribed, aft_mass_kg, forward_mass_kg,
        deployment_arithmetic(mu, FLIGHT_DEPLOYED_M, FLIGHT_STOP_T_S - separation_start_T_s),
        tension_rises_to_2N=f.tension_max_braking_N >= RISE_TO_2N_MIN_N,
        recoils=bool(f.first_slack_after_end_T_s and (f.recoil_speed_max_m_s or 0) > 0),
        residual_tension_agrees=bool(mean50 and abs(mean50 - FLIGHT_RESIDUAL_TENSION_N) < RESIDUAL_TENSION_TOLERANCE_N),
        line_angle_agrees=bool(angle and lo <= angle <= hi),
        precession_slows_after=bool(a.precession_after_deg_s
                                    and a.precession_after_deg_s < PRECESSION_SLOWDOWN * a.precession_during_deg_s),
        forward_period_agrees=abs(fw.momentum_offset_period_s - FLIGHT_FORWARD_PERIOD_S) <= FORWARD_PERIOD_TOLERANCE_S,
        forward_mean_deviation_agrees=abs(fw.mean_deviation_separation_deg - FLIGHT_FORWARD_DEVIATION_DEG)
        <= FORWARD_DEVIATION_TOLERANCE_DEG,
        force_theta_agrees=abs(f.aft_force.theta_stats["mean"] - prescribed.theta_deg) <= FORCE_THETA_TOLERANCE_DEG,
        phi_rate_contradicts=abs(f.aft_force.phi_rate_deg_s) < PHI_RATE_FRACTION * prescribed.phi_rate_deg_s,
        separation_start_T_s=float(separation_start_T_s),
    )
