"""Scenario -> the dynamics core's objects (degrees -> radians, rev/s -> rad/s, flight time -> t).

Nothing here integrates: :func:`build` only assembles the model and the
initial state. Time ``t`` of the core is seconds after separation; flight time
T = t + ``flight_time_offset``.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..dynamics.integrate import (build_model, initial_state, IntegratorOptions, PayloadModel, PayloadState,
                                  simulate, Trajectory)
from ..dynamics.payload import Payload, radial_pair
from ..errors import ParameterError, ScenarioError
from ..tether.history import load_tension_history
from ..tether.profile import TetherProfile
from .aggregate import Scenario

if TYPE_CHECKING:
    from ..magnetometer import MagnetometerConfig


@dataclass(frozen=True, kw_only=True, eq=False)
class Simulation:
    """Everything a run needs, in the core's units (SI, radians, t = s after separation).

    scenario: the source scenario. model: assembled payload. state0: state at
    t = 0 (separation). tether: tension profile (zero if tether.enabled is
    false). options: integrator options. t_end: s after separation
    (flight.end - flight.separation_start). sample_dt: s. field: inertial unit
    3-vector (read-only). flight_time_offset: s, flight time T = t + offset.
    """

    scenario: Scenario
    model: PayloadModel
    state0: PayloadState
    tether: TetherProfile
    options: IntegratorOptions
    t_end: float
    sample_dt: float
    field: NDArray[np.float64]
    flight_time_offset: float

    def flight_time(self, t: float | NDArray[np.float64]) -> float | NDArray[np.float64]:
        """Flight time T+ (s) of a time after separation."""
        return t + self.flight_time_offset

    def run(self) -> Trajectory:
        """Integrate the whole run with :func:`oedipus_ros.dynamics.integrate.simulate`."""
        return simulate(
            self.model, self.state0, t_end=self.t_end, sample_dt=self.sample_dt, tether=self.tether,
            options=self.options, field=self.field,
        )


def build_payload(scenario: Scenario) -> Payload:
    """Hub + one radial boom pair along +/-x; payload.inertia includes the booms."""
    b = scenario.booms
    pair = radial_pair(
        "boom", along="x", root_offset=b.root_offset, length=b.length, density=b.density, EI=b.EI,
        tip_mass=b.tip_mass, loss_per_cycle=b.loss_per_cycle, n_modes=b.n_modes, plane_offset=b.plane_offset,
    )
    return Payload.from_total_inertia(scenario.payload.preset, scenario.payload.inertia, pair, mass=scenario.payload.mass)


def build_tether(scenario: Scenario) -> TetherProfile:
    """The tension profile; no force at all when tether.enabled is false. A ``tether.history_csv``
    replaces the two levels, held over the graph's lock steps (``graph.step``) as the node does."""
    t, f = scenario.tether, scenario.flight
    on = t.enabled
    history = None
    if on and t.history_csv:
        try:
            history = load_tension_history(t.history_csv, separation_start=f.separation_start,
                                           hold_step=scenario.graph.step)
        except ParameterError as exc:
            raise ScenarioError(str(exc), key="tether.history_csv") from None
    return TetherProfile(
        tension=t.tension if on else 0.0,
        theta=math.radians(t.theta_deg),
        phi0=math.radians(t.phi0_deg),
        phi_rate=math.radians(t.phi_rate_deg_s),
        separation_duration=f.separation_end - f.separation_start,
        residual_tension=t.residual_tension if on else 0.0,
        history=history,
    )


def build_options(scenario: Scenario) -> IntegratorOptions:
    i = scenario.integrator
    return IntegratorOptions(
        method=i.method, rtol=i.rtol, atol=i.atol, max_step=math.inf if i.max_step == 0 else i.max_step
    )


def build(scenario: Scenario) -> Simulation:
    """Assemble the model, initial state, tether profile and options of ``scenario``.

    Raises :class:`ScenarioError` if the dynamics core rejects a value (it
    should not: the schema's ranges are tighter than the core's), and for a
    coupled scenario (coupled.enabled), which this single-payload model would
    silently get wrong: use :func:`.coupled_build.build_coupled_simulation`.
    """
    if scenario.coupled.enabled:
        raise ScenarioError(
            "this is a coupled two-payload scenario; the single-payload model cannot run it "
            "(oedipus-sim run and the coupled graph handle it: coupled_tether_node, payload nodes under /aft and "
            "/forward)", key="coupled.enabled", path=scenario.source)
    try:
        payload = build_payload(scenario)
        model = build_model(payload, tether_attachment=scenario.tether.attachment, damping=scenario.damping.convention)
        ini = scenario.initial
        state0 = initial_state(
            model,
            spin_rate=2.0 * math.pi * scenario.spin.rate_rev_s,
            coning_half_angle=math.radians(ini.coning_deg),
            nutation_phase=math.radians(ini.nutation_phase_deg),
            booms=ini.booms,
            attitude=ini.attitude,
        )
        tether = build_tether(scenario)
        options = build_options(scenario)
    except (ParameterError, ValueError) as exc:
        if isinstance(exc, ScenarioError):
            raise
        raise ScenarioError(
            f"the dynamics core rejected this scenario: {exc}", path=scenario.source
        ) from None
    d = np.asarray(scenario.field.direction, dtype=float)
    field = d / np.linalg.norm(d)
    field.setflags(write=False)
    return Simulation(
        scenario=scenario,
        model=model,
        state0=state0,
        tether=tether,
        options=options,
        t_end=scenario.duration,
        sample_dt=scenario.output.sample_dt,
        field=field,
        flight_time_offset=scenario.flight.separation_start,
    )


def build_magnetometer(scenario: Scenario) -> "MagnetometerConfig":
    """The magnetometer model of ``scenario`` (sample counter k at flight time
    separation_start + k / graph.magnetometer_rate_hz)."""
    # start-up: scipy.spatial.transform and the magnetometer add ~0.6 s to importing the scenario
    # (every command does), and only a run with the sensor needs them
    from scipy.spatial.transform import Rotation

    from ..magnetometer import MagnetometerConfig
    from ..errors import ParameterError

    m = scenario.magnetometer
    xy, xz, yz = m.misalignment
    try:
        return MagnetometerConfig(
            field_inertial=scenario.field.direction,
            field_strength=m.field_strength,
            mount=tuple(Rotation.from_euler("xyz", m.mount_rpy_deg, degrees=True).as_quat()),
            bias=m.bias,
            scale_factor=m.scale_factor,
            misalignment=((0.0, xy, xz), (xy, 0.0, yz), (xz, yz, 0.0)),
            noise_std=m.noise_std,
            saturation=m.saturation if m.saturation > 0 else float("inf"),
            lsb=m.lsb,
            sample_rate=scenario.graph.magnetometer_rate_hz,
            seed=m.seed,
        )
    except ParameterError as exc:
        raise ScenarioError(str(exc), key="magnetometer") from None
