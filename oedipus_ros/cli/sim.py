"""``oedipus-sim``: run a scenario on the dynamics core, or analyse its modes.

    oedipus-sim run SCENARIO [--set key=value ...] [--csv PATH] [--summary PATH] [--json] [--energy]
    oedipus-sim modes SCENARIO [--set key=value ...] [--json]
    oedipus-sim calibrate-coupled [SCENARIO] [--set key=value ...] [--json]
    oedipus-sim keys [--markdown] | list

SCENARIO is a name in config/ (aft_free, aft_tether, aft_tether_damped,
forward_tether, coupled_flight) or a path to a scenario / ROS 2 parameter file. A coupled scenario
with ``line.beads`` > 0 (or ``--energy``) runs on the lumped-line kernel and adds the energy
bookkeeping (``line.beads_from``: beads from separation or from the spool stop). Exit status: 0
success, 2 bad input (the message names the key or file), 3 integration failure.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path
import sys
from typing import Any, TYPE_CHECKING

import numpy as np
from tqdm import tqdm

from .. import __version__
from ..analysis.metrics import coning_metrics, non_finite_series
from ..dynamics.integrate import method_advice, resolve_method, simulate
from ..errors import RunError
from ..graph_names import EXIT_NOT_CONVERGED
from ..scenario import build, describe_keys, format_keys, load_scenario, parse_set_args, scenario_names
from ._entry import command

if TYPE_CHECKING:
    from ..dynamics.integrate import Trajectory
    from ..scenario import Simulation


def _load(args: argparse.Namespace) -> "Simulation":
    return build(load_scenario(args.scenario, overrides=parse_set_args(args.set or [])))


def run_summary(sim: "Simulation", tr: "Trajectory") -> dict[str, Any]:
    """Machine-readable summary of one run (degrees for angles, SI otherwise)."""
    T = sim.flight_time(tr.t)
    H = np.linalg.norm(tr.h_inertial, axis=1)
    E = tr.energy
    metrics = coning_metrics(T, tr.deviation, tr.coning, tr.momentum_offset)
    dissipated = float(np.trapezoid(tr.dissipation, tr.t)) if len(tr.t) > 1 else 0.0
    sim_s = float(tr.t[-1] - tr.t[0])
    return {
        "scenario": sim.scenario.name,
        "version": __version__,
        "parameters": sim.scenario.to_flat(),
        "metrics": metrics.to_dict(),
        "conservation": {
            "H_norm_max_rel_change": float(np.abs(H / H[0] - 1).max()),
            "H_vector_max_rel_change": float(np.abs(tr.h_inertial - tr.h_inertial[0]).max() / H[0]),
            "energy_J": {"initial": float(E[0]), "final": float(E[-1])},
            "energy_max_rel_change": float(np.abs(E / E[0] - 1).max()),
            "dissipated_J": dissipated,
            "energy_balance_rel_error": float(abs((E[0] - E[-1]) - dissipated) / E[0]) if sim.tether.tension == 0 else None,
        },
        "performance": {
            "simulated_s": sim_s,
            "wall_time_s": tr.wall_time,
            "sim_s_per_wall_s": sim_s / tr.wall_time if tr.wall_time > 0 else None,
            "rhs_evaluations": tr.n_rhs,
            "modal_dof": tr.n,
            "integrator": {"method": sim.options.method, "rtol": sim.options.rtol, "atol": sim.options.atol,
                           "resolved_method": resolve_method(sim.model, sim.options.method)},
        },
    }


def _write_csv(path: Path, sim: "Simulation", tr: "Trajectory") -> None:
    """Time series in SI units and radians (body frame B, inertial frame N)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = {
        "flight_time_s": sim.flight_time(tr.t), "t_after_separation_s": tr.t,
        "deviation_rad": tr.deviation, "coning_half_angle_rad": tr.coning, "momentum_offset_rad": tr.momentum_offset,
        **{f"H_inertial_{a}_Nms": tr.h_inertial[:, i] for i, a in enumerate("xyz")},
        **{f"omega_body_{a}_rad_s": tr.omega[:, i] for i, a in enumerate("xyz")},
        **{f"quat_{a}": tr.quat[:, i] for i, a in enumerate("xyzw")},
        "kinetic_energy_J": tr.kinetic_energy, "potential_energy_J": tr.potential_energy,
        "dissipation_W": tr.dissipation,
    }
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(np.column_stack(list(cols.values())).tolist())


def _print_run(s: dict[str, Any]) -> None:
    m = s["metrics"]
    print(f"scenario {s['scenario']}: tip-off coning {m['tipoff_coning_deg']:.3f} deg")
    print(f"{'':10s}{'deviation':>12s}{'coning':>12s}{'H offset':>12s}   (deg)")
    for key, row in m["at"].items():
        print(f"{key:10s}" + "".join(f"{row[k]:12.3f}" for k in ("deviation_deg", "coning_deg", "momentum_offset_deg")))
    print(f"{'max':10s}" + "".join(f"{m['max'][k]['value']:12.3f}" for k in ("deviation_deg", "coning_deg", "momentum_offset_deg")))
    c, p = s["conservation"], s["performance"]
    print(f"|H| max rel. change {c['H_norm_max_rel_change']:.2e}; T+V {c['energy_J']['initial']:.4f} -> "
          f"{c['energy_J']['final']:.4f} J (dissipated {c['dissipated_J']:.4f} J)")
    rate = p["sim_s_per_wall_s"]
    print(f"{p['simulated_s']:.0f} s simulated in {p['wall_time_s']:.2f} s wall ({rate:.0f}x real time), "
          f"{p['rhs_evaluations']} RHS evaluations, {p['modal_dof']} modal DOF, {p['integrator']['method']}"
          + (f" ({p['integrator']['resolved_method']})" if p['integrator']['method'] == "auto" else ""))


def _run_with_progress(sim: "Simulation", mode: str) -> "Trajectory":
    """Integrate, with a tqdm bar on stderr: ``on`` always, ``auto`` on a terminal once the run has
    taken 2 s, ``off`` never. Start-up advice (a method that will be slow on stiff booms) first."""
    advice = method_advice(sim.model, sim.options, duration=sim.t_end)
    if advice:
        print(f"oedipus-sim: warning: {advice}", file=sys.stderr, flush=True)
    if mode == "off" or (mode == "auto" and not sys.stderr.isatty()):
        return sim.run()
    kw = dict(t_end=sim.t_end, sample_dt=sim.sample_dt, tether=sim.tether, options=sim.options, field=sim.field)

    off = sim.flight_time_offset
    # mininterval 0: a frame at every progress call (every 5 simulated seconds), however fast the run
    with tqdm(total=round(sim.t_end, 1), desc=f"{sim.scenario.name} T+{off:.0f} s", unit="sim s", file=sys.stderr,
              delay=0.0 if mode == "on" else 2.0, mininterval=0.0, bar_format="{desc} {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} "
              "sim s [{elapsed}<{remaining}]", dynamic_ncols=True) as bar:
        def progress(t: float) -> None:
            bar.set_description_str(f"{sim.scenario.name} T+{t + off:.0f} s", refresh=False)
            bar.update(round(t, 1) - bar.n)

        return simulate(sim.model, sim.state0, progress=progress, progress_interval=5.0, **kw)


def cmd_run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, overrides=parse_set_args(args.set or []))
    if scenario.coupled.enabled:
        return cmd_run_coupled(args, scenario)
    sim = build(scenario)
    tr = _run_with_progress(sim, args.progress)
    _check_finite({"deviation": tr.deviation, "coning": tr.coning, "momentum_offset": tr.momentum_offset})
    summary = run_summary(sim, tr)
    if args.csv:
        _write_csv(Path(args.csv), sim, tr)
    if not _write_summary(args, summary):
        _print_run(summary)
    return 0


def _check_finite(series: dict[str, Any]) -> None:
    """RunError (exit 3, nothing written) if a true coning measure of the run is not finite."""
    bad = non_finite_series(series)
    if bad:
        raise RunError(f"the run's {', '.join(bad)} went non-finite (NaN or inf); no summary or CSV written")


def _write_summary(args: argparse.Namespace, summary: dict[str, Any]) -> bool:
    """``--summary PATH`` writes the JSON summary; ``--json`` prints it (returns True: nothing else to print)."""
    if args.summary:
        Path(args.summary).parent.mkdir(parents=True, exist_ok=True)
        Path(args.summary).write_text(json.dumps(summary, indent=2) + "\n")
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
        return True
    return False



def _print_payloads(summary: dict) -> None:
    """Both payloads' tip-off coning and metrics table (deg) of a coupled run summary."""
    for name in ("aft", "forward"):
        m = summary[name]
        print(f"{name} payload: tip-off coning {m['tipoff_coning_deg']:.3f} deg")
        print(f"  {'':10s}{'deviation':>12s}{'coning':>12s}{'H offset':>12s}   (deg)")
        for key, row in m["at"].items():
            print(f"  {key:10s}" + "".join(f"{row[k]:12.3f}" for k in ("deviation_deg", "coning_deg", "momentum_offset_deg")))


def cmd_run_coupled(args: argparse.Namespace, scenario: Any) -> int:
    """``run`` of a coupled scenario (coupled.enabled): both payloads and the computed line."""
    # start-up: the coupled model (line kernels, lumped line, calibration, modal analysis) is ~1.5 s of imports (load 11) a single-payload run skips
    from ..analysis.coupled_summary import coupled_columns, coupled_summary, flight_line
    from ..scenario.coupled_build import build_coupled_simulation

    sim = build_coupled_simulation(scenario)
    if scenario.line.beads > 0 or scenario.line.per_wavelength > 0 or getattr(args, "energy", False):
        return _run_coupled_energy(args, sim)
    tr = sim.run()
    summary = {"scenario": scenario.name, "version": __version__, "parameters": scenario.to_flat(),
               **coupled_summary(tr, flight_time_offset=sim.flight_time_offset)}
    if args.csv:
        path = Path(args.csv)
        path.parent.mkdir(parents=True, exist_ok=True)
        cols = coupled_columns(tr, flight_time_offset=sim.flight_time_offset)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(cols)
            w.writerows(np.column_stack(list(cols.values())).tolist())
    if _write_summary(args, summary):
        return 0
    print(f"scenario {summary['scenario']} (coupled: both payloads, computed tether)")
    print(flight_line(summary["flight"]))
    _print_payloads(summary)
    ln = summary["tether"]
    fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    print("tether:")
    print(f"  thrust off T+{fmt(ln['thrust_off_flight_time_s'], '.2f')} s; separation end (spool stop) "
          f"T+{fmt(ln['separation_end_flight_time_s'], '.2f')} s with {ln['deployed_length_at_end_m']:.2f} m deployed")
    print(f"  tension: {fmt(ln.get('tension_just_after_thrust_off_N'), '.3f')} N after thrust off, mean "
          f"{fmt(ln.get('tension_mean_braking_N'), '.3f')} N while braking, {fmt(ln.get('tension_1s_before_end_N'), '.3f')} N "
          f"before the stop; after the stop +50 s: mean {fmt(ln.get('tension_mean_after_end_plus_50s_N'), '.4f')} N, "
          f"max {fmt(ln.get('tension_max_after_end_plus_50s_N'), '.4f')} N")
    print(f"  recoil: first slack T+{fmt(ln.get('first_slack_after_end_flight_time_s'), '.2f')} s, max closing speed "
          f"{fmt(ln.get('recoil_speed_max_m_s'), '.4f')} m/s")
    print(f"  line angle from the field: {ln['line_angle_T+450_deg']:.2f} deg at T+450, {ln['line_angle_T+800_deg']:.2f} "
          f"deg at T+800, mean after the stop {fmt(ln.get('line_angle_mean_after_end_deg'), '.2f')} deg")
    if "aft_force_theta_deg" in ln:
        th = ln["aft_force_theta_deg"]
        print(f"  force on the aft payload while braking: theta {th['mean']:.2f} deg ({th['min']:.2f}..{th['max']:.2f}) "
              f"from the field, azimuth rate {ln['aft_force_phi_rate_deg_s']:.3f} deg/s (the paper assumed 7 deg, 0.65 deg/s)")
    print(f"  events: {ln['events']}")
    pr = summary.get("momentum_precession")
    if pr:
        print(f"momentum direction rate (deg/s) during / after separation: aft {pr['aft_during_separation_deg_s']:.4f} / "
              f"{fmt(pr.get('aft_after_separation_deg_s'), '.4f')}, forward {pr['forward_during_separation_deg_s']:.4f} / "
              f"{fmt(pr.get('forward_after_separation_deg_s'), '.4f')}; forward cycle period "
              f"{fmt(pr.get('forward_momentum_offset_period_s'), '.1f')} s")
    p = summary["performance"]
    print(f"{p['simulated_s']:.0f} s simulated in {p['wall_time_s']:.2f} s wall ({p['sim_s_per_wall_s']:.0f}x real time), "
          f"{p['rhs_evaluations']} RHS evaluations, modal DOF aft {p['aft_modal_dof']}, forward {p['forward_modal_dof']}")
    return 0


def energy_run_summary(run: Any) -> dict[str, Any]:
    """Summary of an energy-bookkept coupled run (:func:`~oedipus_ros.scenario.coupled_build.run_energy`):
    both payloads' metrics, the line (spool-end and aft-end segment tensions of the bookkept part), the
    energy bookkeeping (J) and the performance."""
    # start-up: as in cmd_run_coupled
    from ..analysis.coupled_summary import flight_timeline
    from ..scenario.coupled_build import energy_columns

    sim, hist, tr = run.sim, run.history, run.lumped
    off = sim.flight_time_offset
    T = hist.t + off
    out: dict[str, Any] = {"scenario": sim.scenario.name, "version": __version__,
                           "parameters": sim.scenario.to_flat(), "flight": flight_timeline(sim.config, off)}
    for name, p in (("aft", hist.aft), ("forward", hist.forward)):
        out[name] = coning_metrics(T, p.deviation, p.coning, p.momentum_offset).to_dict()
    ev = hist.events
    stop = next((e.t for e in ev if e.kind == "spool_stop"), None)
    thrust = next((e.t for e in ev if e.kind == "thrust_off"), None)
    ten = tr.tension
    out["tether"] = {
        "beads": run.beads, "beads_from": run.protocol, "energy_from_flight_time_s": run.energy_from_flight_time,
        "thrust_off_flight_time_s": None if thrust is None else thrust + off,
        "separation_end_flight_time_s": None if stop is None else stop + off,
        "deployed_length_final_m": float(tr.length[-1]),
        "tension_spool_end_final_N": float(ten[-1]), "tension_aft_end_final_N": float(tr.tension_segments[-1, -1]),
        "tension_spool_end_max_N": float(ten.max()),
        "events": {k: sum(e.kind == k for e in ev) for k in sorted({e.kind for e in ev})},
    }
    out["energy"] = energy_columns(run)
    sim_s = float(hist.t[-1] - hist.t[0])
    out["performance"] = {"simulated_s": sim_s, "wall_time_s": run.wall_time,
                          "sim_s_per_wall_s": sim_s / run.wall_time if run.wall_time > 0 else None,
                          "rhs_evaluations": run.n_rhs, "aft_modal_dof": hist.model.na,
                          "forward_modal_dof": hist.model.nf}
    return out


def _energy_csv(path: Path, run: Any) -> None:
    """Both payloads' measures (rad) over the flight, and the energy terms (J) over the bookkept part (empty
    before it)."""
    hist, tr = run.history, run.lumped
    cols: dict[str, Any] = {"flight_time_s": hist.t + run.sim.flight_time_offset, "t_after_separation_s": hist.t,
                            "deployed_length_m": hist.length}
    for name, p in (("aft", hist.aft), ("forward", hist.forward)):
        cols.update({f"{name}_deviation_rad": p.deviation, f"{name}_coning_half_angle_rad": p.coning,
                     f"{name}_momentum_offset_rad": p.momentum_offset})
    k = len(hist.t) - len(tr.t)
    cols["tension_spool_end_N"] = np.concatenate([np.full(k, np.nan), tr.tension])
    for key, v in tr.energy_terms.items():
        cols[f"{key}_J"] = np.concatenate([np.full(k, np.nan), v])
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        w.writerows(np.column_stack(list(cols.values())).tolist())


def _run_coupled_energy(args: argparse.Namespace, sim: Any) -> int:
    # start-up: as in cmd_run_coupled
    from ..analysis.coupled_summary import flight_line
    from ..scenario.coupled_build import run_energy

    run = run_energy(sim)
    summary = energy_run_summary(run)
    if args.csv:
        _energy_csv(Path(args.csv), run)
    if _write_summary(args, summary):
        return 0
    ln = summary["tether"]
    line = "massless line" if run.beads == 0 else f"{run.beads} beads"
    print(f"scenario {summary['scenario']} (coupled, lumped-line kernel: {line}"
          + ("" if run.protocol == "separation" else ", beads from the spool stop, brake held from there; massless before")
          + ")")
    print(flight_line(summary["flight"]))
    _print_payloads(summary)
    fmt = lambda v, f: "-" if v is None else format(v, f)  # noqa: E731
    print(f"tether: thrust off T+{fmt(ln['thrust_off_flight_time_s'], '.2f')} s, spool stop "
          f"T+{fmt(ln['separation_end_flight_time_s'], '.2f')} s, {ln['deployed_length_final_m']:.2f} m deployed; "
          f"tension at the end: spool end {ln['tension_spool_end_final_N']:.4f} N, aft end "
          f"{ln['tension_aft_end_final_N']:.4f} N; events {ln['events']}")
    e = summary["energy"]
    print(f"energy bookkeeping, T+{e['energy_from_T_s']:.1f} s to the end (J):")
    groups = (("attachment work (integral of F . v)", ("aft_attach_work_J", "forward_attach_work_J")),
              ("losses", ("aft_boom_dissipation_J", "forward_boom_dissipation_J", "tether_damping_J", "brake_work_J",
                          "deploy_loss_J")),
              ("sources", ("thrust_work_J", "spool_pull_work_J", "aft_tidal_work_J", "forward_tidal_work_J")),
              ("changes", ("aft_rotational_change_J", "aft_vibrational_change_J", "aft_translational_change_J",
                           "forward_rotational_change_J", "forward_vibrational_change_J",
                           "forward_translational_change_J", "spool_change_J", "tether_energy_change_J", "wire_out_J")),
              ("aft attitude", ("aft_attitude_work_J", "aft_attitude_residual_J")),
              ("balance residuals", ("aft_balance_residual_J", "forward_balance_residual_J")))
    for title, keys in groups:
        print(f"  {title}:")
        for k in keys:
            print(f"    {k[:-2]:32s}{e[k]:14.6g}")
    p = summary["performance"]
    print(f"{p['simulated_s']:.0f} s simulated in {p['wall_time_s']:.2f} s wall ({p['sim_s_per_wall_s']:.1f}x real time), "
          f"{p['rhs_evaluations']} RHS evaluations")
    return 0


def cmd_calibrate_coupled(args: argparse.Namespace) -> int:
    """Calibrate spool.brake_torque and thrust.shutoff_rate: the spool stops at 958 m at T+448 s."""
    # start-up: as in cmd_run_coupled
    from ..coupled.calibrate import calibrate
    from ..scenario.coupled_build import build_coupled_simulation

    sim = build_coupled_simulation(load_scenario(args.scenario, overrides=parse_set_args(args.set or [])))
    cal = calibrate(sim.factory, sim.config, options=sim.options,
                    target_time=448.0 - sim.flight_time_offset)
    if args.json:
        json.dump(cal.to_dict(), sys.stdout, indent=2)
        print()
    else:
        print(f"spool.brake_torque: {cal.brake_torque:.9g}   # N m")
        print(f"thrust.shutoff_rate: {cal.shutoff_rate:.9g}   # rad/s")
        print(f"-> spool stops at T+{cal.stop_time + sim.flight_time_offset:.6f} s with {cal.stop_length:.6f} m; thrust off at "
              f"T+{cal.thrust_off_time + sim.flight_time_offset:.3f} s; tension {cal.tension_at_thrust_off:.4f} N 1 s after "
              f"shut-off, mean {cal.mean_tension:.4f} N while braking, {cal.tension_before_stop:.4f} N 1 s before the stop")
        print(f"{cal.evaluations} runs, {cal.wall_time:.1f} s wall; solver: {cal.message}")
    return 0 if cal.success else EXIT_NOT_CONVERGED


def modes_summary(sim: "Simulation") -> dict[str, Any]:
    # start-up: as in cmd_run_coupled (scipy.linalg eigenproblems)
    from ..dynamics.modal import clamped_hub_modes, free_modes

    spin = float(sim.state0.omega[2])
    out: dict[str, Any] = {"scenario": sim.scenario.name, "spin_rate_rad_s": spin}
    if sim.model.n:
        still = clamped_hub_modes(sim.model, 0.0)
        spinning = clamped_hub_modes(sim.model, spin)
        damped = clamped_hub_modes(sim.model, spin, damped=True)
        out["clamped_hub"] = [
            {"boom": b, "plane": p, "nonspinning_rad_s": float(w0), "spinning_rad_s": float(w),
             "damping_ratio": float(d / np.hypot(d, wd)) if wd > 0 else None}
            for b, p, w0, w, d, wd in zip(spinning.boom, spinning.plane, still.omega, spinning.omega, damped.decay, damped.omega)
        ]
    fm = free_modes(sim.model, spin)
    out["nutation"] = {
        "frequency_rad_s": fm.nutation_frequency,
        "rigid_frequency_rad_s": fm.rigid_nutation_frequency,
        "growth_rate_1_s": fm.nutation_growth_rate,
        "time_constant_s": (1.0 / fm.nutation_growth_rate) if fm.nutation_growth_rate != 0 else None,
        "stable": fm.nutation_growth_rate <= 0,
    }
    out["eigenvalues"] = [[float(z.real), float(z.imag)] for z in fm.eigenvalues]
    return out


def cmd_modes(args: argparse.Namespace) -> int:
    out = modes_summary(_load(args))
    if args.json:
        json.dump(out, sys.stdout, indent=2)
        print()
        return 0
    print(f"scenario {out['scenario']}, spin {out['spin_rate_rad_s']:.4f} rad/s")
    if "clamped_hub" in out:
        print("boom modes, hub held at constant spin (rad/s):")
        print(f"  {'boom':10s}{'plane':14s}{'non-spinning':>14s}{'spinning':>12s}{'zeta':>9s}")
        for r in out["clamped_hub"][::2]:  # each frequency appears for both booms of the pair
            z = f"{r['damping_ratio']:.4f}" if r["damping_ratio"] is not None else "-"
            print(f"  {r['boom']:10s}{r['plane']:14s}{r['nonspinning_rad_s']:14.3f}{r['spinning_rad_s']:12.3f}{z:>9s}")
    n = out["nutation"]
    tau = f"{n['time_constant_s']:.1f} s" if n["time_constant_s"] else "inf"
    print(f"nutation: {n['frequency_rad_s']:.5f} rad/s (rigid {n['rigid_frequency_rad_s']:.5f}), "
          f"growth rate {n['growth_rate_1_s']:.3e} 1/s (time constant {tau}), {'stable' if n['stable'] else 'UNSTABLE'}")
    return 0


def markdown_keys() -> str:
    """Every scenario key as a Markdown table, generated from the schema (never kept by hand)."""
    def cell(text: str) -> str:
        return str(text).replace("|", "\\|").replace("\n", " ") or " "

    lines = ["| key | type | default | unit | allowed | description |", "|---|---|---|---|---|---|"]
    lines += [f"| `{r.key}` | {cell(r.type)} | {cell(r.default_text)} | {cell(r.unit)} | {cell(r.range)} | "
              f"{cell(r.description)} |" for r in describe_keys()]
    return "\n".join(lines)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="oedipus-sim", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Scenario keys (--set key=value):\n" + format_keys())
    p.add_argument("--version", action="version", version=__version__)
    sub = p.add_subparsers(dest="command", required=True)
    for name, fn, hlp in (("run", cmd_run, "integrate a scenario"), ("modes", cmd_modes, "linearised modal analysis")):
        sp = sub.add_parser(name, help=hlp)
        sp.add_argument("scenario", help=f"name ({', '.join(scenario_names())}) or path")
        sp.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a dotted key (repeatable)")
        sp.add_argument("--json", action="store_true", help="print the summary as JSON")
        if name == "run":
            sp.add_argument("--csv", metavar="PATH", help="write the time series (SI, radians)")
            sp.add_argument("--summary", metavar="PATH", help="write the JSON summary to a file")
            sp.add_argument("--progress", choices=("auto", "on", "off"), default="auto",
                            help="progress bar on stderr: auto (default) = on a terminal after 2 s")
            sp.add_argument("--energy", action="store_true",
                            help="coupled scenario: run on the lumped-line kernel (also with line.beads = 0, the "
                                 "massless line) and add the energy bookkeeping")
        sp.set_defaults(fn=fn)
    cp = sub.add_parser("calibrate-coupled", help="calibrate brake torque and thrust shut-off rate (coupled scenario)")
    cp.add_argument("scenario", nargs="?", default="coupled_flight", help="coupled scenario (default coupled_flight)")
    cp.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a dotted key (repeatable)")
    cp.add_argument("--json", action="store_true", help="print the result as JSON")
    cp.set_defaults(fn=cmd_calibrate_coupled)
    keys = sub.add_parser("keys", help="list every scenario key (type, default, unit, allowed range)")
    keys.add_argument("--markdown", action="store_true", help="as a Markdown table (for docs)")
    keys.set_defaults(fn=lambda a: print(markdown_keys() if a.markdown else format_keys()) or 0)
    sub.add_parser("list", help="list the scenarios in config/").set_defaults(
        fn=lambda a: print("\n".join(scenario_names())) or 0)
    return p


@command("oedipus-sim")
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    return int(args.fn(args))


if __name__ == "__main__":
    sys.exit(main())
