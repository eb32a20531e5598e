"""Speed and convergence of the coupled flight with the lumped-mass tether.

    python benchmarks/bench_lumped.py [--beads 0 10 20 40] [--method auto|DOP853C|DOP853|Radau ...] [--rtol 1e-9 ...]
                                      [--t-end 679] [--wall-limit 600] [--set KEY=VALUE] [--json PATH]

Runs coupled_flight from its start of separation S to S+t_end (default 679 s) with
N beads (line.beads; node insertion at the spool, oedipus_ros.coupled.lumped) for
every combination of --beads, --method and --rtol (atol = rtol / 100), each in its own
process, and prints simulated seconds per wall second and per CPU second
(time.process_time of that process; the machine is shared). A run that exceeds
--wall-limit is stopped and reported with the simulated time it reached. It then
prints the convergence table: aft and forward coning half-angle and spin-axis
deviation from the field, spool-end tension and deployed length at T+450 s and at the
end, per run. N = 0 is the massless line through the same runner. Compare within one
table (single runs on a shared machine).
"""

from __future__ import annotations

import argparse
import itertools
import json
import multiprocessing as mp
import time

CHECK_FLIGHT_TIMES = (450.0, 800.0)


def _metrics(lm, t, y, mode, field, offset):  # noqa: ANN001, ANN202
    import numpy as np

    from oedipus_ros.coupled.lumped import LumpedTrajectory

    tr = LumpedTrajectory(lm, np.array([t]), np.asarray(y)[None, :], np.asarray(mode)[None, :], field=field)
    a, f = tr.coupled.aft, tr.coupled.forward
    return {"flight_time_s": t + offset, "aft_coning_deg": float(np.degrees(a.coning[0])),
            "aft_deviation_deg": float(np.degrees(a.deviation[0])),
            "forward_coning_deg": float(np.degrees(f.coning[0])),
            "forward_deviation_deg": float(np.degrees(f.deviation[0])),
            "tension_N": float(tr.tension[0]), "length_m": float(tr.length[0]), "beads": int(tr.n_active[0])}


def _run(n: int, method: str, rtol: float, t_end: float, sets: list, q) -> None:  # noqa: ANN001
    from oedipus_ros.coupled.lumped import LumpedOptions, simulate_lumped
    from oedipus_ros.scenario import load_scenario, parse_set_args
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation, lumped_from_scenario

    sc = load_scenario("coupled_flight", overrides=parse_set_args(sets))
    sim = build_coupled_simulation(sc)
    offset = sim.flight_time_offset
    lm, y, m = lumped_from_scenario(sc, n_beads=n)
    if method == "auto":  # the measured choice (lumped.suggested_options); --rtol ignored
        from oedipus_ros.coupled.lumped import suggested_options

        opts = suggested_options(lm)
    else:
        opts = LumpedOptions(method=method, rtol=rtol, atol=rtol / 100)
    simulate_lumped(lm, y, m, t_end=1e-3, sample_dt=1e-3, options=opts)  # compile
    checks = sorted(ft - offset for ft in CHECK_FLIGHT_TIMES if ft - offset <= t_end + 1e-9)
    stops = sorted(set([*checks, t_end]))
    t, dt = 0.0, 1.0  # 1 s chunks: a stopped run still reports the rate it reached
    start, cpu = time.perf_counter(), time.process_time()
    events = 0
    while t < t_end - 1e-9:
        step = min(dt, t_end - t, *[c - t for c in stops if c > t + 1e-9])
        tr = simulate_lumped(lm, y, m, t0=t, t_end=t + step, sample_dt=step, options=opts, field=sim.field)
        y, m = tr.y[-1], tr.modes[-1]
        events += sum(1 for e in tr.events if e.kind == "bead_insert")
        t += step
        wall, c = time.perf_counter() - start, time.process_time() - cpu
        row = None
        if any(abs(t - s) < 1e-9 for s in checks):
            row = _metrics(lm, t, y, m, sim.field, offset)
        q.put((t, wall, c, row, events, lm.segment_length))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--beads", type=int, nargs="+", default=[10, 40])
    p.add_argument("--method", nargs="+", default=["auto"], choices=["auto", "DOP853C", "DOP853", "RK45", "Radau", "BDF", "LSODA"],
                   help="auto: lumped.suggested_options (its own rtol)")
    p.add_argument("--rtol", type=float, nargs="+", default=[1e-9])
    p.add_argument("--t-end", type=float, default=679.0, help="simulated seconds after separation (679: T+800 s)")
    p.add_argument("--wall-limit", type=float, default=600.0)
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args()
    rows = []
    for n, method, rtol in itertools.product(args.beads, args.method, args.rtol):
        q = mp.Queue()
        proc = mp.Process(target=_run, args=(n, method, rtol, args.t_end, args.sets, q))
        proc.start()
        last = (0.0, 0.0, 0.0, None, 0, 0.0)
        checks = []
        deadline = time.monotonic() + args.wall_limit + 180.0
        while (proc.is_alive() or not q.empty()) and time.monotonic() < deadline:
            try:
                last = q.get(timeout=1.0)
                if last[3] is not None:
                    checks.append(last[3])
            except Exception:  # noqa: BLE001 - queue.Empty
                pass
            if last[1] > args.wall_limit:
                break
        if proc.is_alive():
            proc.terminate()
        proc.join()
        sim_t, wall, cpu, _row, ins, h = last
        rows.append({"beads": n, "method": method, "rtol": None if method == "auto" else rtol, "segment_length_m": h, "insertions": ins,
                     "simulated_s": sim_t, "wall_s": wall, "cpu_s": cpu,
                     "sim_s_per_wall_s": sim_t / wall if wall else None, "sim_s_per_cpu_s": sim_t / cpu if cpu else None,
                     "complete": sim_t >= args.t_end - 1e-9, "checks": checks})
    print(f"{'beads':>5} {'method':>7} {'rtol':>7} {'h (m)':>7} {'ins.':>4} {'sim s':>7} {'wall s':>7} {'cpu s':>7} "
          f"{'sim/wall':>8} {'sim/cpu':>8} complete")
    for r in rows:
        rw = "-" if r["sim_s_per_wall_s"] is None else f"{r['sim_s_per_wall_s']:.3g}"
        rc = "-" if r["sim_s_per_cpu_s"] is None else f"{r['sim_s_per_cpu_s']:.3g}"
        rt = "-" if r["rtol"] is None else f"{r['rtol']:7.0e}"
        print(f"{r['beads']:5d} {r['method']:>7} {rt:>7} {r['segment_length_m']:7.2f} {r['insertions']:4d} "
              f"{r['simulated_s']:7.1f} {r['wall_s']:7.1f} {r['cpu_s']:7.1f} {rw:>8} {rc:>8} {r['complete']}")
    print("\nconvergence (flight time s: aft coning / deviation, forward coning / deviation (deg), spool-end tension (N), "
          "deployed length (m), beads)")
    for r in rows:
        for c in r["checks"]:
            rt = "-" if r["rtol"] is None else f"{r['rtol']:7.0e}"
            print(f"N = {r['beads']:3d} {r['method']:>7} {rt:>7}  T+{c['flight_time_s']:.0f}: "
                  f"aft {c['aft_coning_deg']:.3f} / {c['aft_deviation_deg']:.3f}, forward {c['forward_coning_deg']:.3f} / "
                  f"{c['forward_deviation_deg']:.3f}, T {c['tension_N']:.4f}, ell {c['length_m']:.2f}, beads {c['beads']}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
