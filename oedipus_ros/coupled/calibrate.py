"""Calibrate the brake torque and the thrust shut-off rate (the coupled model's only fit).

Targets (Tyc & Han): the spool stops with 958 m deployed at apogee, T+448 s
(327 s after separation). Unknowns: ``spool.brake_torque`` (N m) and
``thrust.shutoff_rate`` (rad/s). Two equations, two unknowns, solved with
:func:`scipy.optimize.root` (MINPACK hybrd), each residual evaluation a coupled
run from separation to the first spool stop (an integration event).

    oedipus-sim calibrate-coupled [SCENARIO] [--set key=value ...] [--json]

SCENARIO defaults to config/coupled_flight.yaml. It prints the two values to
store in the scenario file (with a comment naming this command).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import time
from typing import Callable

import numpy as np
from scipy.optimize import root

from ..errors import IntegrationError
from .config import CoupledConfig
from .flight import FlightSetup, TARGET_LENGTH, TARGET_STOP_TIME
from .system import CoupledOptions, simulate_coupled


@dataclass(frozen=True)
class Calibration:
    """Result: the two calibrated values, the deployment they give, and solver facts."""

    brake_torque: float
    shutoff_rate: float
    stop_time: float
    stop_length: float
    thrust_off_time: float
    mean_tension: float
    tension_at_thrust_off: float
    tension_before_stop: float
    evaluations: int
    wall_time: float
    success: bool
    message: str

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def _with(config: CoupledConfig, brake: float, rate: float) -> CoupledConfig:
    return dataclasses.replace(config, spool=dataclasses.replace(config.spool, brake_torque=float(brake)),
                               thrust=dataclasses.replace(config.thrust, shutoff_rate=float(rate)))


def deployment_end(setup: FlightSetup, options: CoupledOptions, t_max: float = 3 * TARGET_STOP_TIME):
    """Run to the first spool stop; returns (stop time s, deployed length m, trajectory)."""
    tr = simulate_coupled(setup.model, setup.y0, setup.mode0, t_end=t_max, sample_dt=1.0, options=options,
                          stop_at="spool_stop")
    stops = [e for e in tr.events if e.kind == "spool_stop"]
    if not stops:
        return float(tr.t[-1]), float(tr.length[-1]) + 1e3, tr  # never stopped: push the solver back
    return float(stops[0].t), float(tr.length[-1]), tr


def calibrate(factory: Callable[[CoupledConfig], FlightSetup], config: CoupledConfig, *,
              options: CoupledOptions = CoupledOptions(rtol=1e-9, atol=1e-11),
              target_time: float = TARGET_STOP_TIME, target_length: float = TARGET_LENGTH,
              guess: tuple[float, float] | None = None, xtol: float = 1e-9) -> Calibration:
    """Solve stop time = target_time, stop length = target_length for (brake torque, shut-off rate)."""
    n = [0]
    start = time.perf_counter()

    def residual(x: np.ndarray) -> np.ndarray:
        n[0] += 1
        brake, rate = float(x[0]), float(x[1])
        if brake <= 0 or rate <= 0:
            return np.array([10.0 + abs(brake), 10.0 + abs(rate)])
        try:
            t_stop, ell, _ = deployment_end(factory(_with(config, brake, rate)), options)
        except IntegrationError as exc:  # the spool ran out of wire: too weak a brake
            return np.array([(exc.time - target_time) / target_time, (config.spool.total_length - target_length) / target_length])
        return np.array([(t_stop - target_time) / target_time, (ell - target_length) / target_length])

    x0 = np.array(guess if guess is not None else (config.spool.brake_torque, config.thrust.shutoff_rate), dtype=float)
    sol = root(residual, x0, method="hybr", options={"xtol": xtol, "factor": 0.1})
    brake, rate = float(sol.x[0]), float(sol.x[1])
    t_stop, ell, tr = deployment_end(factory(_with(config, brake, rate)), options)
    off = [e.t for e in tr.events if e.kind == "thrust_off"]
    t_off = off[0] if off else 0.0
    k = tr.t > t_off + 1.0
    T = tr.tension
    return Calibration(
        brake_torque=brake, shutoff_rate=rate, stop_time=t_stop, stop_length=ell, thrust_off_time=t_off,
        mean_tension=float(np.trapezoid(T[k], tr.t[k]) / (tr.t[k][-1] - tr.t[k][0])) if k.sum() > 1 else float("nan"),
        tension_at_thrust_off=float(np.interp(t_off + 1.0, tr.t, T)),
        tension_before_stop=float(np.interp(t_stop - 1.0, tr.t, T)),
        evaluations=n[0] + 1, wall_time=time.perf_counter() - start, success=bool(sol.success), message=str(sol.message),
    )
