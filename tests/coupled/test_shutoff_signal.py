"""The thrust shut-off's signal: the spool's own rate, or the separation rate (the rate of a steady payout).

Checked against arithmetic done here on the samples, not against the kernel: where the thrust stops, the
separation speed over the winding radius equals the shut-off rate; and across shut-off rates the thrust's
duration moves smoothly with the separation rate, where the spool's own rate (which the snatching line raises
in steps while the brake is off) makes it jump from one snatch to the next.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from oedipus_ros.coupled import CoupledConfig, LineConfig, SpoolConfig, ThrustConfig, simulate_coupled
from oedipus_ros.coupled.flight import oedipus_flight
from oedipus_ros.coupled.point_mass import PointMassSystem, point_mass_setup
from oedipus_ros.coupled.system import CoupledOptions
from oedipus_ros.errors import ParameterError
from oedipus_ros.stepping import Stepper

#: A lightly damped (Zener) line, where the spool's rate rings most: loss factor 0.055.
ZENER = LineConfig(damping_model="zener", loss_factor=0.055)


def _config(signal: str, rate: float, line: LineConfig = LineConfig()) -> CoupledConfig:
    return CoupledConfig(line=line, spool=SpoolConfig(brake_torque=0.085),
                         thrust=ThrustConfig(shutoff_rate=rate, shutoff_signal=signal))


def test_the_thrust_stops_where_the_separation_speed_over_the_radius_is_the_shutoff_rate():
    cfg = _config("separation_rate", 60.0)
    flight = oedipus_flight(cfg)
    tr = simulate_coupled(flight.model, flight.y0, flight.mode0, t_end=60.0, sample_dt=1.0, stop_at="thrust_off")
    assert [e.kind for e in tr.events if e.kind == "thrust_off"] == ["thrust_off"]
    y = tr.y[-1]
    d, v = y[6:9] - y[0:3], y[9:12] - y[3:6]
    speed = float(d @ v / np.linalg.norm(d))
    assert speed / cfg.spool.radius(float(y[12])) == pytest.approx(60.0, rel=1e-7)
    # the spool's own rate differs there by ~4e-4 relative on this line: far outside the 1e-7 above


def _thrust_off_time(signal: str, rate: float) -> float:
    flight = oedipus_flight(_config(signal, rate, ZENER))
    pm = point_mass_setup(flight.model, flight.y0, flight.mode0)
    stepper = Stepper(PointMassSystem(pm.model, pm.mode0), pm.y0, 0.0, CoupledOptions(rtol=1e-9, atol=1e-11))
    assert stepper.advance_to(120.0, stop_at="thrust_off").stopped
    return float(stepper.t)


def test_the_thrust_duration_is_smooth_in_the_shutoff_rate_on_the_separation_rate_only():
    """Shut-off rates 50..80 rad/s in steps of 1 on the Zener line (point masses): with the separation rate each
    step moves the thrust's end by the steady-payout estimate r / a_f per rad/s (~0.1 s here), never by more
    than 0.5 s; with the spool's own rate the end sits at a snatch and jumps by a snatch interval (seconds)."""
    rates = np.arange(50.0, 81.0, 1.0)
    smooth = np.diff([_thrust_off_time("separation_rate", r) for r in rates])
    stepped = np.diff([_thrust_off_time("spool_rate", r) for r in rates])
    assert np.all(smooth > 0) and smooth.max() < 0.5, smooth
    assert stepped.max() > 1.0, stepped


def test_an_unknown_signal_is_refused_with_the_choices():
    with pytest.raises(ParameterError, match="thrust.shutoff_signal must be 'spool_rate' or 'separation_rate'"):
        dataclasses.replace(ThrustConfig(), shutoff_signal="tachometer")
