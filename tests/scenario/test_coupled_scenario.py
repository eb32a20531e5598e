"""coupled_flight scenario, oedipus-sim run/calibrate-coupled, bad input, the stepping API, stick-slip."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from coupled_helpers import point_body
from oedipus_ros.cli.sim import main
from oedipus_ros.coupled import CoupledOptions, CoupledStepper, simulate_coupled
from oedipus_ros.coupled.calibrate import calibrate, deployment_end
from oedipus_ros.scenario import load_scenario, parse_set_args
from oedipus_ros.scenario.coupled_build import build_coupled_simulation


def test_coupled_flight_scenario_builds_with_the_stored_calibration():
    s = load_scenario("coupled_flight")
    assert s.coupled.enabled and not s.tether.enabled
    sim = build_coupled_simulation(s)
    start = s.flight.separation_start  # the file's default, whatever it is: the run starts there
    assert sim.t_end == pytest.approx(800.0 - start)
    assert sim.config.spool.brake_torque == s.spool.brake_torque
    assert sim.config.thrust.shutoff_rate == s.thrust.shutoff_rate
    assert sim.config.gravity.apogee_time == pytest.approx(448.0 - start)
    setup = sim.factory(sim.config)
    assert setup.model.na == 12 and setup.model.nf == 0  # aft 3 modes x 2 directions x 2 booms, forward rigid
    assert setup.model.reduced_mass == pytest.approx(131 * 84 / 215)


def test_the_files_defaults_as_a_whole_stop_the_spool_with_958_m_at_T448():
    """The file's separation_start, brake_torque and shutoff_rate together (whatever they are): a fresh run to the
    first spool stop meets the paper's end of separation, 958 m at T+448 s. A stale fit fails here: with the
    T+121 s values and the start moved to T+170 s the spool stops at T+496.7 s with 956.6 m. Bound 0.01 s and
    0.01 m (measured 1e-7 s and 3e-7 m: the stored values are rounded to 9-10 digits)."""
    s = load_scenario("coupled_flight")
    sim = build_coupled_simulation(s)
    t_stop, ell, _ = deployment_end(sim.factory(sim.config), sim.options)
    assert t_stop + s.flight.separation_start == pytest.approx(448.0, abs=0.01)
    assert ell == pytest.approx(958.0, abs=0.01)


def test_run_coupled_short_json_and_csv(tmp_path, capsys):
    out = tmp_path / "c.csv"
    # the test's own start and shut-off (the T+121 s calibration's rate, on the spool's rate), not the file's: the
    # thrust phase then ends at ~T+135 s, inside the 15 s window, whatever the file's calibration
    rc = main(["run", "coupled_flight", "--set", "flight.separation_start=121", "--set", "thrust.shutoff_rate=76.86",
               "--set", "thrust.shutoff_signal=spool_rate", "--set", "flight.end=136", "--set", "booms.n_modes=1",
               "--json", "--csv", str(out)])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert set(s) >= {"aft", "forward", "tether", "performance", "parameters"}
    assert s["tether"]["thrust_off_flight_time_s"] is not None  # thrust phase ends ~T+135 s
    with out.open() as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    for col in ("tension_N", "deployed_length_m", "line_angle_rad", "aft_deviation_rad", "forward_coning_half_angle_rad"):
        assert col in head
    assert len(rows) == 1 + int(15 / 0.5) + 1


def test_run_coupled_prints_both_payloads_and_the_tether(capsys):
    assert main(["run", "coupled_flight", "--set", "flight.separation_start=121", "--set", "flight.end=126",
                 "--set", "booms.n_modes=0"]) == 0
    text = capsys.readouterr().out
    assert "aft payload" in text and "forward payload" in text and "tether:" in text and "line angle" in text


@pytest.mark.parametrize("override,key", [
    ("spool.brake_torque=-1", "spool.brake_torque"),
    ("line.EA=0", "line.EA"),
    ("gravity.mode=sideways", "gravity.mode"),
    ("coupled.forward_coning_deg=90", "coupled.forward_coning_deg"),
    ("separation.attachment_aft=[0,0,9]", "separation.attachment_aft"),
])
def test_bad_coupled_values_are_refused_naming_the_key(override, key, capsys):
    assert main(["run", "coupled_flight", "--set", override]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err


def test_coupled_needs_the_aft_preset(capsys):
    assert main(["run", "coupled_flight", "--set", "payload.preset=forward"]) == 2
    assert "coupled.enabled" in capsys.readouterr().err


def test_spool_inertia_larger_than_forward_payload_is_refused():
    from oedipus_ros.coupled import CoupledConfig, SpoolConfig, build_coupled
    from oedipus_ros.errors import ParameterError

    with pytest.raises(ParameterError, match="spool.inertia"):
        build_coupled(point_body("a", 131.0), point_body("f", 84.0, inertia=0.005),
                      CoupledConfig(spool=SpoolConfig(inertia=0.01)))


def _rigid_sim(**extra):
    sets = ["booms.n_modes=0", *[f"{k}={v}" for k, v in extra.items()]]
    return build_coupled_simulation(load_scenario("coupled_flight", overrides=parse_set_args(sets)))


def test_calibration_root_finding_meets_its_targets():
    """The calibration machinery (root finding on two deployment targets), on short targets so it is quick."""
    sim = _rigid_sim()
    opts = CoupledOptions(rtol=1e-9, atol=1e-11)
    cal = calibrate(sim.factory, sim.config, options=opts, target_time=60.0, target_length=200.0, guess=(0.3, 60.0))
    assert cal.success
    assert cal.stop_time == pytest.approx(60.0, abs=1e-6)
    assert cal.stop_length == pytest.approx(200.0, abs=1e-6)
    # independent of the solver: a fresh run with the returned values hits the targets
    import dataclasses

    cfg = dataclasses.replace(sim.config, spool=dataclasses.replace(sim.config.spool, brake_torque=cal.brake_torque),
                              thrust=dataclasses.replace(sim.config.thrust, shutoff_rate=cal.shutoff_rate))
    t_stop, ell, _ = deployment_end(sim.factory(cfg), opts)
    assert t_stop == pytest.approx(60.0, abs=1e-5) and ell == pytest.approx(200.0, abs=1e-5)


def test_stepper_matches_the_whole_run():
    """Regression/consistency: advancing in 0.5 s steps (mode carried across steps) = one whole run, to the
    tolerance, through the thrust shut-off and the initial slack/taut events."""
    sim = _rigid_sim()
    s = sim.factory(sim.config)
    opts = CoupledOptions(rtol=1e-11, atol=1e-13)
    whole = simulate_coupled(s.model, s.y0, s.mode0, t_end=20.0, sample_dt=0.5, options=opts)
    st = CoupledStepper(s.model, s.y0, s.mode0, options=opts)
    ys = [st.advance_to(0.5 * k).y[-1] for k in range(1, 41)]
    assert [e.kind for e in st.events] == [e.kind for e in whole.events]
    scale = np.maximum(np.abs(whole.y[1:]).max(0), 1e-3)
    assert np.abs((np.array(ys) - whole.y[1:]) / scale).max() < 1e-6


def test_brake_stick_slip_holds_within_capacity():
    """While stuck the spool rate is exactly 0 and the holding torque within the brake's capacity; while slipping
    after the thrust the brake work grows at tau_b |sigma|."""
    sim = _rigid_sim(**{"spool.brake_torque": 1.5, "thrust.shutoff_rate": 30.0})
    s = sim.factory(sim.config)
    tr = simulate_coupled(s.model, s.y0, s.mode0, t_end=30.0, sample_dt=0.1, options=CoupledOptions(rtol=1e-10, atol=1e-12))
    kinds = [e.kind for e in tr.events]
    assert "spool_stop" in kinds
    stuck = tr.modes[:, 2] == 0
    assert stuck.any()
    assert np.all(tr.spool_rate[stuck] == 0.0)
    tau = sim.config.spool.brake_torque
    H = np.array([s.model.holding_torque(t, y, m) for t, y, m in zip(tr.t[stuck], tr.y[stuck], tr.modes[stuck])])
    assert np.all(np.abs(H) <= tau * (1 + 1e-9))
    slip = (tr.modes[:, 2] != 0) & (tr.modes[:, 3] == 1)
    assert np.all(np.sign(tr.spool_rate[slip]) == tr.modes[slip, 2])


def test_single_payload_build_refuses_a_coupled_scenario():
    from oedipus_ros.scenario import ScenarioError, build

    with pytest.raises(ScenarioError, match="coupled.enabled"):
        build(load_scenario("coupled_flight"))


def test_sweep_core_runner_runs_the_coupled_flight():
    """A sweep case of the coupled scenario runs the coupled model and reports the aft payload's history (and,
    with the energy bookkeeping, the forward's and the energy bookkeeping: the case runs on the lumped-line kernel with
    N = 0, the massless line with its taut/slack switch inside the right-hand side instead of an event, so
    the histories agree to the integrator's tolerance, not to the last digit)."""
    from oedipus_ros.sweep.run import CaseTask, run_core

    s = load_scenario("coupled_flight", overrides=parse_set_args(["flight.separation_start=121", "flight.end=126",
                                                                  "booms.n_modes=0"]))
    h = run_core(CaseTask("c0", 0, {}, s.to_flat(), str(s.source), (126.0,)))
    sim = build_coupled_simulation(s)
    tr = sim.run()
    assert h.flight_time[0] == 121.0 and h.flight_time[-1] == pytest.approx(126.0)
    np.testing.assert_allclose(h.coning, tr.aft.coning, rtol=0, atol=1e-8)
    np.testing.assert_allclose(h.forward[1], tr.forward.coning, rtol=0, atol=1e-7)
