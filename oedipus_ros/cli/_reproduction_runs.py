"""The runs behind ``oedipus-reproduce`` (cli/reproduce.py): the five flights through the node graph, the
sensitivity runs on the core and coupled_flight through the coupled graph, turned into results
(:mod:`oedipus_ros.analysis`) and rendered (:mod:`oedipus_ros.reports`).

A module of its own so that ``oedipus-reproduce --energy-only`` does not import the graph (rclpy), the
core's kernels and the reproduction's figures.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import load_run, summarize
from ..analysis.coupled_facts import PrescribedTether, compare_coupled, coupled_facts
from ..analysis.reproduction import CoreMetrics, GraphRun, Sensitivity, core_metrics, reproduction_results
from ..dynamics.payload import oedipus_aft, oedipus_forward
from ..errors import RunError
from ..reports import reproduction as report
from ..graph.mission import run_mission
from ..scenario import build, load_scenario
from ..viz.from_bag import analysis_topic_names


GRAPH_RUNS = {
    "aft_free": ("aft_free", {}),
    "aft_tether": ("aft_tether", {}),
    "aft_tether_damped": ("aft_tether_damped", {}),
    "aft_tether_damped_paper_eta": ("aft_tether_damped", {"damping.convention": "paper_eta"}),
    "forward_tether": ("forward_tether", {}),
}


def _record(out: Path) -> dict[str, GraphRun]:
    runs: dict[str, GraphRun] = {}
    for label, (name, over) in GRAPH_RUNS.items():
        bag = out / f"{label}.mcap"
        bag.unlink(missing_ok=True)
        sc = load_scenario(name, overrides={**over, "record.path": str(bag), "scenario.name": label})
        res = run_mission(sc, record=True)
        if not res.ok:
            raise RunError(f"graph run {label} failed: {res.failure}")
        run = load_run(bag, topics=analysis_topic_names(bag))  # all but the marker arrays
        runs[label] = GraphRun(label, bag, run, summarize(run), res.wall_time_s)
        print(f"  {label}: {res.simulated_s:.0f} s of flight in {res.wall_time_s:.1f} s, {bag}", file=sys.stderr)
    return runs


def _core(name: str, **over: Any) -> Any:  # noqa: ANN401
    sim = build(load_scenario(name, overrides={k: str(v) for k, v in over.items()}))
    return sim, sim.run()


def _core_metrics(name: str, **over: Any) -> CoreMetrics:  # noqa: ANN401
    sim, tr = _core(name, **over)
    fl = sim.scenario.flight
    return core_metrics(sim.flight_time(tr.t), deviation=tr.deviation, coning=tr.coning,
                        momentum_offset=tr.momentum_offset, h_inertial=tr.h_inertial,
                        separation=(fl.separation_start, fl.separation_end))


def _sensitivity() -> Sensitivity:
    loss = {conv: {eta: _core_metrics("aft_tether", **{"booms.loss_per_cycle": eta, "damping.convention": conv})
                   for eta in (0.1, 0.4, 0.8, 1.6, 3.2)}
            for conv in ("energy_fraction", "paper_eta")}
    a_t_forward = {a: _core_metrics("forward_tether", **{"tether.attachment": a}) for a in (0.25, 0.5, 0.75, 1.0)}
    a_t_aft = {a: _core_metrics("aft_tether_damped", **{"tether.attachment": a}) for a in (0.25, 0.5, 1.0)}
    modes = {n: _core_metrics("aft_tether_damped", **{"booms.n_modes": n}) for n in (1, 3, 5)}
    theta = {th: _core_metrics("aft_tether_damped", **{"tether.theta_deg": th}) for th in (5.0, 7.0, 10.0)}
    attitude = {att: _core_metrics("aft_free", **{"initial.attitude": att}) for att in ("body_aligned", "momentum_aligned")}
    zeta = {}
    for conv in ("energy_fraction", "paper_eta"):
        sim, _ = _core("aft_tether_damped", **{"damping.convention": conv, "flight.end": 122})
        zeta[conv] = float(sim.model.coefficients.zeta[0])  # first mode, first boom direction
    return Sensitivity(loss, a_t_forward, a_t_aft, modes, theta, attitude, zeta)


def coupled_section(bags: Path, out: Path) -> str:
    """Record coupled_flight through the coupled graph, compare its facts, return the section's markdown."""
    bag = bags / "coupled_flight.mcap"
    bag.unlink(missing_ok=True)
    sc = load_scenario("coupled_flight", overrides={"record.path": str(bag)})
    res = run_mission(sc, record=True)
    if not res.ok:
        raise RunError(f"graph run coupled_flight failed: {res.failure}")
    print(f"  coupled_flight: {res.simulated_s:.0f} s of flight in {res.wall_time_s:.1f} s, {bag}", file=sys.stderr)
    run = load_run(bag, namespace="aft")
    field = np.asarray(sc.field.direction, dtype=float)
    facts = coupled_facts(run, field=field / np.linalg.norm(field))
    pre = load_scenario("aft_tether")  # the prescribed model's inputs
    te = pre.tether
    prescribed = PrescribedTether(te.tension, te.theta_deg, te.phi_rate_deg_s, te.attachment, te.residual_tension,
                                  pre.flight.separation_end)
    cmp = compare_coupled(facts, prescribed, aft_mass_kg=oedipus_aft().mass, forward_mass_kg=oedipus_forward().mass,
                          separation_start_T_s=sc.flight.separation_start)
    figs = report.coupled_figures(run, cmp, out)
    return report.coupled_section(cmp, figs, bag=bag, simulated_s=res.simulated_s, wall_s=res.wall_time_s)


def full_report(bags: Path, out: Path) -> tuple[str, dict[str, Any]]:
    """Record the flights into ``bags``, run the sensitivity studies, draw the figures into ``out/figures``:
    the report's Markdown with its coupled section, and the JSON record (summaries, sensitivity)."""
    start = time.perf_counter()
    print("recording through the node graph:", file=sys.stderr)
    runs = _record(bags)
    print("sensitivity runs on the core:", file=sys.stderr)
    sens = _sensitivity()
    results = reproduction_results(runs, sens)
    figs = report.figures(results, out)
    text = report.report(results, figs, time.perf_counter() - start)
    print("coupled flight through the coupled graph:", file=sys.stderr)
    text = report.splice_coupled(text, coupled_section(bags, out))
    return text, {"summaries": {k: r.summary.to_dict() for k, r in runs.items()}, "sensitivity": sens.to_dict()}


def rewrite_coupled_section(bags: Path, out: Path) -> None:
    """``--coupled-only``: record coupled_flight and replace the coupled section of ``out/REPRODUCTION.md``."""
    doc = out / "REPRODUCTION.md"
    print("recording coupled_flight through the coupled graph:", file=sys.stderr)
    section = coupled_section(bags, out)
    doc.write_text(report.splice_coupled(doc.read_text() if doc.exists() else "# Reproduction\n", section))
    print(f"wrote the coupled section of {doc}", file=sys.stderr)
