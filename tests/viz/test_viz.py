"""Visualization: geometry against the dynamics model, marker encoding, the node in the graph.

References: the model's boom element position p = r + (l xi - Delta) e + u
(dynamics/assembly.py), evaluated here from ``clamped_free_shapes`` with the
foreshortening integral done by ``scipy.integrate.quad`` and the rotation
written out from the quaternion: independent of :mod:`oedipus_ros.viz`.
Marker bytes: rclpy's own serialization (deserialized values must agree);
recorded bags: mcap-ros2-support and rosbags.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from oedipus_ros.dynamics import build_model, three_orthogonal_pairs
from oedipus_ros.dynamics.beam_modes import clamped_free_shapes
from oedipus_ros.scenario import build, load_scenario
from oedipus_ros.viz import GeometryOptions, PayloadSampler, describe, payload_geometry
from oedipus_ros.errors import ParameterError
from oedipus_ros.viz.markers import ARROW, CYLINDER, LINE_STRIP, SPHERE, TEXT

SCHEMA = Path(__file__).resolve().parents[2] / "msgs_json" / "topics" / "markers.json"


def _R(quat) -> np.ndarray:
    """Body -> inertial rotation of a unit quaternion [x, y, z, w], written out."""
    x, y, z, w = np.asarray(quat) / np.linalg.norm(quat)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def _model_point(boom, qb: np.ndarray, xi: float) -> np.ndarray:
    """Body-frame element position of the model at xi; qb (2, n): direction, mode."""
    n, l = boom.n_modes, boom.length
    r, e = np.asarray(boom.root), np.asarray(boom.axis)
    t = np.array([boom.t1, boom.t2])
    if n == 0:
        return r + l * xi * e

    def slope2(z: float) -> float:
        d1 = clamped_free_shapes([z], n, 1)[:, 0]
        return float(sum((d1 @ qb[a]) ** 2 for a in range(2)))

    delta = 0.5 * l * quad(slope2, 0.0, xi, epsabs=1e-15, epsrel=1e-13, limit=200)[0] if xi > 0 else 0.0
    phi = clamped_free_shapes([xi], n, 0)[:, 0]
    u = l * ((phi @ qb[0]) * t[0] + (phi @ qb[1]) * t[1])
    return r + (l * xi - delta) * e + u


def _boom_q(labels, q, boom) -> np.ndarray:
    qb = np.zeros((2, boom.n_modes))
    for i, lab in enumerate(labels):
        if lab.boom == boom.name:
            qb[lab.direction - 1, lab.mode - 1] = q[i]
    return qb


@pytest.fixture(scope="module")
def aft():
    sim = build(load_scenario("aft_tether_damped"))
    return sim


def _payloads(aft):
    m = aft.model
    yield m.payload, m.coefficients.labels, m.tether_attachment
    m3 = build_model(three_orthogonal_pairs(n_modes=4, d=0.05), tether_attachment=0.4)
    yield m3.payload, m3.coefficients.labels, m3.tether_attachment


@pytest.mark.parametrize("amplitude", [1e-3, 3e-2])
def test_boom_tip_and_shape_equal_the_model_to_1e_12_m(aft, amplitude):
    rng = np.random.default_rng(7)
    for payload, labels, r_t in _payloads(aft):
        s = PayloadSampler(payload, labels, tether_attachment=r_t, field=(0.0, 0.0, 1.0),
                           options=GeometryOptions(magnification=1.0, n_points=9))
        for _ in range(3):
            q = amplitude * rng.standard_normal(len(labels))
            quat = rng.standard_normal(4)
            origin = rng.standard_normal(3)
            g = payload_geometry(s, t=200.0, quat=quat, q=q, momentum=(0, 0, 26.0), origin=origin)
            R = _R(quat)
            for boom, shape in zip(payload.booms, g.booms):
                qb = _boom_q(labels, q, boom)
                tip = origin + R @ _model_point(boom, qb, 1.0)
                assert np.max(np.abs(shape.tip - tip)) < 1e-12, (boom.name, shape.tip - tip)
                assert np.max(np.abs(shape.points[-1] - tip)) < 1e-12
                for pm, p in zip(boom.point_masses, shape.masses):
                    assert np.max(np.abs(p - (origin + R @ _model_point(boom, qb, pm.xi)))) < 1e-12
                for xi, p in zip(np.linspace(0, 1, 9), shape.points):
                    assert np.max(np.abs(p - (origin + R @ _model_point(boom, qb, xi)))) < 1e-12, (boom.name, xi)
            # foreshortening is really in there: the tip moved inward along the boom by Delta(1) > 0
            b0 = payload.booms[0]
            body_tip = R.T @ (g.booms[0].tip - origin)
            inward = (np.asarray(b0.root) + b0.length * np.asarray(b0.axis) - body_tip) @ np.asarray(b0.axis)
            assert inward > 0.1 * amplitude**2 * b0.length


def test_magnification_draws_the_model_shape_at_m_q(aft):
    m = aft.model
    labels = m.coefficients.labels
    s = PayloadSampler(m.payload, labels, tether_attachment=m.tether_attachment, field=(0, 0, 1))
    q = 0.004 * np.random.default_rng(1).standard_normal(len(labels))
    quat = (0.1, -0.2, 0.3, 0.9)
    g = payload_geometry(s, t=0.0, quat=quat, q=q, momentum=(0, 0, 1), magnification=25.0)
    R = _R(quat)
    for boom, shape in zip(m.payload.booms, g.booms):
        ref = R @ _model_point(boom, 25.0 * _boom_q(labels, q, boom), 1.0)
        assert np.max(np.abs(shape.tip - ref)) < 1e-12
    assert g.magnification == 25.0
    assert "x25" in [d for d in describe(g) if d.kind == TEXT][0].text


def test_arrows_quaternions_and_hub(aft):
    m = aft.model
    labels = m.coefficients.labels
    opts = GeometryOptions()
    s = PayloadSampler(m.payload, labels, tether_attachment=m.tether_attachment, field=(0.2, 0.0, 1.0), options=opts)
    quat = np.array([0.05, 0.02, 0.6, 0.79])
    H = np.array([0.4, -1.3, 25.8])
    F = np.array([0.1, 0.12, 0.99])
    g = payload_geometry(s, t=300.5, quat=quat, q=np.zeros(len(labels)), momentum=H, tether_force=F)
    specs = describe(g)
    by = {d.ns: d for d in specs}
    mom = by["aft/momentum"]
    assert mom.kind == ARROW
    np.testing.assert_allclose((np.array(mom.points[1]) - mom.points[0]) / opts.momentum_scale, H, rtol=1e-15, atol=1e-14)
    R = _R(quat)
    sa = by["aft/spin_axis"]
    np.testing.assert_allclose(np.array(sa.points[1]) / opts.spin_axis_length, R[:, 2], atol=1e-15)
    tf = by["aft/tether_force"]
    np.testing.assert_allclose(tf.points[0], R @ m.tether_attachment, atol=1e-15)
    np.testing.assert_allclose((np.array(tf.points[1]) - tf.points[0]) / opts.force_scale, F, atol=1e-15)
    fd = np.array(by["aft/field"].points[1]) / opts.field_length
    np.testing.assert_allclose(fd, np.array([0.2, 0, 1]) / math.hypot(0.2, 1), atol=1e-15)
    hub = by["aft/hub"]
    assert hub.kind == CYLINDER
    for d in specs:
        assert abs(np.linalg.norm(d.orientation) - 1.0) < 1e-12
    np.testing.assert_allclose(hub.orientation, quat / np.linalg.norm(quat), atol=1e-15)
    # equivalent solid cylinder: m r^2 / 2 = C, m (3 r^2 + h^2) / 12 = A
    I = m.payload.undeformed_inertia
    r, h = hub.scale[0] / 2, hub.scale[2]
    assert abs(131.0 * r * r / 2 - I[2, 2]) < 1e-9
    assert abs(131.0 * (3 * r * r + h * h) / 12 - 0.5 * (I[0, 0] + I[1, 1])) < 1e-9
    kinds = sorted(d.kind for d in specs)
    assert kinds == sorted([CYLINDER, LINE_STRIP, LINE_STRIP, SPHERE, SPHERE, ARROW, ARROW, ARROW, ARROW, TEXT])
    txt = by["aft/text"].text
    assert "T+300.5 s" in txt and f"coning {math.degrees(g.coning):.2f} deg" in txt


def test_bad_options_and_inputs_name_the_field(aft):
    m = aft.model
    with pytest.raises(ParameterError, match="magnification"):
        GeometryOptions(magnification=0.5)
    with pytest.raises(ParameterError, match="n_points"):
        GeometryOptions(n_points=1)
    s = PayloadSampler(m.payload, m.coefficients.labels, tether_attachment=m.tether_attachment, field=(0, 0, 1))
    with pytest.raises(ParameterError, match="q: must be 12"):
        payload_geometry(s, t=0, quat=(0, 0, 0, 1), q=np.zeros(3), momentum=(0, 0, 1))
    with pytest.raises(ParameterError, match="quat"):
        payload_geometry(s, t=0, quat=(0, 0, 0, 0), q=np.zeros(12), momentum=(0, 0, 1))


def test_cdr_encoding_equals_rclpy_serialization(aft):
    from rclpy.serialization import deserialize_message, serialize_message
    from visualization_msgs.msg import MarkerArray

    from oedipus_ros.cdr import encode_marker_array
    from oedipus_ros.viz.markers import MarkerSpec
    from oedipus_ros.ros.markers import marker_array

    m = aft.model
    s = PayloadSampler(m.payload, m.coefficients.labels, tether_attachment=m.tether_attachment, field=(0, 0, 1))
    rng = np.random.default_rng(3)
    cases = []
    for k in range(5):
        g = payload_geometry(s, t=121.0 + 0.05 * k + 1e-9 * k, quat=rng.standard_normal(4),
                             q=0.01 * rng.standard_normal(12), momentum=rng.standard_normal(3),
                             tether_force=rng.standard_normal(3))
        cases.append(describe(g))
    cases.append((MarkerSpec(ns="x", id=7, kind=TEXT, t=1.5, text="é ünïcode"),))
    cases.append(())
    for specs in cases:
        mine = encode_marker_array(specs)
        ref = serialize_message(marker_array(specs))
        # rclpy's buffer may carry estimated-size tail bytes and uninitialised padding; compare values
        assert deserialize_message(mine, MarkerArray) == deserialize_message(ref, MarkerArray)
        assert len(mine) % 4 == 0 and mine[:4] == b"\x00\x01\x00\x00"  # CDR LE, padded as on the wire


# ---------------------------------------------------------------------------- the node in the graph

def _run(tmp: Path, name: str, viz: bool):
    from oedipus_ros.graph.mission import run_mission

    sc = load_scenario("aft_tether_damped", overrides={
        "flight.end": "136", "flight.separation_end": "131", "coning.window_s": "5",
        "viz.enabled": str(viz).lower(), "record.path": str(tmp / f"{name}.mcap")})
    res = run_mission(sc, record=True)
    assert res.ok
    return Path(res.bag)


def _messages(bag: Path) -> dict[str, list[bytes]]:
    from mcap.reader import make_reader

    out: dict[str, list[bytes]] = {}
    with bag.open("rb") as fh:
        for _s, ch, msg in make_reader(fh).iter_messages():
            out.setdefault(ch.topic, []).append(msg.data)
    return out


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("viz")
    return _run(tmp, "off", False), _run(tmp, "on", True)


def test_visualization_leaves_every_other_topic_byte_identical(bags):
    off, on = (_messages(b) for b in bags)
    assert set(on) - set(off) == {"/aft/markers"}  # (its sync topic is internal: not recorded by default)
    assert set(off) <= set(on)
    for topic, data in off.items():
        assert on[topic] == data, topic
    assert len(on["/aft/markers"]) == 15 + 1  # viz.rate_hz 1 Hz over T+121..136, both ends


def test_recorded_markers_read_back_and_match_the_state(bags):
    import jsonschema
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import deserialize_message
    from rosbags.highlevel import AnyReader
    from visualization_msgs.msg import MarkerArray

    bag = bags[1]
    schema = json.loads(SCHEMA.read_text().replace("{ns}", "aft"))
    validator = jsonschema.Draft202012Validator(schema)
    mcap_msgs, H, att = [], {}, {}
    with bag.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for _s, ch, msg, dec in reader.iter_decoded_messages():
            if ch.topic == "/aft/markers":
                mcap_msgs.append((msg.data, dec))
            elif ch.topic == "/aft/angular_momentum":
                H[dec.header.stamp.sec * 10**9 + dec.header.stamp.nanosec] = (dec.vector.x, dec.vector.y, dec.vector.z)
            elif ch.topic == "/aft/attitude":
                q = dec.quaternion
                att[dec.header.stamp.sec * 10**9 + dec.header.stamp.nanosec] = (q.x, q.y, q.z, q.w)
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/aft/markers"]
        assert conns and conns[0].msgtype == "visualization_msgs/msg/MarkerArray"
        rb = [(raw, reader.deserialize(raw, c.msgtype)) for c, _t, raw in reader.messages(connections=conns)]
    assert len(rb) == len(mcap_msgs) > 0
    scale = GeometryOptions().momentum_scale
    for (raw, a), (raw2, b) in zip(mcap_msgs, rb):
        assert raw == raw2
        msg = deserialize_message(raw, MarkerArray)
        validator.validate(_to_dict(msg))
        assert len(a.markers) == len(b.markers) == len(msg.markers)
        for ma, mb, mr in zip(a.markers, b.markers, msg.markers):
            assert ma.ns == mb.ns == mr.ns and ma.type == mb.type == mr.type and ma.text == mb.text == mr.text
            for x, y, z in ((ma.pose.position, mb.pose.position, mr.pose.position),
                            (ma.pose.orientation, mb.pose.orientation, mr.pose.orientation)):
                for k in ("x", "y", "z"):
                    assert getattr(x, k) == getattr(y, k) == getattr(z, k)
            assert [(p.x, p.y, p.z) for p in ma.points] == [(p.x, p.y, p.z) for p in mb.points] \
                == [(p.x, p.y, p.z) for p in mr.points]
            o = mr.pose.orientation
            assert abs(math.sqrt(o.x**2 + o.y**2 + o.z**2 + o.w**2) - 1) < 1e-12
        t = msg.markers[0].header.stamp.sec * 10**9 + msg.markers[0].header.stamp.nanosec
        mom = next(m for m in msg.markers if m.ns == "aft/momentum")
        arrow = np.array([[p.x, p.y, p.z] for p in mom.points])
        np.testing.assert_allclose((arrow[1] - arrow[0]) / scale, H[t], rtol=1e-14, atol=1e-13)
        hub = next(m for m in msg.markers if m.ns == "aft/hub").pose.orientation
        np.testing.assert_allclose([hub.x, hub.y, hub.z, hub.w], att[t], atol=1e-15)


def _to_dict(msg) -> object:
    if hasattr(msg, "get_fields_and_field_types"):
        return {k: _to_dict(getattr(msg, k)) for k in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ in ("array", "ndarray"):
        return [_to_dict(x) for x in msg]
    if hasattr(msg, "item"):
        return msg.item()
    return msg


def test_rate_must_divide_the_telemetry_rate():
    from oedipus_ros.nodes.visualization_node import sample_period_ns
    from oedipus_ros.errors import ParameterError

    assert sample_period_ns(2.0, 20.0) == 500_000_000
    assert sample_period_ns(20.0, 20.0) == 50_000_000
    with pytest.raises(ParameterError, match="viz.rate_hz = 3 Hz must divide graph.telemetry_rate_hz = 20 Hz"):
        sample_period_ns(3.0, 20.0)


# ---------------------------------------------------------------------------- afterwards, from any bag

def test_markers_afterwards_equal_the_nodes_markers(bags, tmp_path, capsys):
    from oedipus_ros.cli.analyze import main

    off, on = bags
    out = tmp_path / "with_markers.mcap"
    assert main([str(off), "--markers", str(out)]) == 0
    assert "16 marker arrays" in capsys.readouterr().err
    got, node, src = _messages(out), _messages(on), _messages(off)
    assert got["/aft/markers"] == node["/aft/markers"]  # same bytes as the node published
    assert {t: d for t, d in got.items() if t != "/aft/markers"} == src
    assert main([str(off), "--markers", str(out)]) == 2  # never overwrites
    assert "exists" in capsys.readouterr().err
    assert main([str(on), "--markers", str(tmp_path / "again.mcap")]) == 2  # already has markers
    assert "already has 16 messages on /aft/markers" in capsys.readouterr().err


def test_animation_gif_from_a_bag(bags, tmp_path, capsys):
    from PIL import Image

    from oedipus_ros.cli.analyze import main

    gif = tmp_path / "aft.gif"
    assert main([str(bags[0]), "--animate", str(gif), "--viz-rate", "1", "--magnification", "20"]) == 0
    err = capsys.readouterr().err
    assert "animating aft.gif" in err and "16/16" in err  # tqdm bar: one frame per second, T+121..136
    with Image.open(gif) as im:
        assert im.n_frames == 16
    assert main([str(bags[0]), "--animate", str(tmp_path / "aft.png")]) == 2
    assert "must end in .gif" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main([str(bags[0]), "--animate", str(gif), "--magnification", "0.5"])
    assert exc.value.code == 2
    assert "--magnification: must be in [1, 10000]" in capsys.readouterr().err


def test_foxglove_layout_refers_to_recorded_topics_and_fields():
    from oedipus_ros.ros import topics

    layout = json.loads((SCHEMA.parents[2] / "docs" / "foxglove_layout.json").read_text())
    panels = layout["configById"]

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)
    registry = topics.graph_topics("aft")
    assert panels["3D!payload"]["followTf"] == "inertial" and panels["3D!payload"]["topics"]["/aft/markers"]["visible"]
    plotted = [p["value"] for cfg in panels.values() for p in cfg.get("paths", [])]
    assert len(plotted) == 13
    for path in plotted:
        topic, *fields = path.split(".")
        assert topic in registry, path
        cls = registry[topic][1]
        for f in [f for f in fields if not f.startswith("@")]:
            assert f in cls.get_fields_and_field_types(), path
            cls = type(getattr(cls(), f))


def test_reproduce_writes_the_aft_payload_gif(bags, tmp_path):
    from PIL import Image

    from oedipus_ros.reports.animation import ANIMATION_RATE_HZ, aft_payload_gif

    gif = aft_payload_gif(bags[1], tmp_path / "figures")
    assert gif == tmp_path / "figures" / "aft_payload.gif"
    with Image.open(gif) as im:
        assert im.n_frames == int(15 * ANIMATION_RATE_HZ) + 1  # T+121, 125, 129, 133


def test_visualization_node_in_its_own_process_publishes_the_same_markers(bags):
    """The node as a separate process (its main(), lock-step over DDS) draws what the in-process one drew."""
    import os
    import subprocess
    import sys

    from graph_probe import probe_factory

    from oedipus_ros.nodes.flight_sequence_node import DEFAULT_PARTICIPANTS
    from oedipus_ros.graph.mission import run_mission

    root = Path(__file__).resolve().parents[2]
    over = {"flight.end": "136", "flight.separation_end": "131", "coning.window_s": "5"}
    cmd = [sys.executable, "-m", "oedipus_ros.nodes.visualization_node", "--ros-args", "--params-file",
           str(root / "config" / "aft_tether_damped.yaml"), "-r", "__ns:=/aft",
           *[a for k, v in over.items() for a in ("-p", f"{k}:={float(v)}")]]
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "PYTHONPATH": str(root)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        store: list = []
        sc = load_scenario("aft_tether_damped", overrides={**over, "viz.enabled": "false"})
        res = run_mission(sc, participants=[*DEFAULT_PARTICIPANTS, "visualization_node"],
                          extra_nodes=probe_factory(store))
        assert res.ok
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err[-2000:]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    got, want = store[0].raw["markers"], _messages(bags[1])["/aft/markers"]
    assert len(got) == 16 and got == want


def test_viz_core_imports_no_ros():
    """geometry, markers, from_bag, export, coupled, the CDR encoder and the GIF (reports.animation) are plain
    numpy and matplotlib: no rclpy, no message packages."""
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "from oedipus_ros import cdr\n"
        "from oedipus_ros.viz import geometry, markers, from_bag, export, coupled\n"
        "from oedipus_ros.reports import animation\n"
        "from oedipus_ros.scenario import build, load_scenario\n"
        "sim = build(load_scenario('aft_tether_damped'))\n"
        "m = sim.model\n"
        "s = geometry.PayloadSampler(m.payload, m.coefficients.labels, tether_attachment=m.tether_attachment,"
        " field=sim.field)\n"
        "g = geometry.payload_geometry(s, t=1.0, quat=(0, 0, 0, 1), q=np.zeros(12), momentum=(0, 0, 26))\n"
        "assert len(cdr.encode_marker_array(markers.describe(g))) > 1000\n"
        "bad = sorted(k for k in sys.modules if k.split('.')[0] in ('rclpy', 'visualization_msgs', 'geometry_msgs',"
        " 'std_msgs', 'builtin_interfaces', 'sensor_msgs'))\n"
        "assert not bad, bad\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
