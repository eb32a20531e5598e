"""Scenario -> the coupled core's objects (degrees -> radians, flight time -> t).

Nothing here integrates except :meth:`CoupledSimulation.run` and :func:`run_energy`. The aft payload comes from the ``payload``/``booms``/
``initial``/``spin`` sections (as in :mod:`.build`), the forward payload is
Table 1's forward payload with the ``coupled.forward_*`` keys, and the line,
spool, thrust, separation and gravity from their sections.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import math
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from ..coupled import (build_coupled, CoupledConfig, CoupledOptions, GravityConfig, initial_coupled_state,
                       LineConfig, SeparationConfig, SpoolConfig, ThrustConfig)
from ..coupled.energy import energy_breakdown
from ..coupled.flight import FlightSetup
from ..coupled.lumped import (MAX_BEADS, REFERENCE_LENGTH, resolved_segment_length, build_lumped, initial_lumped_state, LumpedOptions, simulate_lumped,
                              suggested_options)
from ..coupled.system import CoupledTrajectory, simulate_coupled
from ..dynamics.integrate import build_model, initial_state, PayloadModel
from ..dynamics.payload import oedipus_forward
from ..errors import ParameterError, ScenarioError
from .aggregate import Scenario
from .build import build_field, build_payload


def coupled_config(scenario: Scenario) -> CoupledConfig:
    """The coupled model's configuration of ``scenario`` (SI, radians)."""
    ln, sp, th, se, gr, fl = (scenario.line, scenario.spool, scenario.thrust, scenario.separation, scenario.gravity,
                              scenario.flight)
    return CoupledConfig(
        line=LineConfig(EA=ln.EA, damping_time=ln.damping_time, linear_density=ln.linear_density,
                        damping_model=ln.damping_model, loss_factor=ln.loss_factor, zener_arms=ln.zener_arms,
                        transverse_loss_factor=ln.transverse_loss_factor),
        spool=SpoolConfig(inertia=sp.inertia, axis=sp.axis, core_radius=sp.core_radius, winding_width=sp.winding_width,
                          wire_diameter=sp.wire_diameter, total_length=sp.total_length, brake_torque=sp.brake_torque),
        thrust=ThrustConfig(force=th.force, direction=th.direction, shutoff_rate=th.shutoff_rate,
                            shutoff_signal=th.shutoff_signal),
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
        aft, fwd = build_coupled_payload(scenario, "aft"), build_coupled_payload(scenario, "forward")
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
    except ParameterError as exc:
        raise ScenarioError(f"the coupled core rejected this scenario: {exc}", path=scenario.source) from None
    return CoupledSimulation(scenario=scenario, factory=factory, config=config, options=options,
                             t_end=scenario.duration, sample_dt=scenario.output.sample_dt,
                             field=build_field(scenario), flight_time_offset=scenario.flight.separation_start)


def build_coupled_payload(scenario: Scenario, which: str) -> PayloadModel:
    """The ``which`` ("aft" or "forward") payload's model of a coupled scenario, without the line: the
    forward one keeps the spool's inertia (:attr:`oedipus_ros.coupled.system.CoupledModel.forward`)."""
    if which not in ("aft", "forward"):
        raise ScenarioError(f"a coupled run's payloads are 'aft' and 'forward', not {which!r}",
                            key="coupled.enabled", path=scenario.source)
    c = scenario.coupled
    try:
        if which == "aft":  # the payload/booms sections
            payload = build_payload(scenario)
        else:  # Table 1's forward payload with the coupled.forward_* keys
            payload = oedipus_forward(n_modes=c.forward_n_modes, loss_per_cycle=c.forward_loss_per_cycle)
        return build_model(payload, damping=scenario.damping.convention)
    except ParameterError as exc:
        raise ScenarioError(f"the coupled core rejected this scenario: {exc}", path=scenario.source) from None


def line_resolution(scenario: Scenario) -> tuple[int, float]:
    """(beads, segment length m; 0 = from the beads) of the scenario's beaded line: ``line.per_wavelength`` > 0
    resolves the transverse wavelength at the spin and ``line.resolved_tension``
    (:func:`~oedipus_ros.coupled.lumped.resolved_segment_length`), else ``line.beads`` and ``line.segment_length``."""
    ln = scenario.line
    if not ln.per_wavelength:
        return int(ln.beads), float(ln.segment_length)
    if not ln.linear_density > 0:
        raise ScenarioError("line.per_wavelength > 0 needs line.linear_density > 0 kg/m", key="line.per_wavelength",
                            path=scenario.source)
    h = resolved_segment_length(ln.per_wavelength, ln.linear_density, tension=ln.resolved_tension)
    n = max(1, int(round(REFERENCE_LENGTH / h - 1.5)))
    if n > MAX_BEADS:
        raise ScenarioError(f"line.per_wavelength = {ln.per_wavelength:g} at line.resolved_tension = "
                            f"{ln.resolved_tension:g} N needs {n} beads, more than {MAX_BEADS}",
                            key="line.per_wavelength", path=scenario.source)
    return n, h


def lumped_from_scenario(scenario: Scenario, *, n_beads: int | None = None, segment_length: float | None = None):  # noqa: ANN201
    """(model, y0, mode0) of a coupled scenario with its ``line.beads`` (or ``n_beads``) lumped-mass line and its
    ``line.segment_length`` (or ``segment_length``; 0 = ell_ref / (N + 1.5))."""
    sim = build_coupled_simulation(scenario)
    s = sim.factory(sim.config)
    n, h = line_resolution(scenario)
    n = n if n_beads is None else int(n_beads)
    h = h if segment_length is None else segment_length
    lm = build_lumped(s.model, n_beads=n, segment_length=h or None)
    y, mode = initial_lumped_state(lm, s.y0, s.mode0)
    return lm, y, mode


# --------------------------------------------------------------------------- energy-bookkept runs

#: Integrators: a beaded line uses oedipus_ros.coupled.lumped.suggested_options (chosen by the segments' axial
#: frequency and damping rate, measured in benchmarks/bench_lumped.py and bench_line.py); N = 0 the scenario's
#: coupled.method / rtol / atol
#: (the massless line's integrator).
#: Brake torque (N m) of the bead phase of the spool_stop protocol: the brake holds from the first stop on (the
#: flight: the 958 m configuration "is maintained for the remainder of the flight"). With the brake's own
#: torque the line's tension, which an off-axis end modulates at the spin frequency, makes the spool stick and
#: slip again and again, and the beaded run stalls in those events (Radau: step size underflow; DOP853: more
#: than 200000 mode changes). Applied to N = 0 too, so the protocol compares like with like.
HOLD_BRAKE_TORQUE = 100.0


@dataclass(frozen=True, eq=False)
class EnergyRun:
    """A coupled run through the lumped-line kernel, which records the attachment power integrals.

    ``history``: both payloads over the whole flight (a :class:`CoupledTrajectory` of the coupled part of the
    state; with ``protocol == "spool_stop"`` the massless run up to the first spool stop, then the beaded one).
    ``lumped``: the bookkept part (a :class:`~oedipus_ros.coupled.lumped.LumpedTrajectory`), from
    ``history.t`` = ``lumped.t[0]`` on. N = 0 is the massless line exactly (same segment law and spool pull;
    oedipus_ros.coupled.lumped), integrated by the massless run's method.
    """

    sim: CoupledSimulation
    beads: int
    protocol: str
    history: CoupledTrajectory
    lumped: object
    wall_time: float
    n_rhs: int

    @property
    def energy_from_flight_time(self) -> float:
        return float(self.lumped.t[0]) + self.sim.flight_time_offset


def run_energy(sim: CoupledSimulation, *, beads: int | None = None, beads_from: str | None = None) -> EnergyRun:
    """Integrate ``sim`` with the lumped-line kernel: ``beads`` (default ``line.beads``) point masses from
    ``beads_from`` (default ``line.beads_from``): ``separation`` or ``spool_stop`` (the massless line
    through separation, :func:`~oedipus_ros.coupled.system.simulate_coupled` up to the first spool stop,
    then the beads on the straight line between the attachments, with
    the brake holding from the stop on: :data:`HOLD_BRAKE_TORQUE`)."""
    ln = sim.scenario.line
    n_res, h_res = line_resolution(sim.scenario)
    n = n_res if beads is None else int(beads)
    proto = str(ln.beads_from if beads_from is None else beads_from)
    if proto not in ("separation", "spool_stop"):
        raise ScenarioError(f"line.beads_from must be separation or spool_stop, got {proto!r}", key="line.beads_from",
                            path=sim.scenario.source)
    o = sim.options
    h = h_res or None

    def options(lm) -> LumpedOptions:  # noqa: ANN001
        if n == 0:  # the massless line's own integrator
            return LumpedOptions(method=o.method, rtol=o.rtol, atol=o.atol, max_step=o.max_step)
        return suggested_options(lm)

    s = sim.factory(sim.config)
    try:
        if proto == "separation":
            lm = build_lumped(s.model, n_beads=n, segment_length=h)
            opts = options(lm)
            y, m = initial_lumped_state(lm, s.y0, s.mode0)
            tr = simulate_lumped(lm, y, m, t_end=sim.t_end, sample_dt=sim.sample_dt, options=opts, field=sim.field)
            return EnergyRun(sim, n, proto, tr.coupled, tr, tr.wall_time, tr.n_rhs)
        c = simulate_coupled(s.model, s.y0, s.mode0, t_end=sim.t_end, sample_dt=sim.sample_dt, options=o,
                             field=sim.field, stop_at="spool_stop")
        if c.t[-1] >= sim.t_end - 1e-9:
            raise ScenarioError("line.beads_from = spool_stop: the spool does not stop before the end of the run",
                                key="line.beads_from", path=sim.scenario.source)
        t0 = float(c.t[-1])
        held = sim.factory(dataclasses.replace(sim.config, spool=dataclasses.replace(sim.config.spool, brake_torque=HOLD_BRAKE_TORQUE)))
        lm = dataclasses.replace(build_lumped(held.model, n_beads=n, segment_length=h), ell0=float(c.y[-1, 12]))
        opts = options(lm)
        y, m = initial_lumped_state(lm, c.y[-1], c.modes[-1])
        tr = simulate_lumped(lm, y, m, t0=t0, t_end=sim.t_end, sample_dt=sim.sample_dt, options=opts, field=sim.field)
    except ParameterError as exc:
        raise ScenarioError(f"the lumped-line core rejected this scenario: {exc}", path=sim.scenario.source) from None
    nc = s.model.n_state
    hist = CoupledTrajectory(s.model, np.concatenate([c.t[:-1], tr.t]), np.concatenate([c.y[:-1], tr.y[:, :nc]]),
                             np.concatenate([c.modes[:-1], tr.modes]), tuple(c.events) + tuple(tr.events), sim.field)
    return EnergyRun(sim, n, proto, hist, tr, c.wall_time + tr.wall_time, c.n_rhs + tr.n_rhs)


#: The energy bookkeeping of a run, J, over the bookkept window (from ``energy_from_T_s``): the changes of the
#: energy terms, the integrals (attachment power F . v, boom dissipation, tether damping, brake, thrust, spool
#: pull, the scheme's accretion loss, the wire's kinetic energy leaving the forward payload), the tidal work on
#: each mass centre, and the balances. See :func:`energy_columns`.
ENERGY_COLUMNS = (
    "energy_from_T_s",
    "aft_attach_work_J", "forward_attach_work_J", "aft_boom_dissipation_J", "forward_boom_dissipation_J",
    "tether_damping_J", "brake_work_J", "thrust_work_J", "spool_pull_work_J", "deploy_loss_J", "wire_out_J",
    "aft_rotational_change_J", "aft_vibrational_change_J", "aft_translational_change_J",
    "forward_rotational_change_J", "forward_vibrational_change_J", "forward_translational_change_J",
    "spool_change_J", "tether_energy_change_J", "aft_tidal_work_J", "forward_tidal_work_J",
    "aft_gravity_gradient_work_J", "forward_gravity_gradient_work_J",
    "aft_attitude_work_J", "aft_attitude_residual_J", "aft_balance_residual_J", "forward_balance_residual_J",
)


def energy_columns(run: EnergyRun) -> dict[str, float]:
    """Energy bookkeeping (J) over the bookkept window, from :func:`~oedipus_ros.coupled.energy.energy_breakdown`
    at its first and last samples (integrals as differences, so a window that starts at the spool stop counts
    from there).

    ``aft_attitude_work_J``: the tether's work on the aft payload's attitude (torque . omega), from the
    attachment work minus the work on its mass centre (Delta translational - tidal work);
    ``aft_attitude_residual_J``: that plus the gravity-gradient work on attitude and booms minus (Delta
    rotational + Delta vibrational + boom dissipation): a check of the kernel's attachment integral against
    the state's energies (0 up to the integration error). Balance residuals per body (attachment and gravity
    work in, energy change plus losses out; the forward with its spool, thrust, brake and the wire leaving it).
    Gravity's work is from the integrals the kernel records (oedipus_ros.coupled.energy.gravity_work).
    """
    tr = run.lumped
    a = energy_breakdown(tr.model, float(tr.t[0]), tr.y[0])
    b = energy_breakdown(tr.model, float(tr.t[-1]), tr.y[-1])
    d = {k: b[k] - a[k] for k in a}
    # gravity on each payload, from the integrals the kernel records: tidal force on the mass centre
    # (wa, wf) and the gravity-gradient work on attitude and booms (ga, gf; coupled.energy.gravity_work)
    wa, wf = d["tidal_work_aft"], d["tidal_work_forward"]
    ga = d["gg_time_aft"] - d["aft_gravity_gradient"]
    gf = d["gg_time_forward"] - d["forward_gravity_gradient"]
    out = {
        "energy_from_T_s": run.energy_from_flight_time,
        "aft_attach_work_J": d["attach_power_aft"], "forward_attach_work_J": d["attach_power_forward"],
        "aft_boom_dissipation_J": d["boom_dissipation_aft"], "forward_boom_dissipation_J": d["boom_dissipation_forward"],
        "tether_damping_J": d["tether_damping"], "brake_work_J": d["brake_work"], "thrust_work_J": d["thrust_work"],
        "spool_pull_work_J": d["spool_pull_work"], "deploy_loss_J": d["deploy_loss"], "wire_out_J": d["wire_out"],
        "aft_rotational_change_J": d["aft_rotational"], "aft_vibrational_change_J": d["aft_vibrational"],
        "aft_translational_change_J": d["aft_translational"],
        "forward_rotational_change_J": d["forward_rotational"], "forward_vibrational_change_J": d["forward_vibrational"],
        "forward_translational_change_J": d["forward_translational"], "spool_change_J": d["spool"],
        "tether_energy_change_J": d["tether_kinetic"] + d["tether_elastic"],
        "aft_tidal_work_J": wa, "forward_tidal_work_J": wf,
    }
    out["aft_attitude_work_J"] = out["aft_attach_work_J"] - (out["aft_translational_change_J"] - wa)
    out["aft_gravity_gradient_work_J"], out["forward_gravity_gradient_work_J"] = ga, gf
    out["aft_attitude_residual_J"] = out["aft_attitude_work_J"] + ga - (
        out["aft_rotational_change_J"] + out["aft_vibrational_change_J"] + out["aft_boom_dissipation_J"])
    out["aft_balance_residual_J"] = out["aft_attach_work_J"] + wa + ga - (
        d["aft_translational"] + d["aft_rotational"] + d["aft_vibrational"] + d["boom_dissipation_aft"])
    out["forward_balance_residual_J"] = (out["forward_attach_work_J"] + d["spool_pull_work"] + d["thrust_work"] + wf + gf
                                         - (d["forward_translational"] + d["forward_rotational"]
                                            + d["forward_vibrational"] + d["spool"])
                                         - d["boom_dissipation_forward"] - d["brake_work"] - d["wire_out"])
    return {k: float(out[k]) for k in ENERGY_COLUMNS}
