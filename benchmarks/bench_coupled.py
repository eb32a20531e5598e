"""Speed of the coupled two-body core next to the single-payload runs, and its convergence.

    python benchmarks/bench_coupled.py [--json PATH] [--no-compile-cost] [--no-convergence]

Runs coupled_flight (its start of separation .. T+800 s: aft flexible 3 modes per direction,
forward rigid, line, spool, brake, gravity gradient) with the compiled loop
(``coupled.method=DOP853C``, the default, at the default rtol 1e-9 and at
1e-8) and with solve_ivp's DOP853 at rtol 1e-9 (the previous default); with the aft booms rigid (both paths);
the graph tether node's integration pattern (0.5 s steps sampled every 5 ms,
first 60 s) on both paths; and the single-payload aft_tether_damped and
forward_tether; after one short
warm-up run of each path that compiles (or loads) the kernels. Reports
simulated seconds per wall second and per CPU second (``time.process_time``:
the machine is shared, so CPU time is the steadier figure), RHS evaluations and
the load (``uptime``) before and after.

First-run compile cost: a short run in a fresh process with an empty numba
cache (``NUMBA_CACHE_DIR`` in a temporary directory), then the same again with
that cache filled: the difference is what the first process after an install
or an edit of the kernels pays once.

Convergence: the full flight with the compiled loop at rtol 1e-4 .. 1e-11
(atol = rtol / 100, the scenario's ratio) against rtol 1e-12: aft and forward
coning half-angle and deviation at T+450 and T+800, tension and deployed length
there, and the stop time (first spool stop) -- plus solve_ivp's DOP853 at the
previous default (rtol 1e-9, atol 1e-11) against the same reference. Criteria
(the coupled model's acceptance criteria for the angles): angles <= 0.01 deg, tension <= 1e-3 N, length
<= 1 mm, stop time <= 1 ms; the table also shows where the evaluations stop
falling (the explicit step held by stability on the ~173 rad/s boom mode).
Single runs on a shared machine: compare ratios within one table.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from oedipus_ros.scenario import build, load_scenario, parse_set_args
from oedipus_ros.scenario.coupled_build import build_coupled_simulation

FLIGHT_TIMES = (450.0, 800.0)
#: the previous default: solve_ivp's DOP853 at the previous scenario tolerance
OLD = ["coupled.method=DOP853", "coupled.rtol=1e-9", "coupled.atol=1e-11"]
#: the scenario file's start of separation (flight time, s): the short runs end a few seconds after it
START = load_scenario("coupled_flight").flight.separation_start
CRITERIA = {"deg": 0.01, "N": 1e-3, "m": 1e-3, "s": 1e-3}


def _uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "uptime unavailable"


def _coupled_run(sets: list[str]):  # noqa: ANN202
    sim = build_coupled_simulation(load_scenario("coupled_flight", overrides=parse_set_args(sets)))
    cpu = time.process_time()
    tr = sim.run()
    return sim, tr, time.process_time() - cpu


def _row(name: str, tr, cpu: float, events: int) -> dict:  # noqa: ANN001
    span = float(tr.t[-1] - tr.t[0])
    return {"run": name, "simulated_s": span, "wall_s": tr.wall_time, "cpu_s": cpu,
            "sim_s_per_wall_s": span / tr.wall_time, "sim_s_per_cpu_s": span / cpu, "rhs_evals": int(tr.n_rhs),
            "us_per_eval_cpu": 1e6 * cpu / max(tr.n_rhs, 1), "events": events}


def _coupled(sets: list[str]) -> dict:
    _sim, tr, cpu = _coupled_run(sets)
    return _row("coupled_flight " + " ".join(sets), tr, cpu, len(tr.events))


def _single(name: str) -> dict:
    sim = build(load_scenario(name))
    cpu = time.process_time()
    tr = sim.run()
    return _row(name, tr, time.process_time() - cpu, 0)


def _prediction(sets: list[str], span: float = 60.0) -> dict:
    """The graph tether node's integration pattern (LinePredictor): 0.5 s steps from separation, each
    sampled at 101 profile points (5 ms), through the same stepper; first ``span`` s (the spike, thrust,
    braking)."""
    from oedipus_ros.coupled.system import CoupledSystem
    from oedipus_ros.stepping import Stepper

    sim = build_coupled_simulation(load_scenario("coupled_flight", overrides=parse_set_args(sets)))
    s = sim.factory(sim.config)
    stepper = Stepper(CoupledSystem(s.model, s.mode0), s.y0, 0.0, sim.options)
    t = 0.0
    cpu, wall = time.process_time(), time.perf_counter()
    while t < span - 1e-9:
        t1 = t + 0.5
        stepper.advance_to(t1, np.linspace(t, t1, 101)[1:])
        t = t1
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    return {"run": "prediction pattern (0.5 s x 101 samples) " + " ".join(sets), "simulated_s": span, "wall_s": wall,
            "cpu_s": cpu, "sim_s_per_wall_s": span / wall, "sim_s_per_cpu_s": span / cpu, "rhs_evals": stepper.n_rhs,
            "us_per_eval_cpu": 1e6 * cpu / max(stepper.n_rhs, 1), "events": len(stepper.events)}


def _metrics(sim, tr) -> dict[str, float]:  # noqa: ANN001
    """The convergence table's quantities (deg, N, m, s)."""
    T = tr.t + sim.flight_time_offset
    out: dict[str, float] = {}
    for tq in FLIGHT_TIMES:
        for name, p in (("aft", tr.aft), ("forward", tr.forward)):
            out[f"{name} coning T+{tq:g} (deg)"] = float(np.degrees(np.interp(tq, T, p.coning)))
            out[f"{name} deviation T+{tq:g} (deg)"] = float(np.degrees(np.interp(tq, T, p.deviation)))
        out[f"tension T+{tq:g} (N)"] = float(np.interp(tq, T, tr.tension))
        out[f"length T+{tq:g} (m)"] = float(np.interp(tq, T, tr.length))
    stop = next((e.t for e in tr.events if e.kind == "spool_stop"), np.nan)
    out["stop time (s)"] = float(stop + sim.flight_time_offset)
    return out


def _unit(key: str) -> str:
    return key.rsplit("(", 1)[1].rstrip(")")


def convergence() -> dict:
    rows = {}
    for rtol in (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        sets = [f"coupled.rtol={rtol:g}", f"coupled.atol={rtol / 100:g}"]
        sim, tr, cpu = _coupled_run(sets)
        rows[f"DOP853C rtol {rtol:.0e}"] = {"metrics": _metrics(sim, tr), "rhs_evals": int(tr.n_rhs), "cpu_s": cpu}
    sim, tr, cpu = _coupled_run(OLD)
    rows[f"DOP853 (solve_ivp) rtol {sim.options.rtol:.0e}"] = {"metrics": _metrics(sim, tr), "rhs_evals": int(tr.n_rhs),
                                                             "cpu_s": cpu}
    ref = rows["DOP853C rtol 1e-12"]["metrics"]
    keys = list(ref)
    groups = {"aft angles (deg)": [k for k in keys if k.startswith("aft")],
              "forward angles (deg)": [k for k in keys if k.startswith("forward")],
              "tension (N)": [k for k in keys if k.startswith("tension")],
              "length (m)": [k for k in keys if k.startswith("length")], "stop time (s)": ["stop time (s)"]}
    print("\nconvergence over the full flight: largest |value - value at DOP853C rtol 1e-12| of each group "
          "(atol = rtol / 100;\n  angles: coning half-angle and deviation at T+450 and T+800; tension and length "
          "at T+450 and T+800; first spool stop)")
    print(f"{'setting':30s}{'RHS evals':>11s}{'CPU s':>8s}" + "".join(f"{g:>22s}" for g in groups) + "  criteria")
    loosest = None
    for name, r in rows.items():
        diff = {k: abs(r["metrics"][k] - ref[k]) for k in keys}
        r["abs_diff"] = diff
        ok = all(d <= CRITERIA[_unit(k)] for k, d in diff.items())
        r["meets_criteria"] = ok
        if ok and loosest is None and name.startswith("DOP853C") and name != "DOP853C rtol 1e-12":
            loosest = name
        print(f"{name:30s}{r['rhs_evals']:11d}{r['cpu_s']:8.2f}"
              + "".join(f"{max(diff[k] for k in ks):22.1e}" for ks in groups.values()) + ("  met" if ok else "  NOT met"))
    print("reference values: " + "; ".join(f"{k} {v:.6f}" for k, v in ref.items()))
    print("criteria: " + ", ".join(f"{v:g} {u}" for u, v in CRITERIA.items()) + f"; loosest DOP853C meeting them: {loosest}")
    return {"rows": rows, "loosest_meeting_criteria": loosest, "criteria": CRITERIA}


def compile_cost() -> dict:
    """Wall and CPU time of a short run in a fresh process, numba cache empty, then filled; each path."""
    out = {}
    for path, sets in (("DOP853C (default)", []), ("solve_ivp DOP853", ["coupled.method=DOP853"])):
        code = ("import time; c = time.process_time(); w = time.perf_counter()\n"
                "from oedipus_ros.scenario import load_scenario, parse_set_args\n"
                "from oedipus_ros.scenario.coupled_build import build_coupled_simulation\n"
                f"sets = {[f'flight.end={START + 1:g}', *sets]!r}\n"
                "build_coupled_simulation(load_scenario('coupled_flight', overrides=parse_set_args(sets))).run()\n"
                "print(time.perf_counter() - w, time.process_time() - c)\n")
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache)
            for label in ("empty cache (first run)", "cache filled"):
                res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
                wall, cpu = (float(v) for v in res.stdout.split()[-2:])
                out[f"{path}, {label}"] = {"wall_s": wall, "cpu_s": cpu}
    print("\nfirst-run compile cost (fresh process: imports + build + 1 s of flight, NUMBA_CACHE_DIR temporary)")
    for label, r in out.items():
        print(f"  {label:45s} wall {r['wall_s']:7.2f} s   CPU {r['cpu_s']:7.2f} s")
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", metavar="PATH")
    p.add_argument("--no-compile-cost", action="store_true", help="skip the fresh-process compile measurement")
    p.add_argument("--no-convergence", action="store_true", help="skip the tolerance table")
    args = p.parse_args()
    result: dict = {"uptime_before": _uptime()}
    print("load before:", result["uptime_before"])
    warm = f"flight.end={START + 10:g}"
    _coupled([warm])  # compile / load the caches of both paths
    _coupled([warm, *OLD])
    rows = [_coupled([]), _coupled(["coupled.rtol=1e-8", "coupled.atol=1e-10"]), _coupled(OLD),
            _coupled(["booms.n_modes=0"]), _coupled(["booms.n_modes=0", *OLD]), _prediction([]), _prediction(OLD),
            _single("aft_tether_damped"), _single("forward_tether")]
    print(f"{'run':52s}{'sim s':>7s}{'wall s':>8s}{'CPU s':>8s}{'sim/wall':>10s}{'sim/CPU':>9s}{'RHS evals':>11s}"
          f"{'us/eval':>9s}{'events':>7s}")
    for r in rows:
        print(f"{r['run']:52s}{r['simulated_s']:7.0f}{r['wall_s']:8.2f}{r['cpu_s']:8.2f}{r['sim_s_per_wall_s']:10.1f}"
              f"{r['sim_s_per_cpu_s']:9.1f}{r['rhs_evals']:11d}{r['us_per_eval_cpu']:9.2f}{r['events']:7d}")
    result["rows"] = rows
    if not args.no_convergence:
        result["convergence"] = convergence()
    if not args.no_compile_cost:
        result["compile_cost"] = compile_cost()
    result["uptime_after"] = _uptime()
    print("load after:", result["uptime_after"])
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(result, fh, indent=2)


if __name__ == "__main__":
    main()
