"""Coupled model: conservation laws and the energy balance (docs/COUPLED.md's verification list)."""

from __future__ import annotations

import math

import numpy as np

from oedipus_ros.coupled import (CoupledConfig, CoupledOptions, GravityConfig, LineConfig, SeparationConfig,
                                 SpoolConfig, ThrustConfig, build_coupled, initial_coupled_state, simulate_coupled)
from oedipus_ros.dynamics.integrate import build_model, initial_state
from oedipus_ros.dynamics.payload import oedipus_aft, oedipus_forward

SPIN = 2 * math.pi * 0.71
OFF_AXIS = SeparationConfig(attachment_aft=(0.2, 0.1, 0.5), attachment_forward=(-0.15, 0.05, -0.6), spring_velocity=1.0)


def _payloads(aft_loss: float):
    aft = build_model(oedipus_aft(n_modes=3, loss_per_cycle=aft_loss))
    fwd = build_model(oedipus_forward(n_modes=0))
    a0 = initial_state(aft, spin_rate=SPIN, coning_half_angle=math.radians(3.5))
    f0 = initial_state(fwd, spin_rate=SPIN, coning_half_angle=math.radians(7.0))
    return aft, fwd, a0, f0


def test_momentum_and_energy_conserved_flexible_off_axis_with_events():
    """Brake off, no gravity, damping or thrust; aft flexible and spinning, forward rigid, off-axis attachments,
    the line going slack and taut repeatedly: P, H about the mass centre (orbital + bodies + spool) and E conserved
    to <= 1e-7 over 100 s."""
    aft, fwd, a0, f0 = _payloads(0.0)
    cfg = CoupledConfig(line=LineConfig(EA=2e4, damping_time=0.0), spool=SpoolConfig(brake_torque=0.0),
                        thrust=ThrustConfig(force=0.0, shutoff_rate=0.0), separation=OFF_AXIS,
                        gravity=GravityConfig(mode="none"))
    m = build_coupled(aft, fwd, cfg)
    y0, mode0 = initial_coupled_state(m, a0, f0)
    mode0[2], mode0[3] = 1.0, 0.0  # spool free, brake off
    y0[13] = cfg.separation.spring_velocity / cfg.spool.radius(y0[12])  # paying out at the separation rate
    tr = simulate_coupled(m, y0, mode0, t_end=100.0, sample_dt=0.5, options=CoupledOptions(rtol=1e-9, atol=1e-11))
    kinds = [e.kind for e in tr.events]
    assert kinds.count("slack") >= 2 and kinds.count("taut") >= 2, kinds
    assert np.abs(tr.aft.q).max() > 1e-4  # the booms do move
    p_scale = m.aft_mass * np.abs(y0[3:6]).max()
    assert np.abs(tr.linear_momentum - tr.linear_momentum[0]).max() <= 1e-7 * p_scale
    H = tr.angular_momentum
    assert np.abs(H - H[0]).max() <= 1e-7 * np.linalg.norm(H[0])
    E = tr.energy
    assert np.abs(E - E[0]).max() <= 1e-7 * E[0]


def test_energy_balance_with_brake_thrust_and_damping():
    """Gravity off: E(t) - E(0) = thrust work - brake work - boom dissipation - line damping (<= 1e-6 rel),
    through thrust shut-off, brake slip, the spool stopping (stick) and the recoil."""
    aft, fwd, a0, f0 = _payloads(0.10)
    cfg = CoupledConfig(line=LineConfig(EA=2e4, damping_time=0.05), spool=SpoolConfig(brake_torque=0.3),
                        thrust=ThrustConfig(force=28.0, shutoff_rate=30.0), separation=OFF_AXIS,
                        gravity=GravityConfig(mode="none"))
    m = build_coupled(aft, fwd, cfg)
    y0, mode0 = initial_coupled_state(m, a0, f0)
    tr = simulate_coupled(m, y0, mode0, t_end=40.0, sample_dt=0.5, options=CoupledOptions(rtol=1e-9, atol=1e-11))
    kinds = [e.kind for e in tr.events]
    assert "thrust_off" in kinds and "spool_stop" in kinds, kinds
    w = tr.work
    assert w["thrust"][-1] > 0 and w["brake"][-1] > 0 and w["booms_aft"][-1] > 0 and w["line"][-1] > 0
    E = tr.energy
    balance = (E - E[0]) - (w["thrust"] - w["brake"] - w["booms_aft"] - w["booms_forward"] - w["line"])
    assert np.abs(balance).max() <= 1e-6 * np.abs(E).max()


def test_energy_conserved_in_a_fixed_gravity_gradient_flexible_aft():
    """R fixed, the line slack, brake holding, aft flexible: the tidal forces, the gravity-gradient torques and
    the booms' modal gravity-gradient force derive from one potential, so the total energy is conserved (to
    1e-7 of the gravity-gradient potential's own variation)."""
    aft, fwd, a0, f0 = _payloads(0.0)
    g = GravityConfig(mode="fixed", mu=1e16, vertical_from_field=math.radians(40))  # large k = mu/R^3: a strong test
    cfg = CoupledConfig(spool=SpoolConfig(brake_torque=100.0), thrust=ThrustConfig(force=0.0, shutoff_rate=0.0),
                        line=LineConfig(damping_time=0.0), gravity=g,
                        separation=SeparationConfig(spring_velocity=0.0, initial_length=50.0))
    m = build_coupled(aft, fwd, cfg)
    y0, _ = initial_coupled_state(m, a0, f0)
    y0[12] = 60.0  # slack line: each body moves in the tidal field alone
    tr = simulate_coupled(m, y0, np.array([0.0, 0.0, 0.0, 1.0]), t_end=40.0, sample_dt=0.5,
                          options=CoupledOptions(rtol=1e-11, atol=1e-13))
    assert not tr.events
    from oedipus_ros.coupled.kernel import gravity_k

    k, e = gravity_k(0.0, m.params), np.asarray(g.vertical)
    eb = np.einsum("tba,b->ta", tr.aft.rotation, e)
    I = tr.aft.inertia
    v_gg = 0.5 * k * (3 * np.einsum("ta,tab,tb->t", eb, I, eb) - np.trace(I, axis1=1, axis2=2))
    E = tr.energy
    assert np.ptp(v_gg) > 1e-4
    assert np.abs(E - E[0]).max() <= 1e-7 * np.ptp(v_gg)
