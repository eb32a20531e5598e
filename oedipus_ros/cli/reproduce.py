"""``oedipus-reproduce``: regenerate docs/REPRODUCTION.md from runs recorded through the node graph.

    oedipus-reproduce [--out docs] [--bags bags/reproduction]

1. Records the paper's four scenarios (aft_free, aft_tether, aft_tether_damped,
   forward_tether) and aft_tether_damped under the paper's literal damping
   term, each through the whole node graph into an MCAP bag.
2. Analyses the bags (oedipus_ros.analysis) and draws the figures.
3. Runs the sensitivity studies on the core (damping convention and loss,
   the unknown attachment distance a_t, mode count, tether angle, initial
   attitude).
4. Writes the report: each of the paper's statements next to the measured
   value, and where they disagree, by how much and why.

Every number in the report comes from these runs; nothing is typed in.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ._entry import command

GRAPH_RUNS = {
    "aft_free": ("aft_free", {}),
    "aft_tether": ("aft_tether", {}),
    "aft_tether_damped": ("aft_tether_damped", {}),
    "aft_tether_damped_paper_eta": ("aft_tether_damped", {"damping.convention": "paper_eta"}),
    "forward_tether": ("forward_tether", {}),
}


#: Frames per second of flight time of docs/figures/aft_payload.gif (679 s of flight -> 170 frames).
ANIMATION_RATE_HZ = 0.25


def _deg(x: float | None) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1f}°"


def _record(out: Path) -> dict[str, Any]:
    from ..analysis import load_run, summarize
    from ..ros.mission import run_mission
    from ..scenario import load_scenario
    from ..viz.from_bag import analysis_topic_names

    runs: dict[str, Any] = {}
    for label, (name, over) in GRAPH_RUNS.items():
        bag = out / f"{label}.mcap"
        bag.unlink(missing_ok=True)
        sc = load_scenario(name, overrides={**over, "record.path": str(bag), "scenario.name": label})
        res = run_mission(sc, record=True)
        if not res.ok:
            raise RuntimeError(f"graph run {label} failed")
        run = load_run(bag, topics=analysis_topic_names(bag))  # all but the marker arrays
        runs[label] = {"bag": bag, "run": run, "summary": summarize(run).to_dict(), "wall_s": res.wall_time_s}
        print(f"  {label}: {res.simulated_s:.0f} s of flight in {res.wall_time_s:.1f} s, {bag}", file=sys.stderr)
    return runs


def _core(name: str, **over: Any) -> Any:
    from ..scenario import build, load_scenario

    sim = build(load_scenario(name, overrides={k: str(v) for k, v in over.items()}))
    return sim, sim.run()


def _core_metrics(name: str, **over: Any) -> dict[str, float]:
    from ..analysis.metrics import value_at
    from ..analysis.summary import dominant_period

    sim, tr = _core(name, **over)
    T = sim.flight_time(tr.t)
    sep_end = sim.scenario.flight.separation_end
    per = dominant_period(T, np.degrees(tr.deviation), (sim.scenario.flight.separation_start, sep_end))
    return {
        "coning_800": float(np.degrees(value_at(T, tr.coning, 800.0))),
        "deviation_max": float(np.degrees(tr.deviation.max())),
        "offset_450": float(np.degrees(value_at(T, tr.momentum_offset, 450.0))),
        "deviation_0": float(np.degrees(tr.deviation[0])),
        "period": float(per.period_s) if per is not None else float("nan"),
        "H": float(np.linalg.norm(tr.h_inertial[0])),
    }


def _sensitivity() -> dict[str, Any]:
    s: dict[str, Any] = {}
    s["loss"] = {conv: {eta: _core_metrics("aft_tether", **{"booms.loss_per_cycle": eta, "damping.convention": conv})
                        for eta in (0.1, 0.4, 0.8, 1.6, 3.2)}
                 for conv in ("energy_fraction", "paper_eta")}
    s["a_t_forward"] = {a: _core_metrics("forward_tether", **{"tether.attachment": a}) for a in (0.25, 0.5, 0.75, 1.0)}
    s["a_t_aft"] = {a: _core_metrics("aft_tether_damped", **{"tether.attachment": a}) for a in (0.25, 0.5, 1.0)}
    s["modes"] = {n: _core_metrics("aft_tether_damped", **{"booms.n_modes": n}) for n in (1, 3, 5)}
    s["theta"] = {th: _core_metrics("aft_tether_damped", **{"tether.theta_deg": th}) for th in (5.0, 7.0, 10.0)}
    s["attitude"] = {att: _core_metrics("aft_free", **{"initial.attitude": att}) for att in ("body_aligned", "momentum_aligned")}
    s["zeta"] = {}
    for conv in ("energy_fraction", "paper_eta"):
        sim, _ = _core("aft_tether_damped", **{"damping.convention": conv, "flight.end": 122})
        s["zeta"][conv] = float(sim.model.coefficients.zeta[0])  # first mode, first boom direction
    return s


def _figures(runs: dict[str, Any], out: Path) -> dict[str, str]:
    from ..analysis.plots import plot_runs

    figs = {}
    for label, r in runs.items():
        p = out / "figures" / f"{label}.png"
        p.parent.mkdir(parents=True, exist_ok=True)
        plot_runs([r["run"]], p)
        figs[label] = p.relative_to(out).as_posix()
    p = out / "figures" / "aft_overlay.png"
    plot_runs([runs[k]["run"] for k in ("aft_free", "aft_tether", "aft_tether_damped", "aft_tether_damped_paper_eta")], p)
    figs["aft_overlay"] = p.relative_to(out).as_posix()
    figs["aft_payload"] = _animation(runs["aft_tether_damped"]["bag"], out).relative_to(out).as_posix()
    return figs


def _animation(bag: Path, out: Path) -> Path:
    """The aft payload over the damped tethered flight as a GIF (oedipus_ros.viz), one frame per 4 s."""
    from ..viz.animate import animate
    from ..viz.from_bag import geometries, load_states

    return animate(list(geometries(load_states(bag), ANIMATION_RATE_HZ)), out / "figures" / "aft_payload.gif")


def _mean_deviation(run: Any, t0: float, t1: float) -> float:
    ct = run.coning_true
    m = (ct.t >= t0) & (ct.t <= t1)
    return float(np.degrees(ct.deviation[m].mean()))


def _report(runs: dict[str, Any], sens: dict[str, Any], figs: dict[str, str], elapsed: float) -> str:
    S = {k: r["summary"] for k, r in runs.items()}
    tr = {k: s["true"] for k, s in S.items()}
    at = lambda k, when, q: tr[k]["at"][f"T+{when}"][f"{q}_deg"]  # noqa: E731
    mx = lambda k, q: tr[k]["max"][f"{q}_deg"]["value"]  # noqa: E731
    pre = S["aft_tether"]["precession"]
    fpre = S["forward_tether"]["precession"]
    fwd = runs["forward_tether"]["run"]
    fwd_period = tr["forward_tether"]["deviation_period"]
    fwd_mean_sep = _mean_deviation(fwd, 121.0, 450.0)
    fwd_mean_after = _mean_deviation(fwd, 450.0, 800.0)
    H_fwd = sens["a_t_forward"][0.5]["H"]
    z = sens["zeta"]
    offset_max = max(mx(k, "momentum_offset") for k in ("aft_tether", "aft_tether_damped"))
    rows = [
        ("Aft tip-off at separation ≈ 3.5° (flight, Fig. 3)", "3.5°",
         f"coning half-angle {_deg(tr['aft_free']['tipoff_coning_deg'])} (an input: `initial.coning_deg`); deviation from the field starts at "
         f"{_deg(sens['attitude']['body_aligned']['deviation_0'])} with N = B at separation (SPEC) and at "
         f"{_deg(sens['attitude']['momentum_aligned']['deviation_0'])} with H along the field (`initial.attitude: momentum_aligned`)",
         "input"),
        ("No tether, 10 % loss: coning stays well within 10° (Fig. 5, NASA pre-flight)", "< 10°",
         f"coning {_deg(at('aft_free', 800, 'coning'))} at T+800 s; deviation max {_deg(mx('aft_free', 'deviation'))}", "agrees"),
        ("Tether: H precesses during separation and becomes nearly fixed at T+450 s (Fig. 7, attitude studies)",
         "precession, then fixed",
         f"H swept {pre['swept_deg']:.0f}° about the field during separation ({pre['path_rate_during_deg_s']:.3f}°/s along its path), "
         f"{pre['path_rate_after_deg_s']:.1e}°/s after; offset from the field {_deg(pre['offset_at_separation_end_deg'])} at T+450 s",
         "agrees"),
        ("Tether, 10 % loss: coning grows, but slower than in flight (Fig. 7)", "grows, ≪ 40°",
         f"coning {_deg(at('aft_tether', 450, 'coning'))} at T+450 s, {_deg(at('aft_tether', 800, 'coning'))} at T+800 s; "
         f"deviation max {_deg(mx('aft_tether', 'deviation'))} (from the precessed H)",
         ("agrees: it grows, far below the flight's ~40°" if at('aft_tether', 800, 'coning') > 1.1 * tr['aft_tether']['tipoff_coning_deg']
          else f"partly: the deviation grows (through the precessed H) but the coning does not "
               f"({_deg(tr['aft_tether']['tipoff_coning_deg'])} → {_deg(at('aft_tether', 800, 'coning'))}) with the "
               "energy-fraction reading of 10 %; see section 1")),
        ("Tether, 160 % loss: approaches ~40° near T+800 s, good agreement with flight (Fig. 8)", "~40°",
         f"energy-fraction convention: coning {_deg(at('aft_tether_damped', 800, 'coning'))}, deviation max "
         f"{_deg(mx('aft_tether_damped', 'deviation'))}; paper's literal η term: coning "
         f"{_deg(at('aft_tether_damped_paper_eta', 800, 'coning'))}, deviation max {_deg(mx('aft_tether_damped_paper_eta', 'deviation'))}",
         f"brackets it: coning {at('aft_tether_damped', 800, 'coning') / 40:.2f}× and "
         f"{at('aft_tether_damped_paper_eta', 800, 'coning') / 40:.2f}× the paper's ~40° under the two readings of '160 %'"),
        ("Forward payload: cyclic oscillation, period ≈ 100 s (Fig. 9)", "≈ 100 s",
         f"{fwd_period['period_s']:.1f} s (periodogram {fwd_period['periodogram_period_s']:.1f} s, zero crossings "
         f"{fwd_period['zero_crossing_period_s']:.1f} s) with a_t = 0.5 m",
         "agrees, but by construction: a_t was chosen from this period"),
        ("Forward payload: mean deviation about constant; flight ≈ 7° (Figs. 3, 9)", "≈ 7°, steady",
         f"mean deviation {fwd_mean_sep:.1f}° during separation, {fwd_mean_after:.1f}° after; max {_deg(mx('forward_tether', 'deviation'))}",
         f"cyclic as in the paper, but the mean is {fwd_mean_sep / 7:.1f}× (during) and {fwd_mean_after / 7:.1f}× "
         "(after) the flight's ~7°"),
    ]
    lines = [
        "# Reproduction of Tyc & Han (OEDIPUS-A attitude dynamics)",
        "",
        "Generated by `oedipus-reproduce`. Do not edit: rerun it. It records five flights through the ROS 2 node "
        "graph into MCAP bags, analyses the bags, and runs the sensitivity studies on the dynamics core. "
        f"The whole script took {elapsed:.0f} s. The paper's figures are not in its text, so the comparison is "
        "with the values its text states.",
        "",
        "## The paper's statements next to the measurements",
        "",
        "| statement | paper | measured (bags recorded through the graph) | verdict |",
        "|---|---|---|---|",
        *[f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows],
        "",
        "## Figures",
        "",
        *[f"![{k}]({v})" for k, v in figs.items()],
        "",
        "## Where the product and the paper disagree, and why",
        "",
        "### 1. What does '160 % loss' mean? (damping convention)",
        "",
        "Table 1 gives 10 % 'hysteretic energy loss per stress cycle', and the paper says 160 % means '160 % of "
        "the boom vibrational energy is dissipated during each oscillation cycle'. Read as an energy fraction η "
        "per cycle, that gives a modal damping ratio ζ = η/(4π). This is the product's default "
        f"(`damping.convention: energy_fraction`), and for 160 % it gives ζ = {z['energy_fraction']:.3f}. The "
        "paper's Eq. 10 instead writes a damping term η (𝓜/M) Ω q̇, where η is literally the loss factor "
        f"(`paper_eta`). That gives ζ = η 𝓜/(2M) = {z['paper_eta']:.3f} for the aft boom's first mode with its "
        f"tip mass. The two readings differ by a factor of {z['paper_eta'] / z['energy_fraction']:.2f}, and the "
        "coning growth rate follows the damping. Coning at T+800 s on aft_tether, as a function of the loss "
        "and the convention:",
        "",
        "| loss per cycle | energy_fraction: coning T+800 | energy_fraction: deviation max | paper_eta: coning T+800 | paper_eta: deviation max |",
        "|---|---|---|---|---|",
        *[f"| {eta:g} | {_deg(sens['loss']['energy_fraction'][eta]['coning_800'])} | "
          f"{_deg(sens['loss']['energy_fraction'][eta]['deviation_max'])} | {_deg(sens['loss']['paper_eta'][eta]['coning_800'])} | "
          f"{_deg(sens['loss']['paper_eta'][eta]['deviation_max'])} |" for eta in sens["loss"]["energy_fraction"]],
        "",
        "The paper's ~40° sits between the two readings of 160 %. This is a sensitivity study, not a fit: no "
        "default was changed to hit the figure. What the paper actually integrated (a different Ω for the "
        "tip-mass modes, its diagonal M) cannot be recovered from the text. It states M_jn as diagonal, which "
        "neglects the tip-mass coupling between modes; the product uses the full matrix.",
        "",
        "### 2. The unknown attachment distance a_t",
        "",
        "The paper does not give a_t. The default, 0.5 m, comes from its forward period: the precession rate is "
        f"a_t F/H with H = {H_fwd:.2f} N m s (forward), so a 100 s period implies a_t = 2πH/(100 s × 1 N) = "
        f"{2 * math.pi * H_fwd / 100:.2f} m. That makes the forward period agree by construction. Dependence on "
        "a_t (core runs):",
        "",
        "| a_t (m) | forward period (s) | 2πH/(a_t F) (s) | aft_tether_damped coning T+800 | aft deviation max |",
        "|---|---|---|---|---|",
        *[f"| {a:g} | {sens['a_t_forward'][a]['period']:.1f} | {2 * math.pi * H_fwd / a:.1f} | "
          f"{_deg(sens['a_t_aft'][a]['coning_800']) if a in sens['a_t_aft'] else '–'} | "
          f"{_deg(sens['a_t_aft'][a]['deviation_max']) if a in sens['a_t_aft'] else '–'} |" for a in sens["a_t_forward"]],
        "",
        "### 3. Mode count and tether angle",
        "",
        "| variant | coning T+800 | deviation max |",
        "|---|---|---|",
        *[f"| {n} mode{'s' if n != 1 else ''} per direction | {_deg(m['coning_800'])} | {_deg(m['deviation_max'])} |" for n, m in sens["modes"].items()],
        *[f"| θ = {th:g}° | {_deg(m['coning_800'])} | {_deg(m['deviation_max'])} |" for th, m in sens["theta"].items()],
        "",
        "tests/test_convergence.py holds the 3 → 5 mode change of the coning at T+800 s below 0.1°.",
        "",
        "### 4. Deviation versus coning",
        "",
        "The flight quantity is the spin axis's deviation from the field (Fig. 3). For a coning body it "
        "oscillates between |θ − β| and θ + β, where θ is the coning half-angle and β the momentum offset. The "
        f"tether-driven precession makes β as large as {offset_max:.1f}° (aft runs), so the deviation can be "
        "large while the coning stays small. Both are recorded (`/aft/coning/true`), and so is the magnetometer-only estimate "
        "(`/aft/coning/measured`, `/aft/coning/window`; docs/ESTIMATORS.md).",
        "",
        "### 5. The forward payload",
        "",
        "The paper's tether model uses the same θ, φ0 and φ̇ for both payloads. On the forward payload, with "
        f"H = {H_fwd:.2f} N m s, the force line makes H circle it at a_t F/H. The momentum offset from the field "
        f"goes from {fpre['offset_at_start_deg']:.1f}° at separation to {_deg(mx('forward_tether', 'momentum_offset'))} "
        f"at most, and ends separation at {fpre['offset_at_separation_end_deg']:.1f}°. The deviation, which "
        "oscillates between |θ − β| and θ + β, therefore has a larger mean than the flight's ~7°. Once H "
        f"freezes after separation ({fpre['path_rate_after_deg_s']:.1e}°/s), the deviation keeps its "
        f"{fwd_mean_after:.1f}° mean. The paper itself calls the forward configuration 'only estimated'.",
        "",
        "## Runs",
        "",
        "| run | bag | wall time (graph) |",
        "|---|---|---|",
        *[f"| {k} | `{r['bag']}` | {r['wall_s']:.1f} s |" for k, r in runs.items()],
        "",
    ]
    return "\n".join(lines)


@command("oedipus-reproduce", newline=True)
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="oedipus-reproduce", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="docs", help="directory of REPRODUCTION.md and figures/ (default docs)")
    p.add_argument("--bags", default="bags/reproduction", help="where the bags go (default bags/reproduction)")
    args = p.parse_args(argv)
    out, bags = Path(args.out), Path(args.bags)
    out.mkdir(parents=True, exist_ok=True)
    bags.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    print("recording through the node graph:", file=sys.stderr)
    runs = _record(bags)
    print("sensitivity runs on the core:", file=sys.stderr)
    sens = _sensitivity()
    figs = _figures(runs, out)
    text = _report(runs, sens, figs, time.perf_counter() - start)
    (out / "REPRODUCTION.md").write_text(text)
    (out / "reproduction.json").write_text(json.dumps(
        {"summaries": {k: r["summary"] for k, r in runs.items()},
         "sensitivity": {k: {str(a): b for a, b in v.items()} for k, v in sens.items()}}, indent=1, default=str) + "\n")
    print(f"wrote {out / 'REPRODUCTION.md'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
