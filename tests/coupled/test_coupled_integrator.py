"""The compiled integrator (method DOP853C, ``stepping/dop853.py``) on the coupled system, and its events.

Independent references: the analytic elastic bounce of two point masses (free
flight until the line goes taut, then simple harmonic motion at
omega^2 = EA / (ell mu) for half a period, then free flight), for the taut and
slack event times; the events' definitions written out here in Python from the
model's own quantities (strain gate EA eps from the line state, spool rate, the brake's
holding torque, deployed length) for the compiled event values and for the located roots;
scipy's ``solve_ivp`` DOP853 with its own event location (an independent
implementation) and a much tighter run, through every event kind of the coupled
flight (thrust shut-off, spool stop, brake slip, taut, slack).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from coupled_helpers import relative_state, separation, two_point_masses
from oedipus_ros.coupled import CoupledConfig, CoupledOptions, SeparationConfig, SpoolConfig, ThrustConfig, simulate_coupled
from oedipus_ros.errors import IntegrationError
from oedipus_ros.coupled import system as _system
from oedipus_ros.coupled.flight import oedipus_flight
from oedipus_ros.coupled.kernel import SLIP_MARGIN, SPOOL_STOP_RATE, massless_events, massless_rhs

KINDS = {"thrust_off", "spool_stop", "spool_slip", "slack", "taut"}


@pytest.fixture(scope="module")
def flight():
    # Off-axis attachments, a strong brake so that the spool stops, slips and sticks again, gravity gradient on:
    # every event kind within 16 s of the separation.
    cfg = CoupledConfig(separation=SeparationConfig(attachment_aft=(0.2, 0.1, 0.5), attachment_forward=(-0.15, 0.05, -0.6)),
                        spool=SpoolConfig(brake_torque=1.5), thrust=ThrustConfig(shutoff_rate=30.0))
    return oedipus_flight(cfg)


def _python_event(model, kind: str, t: float, y, mode) -> float:  # noqa: ANN001
    """The event ``kind``'s function at (t, y) in ``mode``, written out from the model's quantities."""
    cf = model.config
    if kind in ("taut", "slack"):
        return float(model.line(t, y, mode)[17])  # EA eps
    if kind == "thrust_off":
        return float(y[13] - cf.thrust.shutoff_rate)
    if kind == "spool_stop":  # past zero by the stop's rate tolerance, toward the other direction
        return float(y[13] + mode[2] * SPOOL_STOP_RATE)
    if kind == "spool_slip":
        # the slip side of the brake's hysteresis
        return float(cf.spool.brake_torque * (1.0 + SLIP_MARGIN) - abs(model.holding_torque(t, y, mode)))
    return float(y[12] - cf.spool.total_length)


def _python_watched(model, mode) -> dict[str, float]:  # noqa: ANN001
    """kind -> direction of the events watched in ``mode`` (the rules of coupled/system.py's docstring)."""
    J = model.config.spool.inertia
    out = {("slack" if mode[0] else "taut"): -1.0 if mode[0] else 1.0}
    if mode[1] and J > 0:
        out["thrust_off"] = 1.0
    if mode[3] and J > 0:
        if mode[2] != 0:
            out["spool_stop"] = -mode[2]
        else:
            out["spool_slip"] = -1.0
    out["spool_empty"] = 1.0
    return out


def _recorded(monkeypatch):
    """Record (kind, t, value of that event's function at the event state, before the switch)."""
    rec = []
    switch = _system.CoupledSystem.switch

    def spy(self, kind, t, y):  # noqa: ANN001, ANN202
        rec.append((kind, t, _python_event(self.model, kind, t, y.copy(), np.array(self.mode()))))
        return switch(self, kind, t, y)

    monkeypatch.setattr(_system.CoupledSystem, "switch", spy)
    return rec


def test_compiled_is_the_default():
    assert CoupledOptions().method == "DOP853C"
    with pytest.raises(Exception, match="DOP853C"):
        CoupledOptions(method="Euler")


def test_taut_and_slack_event_times_match_the_analytic_bounce():
    """Point masses separating at v0 from d0 < ell, the spool stuck: taut at (ell - d0) / v0, slack again half a
    period pi / omega later (omega^2 = EA / (ell mu)), then free flight at -v0."""
    EA, ell, d0, v0 = 2e4, 10.0, 9.0, 1.0
    m = two_point_masses(EA=EA)
    y0 = relative_state(m, [0, 0, d0], [0, 0, v0], ell)
    mu = m.reduced_mass
    t_taut = (ell - d0) / v0
    t_slack = t_taut + math.pi / math.sqrt(EA / (ell * mu))
    tr = simulate_coupled(m, y0, np.array([0.0, 0.0, 0.0, 1.0]), t_end=t_slack + 1.0, sample_dt=0.05,
                          options=CoupledOptions(rtol=1e-10, atol=1e-12))
    assert [e.kind for e in tr.events] == ["taut", "slack"]
    assert abs(tr.events[0].t - t_taut) <= 1e-12 * t_taut
    assert abs(tr.events[1].t - t_slack) <= 1e-9 * t_slack
    after = tr.t > t_slack
    d = separation(tr)[after, 2]
    np.testing.assert_allclose(d, ell - v0 * (tr.t[after] - t_slack), rtol=1e-9)


def test_compiled_event_values_are_the_python_event_functions(flight):
    """The compiled event functions (on the work the right-hand side leaves) = the events written out in
    Python from the model's quantities, and the events watched (activity, direction) = the docstring's
    rules, for every mode, at states of a run."""
    m = flight.model
    tr = simulate_coupled(m, flight.y0, flight.mode0, t_end=4.0, sample_dt=0.5)
    g = np.empty(5)
    n = 0
    for mode in ([1, 1, 1, 0], [0, 1, 1, 0], [1, 0, 1, 1], [1, 0, -1, 1], [1, 0, 0, 1], [0, 0, 0, 1]):
        mode = np.array(mode, dtype=float)
        system = _system.CoupledSystem(m, mode)
        active, direction = system.watched(flight.y0)
        expected = _python_watched(m, mode)
        assert int(active.sum()) == len(expected)
        work, dy = system.work_for(flight.y0), np.empty(m.n_state)
        for t, y in zip(tr.t, tr.y):
            massless_rhs(t, y, system.p, work, dy)
            massless_events(t, y, system.p, work, g)
            for j in np.flatnonzero(active):
                kind = system.kind(int(j))
                assert direction[j] == expected[kind]
                assert g[j] == pytest.approx(_python_event(m, kind, t, y, mode), rel=1e-12, abs=1e-12)
                n += 1
    assert n > 100


def test_compiled_loop_agrees_with_solve_ivp_through_every_event_kind(flight, monkeypatch):
    """DOP853C and solve_ivp's DOP853 at rtol 1e-11: the same events, event times within 1e-9 s of each other
    and both within the tolerance of a run at rtol 1e-13 (the compiled one's the closer); states likewise; the
    located roots are zeros of the Python event functions."""
    rec = _recorded(monkeypatch)
    m = flight.model
    runs = {}
    for name, opts in (("compiled", CoupledOptions(rtol=1e-11, atol=1e-13)),
                       ("scipy", CoupledOptions(method="DOP853", rtol=1e-11, atol=1e-13)),
                       ("reference", CoupledOptions(rtol=1e-13, atol=1e-14))):
        runs[name] = simulate_coupled(m, flight.y0, flight.mode0, t_end=16.0, sample_dt=0.5, options=opts)
    c, s, ref = runs["compiled"], runs["scipy"], runs["reference"]
    kinds = [e.kind for e in c.events]
    assert set(kinds) == KINDS, kinds
    assert kinds == [e.kind for e in s.events] == [e.kind for e in ref.events]
    tc, ts, tref = (np.array([e.t for e in r.events]) for r in (c, s, ref))
    assert np.abs(tc - ts).max() <= 1e-9
    assert np.abs(tc - tref).max() <= 1e-10
    assert np.abs(ts - tref).max() <= 1e-9
    assert np.abs(tc - tref).max() <= np.abs(ts - tref).max()
    assert [e.mode for e in c.events] == [e.mode for e in s.events]
    scale = np.maximum(np.abs(ref.y).max(0), 1e-3)
    assert c.y.shape == s.y.shape == ref.y.shape
    assert (np.abs(c.y - ref.y) / scale).max() <= 1e-7
    assert (np.abs(s.y - ref.y) / scale).max() <= 1e-7
    # each root: the event's own function vanishes there (gate EA eps in N, rates in rad/s, torque in N m)
    assert len(rec) == 3 * len(kinds)
    for kind, _t, value in rec:
        assert abs(value) <= (1e-9 if kind in ("slack", "taut") else 1e-11), (kind, value)


def test_compiled_loop_takes_as_many_evaluations_as_scipys_dop853(flight):
    """Same method, same controller: the compiled loop's evaluation count is scipy's to a few per cent (its
    steps land on the output times instead of interpolating, and its event location re-integrates)."""
    m = flight.model
    c = simulate_coupled(m, flight.y0, flight.mode0, t_end=16.0, sample_dt=0.5, options=CoupledOptions(rtol=1e-9, atol=1e-11))
    s = simulate_coupled(m, flight.y0, flight.mode0, t_end=16.0, sample_dt=0.5,
                         options=CoupledOptions(method="DOP853", rtol=1e-9, atol=1e-11))
    assert abs(c.n_rhs - s.n_rhs) <= 0.05 * s.n_rhs, (c.n_rhs, s.n_rhs)


def test_a_diverging_state_is_reported_with_its_time(flight):
    y0 = flight.y0.copy()
    y0[3] = np.nan
    with pytest.raises(IntegrationError, match="DOP853C.*non-finite"):
        simulate_coupled(flight.model, y0, flight.mode0, t_end=1.0, sample_dt=0.5)


#: An off-axis aft end, a strong brake, the thrust off after 30 rad/s: at t = 2 s the payloads still separate.
_AT_REST = CoupledConfig(separation=SeparationConfig(attachment_aft=(0.2, 0.1, 0.5)),
                         spool=SpoolConfig(brake_torque=1.5), thrust=ThrustConfig(shutoff_rate=30.0))
_SLIPPING = np.array([1.0, 0.0, 1.0, 1.0])


def _spool_at_rest(excess: float):  # noqa: ANN202
    """The flight of :data:`_AT_REST` at t = 2 s with the spool's rate set to 0 (what a stop's switch does), and
    the same flight with a brake torque its holding torque H there exceeds by ``excess`` (relative):
    (that flight, t, y, H)."""
    base = oedipus_flight(_AT_REST)
    tr = simulate_coupled(base.model, base.y0, base.mode0, t_end=2.0, sample_dt=1.0)
    t, y = float(tr.t[-1]), tr.y[-1].copy()
    y[13] = 0.0
    H = base.model.holding_torque(t, y, _SLIPPING)
    assert abs(H) > 0
    flight = oedipus_flight(dataclasses.replace(_AT_REST, spool=SpoolConfig(brake_torque=abs(H) / (1.0 + excess))))
    assert flight.model.holding_torque(t, y, _SLIPPING) == pytest.approx(H, rel=1e-15)
    return flight, t, y, H


@pytest.mark.parametrize("excess, sticks", [(1e-12, True), (1e-6, False)])
def test_a_spool_stop_at_the_brake_torque_within_rounding_sticks(excess, sticks):
    """At a spool stop the brake holds when the line's torque equals its own to rounding (a spool creeping to
    rest, as on a line without a rate term, reaches the stop with |holding| = brake (1 + 1e-13)); a real
    excess (1e-6 relative here) keeps it slipping. Before the margin the first case stayed slipping at rate 0,
    so the stop fired again at the same instant until the run failed as chattering."""
    flight, t, y, _ = _spool_at_rest(excess)
    system = _system.CoupledSystem(flight.model, _SLIPPING)
    system.switch("spool_stop", t, y)
    assert y[13] == 0.0
    assert (system.mode()[2] == 0.0) is sticks


def test_a_spool_stuck_within_rounding_of_the_brake_slips_when_the_pull_rises():
    """The brake's hysteresis, seen from the stuck side: a spool that stuck with its holding torque a rounding
    above the brake's (|H| = brake (1 + 1e-12), accepted by the stick test) must slip as soon as the line's pull
    grows, here at once (the payloads still separate, so a stuck spool stretches the line). With one threshold
    the slip watch (brake - |H|, falling) started below zero, so the first rise of the pull went unseen and the
    stuck spool held the stretched line until a later oscillation brought |H| back across."""
    flight, t, y, _ = _spool_at_rest(1e-12)
    system = _system.CoupledSystem(flight.model, _SLIPPING)
    system.switch("spool_stop", t, y)
    assert system.mode()[2] == 0.0  # stuck, within the rounding band
    run = simulate_coupled(flight.model, y, np.array(system.mode()), t0=t, t_end=t + 5.0, sample_dt=0.01,
                           stop_at="spool_slip")
    slips = [e for e in run.events if e.kind == "spool_slip"]
    assert slips, [(e.kind, e.t) for e in run.events]
    assert slips[0].t - t < 1e-3, slips[0].t - t
    line_pull_limit = flight.model.config.spool.brake_torque / flight.model.config.spool.radius(float(y[12]))
    assert run.tension.max() < 1.01 * line_pull_limit, (run.tension.max(), line_pull_limit)


def test_a_slip_that_ends_at_the_instant_it_began_is_a_stick():
    """A spool stop at the very instant its slip began (the pull fell back below the brake within rounding of
    that time) leaves the spool stuck whatever |H| says: it never moved. The same stop a moment later, with
    the same excess of 1e-6 over the brake, slips again."""
    flight, t, y, H = _spool_at_rest(1e-6)
    stuck = np.array([1.0, 0.0, 0.0, 1.0])
    for later, sticks in ((0.0, True), (1e-6, False)):
        system = _system.CoupledSystem(flight.model, stuck)
        system.switch("spool_slip", t, y)
        assert system.mode()[2] == -np.sign(H)
        system.switch("spool_stop", t + later, y)
        assert (system.mode()[2] == 0.0) is sticks
