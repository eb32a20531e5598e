"""The start of separation as an input of the coupled flight: the apogee stays at its flight time.

References: the ballistic arc R(t) = R_apo - g_apo (t - t_apo)^2 / 2 of the model (docs/COUPLED.md),
g_apo = mu / R_apo^2 computed here from the constants, and the paper's apogee T+448 s; the
paper-replay scenarios keep the paper's T+121 s.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from oedipus_ros.cli.sim import main as sim_main
from oedipus_ros.coupled.config import MU_EARTH, R_EARTH
from oedipus_ros.coupled.kernel import gravity_k
from oedipus_ros.scenario import load_scenario
from oedipus_ros.scenario.coupled_build import build_coupled_simulation


@pytest.mark.parametrize("start", [121.0, 185.0, 225.0])
def test_the_gravity_arc_has_its_apogee_at_T448_whatever_the_start(start):
    sim = build_coupled_simulation(load_scenario("coupled_flight", overrides={"flight.separation_start": start}))
    p = sim.factory(sim.config).model.params
    t = np.linspace(0.0, 800.0 - start, 20001)
    k = np.array([gravity_k(float(x), p) for x in t])
    # k = mu / R^3 is smallest where R is largest: the apogee
    assert t[int(np.argmin(k))] + start == pytest.approx(448.0, abs=0.05)
    g = MU_EARTH / (R_EARTH + 512e3) ** 2
    assert sim.config.gravity.altitude(0.0) == pytest.approx(512e3 - 0.5 * g * (448.0 - start) ** 2, rel=1e-12)


def test_the_run_summary_gives_the_altitude_at_the_start(capsys):
    assert sim_main(["run", "coupled_flight", "--set", "flight.separation_start=185", "--set", "flight.end=186",
                     "--json"]) == 0
    fl = json.loads(capsys.readouterr().out)["flight"]
    g = MU_EARTH / (R_EARTH + 512e3) ** 2
    assert fl["separation_start_flight_time_s"] == 185.0
    assert fl["apogee_flight_time_s"] == 448.0
    assert fl["altitude_at_separation_start_m"] == pytest.approx(512e3 - 0.5 * g * 263.0**2, rel=1e-12)
    assert math.isclose(fl["altitude_at_separation_start_m"] / 1e3, 221.0, abs_tol=0.1)


@pytest.mark.parametrize("name", ["aft_free", "aft_tether", "aft_tether_damped", "forward_tether"])
def test_the_paper_replay_scenarios_keep_T121(name):
    assert load_scenario(name).flight.separation_start == 121.0
