"""Each case's calibration: brake torque and thrust shut-off rate for 958 m at T+448 s.

What is calibrated. The paper's "958 m" is a "separation distance" (Tyc & Han); its tension and
length came from a shaft encoder on the spool. The study calibrates the **deployed (unstretched)
length the spool paid out**, ell = 958 m at the first spool stop, and the stop time T+448 s (448 - S
s after a separation start S). The mass-centre distance at the stop (ell plus the stretch plus the
two lever arms, ~1-2 m more) is reported beside it for every case (:mod:`.facts`, F2).

Where the spool stops. An attachment off the spin axis modulates the line's length at the spin rate by
more than its stretch (~4 cm at 1 N), so the line goes slack and taut many times during the deployment
and, near the end, the slow spool sticks and slips again (one case of the quick study: first stop at
799 m, T+418 s, then stick-slip to 821 m at T+451 s). The end of the separation is therefore the
**settled stop** (:func:`settled_stop`): the first spool stop after which the spool pays out less
than :data:`SETTLE_M` to the end of the run.

How. The root finding (:func:`oedipus_ros.coupled.calibrate.solve_brake_and_shutoff`) runs on the
cheap model: translation, massless line and spool, the payloads as point masses with their lever
arms along their mean spin axes (:mod:`oedipus_ros.coupled.point_mass`, the same line, spool and
translation kernels as the full model), ~0.2 s per calibration. The case's own model (attitude
dynamics, flexible aft booms, the case's line) then flies the deployment to T+:data:`CHECK_UNTIL_T_S`
s; where its settled stop misses 958 m by more than :data:`LENGTH_TOLERANCE_M` or T+448 s by more than
:data:`TIME_TOLERANCE_S`, the cheap model's targets are moved by the defect (the full model's stop
minus the cheap model's at the same brake and shut-off: target = goal - defect) and both are
repeated, at most :data:`MAX_CORRECTIONS` times. The attempt with the smallest miss is flown to the
end, and it is accepted only if that full run's settled stop is within both tolerances; every row
says how many corrections it took and whether it was accepted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..coupled.calibrate import solve_brake_and_shutoff, with_brake_and_shutoff
from ..coupled.config import CoupledConfig
from ..errors import IntegrationError
from ..coupled import point_mass
from ..coupled.point_mass import deployment_end, point_mass_setup
from ..coupled.system import CoupledOptions

#: The scenario keys each case's calibration sets (its first guess is analytic, :func:`initial_guess`): a value a
#: study file fixes for them changes only the case ids.
CALIBRATED_KEYS = ("spool.brake_torque", "thrust.shutoff_rate")
#: The paper's end of separation: 958 m deployed at apogee, T+448 s.
TARGET_LENGTH_M, TARGET_STOP_T_S = 958.0, 448.0
#: Acceptance of a calibration on the full run: |ell_stop - 958| <= 1 m and |T_stop - 448| <= 1 s.
LENGTH_TOLERANCE_M, TIME_TOLERANCE_S = 1.0, 1.0
#: Defect corrections after the first full deployment.
MAX_CORRECTIONS = 3
#: The settled stop: the spool pays out less than this (m) after it, to the end of the run.
SETTLE_M = LENGTH_TOLERANCE_M
#: The calibration's deployment runs of the full model end here (flight time, s): 52 s past the target.
CHECK_UNTIL_T_S = 500.0
#: The most point-mass deployments the nested fallback may run (~0.04 s each) before it gives up.
NESTED_BUDGET = 200
#: The cheap model's integrator: its deployments cost ~5 ms at these tolerances.
CHEAP_OPTIONS = CoupledOptions(rtol=1e-9, atol=1e-11)


@dataclass(frozen=True)
class CheapCalibration:
    """The cheap model's solution for its targets (s after separation, m): the two values, where its own
    spool stops with them, its root finder's evaluations and success."""

    brake_torque: float
    shutoff_rate: float
    target_time: float
    target_length: float
    stop_time: float
    stop_length: float
    evaluations: int
    success: bool


def initial_guess(config: CoupledConfig, *, aft_mass: float, forward_mass: float, duration: float,
                  length: float) -> tuple[float, float]:
    """A starting point (brake torque N m, shut-off rate rad/s) from a constant-acceleration picture: the
    springs' speed v0, the thrust F / m_f until the speed v_off, then a constant braking tension over the
    rest; v_off from "both phases add up to ``length`` m in ``duration`` s" (the tidal force, the spool's
    inertia and the thrust-phase tension are left out: the root finder does the rest)."""
    mu = aft_mass * forward_mass / (aft_mass + forward_mass)
    v0 = config.separation.spring_velocity
    a = max(config.thrust.force / forward_mass, 1e-6)

    def thrust_phase(v: float) -> tuple[float, float]:
        t = (v - v0) / a
        return t, 0.5 * (v0 + v) * t

    def miss(v: float) -> float:
        t_th, l_th = thrust_phase(v)
        return t_th + 2.0 * (length - l_th) / v - duration

    hi = v0 + a * duration
    try:
        v_off = brentq(miss, max(v0, 1e-3) * 1.0001, hi * 0.9999) if miss(max(v0, 1e-3) * 1.0001) * miss(hi * 0.9999) < 0 \
            else 2.0 * length / duration
    except ValueError:
        v_off = 2.0 * length / duration
    t_th, l_th = thrust_phase(v_off)
    t_c = max(duration - t_th, 1.0)
    tension = mu * v_off / t_c
    sp = config.spool
    ells = np.linspace(l_th, length, 64)
    r_mean = float(np.mean([sp.radius(x) for x in ells]))
    return tension * r_mean, v_off / sp.radius(l_th)


def _nested(ends, config: CoupledConfig, target_time: float, target_length: float,
            guess: tuple[float, float]) -> tuple[float, float, int]:
    """The robust fallback: for a shut-off rate, the brake torque that stops the spool at ``target_length``
    (the stop length falls as the brake grows: bracketed by halving / doubling, then Brent), and the
    shut-off rate whose stop time is ``target_time`` (the stop time falls as the rate grows: the same)."""
    n = [0]

    def length_miss(brake: float, rate: float) -> tuple[float, float]:
        n[0] += 1
        if n[0] > NESTED_BUDGET:
            raise ValueError("the nested solves' budget is spent")
        try:
            t, ell = ends(with_brake_and_shutoff(config, brake, rate))
        except IntegrationError as exc:  # the spool ran out of wire: too weak a brake
            return exc.time, config.spool.total_length - target_length
        return t, ell - target_length

    def brake_for(rate: float) -> tuple[float, float]:
        lo = hi = max(guess[0], 1e-6)
        while length_miss(lo, rate)[1] < 0 and lo > 1e-9:
            lo /= 2.0
        while length_miss(hi, rate)[1] > 0 and hi < 1e3:
            hi *= 2.0
        if lo == hi:
            hi = 2.0 * lo if length_miss(lo, rate)[1] > 0 else hi
            lo = lo if length_miss(lo, rate)[1] > 0 else lo / 2.0
        b = brentq(lambda x: length_miss(x, rate)[1], lo, hi, xtol=1e-12, rtol=1e-12, maxiter=200)
        return b, length_miss(b, rate)[0]

    def time_miss(rate: float) -> float:
        return brake_for(rate)[1] - target_time

    lo = hi = max(guess[1], 1e-3)
    while time_miss(lo) < 0 and lo > 1e-3:
        lo /= 1.5
    while time_miss(hi) > 0 and hi < 1e4:
        hi *= 1.5
    rate = brentq(time_miss, lo, hi, xtol=1e-10, rtol=1e-12, maxiter=200) if lo != hi else lo
    return brake_for(rate)[0], rate, n[0]


def calibrate_cheap(full_setup_of, config: CoupledConfig, *, target_time: float, target_length: float,
                    guess: tuple[float, float] | None = None) -> CheapCalibration:
    """Solve the point-mass deployment of ``config`` for the targets: scipy's ``root`` from ``guess``
    (default :func:`initial_guess`), and where that does not converge the nested one-dimensional solves
    (brake torque for the length at a given shut-off rate, shut-off rate for the time).
    ``full_setup_of(config)`` builds the full model's start (a :class:`~oedipus_ros.coupled.flight.FlightSetup`);
    its point-mass counterpart is taken from it (:func:`~oedipus_ros.coupled.point_mass.point_mass_setup`)."""
    def ends(cfg: CoupledConfig) -> tuple[float, float]:
        s = full_setup_of(cfg)
        return deployment_end(point_mass_setup(s.model, s.y0, s.mode0), CHEAP_OPTIONS, 3.0 * target_time,
                              settle_m=SETTLE_M)

    if guess is None:
        s = full_setup_of(config)
        guess = initial_guess(config, aft_mass=s.model.aft_mass, forward_mass=s.model.forward_mass,
                              duration=target_time, length=target_length)

    def check(brake: float, rate: float) -> tuple[float, float, bool]:
        try:
            t_stop, ell = ends(with_brake_and_shutoff(config, brake, rate))
        except IntegrationError as exc:
            return exc.time, math.nan, False
        return t_stop, ell, abs(t_stop - target_time) < 1e-4 and abs(ell - target_length) < 1e-3

    brake, rate, n, sol = solve_brake_and_shutoff(ends, config, target_time=target_time, target_length=target_length,
                                                  guess=guess)
    t_stop, ell, ok = check(brake, rate)
    if not (ok and sol.success):
        try:
            b2, r2, n2 = _nested(ends, config, target_time, target_length, guess)
        except ValueError:  # no bracket: no brake / shut-off pair meets both targets on the cheap model
            n2 = 0
        else:
            n += n2
            t2, l2, ok2 = check(b2, r2)
            if ok2 or not ok:
                brake, rate, t_stop, ell, ok = b2, r2, t2, l2, ok2
    return CheapCalibration(brake, rate, target_time, target_length, t_stop, ell, n + 1, bool(ok))


def accepted(stop_T_s: float | None, stop_length_m: float | None) -> bool:
    """Whether a full run's first spool stop (flight time s, deployed length m) meets the acceptance."""
    return (stop_T_s is not None and stop_length_m is not None and abs(stop_T_s - TARGET_STOP_T_S) <= TIME_TOLERANCE_S
            and abs(stop_length_m - TARGET_LENGTH_M) <= LENGTH_TOLERANCE_M)


def settled_stop(t: np.ndarray, length: np.ndarray, events, settle_m: float = SETTLE_M) -> tuple[float | None, float | None]:  # noqa: ANN001
    """:func:`~oedipus_ros.coupled.point_mass.settled_stop` with this module's :data:`SETTLE_M`."""
    return point_mass.settled_stop(t, length, events, settle_m)


def miss(stop_T_s: float | None, stop_length_m: float | None) -> float:
    """The larger of |T_stop - 448| / 1 s and |ell_stop - 958| / 1 m (inf without a stop): <= 1 is accepted."""
    if stop_T_s is None or stop_length_m is None:
        return math.inf
    return max(abs(stop_T_s - TARGET_STOP_T_S) / TIME_TOLERANCE_S, abs(stop_length_m - TARGET_LENGTH_M) / LENGTH_TOLERANCE_M)
