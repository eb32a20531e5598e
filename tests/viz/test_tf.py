"""/tf and /tf_static in a bag (tf2_msgs/msg/TFMessage from its definition): decoded with the bag's own
schema (mcap_ros2), the composed inertial -> aft/magnetometer is the recorded attitude times the mount."""

from __future__ import annotations

import numpy as np
import pytest

from oedipus_ros.bag import BagReader


@pytest.fixture(scope="module")
def tf_bag(tmp_path_factory):
    from oedipus_ros.graph.mission import run_mission
    from oedipus_ros.scenario import load_scenario
    from oedipus_ros.viz.tf import write_tf_bag

    d = tmp_path_factory.mktemp("tf")
    # a mount that is not the identity, so the composition is tested, not assumed
    sc = load_scenario("aft_tether", overrides={"flight.end": "123", "record.path": str(d / "run.mcap"),
                                                "magnetometer.mount_rpy_deg": "[10.0, -20.0, 30.0]"})
    assert run_mission(sc, record=True).ok
    out, n, warnings = write_tf_bag(d / "run.mcap", d / "tf.mcap")
    return d / "run.mcap", out, n


def _decoded(path, topic):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        out = []
        for schema, channel, message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(
                topics=[topic]):
            out.append((schema, decoded))
        return out


def _rot(q) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_tf_decodes_from_the_bags_schema_and_composes_to_attitude_times_mount(tf_bag):
    run, out, n = tf_bag
    from oedipus_ros.scenario import Scenario, build, build_magnetometer
    from oedipus_ros.viz.tf import frame_name

    with BagReader(run) as r:  # the mount the simulation used (its magnetometer model)
        params = r.manifest()["parameters"]
    mount = np.array(build_magnetometer(Scenario.from_flat(params)).mount)
    assert abs(mount[3]) < 0.99  # not the identity: the composition is tested, not assumed
    attitude = _decoded(run, "/aft/attitude")
    tf = _decoded(out, "/tf")
    (static_schema, static), = _decoded(out, "/tf_static")
    assert tf[0][0].name == "tf2_msgs/msg/TFMessage" and "MSG: geometry_msgs/TransformStamped" in tf[0][0].data.decode()
    assert n == len(tf) == len(attitude) == 2 * 20 + 1  # T+121 .. T+123 at 20 Hz
    mag = next(t for t in static.transforms if t.child_frame_id == "aft/magnetometer")
    assert mag.header.frame_id == "aft/body"
    roots = {t.child_frame_id: t for t in static.transforms if t.child_frame_id.endswith("_root")}
    booms = build(Scenario.from_flat(params)).model.payload.booms
    assert sorted(roots) == sorted(f"aft/{frame_name(b.name)}_root" for b in booms) and len(booms) >= 2
    for b in booms:  # the boom roots in the body frame, m
        t = roots[f"aft/{frame_name(b.name)}_root"]
        assert t.header.frame_id == "aft/body"
        assert [t.transform.translation.x, t.transform.translation.y, t.transform.translation.z] == list(b.root)
    r_mount = _rot([mag.transform.rotation.x, mag.transform.rotation.y, mag.transform.rotation.z,
                    mag.transform.rotation.w])
    np.testing.assert_allclose(r_mount, _rot(mount), rtol=0, atol=1e-12)
    for (_, att), (_, msg) in zip(attitude, tf):
        (t,) = msg.transforms
        assert (t.header.frame_id, t.child_frame_id) == ("inertial", "aft/body")
        assert (t.header.stamp.sec, t.header.stamp.nanosec) == (att.header.stamp.sec, att.header.stamp.nanosec)
        q_att = [att.quaternion.x, att.quaternion.y, att.quaternion.z, att.quaternion.w]
        q_tf = [t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z, t.transform.rotation.w]
        composed = _rot(q_tf) @ r_mount  # inertial <- body <- magnetometer, as tf2 chains them
        np.testing.assert_allclose(composed, _rot(q_att) @ _rot(mount), rtol=0, atol=1e-12)


def test_tf_bag_keeps_every_recorded_message_and_refuses_twice(tf_bag, tmp_path):
    from oedipus_ros.errors import ParameterError
    from oedipus_ros.viz.tf import write_tf_bag

    run, out, _ = tf_bag
    with BagReader(run) as a, BagReader(out) as b:
        for topic in a.topics():
            assert [m.data for m in a.messages([topic])] == [m.data for m in b.messages([topic])], topic
    with pytest.raises(ParameterError, match="already has /tf"):
        write_tf_bag(out, tmp_path / "again.mcap")


def test_analyze_tf_option_writes_the_copy(tf_bag, tmp_path, capsys):
    from oedipus_ros.cli.analyze import main

    run, _, _ = tf_bag
    out = tmp_path / "with_tf.mcap"
    assert main([str(run), "--tf", str(out), "--json"]) == 0
    assert f"tf: {out} (41 /tf messages, /tf_static)" in capsys.readouterr().err
    with BagReader(out) as r:
        assert {"/tf", "/tf_static"} <= set(r.topics()) and r.topics()["/tf_static"].message_count == 1
