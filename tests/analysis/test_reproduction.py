"""The reproduction's results as data (oedipus_ros.analysis.reproduction) and their rendering
(oedipus_ros.reports.reproduction), on synthetic bags whose signals are closed-form (test_analysis's
writer, an encoder independent of the loader), and the reports layer's place in the import graph.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from test_analysis import D, default_signals, synthetic_bag
from test_layers import PKG, imports_of, package_modules

from oedipus_ros.analysis import load_run, summarize
from oedipus_ros.analysis.reproduction import (
    GROWTH_FACTOR, CoreMetrics, GraphRun, Sensitivity, core_metrics, reproduction_results,
)
from oedipus_ros.reports.reproduction import report

LABELS = ("aft_free", "aft_tether", "aft_tether_damped", "aft_tether_damped_paper_eta", "forward_tether")
H_FWD = 26.0


def _growing(t: np.ndarray) -> np.ndarray:
    return default_signals()["coning"](t)


def _steady(t: np.ndarray) -> np.ndarray:
    return np.full_like(t, D(3.5))


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("reproduction")
    out = {label: synthetic_bag(tmp / f"{label}.mcap", ns="forward" if label == "forward_tether" else "aft", rate=1.0)
           for label in LABELS}
    out["aft_tether_steady"] = synthetic_bag(tmp / "aft_tether_steady.mcap", ns="aft", rate=1.0,
                                             signals={"coning": _steady})
    return out


def _metrics(k: float) -> CoreMetrics:
    return CoreMetrics(coning_800=10.0 + k, deviation_max=20.0 + k, offset_450=3.0, deviation_0=1.0 + k,
                       period=100.0 * k, H=H_FWD)


SENSITIVITY = Sensitivity(
    loss={c: {eta: _metrics(eta) for eta in (0.1, 1.6)} for c in ("energy_fraction", "paper_eta")},
    a_t_forward={a: _metrics(a) for a in (0.25, 0.5, 1.0)}, a_t_aft={a: _metrics(a) for a in (0.25, 0.5)},
    modes={n: _metrics(n) for n in (1, 3)}, theta={th: _metrics(th) for th in (5.0, 7.0)},
    attitude={"body_aligned": _metrics(0.0), "momentum_aligned": _metrics(2.0)},
    zeta={"energy_fraction": 0.127, "paper_eta": 0.279})


def _results(bags: dict[str, Path], aft_tether: str = "aft_tether"):  # noqa: ANN202
    runs = {}
    for label in LABELS:
        bag = bags[aft_tether if label == "aft_tether" else label]
        run = load_run(bag)
        runs[label] = GraphRun(label, bag, run, summarize(run), 1.5)
    return reproduction_results(runs, SENSITIVITY)


def test_core_metrics_of_closed_form_series():
    T = np.arange(121.0, 800.01, 0.5)
    dev = 0.1 + 0.05 * np.sin(2 * np.pi * (T - 121.0) / 100.0)
    coning = 0.06 + 1e-4 * (T - 121.0)
    H = np.tile([3.0, 4.0, 12.0], (T.size, 1))
    m = core_metrics(T, deviation=dev, coning=coning, momentum_offset=0.2 + 0 * T, h_inertial=H,
                     separation=(121.0, 450.0))
    assert m.coning_800 == pytest.approx(math.degrees(0.06 + 1e-4 * 679.0), rel=1e-12)
    assert m.deviation_max == pytest.approx(math.degrees(0.15), rel=1e-9)
    assert m.deviation_0 == pytest.approx(math.degrees(0.1), rel=1e-12)
    assert m.offset_450 == pytest.approx(math.degrees(0.2), rel=1e-12)
    assert m.period == pytest.approx(100.0, rel=1e-3)
    assert m.H == pytest.approx(13.0, rel=1e-15)


def test_sensitivity_json_keeps_the_record_layout():
    d = json.loads(json.dumps(SENSITIVITY.to_dict()))
    assert list(d) == ["loss", "a_t_forward", "a_t_aft", "modes", "theta", "attitude", "zeta"]
    assert list(d["loss"]["paper_eta"]) == ["0.1", "1.6"] and list(d["modes"]) == ["1", "3"]
    assert d["a_t_forward"]["0.25"] == {"coning_800": 10.25, "deviation_max": 20.25, "offset_450": 3.0,
                                        "deviation_0": 1.25, "period": 25.0, "H": H_FWD}
    assert d["zeta"] == {"energy_fraction": 0.127, "paper_eta": 0.279}


def test_the_results_as_data(bags: dict[str, Path]):
    R = _results(bags)
    t = np.arange(121.0, 800.5, 1.0)
    dev = np.degrees(default_signals()["deviation"](t))
    assert R.forward_mean_deviation_separation_deg == pytest.approx(dev[t <= 450.0].mean(), rel=1e-12)
    assert R.forward_mean_deviation_after_deg == pytest.approx(dev[t >= 450.0].mean(), rel=1e-12)
    assert R.forward_mean_over_flight == pytest.approx((dev[t <= 450.0].mean() / 7.0, dev[t >= 450.0].mean() / 7.0))
    assert R.implied_attachment_m == pytest.approx(2 * math.pi * H_FWD / 100.0, rel=1e-15)
    assert R.precession_period_s == pytest.approx({a: 2 * math.pi * H_FWD / a for a in (0.25, 0.5, 1.0)})
    assert R.zeta_ratio == pytest.approx(0.279 / 0.127)
    assert R.offset_max_deg == pytest.approx(8.0 + 0.01 * 679.0, rel=1e-9)  # the offset signal's value at T+800
    growth = 3.5 * math.exp(679.0 / 300.0)  # the exponential coning at T+800
    assert R.at("aft_tether", 800, "coning") == pytest.approx(growth, rel=1e-9)
    assert R.aft_tether_coning_grows
    assert R.coning_over_paper == pytest.approx({"aft_tether_damped": growth / 40, "aft_tether_damped_paper_eta": growth / 40})
    steady = _results(bags, "aft_tether_steady")
    assert steady.at("aft_tether", 800, "coning") == pytest.approx(3.5) and not steady.aft_tether_coning_grows
    assert steady.tipoff("aft_tether") * GROWTH_FACTOR > steady.at("aft_tether", 800, "coning")


def test_the_report_renders_the_statements_and_tables(bags: dict[str, Path]):
    R = _results(bags)
    text = report(R, {"aft_free": "figures/aft_free.png"}, 12.3)
    rows = {ln.split(" | ")[0]: ln for ln in text.splitlines() if ln.startswith("| ")}
    growth = 3.5 * math.exp(679.0 / 300.0)
    assert rows["| Tether, 10 % loss: coning grows, but slower than in flight (Fig. 7)"] == (
        f"| Tether, 10 % loss: coning grows, but slower than in flight (Fig. 7) | grows, ≪ 40° | coning "
        f"{3.5 * math.exp(329.0 / 300.0):.1f}° at T+450 s, {growth:.1f}° at T+800 s; deviation max 10.0° (from the "
        "precessed H) | agrees: it grows, far below the flight's ~40° |")
    assert rows["| Tether, 160 % loss: approaches ~40° near T+800 s, good agreement with flight (Fig. 8)"].endswith(
        f"| brackets it: coning {growth / 40:.2f}× and {growth / 40:.2f}× the paper's ~40° under the two readings of "
        "'160 %' |")
    assert rows["| Aft tip-off at separation ≈ 3.5° (flight, Fig. 3)"].startswith(
        "| Aft tip-off at separation ≈ 3.5° (flight, Fig. 3) | 3.5° | coning half-angle 3.5° (an input: "
        "`initial.coning_deg`); deviation from the field starts at 1.0° with N = B at separation (SPEC) and at 3.0°")
    assert rows["| 0.25"] == f"| 0.25 | 25.0 | {2 * math.pi * H_FWD / 0.25:.1f} | 10.2° | 20.2° |"
    assert rows["| 1"] == f"| 1 | 100.0 | {2 * math.pi * H_FWD:.1f} | – | – |"  # no aft run at a_t = 1 m
    assert rows["| 1 mode per direction"] == "| 1 mode per direction | 11.0° | 21.0° |"
    assert "![aft_free](figures/aft_free.png)" in text and "The whole script took 12 s." in text
    assert f"| aft_free | `{bags['aft_free']}` | 1.5 s |" in text
    steady = report(_results(bags, "aft_tether_steady"), {}, 1.0)
    assert "| partly: the deviation grows (through the precessed H) but the coning does not (3.5° → 3.5°) with the " \
           "energy-fraction reading of 10 %; see section 1 |" in steady


# ------------------------------------------------------------------------ the layer


def test_reports_sit_on_top_and_hold_every_matplotlib_import():
    """Only the commands import oedipus_ros.reports; only oedipus_ros.reports imports matplotlib (every
    import counts, function-local ones too)."""
    mods = package_modules()
    reports = f"{PKG}.reports"
    assert f"{reports}.figures" in mods and f"{reports}.energy" in mods
    importers, mpl = set(), set()
    for name, (src, is_pkg) in mods.items():
        imports = imports_of(name, src, is_package=is_pkg)
        if any(i == reports or i.startswith(reports + ".") for i in imports) and not name.startswith(reports):
            importers.add(name)
        if any(i.split(".")[0] == "matplotlib" for i in imports):
            mpl.add(name)
    assert importers and all(n.startswith(f"{PKG}.cli.") for n in importers), importers
    assert mpl and all(n.startswith(reports + ".") for n in mpl), mpl
