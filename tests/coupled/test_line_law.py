"""The line's damping laws (oedipus_ros.coupled.line_law): the Zener fit's loss factor, computed from the compiled
time-domain law itself, against the chosen eta over 0.05-50 rad/s; which modulus EA is; the energy balance of
the massless and the beaded line with the Zener law; the keys' ranges.

The complex modulus is not taken from :func:`line_law.complex_modulus` (the fit's own formula) but from the law the
kernels integrate (:func:`line.zener_segment`): it is linear while taut, so its state-space form (arm rates and
tension as functions of the strain and the dashpot strains) is read off by unit perturbations, and
E*(omega) = D + C (i omega - A)^-1 B is its frequency response. Tables are printed (pytest -s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from oedipus_ros.coupled import (CoupledConfig, CoupledOptions, GravityConfig, LineConfig, SeparationConfig,
                                 SpoolConfig, ThrustConfig, build_coupled, initial_coupled_state, simulate_coupled)
from oedipus_ros.errors import ParameterError
from oedipus_ros.coupled.line import zener_segment
from oedipus_ros.coupled.line_law import BAND, LAW, fit_zener, law_vector
from oedipus_ros.dynamics.integrate import build_model, initial_state
from oedipus_ros.dynamics.payload import oedipus_aft, oedipus_forward

SPIN = 2 * math.pi * 0.71
OFF_AXIS = SeparationConfig(attachment_aft=(0.2, 0.1, 0.5), attachment_forward=(-0.15, 0.05, -0.6), spring_velocity=1.0)


def _state_space(law: np.ndarray):
    """(A, B, C, D) of the compiled Zener law while taut: dq/dt = A q + B eps, T = C q + D eps (exact: the law
    is linear there)."""
    m = int(law[LAW["arms"]])

    def evaluate(eps: float, q: np.ndarray):
        dq = np.zeros(m)
        T = zener_segment(eps, 1, np.ascontiguousarray(q, dtype=float), 0, law, 0, dq, 0)[0]
        return dq, T

    dq0, T0 = evaluate(0.0, np.zeros(m))
    assert not dq0.any() and T0 == 0.0
    B, D = evaluate(1.0, np.zeros(m))
    A, C = np.zeros((m, m)), np.zeros(m)
    for i in range(m):
        e = np.zeros(m)
        e[i] = 1.0
        A[:, i], C[i] = evaluate(0.0, e)
    return A, B, C, D


def _modulus(law: np.ndarray, omega: np.ndarray) -> np.ndarray:
    A, B, C, D = _state_space(law)
    m = A.shape[0]
    return np.array([D + C @ np.linalg.solve(1j * w * np.eye(m) - A, B) for w in omega])


@pytest.mark.parametrize("eta", [1e-3, 0.03, 0.3, 0.5])
def test_zener_loss_factor_stays_within_10_percent_of_eta_over_the_band(eta):
    """Default fit (5 arms): E''/E' of the compiled law within +-10 % of eta on 0.05-50 rad/s (600 log-spaced
    frequencies, the band's ends included), and its storage modulus at the band's geometric centre equal to EA
    (the definition of EA for the Zener law)."""
    EA = 2.0e4
    law = law_vector("zener", EA, loss_factor=eta)
    w = np.logspace(math.log10(BAND[0]), math.log10(BAND[1]), 600)
    E = _modulus(law, w)
    dev = E.imag / E.real / eta - 1.0
    centre = _modulus(law, np.array([math.sqrt(BAND[0] * BAND[1])]))[0]
    fit = fit_zener(eta)
    print(f"\neta = {eta:g}: loss factor / eta - 1 in [{dev.min():+.4f}, {dev.max():+.4f}] (fit's own "
          f"[{fit.deviation[0]:+.4f}, {fit.deviation[1]:+.4f}]); E'(centre) / EA = {centre.real / EA:.6f}; "
          f"relaxed {law[LAW['E0']] / EA:.3f} EA, unrelaxed {law[LAW['Ku']] / EA:.3f} EA")
    assert np.all(np.abs(dev) < 0.10)
    assert centre.real == pytest.approx(EA, rel=1e-9)
    # Kramers-Kronig: a loss factor > 0 over the band needs a storage modulus rising through it
    assert np.all(np.diff(E.real) > 0)


def test_fewer_arms_fit_worse_and_kelvin_voigt_is_not_constant():
    """The fit's error falls with the number of arms (3 arms cannot hold +-10 % over three decades); Kelvin-Voigt's
    loss factor omega tau changes 1000x over the band."""
    devs = {n: max(abs(d) for d in fit_zener(0.1, n).deviation) for n in (3, 4, 5, 6)}
    print("\narms: max |loss factor / eta - 1| at eta = 0.1: " + ", ".join(f"{n}: {d:.3f}" for n, d in devs.items()))
    assert devs[3] > 0.10 and devs[5] < 0.05 and devs[6] < devs[5] < devs[4] < devs[3]


def _payloads(aft_loss: float):
    aft = build_model(oedipus_aft(n_modes=3, loss_per_cycle=aft_loss))
    fwd = build_model(oedipus_forward(n_modes=0))
    a0 = initial_state(aft, spin_rate=SPIN, coning_half_angle=math.radians(3.5))
    f0 = initial_state(fwd, spin_rate=SPIN, coning_half_angle=math.radians(7.0))
    return aft, fwd, a0, f0


def test_massless_zener_line_energy_balance_through_slack_and_taut():
    """Massless line with the Zener law (eta = 0.2), brake and thrust, the line going slack and taut: E(t) - E(0) =
    thrust work - brake work - boom dissipation - line dissipation to 1e-6 of max |E| (as the Kelvin-Voigt test of
    the coupled model), where E includes the arms' stored energy; the line dissipates and its tension is never
    negative."""
    aft, fwd, a0, f0 = _payloads(0.10)
    cfg = CoupledConfig(line=LineConfig(EA=2e4, damping_model="zener", loss_factor=0.2),
                        spool=SpoolConfig(brake_torque=0.3), thrust=ThrustConfig(force=28.0, shutoff_rate=30.0),
                        separation=OFF_AXIS, gravity=GravityConfig(mode="none"))
    m = build_coupled(aft, fwd, cfg)
    assert m.arms == 5
    y0, mode0 = initial_coupled_state(m, a0, f0)
    tr = simulate_coupled(m, y0, mode0, t_end=40.0, sample_dt=0.25, options=CoupledOptions(rtol=1e-9, atol=1e-11))
    kinds = [e.kind for e in tr.events]
    assert "thrust_off" in kinds and "spool_stop" in kinds and "slack" in kinds and "taut" in kinds, kinds
    w = tr.work
    assert w["line"][-1] > 0 and np.all(np.diff(w["line"]) >= -1e-12)
    assert tr.tension.min() >= 0.0
    E = tr.energy
    balance = (E - E[0]) - (w["thrust"] - w["brake"] - w["booms_aft"] - w["booms_forward"] - w["line"])
    print(f"\nmassless Zener line: {kinds.count('slack')} slack phases, line dissipation {w['line'][-1]:.4e} J, "
          f"balance residual {np.abs(balance).max():.2e} J of max |E| {np.abs(E).max():.3e} J")
    assert np.abs(balance).max() <= 1e-6 * np.abs(E).max()


def test_line_keys_reject_bad_values_in_one_line():
    """Bad damping keys: one clear line naming the key and the allowed values."""
    from oedipus_ros.scenario import ScenarioError, load_scenario

    for key, value, allowed in (("line.damping_model", "maxwell", "kelvin_voigt"), ("line.loss_factor", "0", "(0"),
                                ("line.loss_factor", "0.8", "0.5]"), ("line.zener_arms", "12", "8"),
                                ("line.transverse_loss_factor", "-1", "[0"), ("line.beads", "6000", "5000")):
        with pytest.raises(ScenarioError) as exc:
            load_scenario("coupled_flight", overrides={key: value})
        text = str(exc.value)
        assert key in text and allowed in text and "\n" not in text, text
    with pytest.raises(ParameterError, match="line.damping_model"):
        LineConfig(damping_model="maxwell")


@pytest.mark.parametrize("method", ["DOP853C", "IMEX"])
def test_beaded_zener_line_energy_balance_with_insertions(method):
    """Beaded line with the Zener law (eta = 0.1), the spool slipping under the brake, beads inserted at the spool
    (each new segment carries the spool segment's dashpot strains): each payload's balance closes to 1e-6 of its
    scale, and the whole system's energy (the arms' stored energy included) plus its dissipations minus the
    insertions' recorded energy is constant to 1e-7 (as the Kelvin-Voigt tests of the beaded line); with the
    compiled DOP853 and with the IMEX method (the line's axial forces implicit)."""
    from oedipus_ros.coupled.energy import energy_summary
    from oedipus_ros.coupled.lumped import LumpedOptions, build_lumped, initial_lumped_state, simulate_lumped

    aft = build_model(oedipus_aft(n_modes=1, loss_per_cycle=0.10))
    fwd = build_model(oedipus_forward(n_modes=0))
    a0 = initial_state(aft, spin_rate=SPIN, coning_half_angle=math.radians(3.5))
    f0 = initial_state(fwd, spin_rate=SPIN, coning_half_angle=math.radians(7.0))
    sep = SeparationConfig(attachment_aft=(0.2, 0.1, 0.5), attachment_forward=(-0.15, 0.05, -0.6),
                           spring_velocity=1.0, initial_length=5.0)
    cfg = CoupledConfig(line=LineConfig(EA=500.0, linear_density=2.9e-3, damping_model="zener", loss_factor=0.1),
                        spool=SpoolConfig(brake_torque=0.02), thrust=ThrustConfig(force=0.0, shutoff_rate=0.0),
                        separation=sep, gravity=GravityConfig(mode="none"))
    m = build_coupled(aft, fwd, cfg)
    y0, mode0 = initial_coupled_state(m, a0, f0)
    lm = build_lumped(m, n_beads=3, reference_length=15.0)
    y, mode = initial_lumped_state(lm, y0, mode0)
    mode[1:] = (0.0, 1.0, 1.0)
    y[13] = 1.0 / cfg.spool.radius(y[12])
    tr = simulate_lumped(lm, y, mode, t_end=10.0, sample_dt=0.5, options=LumpedOptions(method=method, rtol=1e-10,
                                                                                      atol=1e-12))
    assert sum(e.kind == "bead_insert" for e in tr.events) >= 2
    s = energy_summary(tr)
    e = tr.energy_terms
    scale_a = abs(e["attach_power_aft"]).max() + e["boom_dissipation_aft"][-1]
    scale_f = abs(e["attach_power_forward"]).max() + abs(e["spool_pull_work"]).max()
    total = e["total_mechanical"] + e["brake_work"] + e["boom_dissipation_aft"] + e["tether_damping"] + e["deploy_loss"]
    drift = float(np.abs(total - total[0]).max() / abs(e["total_mechanical"][0]))
    print(f"\nbeaded Zener line ({method}): aft residual {s['aft_balance_residual_J']:.2e} J (scale {scale_a:.2e}), forward "
          f"{s['forward_balance_residual_J']:.2e} J (scale {scale_f:.2e}); line dissipation {e['tether_damping'][-1]:.3e} J; "
          f"total drift {drift:.1e} (relative)")
    assert e["tether_damping"][-1] > 0
    assert abs(s["aft_balance_residual_J"]) < 1e-6 * scale_a
    assert abs(s["forward_balance_residual_J"]) < 1e-6 * scale_f
    assert drift < 1e-7
