"""Node behaviour: tether tension history, flight phases, tension drop at separation end."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from std_msgs.msg import String

from graph_probe import TYPES, probe_factory
from oedipus_ros.graph.mission import run_mission
from oedipus_ros.ros import qos, topics
from oedipus_ros.errors import ScenarioError
from oedipus_ros.scenario import load_scenario


def _forces(raw):
    out = []
    for b in raw["tether_force"]:
        m = deserialize_message(b, TYPES["tether_force"])
        out.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.vector.x, m.vector.y, m.vector.z))
    return np.array(out)


def test_tension_history_csv_is_interpolated_at_step_midpoints(tmp_path):
    csv = tmp_path / "tension.csv"
    csv.write_text("flight_time_s,tension_N\n121,0.5\n131,1.5\n200,1.5\n")
    store: list = []
    sc = load_scenario("aft_tether", overrides={"flight.end": "131", "tether.history_csv": str(csv)})
    assert run_mission(sc, extra_nodes=probe_factory(store)).ok
    f = _forces(store[0].raw)
    mid = f[:, 0] + 0.25
    np.testing.assert_allclose(np.linalg.norm(f[:, 1:], axis=1), np.interp(mid, [121, 131, 200], [0.5, 1.5, 1.5]),
                               rtol=1e-12)
    # direction: theta = 7 deg from inertial Z
    np.testing.assert_allclose(f[:, 3] / np.linalg.norm(f[:, 1:], axis=1), np.cos(np.radians(7.0)), rtol=1e-12)


@pytest.mark.parametrize(("text", "fragment"), [
    ("time,force\n1,2\n3,4\n", "flight_time_s, tension_N"),
    ("flight_time_s,tension_N\n130,1\n125,1\n", "increase"),
    ("flight_time_s,tension_N\n121,-1\n130,1\n", ">= 0"),
])
def test_bad_tension_history_names_the_file(tmp_path, text, fragment):
    csv = tmp_path / "bad.csv"
    csv.write_text(text)
    # refused when the scenario is validated (tether.history_csv is read then), before any node starts
    with pytest.raises(ScenarioError) as ei:
        load_scenario("aft_tether", overrides={"flight.end": "131", "tether.history_csv": str(csv)})
    assert str(csv) in str(ei.value) and fragment in str(ei.value)


def test_phases_and_tension_drop_at_separation_end():
    phases: list[str] = []

    def extra(ctx, params, ns):
        store: list = []
        nodes = probe_factory(store)(ctx, params, ns)
        nodes[0].create_subscription(String, topics.PHASE, lambda m: phases.append(m.data), qos.PHASE)
        extra.store = store
        return nodes

    sc = load_scenario("aft_tether", overrides={"flight.separation_end": "131", "flight.end": "136"})
    assert run_mission(sc, extra_nodes=extra).ok
    assert phases == ["separation", "separation_complete", "end"]
    f = _forces(extra.store[0].raw)
    mag = np.linalg.norm(f[:, 1:], axis=1)
    np.testing.assert_allclose(mag[f[:, 0] < 131 - 1e-9], 1.0, rtol=1e-12)
    assert np.all(mag[f[:, 0] >= 131 - 1e-9] == 0.0) and (f[:, 0] >= 131 - 1e-9).sum() == 10
