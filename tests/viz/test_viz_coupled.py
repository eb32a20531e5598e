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
from oedipus_ros.errors import ParameterError
from oedipus_ros.cdr import encode_marker_array
from oedipus_ros.viz.coupled import centres_from_state, coupled_samplers, coupled_scene, describe_coupled
from oedipus_ros.viz.markers import TEXT

SCHEMA = Path(__file__).resolve().parents[2] / "msgs_json" / "topics" / "markers.json"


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
        with pytest.raises(ParameterError, match="viz.separation_scale"):
            coupled_scene(samplers, _states(m, setup.y0), t=121.0, separation_scale=bad)


# -- the coupled graph with visualization (oedipus-mission coupled_flight), recorded ------------------

def _run_graph(tmp: Path, name: str, viz: bool) -> Path:
    from oedipus_ros.graph.mission import run_mission

    sc = load_scenario("coupled_flight", overrides={
        "flight.separation_start": "121", "flight.end": "131", "coning.window_s": "5", "viz.enabled": str(viz).lower(),
        "record.path": str(tmp / f"{name}.mcap")})
    res = run_mission(sc, record=True)
    assert res.ok, res.failure
    return Path(res.bag)


@pytest.fixture(scope="module")
def graph_bags(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("vizc")
    return _run_graph(tmp, "off", False), _run_graph(tmp, "on", True)


def test_coupled_visualization_leaves_every_other_topic_byte_identical(graph_bags):
    from test_viz import _messages

    off, on = (_messages(b) for b in graph_bags)
    assert set(on) - set(off) == {"/aft/markers", "/forward/markers"}
    for topic, data in off.items():
        assert on[topic] == data, topic
    for ns in ("aft", "forward"):  # viz.rate_hz 1 Hz over T+121..131, both ends
        assert len(on[f"/{ns}/markers"]) == 11
        assert len(on[f"/{ns}/position"]) == 10 * 20 + 1  # every telemetry sample


def test_coupled_markers_in_the_bag_draw_the_cores_attachment_points(graph_bags, coupled):
    """Each recorded /aft/markers tether line ends at the attachment points the coupled kernel computes
    from the recorded attitudes and positions (drawn: s c + (p - c)), to 1e-9 m; the positions agree
    with the recorded line distance (to the exchange error); every marker validates against msgs_json."""
    import jsonschema
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    m, setup, _ = coupled
    s = 0.01
    bag = graph_bags[1]
    rec: dict[str, dict[int, object]] = {}
    with bag.open("rb") as fh:
        for _s, ch, _msg, dec in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            if ch.topic.endswith(("/attitude", "/position", "/markers", "/tether/line")):
                stamp = (dec.markers[0].header.stamp if ch.topic.endswith("/markers") else dec.header.stamp)
                rec.setdefault(ch.topic, {})[stamp.sec * 10**9 + stamp.nanosec] = dec

    def vec(p):
        return np.array([p.x, p.y, p.z])

    for t_ns, dec in rec["/tether/line"].items():  # the new position topic against the kernel's distance L
        y = setup.y0.copy()
        y[0:3], y[6:9] = vec(rec["/aft/position"][t_ns].point), vec(rec["/forward/position"][t_ns].point)
        for ns, sl in (("aft", m.aft_slice), ("forward", m.forward_slice)):
            q = rec[f"/{ns}/attitude"][t_ns].quaternion
            y[sl.start:sl.start + 4] = (q.x, q.y, q.z, q.w)
        ls = m.line(0.0, y, setup.mode0)
        # the line sample is the tether node's prediction, whose attitudes differ from the payloads' own
        # (recorded) ones by the exchange error (docs/COUPLED.md): a consistency bound, not 1e-9
        assert abs(ls[0] - dec.vector.y) < 1e-6
        if t_ns in rec["/aft/markers"]:
            line = [mk for mk in rec["/aft/markers"][t_ns].markers if mk.ns == "tether"]
            assert len(line) == 1
            a, b = (vec(p) for p in line[0].points)
            np.testing.assert_allclose(a, ls[11:14] - (1 - s) * y[0:3], rtol=0, atol=1e-9)
            np.testing.assert_allclose(b, ls[14:17] - (1 - s) * y[6:9], rtol=0, atol=1e-9)
    assert len(rec["/aft/markers"]) == 11 and rec["/aft/markers"].keys() == rec["/forward/markers"].keys()
    for ns in ("aft", "forward"):
        schema = json.loads(SCHEMA.read_text().replace("{ns}", ns))
        validator = jsonschema.Draft202012Validator(schema)
        from rclpy.serialization import deserialize_message
        from visualization_msgs.msg import MarkerArray

        from test_viz import _messages, _to_dict

        for raw in _messages(bag)[f"/{ns}/markers"]:
            msg = deserialize_message(raw, MarkerArray)
            validator.validate(_to_dict(msg))
            assert any("line x0.01" in mk.text for mk in msg.markers)
            hub = next(mk for mk in msg.markers if mk.ns == f"{ns}/hub")
            t = msg.markers[0].header.stamp.sec * 10**9 + msg.markers[0].header.stamp.nanosec
            np.testing.assert_allclose(vec(hub.pose.position), s * vec(rec[f"/{ns}/position"][t].point),
                                       rtol=0, atol=1e-12)
