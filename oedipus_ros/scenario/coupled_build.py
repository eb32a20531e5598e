"""Scenario -> the coupled core's objects (issue 11; degrees -> radians, flight time -> t).

Nothing here integrates. The aft payload comes from the ``payload``/``booms``/
``initial``/``spin`` sections (as in :mod:`.build`), the forward payload is
Table 1's forward payload with the ``coupled.forward_*`` keys, and the line,
spool, thrust, separation and gravity from their sections.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..coupled import (CoupledConfig, CoupledConfigError, CoupledOptions, GravityConfig, LineConfig, SeparationConfig,
                       SpoolConfig, ThrustConfig, build_coupled, initial_coupled_state)
from ..coupled.flight import FlightSetup
from ..coupled.system import CoupledTrajectory, simulate_coupled
from ..dynamics.errors import ModelError
from ..dynamics.integrate import build_model, initial_state
from ..dynamics.payload import oedipus_forward
from .build import build_payload
from .errors import ScenarioError
from .aggregate import Scenario

__all__ = ["CoupledSimulation", "build_coupled_simulation", "coupled_config"]


def coupled_config(scenario: Scenario) -> CoupledConfig:
    """The coupled model's configuration of ``scenario`` (SI, radians)."""
    ln, sp, th, se, gr, fl = (scenario.line, scenario.spool, scenario.thrust, scenario.separation, scenario.gravity,
                              scenario.flight)
    return CoupledConfig(
        line=LineConfig(EA=ln.EA, damping_time=ln.damping_time, linear_density=ln.linear_density),
        spool=SpoolConfig(inertia=sp.inertia, axis=sp.axis, core_radius=sp.core_radius, winding_width=sp.winding_width,
                          wire_diameter=sp.wire_diameter, total_length=sp.total_length, brake_torque=sp.brake_torque),
        thrust=ThrustConfig(force=th.force, direction=th.direction, shutoff_rate=th.shutoff_rate),
        separation=SeparationConfig(spring_velocity=se.spring_velocity, attachment_aft=se.attachment_aft,
                                    attachment_forward=se.attachment_forward, initial_length=se.initial_length),
        gravity=GravityConfig(mode=gr.mode, apogee_height=gr.apogee_height,
                              apogee_time=gr.apogee_flight_time - fl.separation_start,
                              vertical_from_field=math.radians(gr.vertical_from_field_deg),
                              vertical_azimuth=math.radians(gr.vertical_azimuth_deg)),
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class CoupledSimulation:
    """Everything a coupled run needs: ``factory(config)`` builds model + state at separation for a config
    (the calibration varies the config), ``config`` the scenario's, ``options``, ``t_end`` (s after
    separation), ``sample_dt`` (s), ``field`` (inertial unit vector), ``flight_time_offset`` (s)."""

    scenario: Scenario
    factory: Callable[[CoupledConfig], FlightSetup]
    config: CoupledConfig
    options: CoupledOptions
    t_end: float
    sample_dt: float
    field: NDArray[np.float64]
    flight_time_offset: float

    def flight_time(self, t):  # noqa: ANN001, ANN201
        return t + self.flight_time_offset

    def run(self) -> CoupledTrajectory:
        s = self.factory(self.config)
        return simulate_coupled(s.model, s.y0, s.mode0, t_end=self.t_end, sample_dt=self.sample_dt,
                                options=self.options, field=self.field)


def build_coupled_simulation(scenario: Scenario) -> CoupledSimulation:
    """Assemble the coupled run of ``scenario`` (coupled.enabled must be true)."""
    if not scenario.coupled.enabled:
        raise ScenarioError("this scenario is not a coupled one (coupled.enabled: false)", key="coupled.enabled",
                            path=scenario.source)
    c, ini = scenario.coupled, scenario.initial
    spin = 2.0 * math.pi * scenario.spin.rate_rev_s
    try:
        aft = build_model(build_payload(scenario), damping=scenario.damping.convention)
        fwd = build_model(oedipus_forward(n_modes=c.forward_n_modes, loss_per_cycle=c.forward_loss_per_cycle),
                          damping=scenario.damping.convention)
        a0 = initial_state(aft, spin_rate=spin, coning_half_angle=math.radians(ini.coning_deg),
                           nutation_phase=math.radians(ini.nutation_phase_deg), booms=ini.booms, attitude=ini.attitude)
        f0 = initial_state(fwd, spin_rate=spin, coning_half_angle=math.radians(c.forward_coning_deg),
                           nutation_phase=math.radians(c.forward_nutation_phase_deg), booms=ini.booms,
                           attitude=ini.attitude)
        config = coupled_config(scenario)
        options = CoupledOptions(method=c.method, rtol=c.rtol, atol=c.atol)

        def factory(cfg: CoupledConfig) -> FlightSetup:
            model = build_coupled(aft, fwd, cfg)
            y0, mode0 = initial_coupled_state(model, a0, f0)
            return FlightSetup(model, y0, mode0)

        factory(config)  # validate now (spool inertia against the forward payload, ...)
    except (ModelError, CoupledConfigError) as exc:
        raise ScenarioError(f"the coupled core rejected this scenario: {exc}", path=scenario.source) from None
    d = np.asarray(scenario.field.direction, dtype=float)
    field = d / np.linalg.norm(d)
    field.setflags(write=False)
    return CoupledSimulation(scenario=scenario, factory=factory, config=config, options=options,
                             t_end=scenario.duration, sample_dt=scenario.output.sample_dt, field=field,
                             flight_time_offset=scenario.flight.separation_start)
