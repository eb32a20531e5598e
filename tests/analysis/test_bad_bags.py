"""Damaged bags and output names: ``oedipus-fit`` warns about a truncated or byte-flipped bag
with the offsets and refuses it unless told to accept a partial bag; ``oedipus-analyze --plot``
prints the path matplotlib actually wrote."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from test_analysis import synthetic_bag  # noqa: E402


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("damaged")
    whole = synthetic_bag(d / "whole.mcap", ns="aft", rate=2.0)
    data = whole.read_bytes()
    cut = d / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    flipped = bytearray(data)
    at = len(data) // 5  # inside the first chunk, which holds coning/measured
    flipped[at:at + 64] = bytes(b ^ 0xFF for b in flipped[at:at + 64])
    flip = d / "flipped.mcap"
    flip.write_bytes(bytes(flipped))
    return {"whole": whole, "cut": cut, "flipped": flip}


class _Reached(Exception):
    """Raised by the stand-in for the fit: the command got past the reference checks."""


@pytest.fixture()
def no_fit(monkeypatch):
    """Replace the (minutes-long) fit by a check that it was reached, with the reference it got."""
    import oedipus_ros.fit

    def reached(scenario, ref, params, **kw):  # noqa: ANN001, ANN003
        raise _Reached(len(ref))

    monkeypatch.setattr(oedipus_ros.fit, "calibrate", reached)


@pytest.mark.parametrize("which", ["cut", "flipped"])
def test_fit_refuses_a_damaged_bag_and_names_the_offsets(which, bags, no_fit, capsys):
    from oedipus_ros.cli.fit import main

    assert main([str(bags[which]), "--scenario", "aft_tether", "--params", "tether.tension"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    warnings = [ln for ln in err.splitlines() if ln.startswith("oedipus-fit: warning: ")]
    assert warnings and all(str(bags[which]) in ln for ln in warnings), err
    assert any("offset" in ln for ln in warnings), err
    assert err.splitlines()[-1].endswith("use --accept-partial to fit the part that was read"), err


def test_fit_accepts_a_partial_bag_when_told_to(bags, no_fit, capsys):
    from oedipus_ros.cli.fit import main

    with pytest.raises(_Reached) as reached:
        main([str(bags["cut"]), "--scenario", "aft_tether", "--params", "tether.tension", "--accept-partial"])
    assert 2 <= reached.value.args[0] < 1359  # part of the 679 s at 2 Hz
    assert "oedipus-fit: warning: " in capsys.readouterr().err


def test_fit_takes_a_whole_bag_without_warnings(bags, no_fit, capsys):
    from oedipus_ros.cli.fit import main

    with pytest.raises(_Reached):
        main([str(bags["whole"]), "--scenario", "aft_tether", "--params", "tether.tension"])
    assert capsys.readouterr().err == ""


def test_analyze_plot_without_a_suffix_prints_the_file_written(bags, tmp_path, capsys):
    from oedipus_ros.cli.analyze import main

    assert main([str(bags["whole"]), "--plot", str(tmp_path / "figure")]) == 0
    written = tmp_path / "figure.png"
    assert written.read_bytes()[:4] == b"\x89PNG"
    assert f"plot: {written}" in capsys.readouterr().out.splitlines()
