"""``oedipus-analyze`` through ``main(argv)``: table, JSON (validated against msgs_json/analysis.json),
plot, topic selection, spans, and the error paths (exit 2, one line naming the file, no traceback)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import jsonschema
import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from oedipus_ros.cli.analyze import main  # noqa: E402
from test_analysis import DEFAULT_TAU, precessing_H, synthetic_bag  # noqa: E402

SCHEMA = json.loads((Path(__file__).resolve().parents[2] / "msgs_json" / "analysis.json").read_text())


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("cli_bags")
    fwd = synthetic_bag(d / "forward_run.mcap", rate=2.0, noise_deg=0.2)
    aft = synthetic_bag(d / "aft_run.mcap", manifest=None, ns="aft", rate=2.0,
                        H=lambda t: precessing_H(t, rate_deg_s=-1.0, beta_deg=11.0))
    data = fwd.read_bytes()
    cut = d / "cut_run.mcap"
    cut.write_bytes(data[: len(data) // 2])
    bad = d / "garbage.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\xff" * 200)
    return {"forward": fwd, "aft": aft, "cut": cut, "bad": bad}


def _json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:
    assert main(argv) == 0
    out = capsys.readouterr().out
    doc = json.loads(out)
    jsonschema.validate(doc, SCHEMA, cls=jsonschema.Draft202012Validator)
    return doc


def test_schema_is_valid() -> None:
    jsonschema.Draft202012Validator.check_schema(SCHEMA)


def test_table(capsys: pytest.CaptureFixture[str], bags: dict[str, Path]) -> None:
    assert main([str(bags["forward"]), str(bags["aft"])]) == 0
    cap = capsys.readouterr()
    assert cap.err == ""
    out = cap.out
    assert "forward_synthetic" in out and "aft_run" in out  # manifest scenario name, else file stem
    assert "T+450" in out and "T+800" in out and "max" in out
    assert "300 over T+121..T+800" in out  # the growth time constant
    assert "stops after separation" in out


def test_json_validates_and_carries_the_numbers(capsys: pytest.CaptureFixture[str], bags: dict[str, Path]) -> None:
    doc = _json(capsys, [str(bags["forward"]), str(bags["aft"]), "--json"])
    assert [r["label"] for r in doc["runs"]] == ["forward_synthetic", "aft_run"]
    fwd, aft = doc["runs"]
    assert fwd["namespace"] == "forward" and aft["namespace"] == "aft" and aft["scenario"] is None
    assert fwd["true"]["tipoff_coning_deg"] == pytest.approx(3.5)
    assert fwd["true"]["growth"]["time_constant_s"] == pytest.approx(DEFAULT_TAU, rel=1e-9)
    assert fwd["true"]["deviation_period"]["period_s"] == pytest.approx(100.0, rel=1e-6)
    assert fwd["magnetometer"]["deviation_period"]["period_s"] == pytest.approx(100.0, rel=0.01)  # noisy
    assert fwd["magnetometer"]["at"]["T+800"]["coning_deg"] is None  # after the last window centre
    assert aft["precession"]["swept_deg"] == pytest.approx(-329.0, rel=1e-9)
    assert aft["precession"]["stops_after_separation"] is True
    assert aft["timeline"]["sources"]["separation_end_s"] == "phase"
    assert fwd["topics"]["/forward/coning/true"] == {"type": "geometry_msgs/msg/Vector3Stamped",
                                                     "messages": 1359, "loaded": True}


def test_topics_and_spans(capsys: pytest.CaptureFixture[str], bags: dict[str, Path]) -> None:
    doc = _json(capsys, [str(bags["forward"]), "--json", "--topics", "coning_true", "/forward/nope",
                         "--growth-span", "450", "800", "--period-span", "121", "800", "--min-period", "50"])
    r = doc["runs"][0]
    assert r["precession"] is None and r["magnetometer"] is None
    g = r["true"]["growth"]
    assert (g["t_start_s"], g["t_end_s"]) == (pytest.approx(450.0), pytest.approx(800.0))
    assert g["time_constant_s"] == pytest.approx(DEFAULT_TAU, rel=1e-9)
    p = r["true"]["deviation_period"]
    assert p["t_end_s"] == pytest.approx(800.0) and p["min_period_s"] == 50.0
    assert p["period_s"] == pytest.approx(100.0, rel=1e-6)
    assert not r["topics"]["/forward/coning/measured"]["loaded"]
    # without the phase topic and /clock, the manifest still gives the timeline
    assert r["timeline"]["sources"]["separation_end_s"] == "manifest"


def test_unknown_topic_is_a_warning(capsys: pytest.CaptureFixture[str], bags: dict[str, Path]) -> None:
    assert main([str(bags["forward"]), "--topics", "coning_true,/forward/nope"]) == 0
    err = capsys.readouterr().err
    assert "/forward/nope is not in the bag" in err and str(bags["forward"]) in err


def test_plot(capsys: pytest.CaptureFixture[str], bags: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "plots" / "runs.png"
    assert main([str(bags["forward"]), str(bags["aft"]), "--plot", str(out)]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert str(out) in capsys.readouterr().out
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main([str(bags["forward"]), "--plot", str(blocker / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(blocker / "x.png") in err and "Traceback" not in err


@pytest.mark.parametrize("which", ["missing", "bad"])
def test_bad_file_exit_2(capsys: pytest.CaptureFixture[str], bags: dict[str, Path], tmp_path: Path, which: str) -> None:
    path = tmp_path / "does_not_exist.mcap" if which == "missing" else bags["bad"]
    assert main([str(bags["forward"]), str(path)]) == 2
    cap = capsys.readouterr()
    assert cap.out == ""  # nothing reported when one of the bags cannot be read
    assert cap.err.count("\n") == 1 and str(path) in cap.err and "Traceback" not in cap.err
    assert cap.err.startswith("oedipus-analyze: error: ")


def test_partial_read_reports_with_warnings(capsys: pytest.CaptureFixture[str], bags: dict[str, Path]) -> None:
    assert main([str(bags["cut"]), "--json"]) == 0
    cap = capsys.readouterr()
    doc = json.loads(cap.out)
    jsonschema.validate(doc, SCHEMA, cls=jsonschema.Draft202012Validator)
    lines = [ln for ln in cap.err.splitlines() if ln]
    assert lines and all(ln.startswith("oedipus-analyze: warning: ") and str(bags["cut"]) in ln for ln in lines)
    assert any("byte offset" in ln for ln in lines)
    r = doc["runs"][0]
    assert r["warnings"] and r["true"] is not None
    assert r["true"]["t_end_s"] < 800.0
    assert r["true"]["at"]["T+800"]["coning_deg"] is None
    assert math.isclose(r["true"]["tipoff_coning_deg"], 3.5, rel_tol=1e-12)


@pytest.mark.parametrize("argv", [["--growth-span", "800", "450"], ["--min-period", "-1"], ["--stop-ratio", "0"],
                                  ["--growth-span", "1", "nan"], []])
def test_bad_options_exit_2(capsys: pytest.CaptureFixture[str], bags: dict[str, Path], argv: list[str]) -> None:
    with pytest.raises(SystemExit) as ei:
        main(([str(bags["forward"])] if argv else []) + argv)
    assert ei.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


# ----------------------------------------------------------- nothing loadable: say why, exit 2


def _foreign_mcap(path: Path) -> Path:
    """A valid MCAP file that is not a ROS 2 bag (JSON messages with a JSON schema)."""
    from mcap.writer import Writer

    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema(name="Pose", encoding="jsonschema", data=b'{"type": "object"}')
        cid = w.register_channel(topic="/pose", message_encoding="json", schema_id=sid)
        for i in range(3):
            w.add_message(channel_id=cid, log_time=i * 10**9, publish_time=i * 10**9, data=json.dumps({"x": i}).encode())
        w.finish()
    return path


def _undecodable_mcap(path: Path) -> Path:
    """A ROS 2 bag whose CDR payloads are too short for their schema."""
    from mcap.writer import Writer

    schema = ("std_msgs/Header header\ngeometry_msgs/Vector3 vector\n" + "=" * 80 + "\nMSG: std_msgs/Header\n"
              "builtin_interfaces/Time stamp\nstring frame_id\n" + "=" * 80 + "\nMSG: builtin_interfaces/Time\n"
              "int32 sec\nuint32 nanosec\n" + "=" * 80 + "\nMSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n")
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema(name="geometry_msgs/msg/Vector3Stamped", encoding="ros2msg", data=schema.encode())
        cid = w.register_channel(topic="/aft/coning/true", message_encoding="cdr", schema_id=sid)
        for i in range(3):
            w.add_message(channel_id=cid, log_time=i * 10**9, publish_time=i * 10**9, data=b"\x00\x01\x00\x00abc")
        w.finish()
    return path


@pytest.mark.parametrize(("make", "argv", "fragment"), [
    (_foreign_mcap, [], "holds no ROS 2 messages"),
    (_undecodable_mcap, [], "no requested topic decodes"),
    (None, ["--topics", "/nope"], "none of the requested topics is in the bag"),
], ids=["not-ros", "bad-cdr", "no-such-topic"])
def test_nothing_loaded_says_why_and_exits_2(capsys: pytest.CaptureFixture[str], bags: dict[str, Path],
                                              tmp_path: Path, make, argv: list[str], fragment: str) -> None:
    bag = make(tmp_path / "x.mcap") if make else bags["aft"]
    assert main([str(bag), *argv]) == 2
    err = capsys.readouterr().err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"oedipus-analyze: error: {bag}: ") and fragment in last, err
    assert "Traceback" not in err
