"""tether.history_csv is a tether profile (oedipus_ros.tether.history): the core (runner: core,
oedipus-sim, the sweep) and the tether node apply the same tension for the same file."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message

from graph_probe import TYPES, probe_factory
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.scenario import ScenarioError, build, load_scenario
from oedipus_ros.tether import TensionHistory
from oedipus_ros.errors import ParameterError

ROWS = "flight_time_s,tension_N\n121,0.5\n126,2.0\n128.2,1.5\n200,1.5\n"


def _scenario(tmp_path, text=ROWS, **extra):
    csv = tmp_path / "tension.csv"
    csv.write_text(text)
    return load_scenario("aft_tether", overrides={"flight.end": "131", "tether.history_csv": str(csv), **extra})


def test_core_and_tether_node_give_the_same_force_for_a_history_file(tmp_path):
    sc = _scenario(tmp_path)
    store: list = []
    assert run_mission(sc, extra_nodes=probe_factory(store)).ok
    node = []
    for b in store[0].raw["tether_force"]:
        m = deserialize_message(b, TYPES["tether_force"])
        node.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.vector.x, m.vector.y, m.vector.z))
    node = np.array(node)
    sim = build(sc)
    segs = sim.tether.segments(0.0, sim.t_end)
    # the core's piecewise-constant magnitude at every step the node published (stamp = step start)
    t_node = node[:, 0] - sim.flight_time_offset
    core = np.array([next(s.params[0] for s in segs if s.t_start - 1e-9 <= t < s.t_end - 1e-9) for t in t_node])
    np.testing.assert_allclose(np.linalg.norm(node[:, 1:], axis=1), core, rtol=1e-12, atol=1e-15)
    # and both are the CSV's linear interpolation at the step midpoints (independent of the code)
    mid = node[:, 0] + 0.5 * sc.graph.step
    np.testing.assert_allclose(core, np.interp(mid, [121, 126, 128.2, 200], [0.5, 2.0, 1.5, 1.5]), rtol=1e-12)
    assert len(node) == round((131 - 121) / sc.graph.step)


def test_core_no_longer_ignores_the_history(tmp_path):
    """A history equal to the two-level tension reproduces the two-level run; a zero history the
    untethered one; a different history changes the motion (it used to be ignored by the core)."""
    base = build(load_scenario("aft_tether", overrides={"flight.end": "131"})).run()
    same = build(_scenario(tmp_path, "flight_time_s,tension_N\n100,1.0\n500,1.0\n")).run()
    np.testing.assert_allclose(same.h_inertial, base.h_inertial, rtol=0, atol=1e-12)
    free = build(load_scenario("aft_tether", overrides={"flight.end": "131", "tether.enabled": "false"})).run()
    zero = build(_scenario(tmp_path, "flight_time_s,tension_N\n100,0\n500,0\n")).run()
    np.testing.assert_allclose(zero.h_inertial, free.h_inertial, rtol=0, atol=1e-12)
    other = build(_scenario(tmp_path)).run()
    assert np.abs(other.h_inertial - base.h_inertial).max() > 1e-3 * np.linalg.norm(base.h_inertial[0])


@pytest.mark.parametrize(("text", "fragment"), [
    ("time,force\n1,2\n3,4\n", "flight_time_s, tension_N"),
    ("flight_time_s,tension_N\n130,1\n125,1\n", "increase"),
    ("flight_time_s,tension_N\n121,-1\n130,1\n", ">= 0"),
])
def test_bad_history_is_a_scenario_error_naming_key_and_file(tmp_path, text, fragment):
    with pytest.raises(ScenarioError) as ei:
        build(_scenario(tmp_path, text))
    msg = str(ei.value)
    assert "tether.history_csv" in msg and str(tmp_path / "tension.csv") in msg and fragment in msg


def test_held_segments_cover_the_span_on_the_step_grid():
    h = TensionHistory(np.array([0.0, 10.0]), np.array([0.0, 10.0]), hold_step=0.5)
    segs = h.held_segments(0.0, 3.2)
    assert segs[0][0] == 0.0 and segs[-1][1] == 3.2
    assert all(a[1] == b[0] for a, b in zip(segs, segs[1:]))
    np.testing.assert_allclose([s[2] for s in segs], 0.25 + 0.5 * np.arange(7))  # F = t at the midpoints
    flat = TensionHistory(np.array([0.0, 100.0]), np.array([1.0, 1.0]), hold_step=0.5)
    assert len(flat.held_segments(1.0, 50.0)) == 1  # equal neighbours merged
    with pytest.raises(ParameterError):
        TensionHistory(np.array([0.0]), np.array([1.0]), hold_step=0.5)
