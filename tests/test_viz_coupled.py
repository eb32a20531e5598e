"""The coupled two-payload scene (oedipus_ros.viz.coupled) against the coupled core.

Reference: the coupled kernel's own attachment points pa = r_a + R_a rho_a and
pf = r_f + R_f rho_f (:func:`oedipus_ros.coupled.kernel.line_state`, entries 11:17),
computed from the same state vector; the drawing code never calls the kernel.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from oedipus_ros.scenario import load_scenario
from oedipus_ros.scenario.coupled_build import build_coupled_simulation
from oedipus_ros.viz import VizError
from oedipus_ros.viz.cdr import encode_marker_array
from oedipus_ros.viz.coupled import centres_from_state, coupled_samplers, coupled_scene, describe_coupled
from oedipus_ros.viz.markers import TEXT

SCHEMA = Path(__file__).resolve().parents[1] / "msgs_json" / "topics" / "markers.json"


@pytest.fixture(scope="module")
def coupled():
    cs = build_coupled_simulation(load_scenario("coupled_flight"))
    setup = cs.factory(cs.config)
    m = setup.model
    samplers = coupled_samplers(m, field=cs.field)
    return m, setup, samplers


def _states(m, y):
    out = []
    for sl, pm, c in zip((m.aft_slice, m.forward_slice), (m.aft, m.forward), centres_from_state(y)):
        v = y[sl]
        n = pm.n
        out.append({"quat": v[0:4], "q": v[7:7 + n], "momentum": (1.0, 2.0, 30.0), "centre": c,
                    "tether_force": (0.0, 0.0, -5.0)})
    return tuple(out)


def _random_states(m, setup, rng):
    """The separation state and states with random attitudes, modal coordinates and centres ~1 km apart."""
    yield setup.y0.copy()
    for _ in range(4):
        y = setup.y0.copy()
        for sl, pm in ((m.aft_slice, m.aft), (m.forward_slice, m.forward)):
            q = rng.normal(size=4)
            y[sl.start:sl.start + 4] = q / np.linalg.norm(q)
            y[sl.start + 7:sl.start + 7 + pm.n] = 1e-2 * rng.normal(size=pm.n)
        y[0:3] = rng.normal(scale=300.0, size=3)
        y[6:9] = y[0:3] + rng.normal(scale=500.0, size=3)
        yield y


@pytest.mark.parametrize("scale", [1.0, 0.01])
def test_tether_line_ends_are_the_cores_attachment_points(coupled, scale):
    m, setup, samplers = coupled
    rng = np.random.default_rng(7)
    for y in _random_states(m, setup, rng):
        ls = m.line(0.0, y, setup.mode0)
        pa, pf = ls[11:14], ls[14:17]
        ca, cf = centres_from_state(y)
        sc = coupled_scene(samplers, _states(m, y), t=130.0, separation_scale=scale, magnification=1.0)
        # drawn = s c + (p - c): at s = 1 the core's points themselves, to 1e-9 m over ~1 km
        np.testing.assert_allclose(sc.line[0], pa - (1.0 - scale) * ca, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sc.line[1], pf - (1.0 - scale) * cf, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sc.aft.origin, scale * ca, rtol=0, atol=1e-12)
        np.testing.assert_allclose(sc.forward.origin, scale * cf, rtol=0, atol=1e-12)
        if scale == 1.0:  # the drawn line length is the core's distance L
            assert abs(np.linalg.norm(sc.line[1] - sc.line[0]) - ls[0]) < 1e-9


def test_coupled_markers_validate_and_state_the_scale(coupled):
    import jsonschema
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import MarkerArray

    from test_viz import _to_dict

    m, setup, samplers = coupled
    y = next(_random_states(m, setup, np.random.default_rng(1)))
    specs = describe_coupled(coupled_scene(samplers, _states(m, y), t=121.0, separation_scale=0.01))
    names = {s.ns.split("/")[0] for s in specs}
    assert names == {"aft", "forward", "tether"}
    texts = [s.text for s in specs if s.kind == TEXT]
    assert len(texts) == 2 and all("line x0.01" in t for t in texts)
    keys = [(s.ns, s.id) for s in specs]
    assert len(keys) == len(set(keys))  # Foxglove/RViz identity: no two markers share ns and id
    schema = json.loads(SCHEMA.read_text().replace("{ns}", "(aft|forward)"))
    msg = deserialize_message(encode_marker_array(specs, frame="inertial"), MarkerArray)
    jsonschema.Draft202012Validator(schema).validate(_to_dict(msg))
    tether = [mk for mk in msg.markers if mk.ns == "tether"]
    assert len(tether) == 1 and len(tether[0].points) == 2


def test_separation_scale_out_of_range_is_refused(coupled):
    m, setup, samplers = coupled
    for bad in (0.0, -1.0, 1.5, float("nan")):
        with pytest.raises(VizError, match="viz.separation_scale"):
            coupled_scene(samplers, _states(m, setup.y0), t=121.0, separation_scale=bad)
