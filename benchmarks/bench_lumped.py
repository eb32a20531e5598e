"""Speed of the coupled flight with the lumped-mass tether (issue 12).

    python benchmarks/bench_lumped.py [--beads 10 40] [--t-end 677] [--wall-limit 600] [--set KEY=VALUE] [--json PATH]

Runs coupled_flight (from separation, T+121 s; default to T+800 s) with N beads
(line.beads) on the core, Radau with the sparse finite-difference Jacobian
(oedipus_ros.coupled.lumped), and prints simulated seconds per wall second. A run
that exceeds --wall-limit is stopped and reported with the simulated time it
reached (so a slow case still gives a measured rate). ``--from-stop``: fly the
massless line through separation and start the beads (on the straight line,
at rest relative to it; their 2.8 kg of wire then adds to the payloads' masses)
at the spool stop, timing only the lumped part after it (the coning-growth
phase T+448 .. T+800 s). Single runs on a shared machine: compare within one table.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time


def _run(n: int, t_end: float, sets: list, from_stop: bool, q) -> None:  # noqa: ANN001
    from oedipus_ros.coupled.lumped import LumpedOptions, build_lumped, initial_lumped_state, simulate_lumped
    from oedipus_ros.scenario import load_scenario, parse_set_args
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation

    sim = build_coupled_simulation(load_scenario("coupled_flight", overrides=parse_set_args(sets)))
    s = sim.factory(sim.config)
    lm = build_lumped(s.model, n_beads=n)
    t = 0.0
    if from_stop:  # massless line through separation, then the beads on the straight line at the spool stop
        import dataclasses

        from oedipus_ros.coupled.system import simulate_coupled

        c = simulate_coupled(s.model, s.y0, s.mode0, t_end=t_end, sample_dt=10.0, options=sim.options,
                             stop_at="spool_stop")
        t = float(c.t[-1])
        lm = dataclasses.replace(lm, ell0=float(c.y[-1, 12]))
        y, m = initial_lumped_state(lm, c.y[-1], c.modes[-1])
        t_end = t + t_end
    else:
        y, m = initial_lumped_state(lm, s.y0, s.mode0)
    simulate_lumped(lm, y, m, t0=t, t_end=t + 1e-3, sample_dt=1e-3)  # compile
    t_start = t
    dt = 1.0
    start = time.perf_counter()
    while t < t_end:
        step = min(dt, t_end - t)  # 1 s chunks: the rate reached is reported even if the run is stopped
        tr = simulate_lumped(lm, y, m, t0=t, t_end=t + step, sample_dt=step, options=LumpedOptions(rtol=1e-6, atol=1e-8))
        y, m = tr.y[-1], tr.modes[-1]
        t += step
        q.put((t - t_start, time.perf_counter() - start))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--beads", type=int, nargs="+", default=[10, 40])
    p.add_argument("--t-end", type=float, default=677.0)
    p.add_argument("--wall-limit", type=float, default=600.0)
    p.add_argument("--from-stop", action="store_true",
                   help="start the beads at the spool stop (massless line through separation); --t-end after it")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args()
    rows = []
    for n in args.beads:
        q = mp.Queue()
        proc = mp.Process(target=_run, args=(n, args.t_end, args.sets, args.from_stop, q))
        proc.start()
        last = (0.0, 0.0)
        deadline = time.monotonic() + args.wall_limit + 120.0
        while proc.is_alive() and time.monotonic() < deadline:
            try:
                last = q.get(timeout=1.0)
            except Exception:  # noqa: BLE001 - queue.Empty
                pass
            if last[1] > args.wall_limit:
                break
        if proc.is_alive():
            proc.terminate()
        proc.join()
        while not q.empty():
            last = q.get()
        sim_t, wall = last
        rows.append({"beads": n, "simulated_s": sim_t, "wall_s": wall,
                     "sim_s_per_wall_s": sim_t / wall if wall else None, "complete": sim_t >= args.t_end - 1e-9})
    print(f"{'beads':>5} {'simulated s':>12} {'wall s':>8} {'sim s / wall s':>15} complete")
    for r in rows:
        rate = "-" if r["sim_s_per_wall_s"] is None else f"{r['sim_s_per_wall_s']:.3g}"
        print(f"{r['beads']:5d} {r['simulated_s']:12.1f} {r['wall_s']:8.1f} {rate:>15} {r['complete']}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
