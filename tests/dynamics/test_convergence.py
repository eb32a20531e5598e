"""Convergence studies: mode count and integrator tolerance (aft_tether_damped), and the
rigid-boom reduction of the forward payload.

A converged answer must not move when the discretisation is refined: 3 -> 5
clamped-free modes per direction, and rtol 1e-10 -> 1e-12. The forward
scenario replaces its stiff booms (421 rad/s vs 4.46 rad/s spin) by rigid ones;
that is justified only if the flexible model gives the same answer.
"""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.scenario import build, load_scenario


def _final(name: str, **overrides: str):
    sim = build(load_scenario(name, overrides=overrides))
    tr = sim.run()
    return np.degrees(tr.coning[-1]), np.degrees(tr.deviation[-1]), tr


@pytest.fixture(scope="module")
def baseline():
    return _final("aft_tether_damped")


def test_mode_count_3_to_5_changes_coning_at_T800_by_less_than_0p1_deg(baseline):
    c3, d3, _ = baseline
    c5, d5, _ = _final("aft_tether_damped", **{"booms.n_modes": "5"})
    assert abs(c5 - c3) < 0.1
    assert abs(d5 - d3) < 0.1
    # and the run really grows the coning (the test is about a non-trivial quantity)
    assert c3 > 7.0


def test_tightening_tolerances_changes_coning_by_less_than_0p1_deg(baseline):
    c, d, _ = baseline
    ct, dt, _ = _final("aft_tether_damped", **{"integrator.rtol": "1e-12", "integrator.atol": "1e-14"})
    assert abs(ct - c) < 0.1 and abs(dt - d) < 0.1
    ce, de, _ = _final("aft_tether_damped", **{"integrator.method": "DOP853", "integrator.rtol": "1e-9",
                                                "integrator.atol": "1e-11"})
    assert abs(ce - c) < 0.1 and abs(de - d) < 0.1


def test_forward_rigid_booms_match_flexible_booms():
    over = {"flight.end": "151"}
    _, _, rigid = _final("forward_tether", **over)
    _, _, flex = _final("forward_tether", **over, **{"booms.n_modes": "1"})
    assert rigid.n == 0 and flex.n == 4
    assert np.abs(np.degrees(rigid.deviation - flex.deviation)).max() < 1e-3
    assert np.abs(np.degrees(rigid.coning - flex.coning)).max() < 1e-3
