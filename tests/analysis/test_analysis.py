"""Analysis layer: bag loading (both decoders), run summary against known synthetic signals, plots.

The bags here are written with the ``mcap`` / ``mcap_ros2`` libraries directly (an encoder
independent of the loader), with rosbag2-style concatenated message definitions taken from
the installed .msg files. The signals are closed-form, so every expected number is known
independently of the code under test: an exact exponential coning theta0 exp((t - 121)/tau),
a sinusoidal deviation of period 100 s, a momentum vector precessing at a known rate until
T+450 s and fixed afterwards.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from oedipus_ros.analysis import bagdata  # noqa: E402
from oedipus_ros.bag import MANIFEST_KEY, MANIFEST_RECORD  # noqa: E402
from oedipus_ros.analysis.bagdata import decode_topic, load_run
from oedipus_ros.errors import BagError  # noqa: E402
from oedipus_ros.cdr import parse_msgdefs  # noqa: E402
from oedipus_ros.analysis.summary import (  # noqa: E402
    dominant_period,
    fit_growth,
    momentum_precession,
    summarize,
)

SHARE = Path(sys.prefix) / "share"
D = math.radians
_PRIM = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
         "int64", "uint64", "string", "wstring"}


# =========================================================================== bag writing helpers


def msgdef(type_name: str) -> str:
    """rosbag2-style definition text: main .msg, then each dependency depth-first after a line
    of 80 '=' and ``MSG: pkg/Type``."""
    pkg, _, name = type_name.split("/")

    def text(p: str, n: str) -> str:
        return (SHARE / p / "msg" / f"{n}.msg").read_text()

    out = [text(pkg, name)]
    seen: set[str] = set()

    def deps(p: str, n: str) -> None:
        for line in text(p, n).splitlines():
            line = line.split("#", 1)[0].strip()
            if not line or len(line.split()) < 2:
                continue
            ftype, rest = line.split(None, 1)
            if re.match(r"^[A-Za-z0-9_]+\s*=", rest):
                continue
            base = re.sub(r"(<=\d+)?(\[.*\])?$", "", ftype)
            if base in _PRIM:
                continue
            dp, dn = base.split("/") if "/" in base else (p, base)
            if f"{dp}/{dn}" in seen:
                continue
            seen.add(f"{dp}/{dn}")
            out.append("=" * 80 + f"\nMSG: {dp}/{dn}\n" + text(dp, dn))
            deps(dp, dn)

    deps(pkg, name)
    return "\n".join(out)


def stamp(t: float) -> dict[str, int]:
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def header(t: float, frame: str) -> dict[str, Any]:
    return {"stamp": stamp(t), "frame_id": frame}


def vec3(t: float, frame: str, x: float, y: float, z: float) -> dict[str, Any]:
    return {"header": header(t, frame), "vector": {"x": float(x), "y": float(y), "z": float(z)}}


Messages = dict[str, tuple[str, list[tuple[int, dict]]]]  # topic -> (type, [(log_ns, msg)])


def encode(type_name: str, msgs: list[dict], text: str | None = None) -> list[bytes]:
    """CDR bytes of ``msgs`` (dicts) by mcap_ros2's encoder, through its public Writer: written into
    an in-memory MCAP and read back."""
    from mcap.reader import make_reader
    from mcap_ros2.writer import Writer

    buf = io.BytesIO()
    w = Writer(buf)
    schema = w.register_msgdef(type_name, text if text is not None else msgdef(type_name))
    for i, m in enumerate(msgs):
        w.write_message("/m", schema, m, log_time=i)
    w.finish()
    buf.seek(0)
    return [msg.data for _, _, msg in make_reader(buf).iter_messages(log_time_order=True)]


def write_bag(path: Path, messages: Messages, *, manifest: dict | None = None, chunk_size: int = 256 * 1024) -> Path:
    """Write an MCAP bag like rosbag2 does: profile ros2, ros2msg schemas, cdr, chunked, zstd."""
    from mcap_ros2.writer import Writer

    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as fh:
        w = Writer(fh, chunk_size=chunk_size)
        schemas = {}
        for topic, (type_name, _) in messages.items():
            if type_name not in schemas:
                schemas[type_name] = w.register_msgdef(type_name, msgdef(type_name))
        allm = sorted(((lt, i, topic, msg) for topic, (_, ms) in messages.items() for i, (lt, msg) in enumerate(ms)),
                      key=lambda r: (r[0], r[2], r[1]))
        for lt, _, topic, msg in allm:
            w.write_message(topic, schemas[messages[topic][0]], msg, log_time=lt, publish_time=lt)
        if manifest is not None:
            w.add_metadata(MANIFEST_RECORD, {MANIFEST_KEY: json.dumps(manifest)})
        w.finish()
    return path


DEFAULT_TAU = 300.0


def default_signals() -> dict[str, Callable[[np.ndarray], np.ndarray]]:
    return {
        "deviation": lambda t: D(7.0) + D(3.0) * np.sin(2 * np.pi * (t - 121.0) / 100.0),
        "coning": lambda t: D(3.5) * np.exp((t - 121.0) / DEFAULT_TAU),
        "offset": lambda t: D(8.0) + D(0.01) * (t - 121.0),
    }


def precessing_H(t: np.ndarray, *, rate_deg_s: float = -3.0, beta_deg: float = 8.0, t0: float = 121.0,
                 t_stop: float = 450.0, H: float = 26.0) -> np.ndarray:
    """H of magnitude H at beta from inertial Z, azimuth rate_deg_s (t - t0) until t_stop, then fixed."""
    psi = np.radians(rate_deg_s) * (np.minimum(t, t_stop) - t0) + np.radians(126.0)
    b = np.radians(beta_deg)
    return H * np.column_stack([np.sin(b) * np.cos(psi), np.sin(b) * np.sin(psi), np.full_like(psi, np.cos(b))])


def synthetic_messages(*, ns: str = "forward", rate: float = 5.0, t0: float = 121.0, t_sep: float = 450.0,
                       t1: float = 800.0, signals: dict | None = None, H: Callable | None = None,
                       window_s: float = 20.0, log_offset_ns: int = 0, full: bool = False,
                       noise_deg: float = 0.0, seed: int = 1) -> Messages:
    """Messages of a run: coning true / measured / window, H, /clock, /flight/phase (+ every other
    topic of the graph when ``full``). Log time = sim time + ``log_offset_ns`` (a wall clock)."""
    sig = {**default_signals(), **(signals or {})}
    n = int(round((t1 - t0) * rate)) + 1
    t = t0 + np.arange(n) / rate
    dev, con, off = sig["deviation"](t), sig["coning"](t), sig["offset"](t)
    Hv = (H or precessing_H)(t)
    rng = np.random.default_rng(seed)
    dev_m = dev + np.radians(noise_deg) * rng.standard_normal(n)

    def lt(tt: float) -> int:
        return int(round(tt * 1e9)) + log_offset_ns

    body, inertial = f"{ns}/body", "inertial"
    msgs: Messages = {
        f"/{ns}/coning/true": ("geometry_msgs/msg/Vector3Stamped",
                               [(lt(a), vec3(a, inertial, b, c, d)) for a, b, c, d in zip(t, dev, con, off)]),
        f"/{ns}/angular_momentum": ("geometry_msgs/msg/Vector3Stamped",
                                    [(lt(a), vec3(a, inertial, *h)) for a, h in zip(t, Hv)]),
        "/clock": ("rosgraph_msgs/msg/Clock", [(lt(a), {"clock": stamp(a)}) for a in t]),
        "/flight/phase": ("std_msgs/msg/String", [(lt(t0), {"data": "separation"}),
                                                  (lt(t_sep) + 1000, {"data": "separation_complete"}),
                                                  (lt(t1) + 1000, {"data": "end"})]),
    }
    # windowed magnetometer fits: windows [t0 + k w, t0 + (k+1) w], stamped at the centre,
    # published on completion; coning/measured y, z hold the latest completed fit (NaN before)
    k_end = int((t1 - t0) // window_s)
    centres = t0 + (np.arange(k_end) + 0.5) * window_s
    done = t0 + (np.arange(k_end) + 1.0) * window_s
    wc, wo = sig["coning"](centres), sig["offset"](centres)
    msgs[f"/{ns}/coning/window"] = ("geometry_msgs/msg/Vector3Stamped",
                                    [(lt(e), vec3(c, body, a, b, 1e-3)) for c, e, a, b in zip(centres, done, wc, wo)])
    meas = []
    for i, a in enumerate(t):
        j = int(np.searchsorted(done, a + 1e-9, side="right")) - 1
        y, z = (wc[j], wo[j]) if j >= 0 else (math.nan, math.nan)
        meas.append((lt(a), vec3(a, body, dev_m[i], y, z)))
    msgs[f"/{ns}/coning/measured"] = ("geometry_msgs/msg/Vector3Stamped", meas)
    if full:
        q = np.column_stack([np.sin(0.1 * t), np.zeros(n), np.cos(0.1 * t) * 0.6, np.cos(0.1 * t) * 0.8])
        msgs[f"/{ns}/attitude"] = ("geometry_msgs/msg/QuaternionStamped", [
            (lt(a), {"header": header(a, inertial), "quaternion": dict(zip("xyzw", map(float, qq)))})
            for a, qq in zip(t, q)])
        for key, frame in (("angular_velocity", body), ("energy", body), ("tether/force", inertial)):
            msgs[f"/{ns}/{key}"] = ("geometry_msgs/msg/Vector3Stamped",
                                    [(lt(a), vec3(a, frame, np.cos(a), np.sin(a), a)) for a in t])
        cov = [1e-18 * (i + 1) for i in range(9)]
        msgs[f"/{ns}/magnetometer"] = ("sensor_msgs/msg/MagneticField", [
            (lt(a), {"header": header(a, f"{ns}/magnetometer"),
                     "magnetic_field": {"x": 5e-5 * np.cos(a), "y": 5e-5 * np.sin(a), "z": 1e-6 * a},
                     "magnetic_field_covariance": cov}) for a in t])
        names = ["boom1/mode1/t1", "boom1/mode1/t2", "boom2/mode1/t1", "boom2/mode1/t2"]
        msgs[f"/{ns}/boom_modes"] = ("sensor_msgs/msg/JointState", [
            (lt(a), {"header": header(a, body), "name": names,
                     "position": [1e-3 * np.sin(a + k) for k in range(4)],
                     "velocity": [1e-3 * np.cos(a + k) for k in range(4)], "effort": []}) for a in t])
        msgs[f"/{ns}/sync/payload_node"] = ("std_msgs/msg/Header",
                                            [(lt(a), {"stamp": stamp(a), "frame_id": "payload_node"}) for a in t])
    return msgs


def synthetic_bag(path: Path, *, manifest: dict | None | str = "default", **kw: Any) -> Path:
    ns = kw.get("ns", "forward")
    if manifest == "default":
        manifest = {"scenario": {"name": f"{ns}_synthetic"}, "version": "0.1.0",
                    "parameters": {"flight.separation_start": kw.get("t0", 121.0),
                                   "flight.separation_end": kw.get("t_sep", 450.0),
                                   "flight.end": kw.get("t1", 800.0), "payload.preset": ns,
                                   "field.direction": [0.0, 0.0, 1.0]}}
    return write_bag(path, synthetic_messages(**kw), manifest=manifest)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return synthetic_bag(tmp_path_factory.mktemp("bags") / "forward_synthetic.mcap")


@pytest.fixture(scope="module")
def full_bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return synthetic_bag(tmp_path_factory.mktemp("bags") / "full.mcap", ns="aft", rate=2.0, t1=300.0, t_sep=250.0, full=True,
                         log_offset_ns=1_700_000_000_000_000_000)


# =========================================================================== loading


def test_load_arrays_and_accessors(run_bag: Path) -> None:
    run = load_run(run_bag)
    assert run.namespace == "forward"
    assert run.label == "forward_synthetic" and run.scenario == "forward_synthetic"
    assert run.warnings == [] and run.missing == []
    ct = run.coning_true
    n = int(round((800 - 121) * 5)) + 1
    assert ct is not None and len(ct.t) == n
    t = 121.0 + np.arange(n) / 5.0
    np.testing.assert_allclose(ct.t, t, rtol=0, atol=1e-9)
    s = default_signals()
    np.testing.assert_allclose(ct.deviation, s["deviation"](t), rtol=1e-15, atol=0)
    np.testing.assert_allclose(ct.coning, s["coning"](t), rtol=1e-15, atol=0)
    np.testing.assert_allclose(ct.momentum_offset, s["offset"](t), rtol=1e-15, atol=0)
    ms = run.angular_momentum
    np.testing.assert_allclose(ms.H, precessing_H(t), rtol=1e-15, atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(ms.unit, axis=1), 1.0, rtol=1e-14)
    cw = run.coning_window
    assert len(cw.t) == 33 and cw.t[0] == pytest.approx(131.0)
    cm = run.coning_measured
    assert np.isnan(cm.coning[0]) and np.isfinite(cm.coning[-1])
    assert run["coning_true"].frame_id == "inertial" and run["coning/window"].frame_id == "forward/body"
    assert run["/forward/coning/true"].decoder == "fixed"
    assert run.phases == [("separation", pytest.approx(121.0)), ("separation_complete", pytest.approx(450.0)),
                          ("end", pytest.approx(800.0))]
    assert run.parameter("flight.separation_end") == 450.0
    with pytest.raises(KeyError, match="not loaded"):
        run["magnetometer"]


def test_topic_selection_decodes_only_those(run_bag: Path) -> None:
    run = load_run(run_bag, topics=["coning_true", "/forward/angular_momentum", "coning/window", "boom_modes"])
    assert set(run.topics) == {"/forward/coning/true", "/forward/angular_momentum", "/forward/coning/window"}
    assert run.missing == ["/forward/boom_modes"]
    assert run.coning_measured is None and run.phases == []
    assert run.available["/forward/coning/measured"] == ("geometry_msgs/msg/Vector3Stamped", 3396)
    # comma-separated in one argument works too
    assert set(load_run(run_bag, topics=["coning_true,angular_momentum"]).topics) == {
        "/forward/coning/true", "/forward/angular_momentum"}


def test_fixed_layout_and_generic_decoders_agree(full_bag: Path) -> None:
    fast = load_run(full_bag)
    slow = load_run(full_bag, fast=False)
    assert set(fast.topics) == set(slow.topics)
    assert len(fast.topics) == 13
    for name, a in fast.topics.items():
        b = slow.topics[name]
        assert b.decoder == "generic"
        # every topic of the graph has a fixed layout, except the phase strings of varying length
        assert a.decoder == ("generic" if name == "/flight/phase" else "fixed"), name
        assert a.type_name == b.type_name and a.frame_id == b.frame_id and a.names == b.names, name
        assert a.t_source == b.t_source, name
        np.testing.assert_array_equal(a.t, b.t, err_msg=name)
        np.testing.assert_array_equal(a.log_time_ns, b.log_time_ns, err_msg=name)
        assert set(a.fields) == set(b.fields), name
        for k in a.fields:
            assert a.fields[k].dtype == b.fields[k].dtype, (name, k)
            assert a.fields[k].shape == b.fields[k].shape, (name, k)
            if a.fields[k].dtype == object:
                assert list(a.fields[k]) == list(b.fields[k]), (name, k)
            else:
                np.testing.assert_array_equal(a.fields[k], b.fields[k], err_msg=f"{name} {k}")
    bm = fast["boom_modes"]
    assert bm.names == ("boom1/mode1/t1", "boom1/mode1/t2", "boom2/mode1/t1", "boom2/mode1/t2")
    assert bm.position.shape == (len(bm), 4) and bm.effort.shape == (len(bm), 0)
    t = bm.t
    np.testing.assert_allclose(bm.position[:, 2], 1e-3 * np.sin(t + 2), rtol=1e-12, atol=1e-18)
    mag = fast["magnetometer"]
    assert mag.covariance.shape == (len(mag), 9) and mag.frame_id == "aft/magnetometer"
    np.testing.assert_allclose(mag.x, 5e-5 * np.cos(mag.t), rtol=1e-12)
    att = fast["attitude"]
    np.testing.assert_allclose(att.w, np.cos(0.1 * att.t) * 0.8, rtol=1e-12)
    assert fast["/clock"].t_source == "clock" and fast["/aft/sync/payload_node"].frame_id == "payload_node"
    # log times are a wall clock here: phases are placed through /clock
    assert fast.phases[1] == ("separation_complete", pytest.approx(250.0))


def test_fixed_layout_falls_back_when_layout_varies() -> None:
    """Different frame_id lengths within a topic -> variable layout -> generic decoder, same values."""
    ty = "geometry_msgs/msg/Vector3Stamped"
    text = msgdef(ty)
    msgs = [vec3(1.0, "a", 1, 2, 3), vec3(2.0, "bbbbbbbbb", 4, 5, 6), vec3(3.0, "a", 7, 8, 9)]
    datas = encode(ty, msgs, text)
    a = decode_topic("/x", ty, text, datas, [1, 2, 3])
    assert a.decoder == "generic" and a.frame_id is None
    np.testing.assert_array_equal(a.z, [3.0, 6.0, 9.0])
    np.testing.assert_array_equal(a.t, [1.0, 2.0, 3.0])
    # same frame, same length, but the string bytes differ -> also generic
    datas = encode(ty, [vec3(1.0, "ab", 1, 2, 3), vec3(2.0, "cd", 4, 5, 6)], text)
    assert decode_topic("/x", ty, text, datas, [1, 2]).decoder == "generic"
    datas = encode(ty, [vec3(1.0, "ab", 1, 2, 3), vec3(2.0, "ab", 4, 5, 6)], text)
    b = decode_topic("/x", ty, text, datas, [1, 2])
    assert b.decoder == "fixed" and b.frame_id == "ab"
    np.testing.assert_array_equal(b.y, [2.0, 5.0])


def test_undecodable_topic_is_skipped_with_a_warning(tmp_path: Path) -> None:
    """A topic whose payload does not match its schema: warning naming file and topic, others load."""
    from mcap.writer import Writer

    ty = "geometry_msgs/msg/Vector3Stamped"
    p = tmp_path / "mixed.mcap"
    with p.open("wb") as fh:
        w = Writer(fh)
        w.start(profile="ros2", library="test")
        sid = w.register_schema(ty, "ros2msg", msgdef(ty).encode())
        good, bad = w.register_channel("/aft/coning/true", "cdr", sid), w.register_channel("/aft/energy", "cdr", sid)
        w.add_message(good, log_time=1, publish_time=1,
                      data=encode(ty, [vec3(121.0, "inertial", 1, 2, 3)])[0])
        w.add_message(bad, log_time=2, publish_time=2, data=b"\x00\x01\x00\x00\x01")  # truncated payload
        w.finish()
    run = load_run(p)
    assert set(run.topics) == {"/aft/coning/true"}
    assert len(run.warnings) == 1 and "mixed.mcap" in run.warnings[0] and "/aft/energy" in run.warnings[0]
    assert run.coning_true.coning[0] == 2.0


def test_parse_msgdefs_sections() -> None:
    defs = parse_msgdefs("sensor_msgs/msg/MagneticField", msgdef("sensor_msgs/msg/MagneticField"))
    assert defs["sensor_msgs/MagneticField"] == [("std_msgs/Header", "header", None),
                                                 ("geometry_msgs/Vector3", "magnetic_field", None),
                                                 ("float64", "magnetic_field_covariance", 9)]
    assert defs["builtin_interfaces/Time"] == [("int32", "sec", None), ("uint32", "nanosec", None)]
    # constants are not fields; bounded sequences are sequences
    d = parse_msgdefs("p/msg/T", "int32 FOO=1\nstring BAR = 'x'\nfloat64[<=3] v\nstring<=8 s\nHeader h\n")
    assert d["p/T"] == [("float64", "v", -1), ("string", "s", None), ("std_msgs/Header", "h", None)]


def test_bag_directory_and_errors(tmp_path: Path, run_bag: Path) -> None:
    d = tmp_path / "bagdir"
    d.mkdir()
    (d / "bagdir_0.mcap").write_bytes(run_bag.read_bytes())
    assert len(load_run(d, topics=["coning_true"]).coning_true.t) == 3396
    with pytest.raises(BagError, match="nope.mcap"):
        load_run(tmp_path / "nope.mcap")
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"this is not an mcap file at all")
    with pytest.raises(BagError, match="bad.mcap") as ei:
        load_run(bad)
    assert ei.value.path is not None and "bad.mcap" in str(ei.value.path)


def test_truncated_bag_partial_read(tmp_path: Path, run_bag: Path) -> None:
    data = run_bag.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    run = load_run(cut)
    assert run.warnings and all("cut.mcap" in w and "offset" in w for w in run.warnings)
    ct = run.coning_true
    assert ct is not None and 0 < len(ct.t) < 3396
    np.testing.assert_allclose(ct.coning, default_signals()["coning"](ct.t), rtol=1e-15)
    s = summarize(run)  # a partial run still summarises
    assert s.warnings == run.warnings


def test_bag_written_by_the_project_writer(tmp_path: Path) -> None:
    """The recorder's format (BagWriter: its definition texts, manifest record, directory layout)."""
    from oedipus_ros.bag import BagWriter, build_manifest, full_definition

    msgs = synthetic_messages(ns="aft", rate=1.0)
    manifest = build_manifest(name="writer_run", parameters={"flight.separation_start": 121.0,
                                                             "flight.separation_end": 450.0, "flight.end": 800.0},
                              commit=None, seed=None, scenario_file=None)
    out = tmp_path / "writer_run_bag"
    datas = {topic: encode(ty, [m for _, m in ms], full_definition(ty).text) for topic, (ty, ms) in msgs.items()}
    with BagWriter(out, layout="directory", manifest=manifest) as w:
        for topic, (ty, _) in msgs.items():
            w.add_topic(topic, ty)
        for lt, i, topic in sorted((lt, i, tp) for tp, (_, ms) in msgs.items() for i, (lt, _) in enumerate(ms)):
            w.write(topic, datas[topic][i], log_time_ns=lt)
    run = load_run(out)
    assert run.label == "writer_run" and run.namespace == "aft" and run.warnings == []
    assert all(a.decoder == "fixed" for n, a in run.topics.items() if n != "/flight/phase")
    s = summarize(run)
    assert s.timeline.sources["separation_end_s"] == "manifest"
    assert s.true.growth.time_constant_s == pytest.approx(DEFAULT_TAU, rel=1e-9)
    assert s.true.deviation_period.period_s == pytest.approx(100.0, rel=1e-6)
    assert s.precession.swept_deg == pytest.approx(-987.0, rel=1e-9)


# =========================================================================== summary


def test_summary_known_signals(run_bag: Path) -> None:
    s = summarize(load_run(run_bag))
    assert s.timeline.separation_start_s == 121.0 and s.timeline.separation_end_s == 450.0
    assert s.timeline.sources["separation_end_s"] == "manifest"
    sig = default_signals()
    tr = s.true
    assert tr.metrics.tipoff_coning_deg == pytest.approx(3.5, rel=1e-12)
    assert tr.tipoff_flight_time_s == pytest.approx(121.0)
    for T in (450.0, 800.0):
        row = tr.metrics.at[f"T+{T:g}"]
        assert row["deviation_deg"] == pytest.approx(math.degrees(sig["deviation"](np.array(T))), abs=1e-9)
        assert row["coning_deg"] == pytest.approx(3.5 * math.exp((T - 121) / DEFAULT_TAU), rel=1e-4)
        assert row["momentum_offset_deg"] == pytest.approx(8.0 + 0.01 * (T - 121), rel=1e-12)
    assert tr.metrics.max["coning_deg"]["flight_time_s"] == pytest.approx(800.0)
    assert tr.metrics.max["deviation_deg"]["value"] == pytest.approx(10.0, abs=1e-9)
    # exact exponential: the log-linear fit returns tau exactly
    assert tr.growth.time_constant_s == pytest.approx(DEFAULT_TAU, rel=1e-9)
    assert tr.growth.theta_start_deg == pytest.approx(3.5, rel=1e-9)
    assert tr.growth.r_squared == pytest.approx(1.0, abs=1e-12)
    for g in tr.growth_phases.values():
        assert g.time_constant_s == pytest.approx(DEFAULT_TAU, rel=1e-9)
    # 100 s sinusoid over the separation phase
    p = tr.deviation_period
    assert (p.t_start_s, p.t_end_s) == (pytest.approx(121.0), pytest.approx(450.0))
    assert p.period_s == pytest.approx(100.0, rel=1e-6)
    assert p.periodogram_period_s == pytest.approx(100.0, rel=0.03)
    assert p.zero_crossing_period_s == pytest.approx(100.0, rel=0.02)
    assert p.amplitude_deg == pytest.approx(3.0, rel=1e-6)
    assert p.n_cycles == pytest.approx(3.29, abs=0.01)
    # magnetometer only: same deviation, window fits at the window centres
    mg = s.magnetometer
    assert mg.metrics.tipoff_coning_deg == pytest.approx(3.5 * math.exp(10 / DEFAULT_TAU), rel=1e-12)
    assert mg.tipoff_flight_time_s == pytest.approx(131.0)  # the first window centre
    assert mg.metrics.at["T+450"]["coning_deg"] == pytest.approx(3.5 * math.exp(329 / DEFAULT_TAU), rel=1e-3)
    assert mg.metrics.at["T+450"]["deviation_deg"] == pytest.approx(tr.metrics.at["T+450"]["deviation_deg"], abs=1e-9)
    assert np.isnan(mg.metrics.at["T+800"]["coning_deg"])  # last window centre is T+791
    assert mg.growth.time_constant_s == pytest.approx(DEFAULT_TAU, rel=1e-9)
    assert mg.deviation_period.period_s == pytest.approx(100.0, rel=1e-6)
    # precession: -3 deg/s about the field until T+450, then fixed
    pr = s.precession
    assert pr.swept_deg == pytest.approx(-3.0 * 329.0, rel=1e-9)
    assert pr.azimuth_rate_during_deg_s == pytest.approx(-3.0, rel=1e-9)
    assert abs(pr.azimuth_rate_after_deg_s) < 1e-9
    assert pr.path_rate_during_deg_s == pytest.approx(3.0 * math.sin(D(8.0)), rel=1e-4)  # small-circle arc
    assert pr.path_rate_after_deg_s < 1e-9
    assert pr.stops_after_separation is True
    assert pr.offset_at_separation_end_deg == pytest.approx(8.0, abs=1e-9)


def test_fit_growth_noisy_and_decaying() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(121, 800, 2000)
    theta = D(3.5) * np.exp((t - 121) / 450.0) * np.exp(0.02 * rng.standard_normal(t.size))
    g = fit_growth(t, theta)
    assert g.time_constant_s == pytest.approx(450.0, rel=0.02)
    g = fit_growth(t, D(10) * np.exp(-(t - 121) / 200.0), (200.0, 700.0))
    assert g.time_constant_s == pytest.approx(-200.0, rel=1e-9) and g.t_start_s >= 200.0 and g.t_end_s <= 700.0
    assert fit_growth(t[:2], theta[:2]) is None
    assert fit_growth(t, np.full_like(t, np.nan)) is None


def test_dominant_period_ignores_nutation_and_noise() -> None:
    """Forward-payload-like deviation: 100 s cycle + stronger 14.2 s nutation + noise."""
    rng = np.random.default_rng(7)
    t = np.arange(121.0, 450.0 + 1e-9, 0.05)
    x = (D(7) + D(3) * np.sin(2 * np.pi * (t - 121) / 100.0 + 0.4) + D(4) * np.sin(2 * np.pi * t / 14.2)
         + D(0.2) * rng.standard_normal(t.size) + D(0.002) * (t - 121))
    p = dominant_period(t, x)
    assert p.period_s == pytest.approx(100.0, rel=0.01)
    assert p.zero_crossing_period_s == pytest.approx(100.0, rel=0.03)
    assert p.strongest_period_s == pytest.approx(14.2, rel=0.01)  # the nutation has more power
    assert p.amplitude_deg == pytest.approx(3.0, rel=0.03)
    # without the band the nutation wins
    assert dominant_period(t, x, min_period_s=None).period_s == pytest.approx(14.2, rel=0.01)
    assert dominant_period(t[:10], x[:10]) is None


def test_precession_general_field_direction() -> None:
    """Same precession about a tilted field: rotate H, pass the field direction."""
    from scipy.spatial.transform import Rotation

    t = np.arange(121.0, 800.0, 0.5)
    Rm = Rotation.from_euler("xy", [20.0, -35.0], degrees=True)
    H = Rm.apply(precessing_H(t, rate_deg_s=1.5, beta_deg=12.0))
    from oedipus_ros.analysis.bagdata import MomentumSeries

    pr = momentum_precession(MomentumSeries(t, H), 121.0, 450.0, field_direction=Rm.apply([0.0, 0.0, 2.0]))
    assert pr.swept_deg == pytest.approx(1.5 * 329, rel=1e-9)
    assert pr.offset_at_end_deg == pytest.approx(12.0, rel=1e-9)
    assert pr.stops_after_separation is True
    # momentum keeps moving after separation (e.g. residual tension) -> does not stop
    H2 = precessing_H(t, rate_deg_s=1.5, t_stop=1e9)
    pr2 = momentum_precession(MomentumSeries(t, H2), 121.0, 450.0)
    assert pr2.stops_after_separation is False
    assert pr2.azimuth_rate_after_deg_s == pytest.approx(1.5, rel=1e-9)


def test_summary_without_manifest_uses_phases(tmp_path: Path) -> None:
    p = synthetic_bag(tmp_path / "nomanifest.mcap", manifest=None, t_sep=400.0, rate=2.0,
                      log_offset_ns=1_600_000_000_000_000_000)
    run = load_run(p)
    assert run.manifest is None and run.label == "nomanifest"
    s = summarize(run)
    assert s.timeline.separation_end_s == pytest.approx(400.0)
    assert s.timeline.sources == {"separation_start_s": "phase", "separation_end_s": "phase", "end_s": "data"}
    assert s.precession.swept_deg == pytest.approx(-3.0 * 279.0, rel=1e-9)
    # only H loaded: no coning summaries, precession with the default separation end
    s2 = summarize(load_run(p, topics=["angular_momentum"]))
    assert s2.true is None and s2.magnetometer is None
    assert s2.timeline.sources["separation_end_s"] == "default" and s2.timeline.separation_end_s == 450.0


def test_summary_to_dict_is_json(run_bag: Path) -> None:
    d = summarize(load_run(run_bag)).to_dict()
    text = json.dumps(d, allow_nan=False)  # NaN became null
    back = json.loads(text)
    assert back["magnetometer"]["at"]["T+800"]["coning_deg"] is None
    assert back["true"]["growth"]["time_constant_s"] == pytest.approx(DEFAULT_TAU)


# =========================================================================== plots


def test_plot_runs_overlay(tmp_path: Path, run_bag: Path) -> None:
    from oedipus_ros.reports.figures import plot_runs

    other = synthetic_bag(tmp_path / "other.mcap", manifest=None, rate=2.0, ns="aft",
                          H=lambda t: precessing_H(t, rate_deg_s=-1.0, beta_deg=11.0))
    runs = [load_run(run_bag), load_run(other)]
    out = tmp_path / "fig" / "runs.png"
    fig = plot_runs(runs, out)
    assert out.stat().st_size > 10_000 and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    axes = {ax.get_label(): ax for ax in fig.axes}
    assert {"deviation", "coning", "momentum_offset", "momentum_path"} <= set(axes)
    dev = axes["deviation"]
    assert dev.get_xlim() == pytest.approx((121.0, 800.0))
    assert "deg" in dev.get_ylabel()
    labels = [t.get_text() for t in fig.legends[0].get_texts()] if fig.legends else \
        [t.get_text() for t in dev.get_legend().get_texts()]
    assert "forward_synthetic" in labels and "other" in labels
    # the true deviation line of the first run is in degrees
    line = next(ln for ln in dev.get_lines() if ln.get_label() == "forward_synthetic")
    x, y = line.get_data()
    np.testing.assert_allclose(y, np.degrees(default_signals()["deviation"](np.asarray(x))), rtol=1e-12)
    # H path: offset from the field times (cos, sin) of the azimuth, degrees; separation end marked
    hp = axes["momentum_path"]
    path = next(ln for ln in hp.get_lines() if ln.get_label() == "forward_synthetic")
    px, py = (np.asarray(v) for v in path.get_data())
    np.testing.assert_allclose(np.hypot(px, py), 8.0, rtol=1e-9)
    marks = [ln for ln in hp.get_lines() if ln.get_label().startswith("_sepend")]
    assert len(marks) == 2
    mx, my = (np.asarray(v) for v in marks[0].get_data())
    psi = math.radians(-3.0 * 329 + 126.0)
    assert (mx[0], my[0]) == (pytest.approx(8 * math.cos(psi), abs=1e-6), pytest.approx(8 * math.sin(psi), abs=1e-6))


def test_loader_module_is_ros_free() -> None:
    import ast

    for mod in ("bagdata", "summary", "metrics", "reproduction", "coupled_facts", "energy_study"):
        src = (Path(bagdata.__file__).parent / f"{mod}.py").read_text()
        names = {a.name.split(".")[0] for n in ast.walk(ast.parse(src)) if isinstance(n, (ast.Import, ast.ImportFrom))
                 for a in (n.names if isinstance(n, ast.Import) else [n]) if getattr(a, "name", None)}
        mods = {n.module.split(".")[0] for n in ast.walk(ast.parse(src)) if isinstance(n, ast.ImportFrom) and n.module}
        assert not ({"rclpy", "rosbag2_py", "rclpy_message_converter"} & (names | mods)), mod
