"""``oedipus-sim``: run a scenario on the dynamics core, or analyse its modes.

    oedipus-sim run SCENARIO [--set key=value ...] [--csv PATH] [--summary PATH] [--json]
    oedipus-sim modes SCENARIO [--set key=value ...] [--json]
    oedipus-sim keys | list

SCENARIO is a name in config/ (aft_free, aft_tether, aft_tether_damped,
forward_tether) or a path to a scenario / ROS 2 parameter file. Exit status: 0
success, 2 bad input (the message names the key or file), 3 integration failure.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__
from ..analysis.metrics import coning_metrics
from ..dynamics.errors import IntegrationError, ModelError
from ..dynamics.integrate import resolve_method
from ..scenario import ScenarioError, build, format_keys, load_scenario, parse_set_args, scenario_names
from ..tether.errors import TetherError

if TYPE_CHECKING:
    from ..dynamics.integrate import Trajectory
    from ..scenario import Simulation

EXIT_INPUT, EXIT_INTEGRATION = 2, 3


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
    from ..dynamics.integrate import method_advice, simulate

    advice = method_advice(sim.model, sim.options, duration=sim.t_end)
    if advice:
        print(f"oedipus-sim: warning: {advice}", file=sys.stderr, flush=True)
    if mode == "off" or (mode == "auto" and not sys.stderr.isatty()):
        return sim.run()
    kw = dict(t_end=sim.t_end, sample_dt=sim.sample_dt, tether=sim.tether, options=sim.options, field=sim.field)
    from tqdm import tqdm

    off = sim.flight_time_offset
    with tqdm(total=round(sim.t_end, 1), desc=f"{sim.scenario.name} T+{off:.0f} s", unit="sim s", file=sys.stderr,
              delay=0.0 if mode == "on" else 2.0, bar_format="{desc} {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} "
              "sim s [{elapsed}<{remaining}]", dynamic_ncols=True) as bar:
        def progress(t: float) -> None:
            bar.set_description_str(f"{sim.scenario.name} T+{t + off:.0f} s", refresh=False)
            bar.update(round(t, 1) - bar.n)

        return simulate(sim.model, sim.state0, progress=progress, progress_interval=5.0, **kw)


def cmd_run(args: argparse.Namespace) -> int:
    sim = _load(args)
    tr = _run_with_progress(sim, args.progress)
    summary = run_summary(sim, tr)
    if args.csv:
        _write_csv(Path(args.csv), sim, tr)
    if args.summary:
        Path(args.summary).parent.mkdir(parents=True, exist_ok=True)
        Path(args.summary).write_text(json.dumps(summary, indent=2) + "\n")
    if args.json:
        json.dump(summary, sys.stdout, indent=2)
        print()
    else:
        _print_run(summary)
    return 0


def modes_summary(sim: "Simulation") -> dict[str, Any]:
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
        sp.set_defaults(fn=fn)
    sub.add_parser("keys", help="list every scenario key").set_defaults(fn=lambda a: print(format_keys()) or 0)
    sub.add_parser("list", help="list the scenarios in config/").set_defaults(
        fn=lambda a: print("\n".join(scenario_names())) or 0)
    return p


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return int(args.fn(args))
    except (ScenarioError, ModelError, TetherError) as exc:
        print(f"oedipus-sim: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except IntegrationError as exc:
        print(f"oedipus-sim: integration failed: {exc}", file=sys.stderr)
        return EXIT_INTEGRATION
    except OSError as exc:
        print(f"oedipus-sim: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
