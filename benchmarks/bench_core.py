"""Speed of the dynamics core: simulated seconds per wall second, variants side by side.

    python benchmarks/bench_core.py [--full] [--json PATH]

Runs aft_tether_damped and forward_tether (T+121 .. T+800 s, 679 s of flight)
with mode counts and integrators side by side in one process, after one
warm-up run that compiles the right-hand side (JIT time is excluded and
reported separately). Without --full the flexible forward variants run only
T+121 .. T+221 s (they are ~40x slower than real-time-limited variants); the
table always states the simulated span. Wall times are single runs on a noisy
machine: compare ratios within one table, not across machines.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import time

import numpy as np

from oedipus_ros.scenario import build, load_scenario


def _run(name: str, overrides: dict[str, str]) -> dict:
    sim = build(load_scenario(name, overrides=overrides))
    tr = sim.run()
    span = float(tr.t[-1] - tr.t[0])
    return {
        "scenario": name, "overrides": overrides, "modal_dof": tr.n, "simulated_s": span,
        "wall_s": tr.wall_time, "sim_s_per_wall_s": span / tr.wall_time, "rhs_evals": tr.n_rhs,
        "us_per_eval": tr.wall_time / max(tr.n_rhs, 1) * 1e6,
        "coning_end_deg": float(np.degrees(tr.coning[-1])), "deviation_end_deg": float(np.degrees(tr.deviation[-1])),
    }


def _cyrk_variant() -> dict | None:
    """Same aft run with the whole integration loop compiled (CyRK's numba DOP853), if installed.

    Not a product dependency: CyRK's solver cannot be cached by numba, so every
    process pays its JIT (reported) before the first run.
    """
    if importlib.util.find_spec("CyRK") is None:
        return None
    from CyRK import nbsolve_ivp

    from oedipus_ros.dynamics.equations import rhs_packed

    sim = build(load_scenario("aft_tether_damped"))
    rows = []
    y = sim.state0.vector
    for _ in range(2):  # first pass includes JIT
        start = time.perf_counter()
        y = sim.state0.vector
        for seg in sim.tether.segments(0.0, sim.t_end):
            te = np.append(np.arange(seg.t_start, seg.t_end - 1e-9, sim.sample_dt), seg.t_end)
            out = nbsolve_ivp(rhs_packed, (seg.t_start, seg.t_end), y, args=(sim.model.rhs_buffer, seg.params),
                              rtol=1e-8, atol=1e-10, rk_method=2, t_eval=te, warnings=False)
            assert out[0], out[1]
            y = out[6][:, -1].copy()  # CyRK 0.20 returns (ok, message, ..., y (ny, nt), t)
        rows.append(time.perf_counter() - start)
    from oedipus_ros.dynamics.integrate import Trajectory

    final = Trajectory(sim.model, np.array([sim.t_end]), y[None, :])
    return {
        "scenario": "aft_tether_damped", "overrides": {"integrator": "CyRK nbsolve_ivp DOP853, rtol 1e-8"},
        "modal_dof": sim.model.n, "simulated_s": sim.t_end, "wall_s": rows[1], "sim_s_per_wall_s": sim.t_end / rows[1],
        "rhs_evals": None, "us_per_eval": None, "jit_s": rows[0] - rows[1],
        "coning_end_deg": float(np.degrees(final.coning[-1])), "deviation_end_deg": float(np.degrees(final.deviation[-1])),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--full", action="store_true", help="flexible forward variants over the whole flight too")
    ap.add_argument("--json", metavar="PATH", help="also write the rows as JSON")
    args = ap.parse_args()

    t0 = time.perf_counter()
    _run("aft_tether_damped", {"flight.end": "130"})  # JIT warm-up (numba cache makes later processes faster)
    print(f"warm-up (JIT compile or cache load): {time.perf_counter() - t0:.1f} s")

    fwd_end = "800" if args.full else "221"
    variants = [
        ("aft_tether_damped", {}),  # default: 3 modes per direction, LSODA rtol 1e-10
        ("aft_tether_damped", {"booms.n_modes": "1"}),
        ("aft_tether_damped", {"booms.n_modes": "5"}),
        ("aft_tether_damped", {"integrator.rtol": "1e-8", "integrator.atol": "1e-10"}),
        ("aft_tether_damped", {"integrator.method": "DOP853", "integrator.rtol": "1e-8", "integrator.atol": "1e-10"}),
        ("aft_tether_damped", {"integrator.method": "DOP853", "integrator.rtol": "1e-10", "integrator.atol": "1e-12"}),
        ("forward_tether", {}),  # default: rigid booms
        ("forward_tether", {"booms.n_modes": "1", "flight.end": fwd_end}),
        ("forward_tether", {"booms.n_modes": "3", "flight.end": fwd_end}),
    ]
    rows = []
    hdr = f"{'scenario':18s} {'variant':52s} {'DOF':>4s} {'sim s':>6s} {'wall s':>7s} {'sim/wall':>9s} {'RHS evals':>10s} {'us/eval':>8s} {'coning end':>10s}"
    print(hdr)
    print("-" * len(hdr))

    def show(r):
        var = ", ".join(f"{k}={v}" for k, v in r["overrides"].items()) or "default"
        ev = f"{r['rhs_evals']:10d}" if r["rhs_evals"] is not None else f"{'-':>10s}"
        us = f"{r['us_per_eval']:8.2f}" if r["us_per_eval"] is not None else f"{'-':>8s}"
        print(f"{r['scenario']:18s} {var:52s} {r['modal_dof']:4d} {r['simulated_s']:6.0f} {r['wall_s']:7.2f} "
              f"{r['sim_s_per_wall_s']:8.0f}x {ev} {us} {r['coning_end_deg']:9.3f}d", flush=True)

    for name, over in variants:
        rows.append(_run(name, over))
        show(rows[-1])
    cy = _cyrk_variant()
    if cy is None:
        print("(CyRK not installed: compiled-loop DOP853 variant skipped; pip install CyRK to include it)")
    else:
        rows.append(cy)
        show(cy)
        print(f"   CyRK JIT per process: {cy['jit_s']:.1f} s (not cacheable), excluded above")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)


if __name__ == "__main__":
    main()
