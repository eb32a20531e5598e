"""The resolved beaded line's integrator, chosen by measurement: damping law x method side by side.

    python benchmarks/bench_line.py [--per-wavelength 10] [--window stop|separation|flight] [--seconds 2]
                                    [--variant zener:DOP853C zener:IMEX kelvin_voigt:Radau ...] [--rtol 1e-7]
                                    [--wall-limit 300] [--set KEY=VALUE] [--json PATH]

coupled_flight with the beaded line resolved at ``--per-wavelength`` segments per transverse wavelength at the
spin frequency and 0.13 N (line.per_wavelength; 10: h = 0.94 m, 1014 beads at 958 m). Two windows:

- ``stop``: the massless line from separation to the first spool stop (T+448 s, 958 m out; not timed), then
  the beads on the straight line between the attachments (the spool_stop protocol of run_energy: the brake
  holds), integrated for ``--seconds``: the whole line out, the most expensive second of the flight.
- ``separation``: the beaded line from separation for ``--seconds``: deployment, a bead inserted at the spool
  every h of pay-out (an insertion restarts the integrator: the cost an implicit method's order ramp-up pays).
- ``flight``: the beaded line from separation to the end of the run (T+800 s: the whole flight; ``--seconds``
  shortens it), in 5-s pieces, each printed to stderr as it ends (simulated time, beads, CPU so far, the
  spool-end tension and the slack segments): a run stopped by ``--wall-limit`` still says how far it got.

Each variant (``law:method``; law ``kelvin_voigt`` at the scenario's tau = 0.05 s or ``zener`` at
line.loss_factor; method ``DOP853C`` the compiled loop, ``IMEX`` the compiled additive Runge-Kutta loop with
the line's axial forces implicit (oedipus_ros.stepping.imex), or scipy's ``Radau`` / ``BDF`` with the sparse
finite-difference Jacobian) runs in its own process; a run that passes ``--wall-limit`` is stopped and reported
with the simulated time it reached. Printed: simulated seconds per CPU second (time.process_time of that
process) and per wall second, the ratio of each variant's sim/CPU to the first's, beads, insertions, and
/proc/loadavg before and after (the machine is shared: compare within one table).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import sys
import time


def _load() -> str:
    with open("/proc/loadavg", encoding="ascii") as f:
        return " ".join(f.read().split()[:3])


def _run(law: str, method: str, rtol: float, per_wavelength: float, window: str, seconds: float, sets: list,
         q) -> None:  # noqa: ANN001
    import dataclasses as dc

    from oedipus_ros.coupled.lumped import LumpedOptions, build_lumped, initial_lumped_state, simulate_lumped
    from oedipus_ros.coupled.system import simulate_coupled
    from oedipus_ros.scenario import load_scenario, parse_set_args
    from oedipus_ros.scenario.coupled_build import HOLD_BRAKE_TORQUE, build_coupled_simulation, line_resolution

    over = parse_set_args([*sets, f"line.damping_model={law}", f"line.per_wavelength={per_wavelength}"])
    sc = load_scenario("coupled_flight", overrides=over)
    sim = build_coupled_simulation(sc)
    n, h = line_resolution(sc)
    s = sim.factory(sim.config)
    if window == "stop":
        c = simulate_coupled(s.model, s.y0, s.mode0, t_end=sim.t_end, sample_dt=sim.sample_dt, options=sim.options,
                             field=sim.field, stop_at="spool_stop")
        t0 = float(c.t[-1])
        held = sim.factory(dc.replace(sim.config, spool=dc.replace(sim.config.spool, brake_torque=HOLD_BRAKE_TORQUE)))
        lm = dc.replace(build_lumped(held.model, n_beads=n, segment_length=h), ell0=float(c.y[-1, 12]))
        y, m = initial_lumped_state(lm, c.y[-1], c.modes[-1])
    else:
        t0 = 0.0
        lm = build_lumped(s.model, n_beads=n, segment_length=h)
        y, m = initial_lumped_state(lm, s.y0, s.mode0)
        if window == "flight":
            seconds = min(seconds, sim.t_end) if seconds > 0 else sim.t_end
    opts = LumpedOptions(method=method, rtol=rtol, atol=rtol / 100)
    simulate_lumped(lm, y, m, t0=t0, t_end=t0 + 1e-4, sample_dt=1e-4, options=opts)  # compile, build the Jacobian
    t, dt = t0, (5.0 if window == "flight" else min(0.25, seconds))
    start, cpu = time.perf_counter(), time.process_time()
    insertions = 0
    while t < t0 + seconds - 1e-9:
        step = min(dt, t0 + seconds - t)
        tr = simulate_lumped(lm, y, m, t0=t, t_end=t + step, sample_dt=step, options=opts, field=sim.field)
        y, m = tr.y[-1], tr.modes[-1]
        insertions += sum(1 for e in tr.events if e.kind == "bead_insert")
        t += step
        q.put((t - t0, time.perf_counter() - start, time.process_time() - cpu, int(tr.n_active[-1]), insertions,
               lm.segment_length, t0 + sim.flight_time_offset, seconds))
        if window == "flight":
            T = tr.tension_segments[-1]
            print(f"{law}:{method} T+{t + sim.flight_time_offset:.0f} s: {int(tr.n_active[-1])} beads, CPU "
                  f"{time.process_time() - cpu:.1f} s, spool-end tension {T[0]:.3f} N, {int((T <= 0).sum())} slack "
                  f"segments", file=sys.stderr, flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--per-wavelength", type=float, default=10.0)
    p.add_argument("--window", choices=["stop", "separation", "flight"], default="stop")
    p.add_argument("--seconds", type=float, default=2.0, help="simulated seconds of the window (flight: 0 = all)")
    p.add_argument("--variant", nargs="+", default=["zener:DOP853C", "zener:IMEX", "kelvin_voigt:Radau",
                                                    "kelvin_voigt:IMEX", "kelvin_voigt:DOP853C"])
    p.add_argument("--rtol", type=float, default=1e-7)
    p.add_argument("--wall-limit", type=float, default=300.0, help="wall seconds of the timed window")
    p.add_argument("--setup-limit", type=float, default=600.0, help="wall seconds allowed before it")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--json", metavar="PATH")
    args = p.parse_args()
    rows = []
    load0 = _load()
    for v in args.variant:
        law, method = v.split(":")
        q = mp.Queue()
        proc = mp.Process(target=_run, args=(law, method, args.rtol, args.per_wavelength, args.window, args.seconds,
                                             args.sets, q))
        before = _load()
        proc.start()
        last = (0.0, 0.0, 0.0, 0, 0, 0.0, 0.0, args.seconds)
        deadline = time.monotonic() + args.wall_limit + args.setup_limit  # setup: the massless run, compilation
        while (proc.is_alive() or not q.empty()) and time.monotonic() < deadline and last[1] <= args.wall_limit:
            try:
                last = q.get(timeout=1.0)
            except Exception:  # noqa: BLE001 - queue.Empty
                pass
        if proc.is_alive():
            proc.terminate()
        proc.join()
        sim_t, wall, cpu, beads, ins, h, start_ft, target = last
        rows.append({"variant": v, "rtol": args.rtol, "per_wavelength": args.per_wavelength, "window": args.window,
                     "from_flight_time_s": start_ft, "segment_length_m": h, "beads": beads, "insertions": ins,
                     "simulated_s": sim_t, "wall_s": wall, "cpu_s": cpu,
                     "sim_s_per_cpu_s": sim_t / cpu if cpu else None, "sim_s_per_wall_s": sim_t / wall if wall else None,
                     "complete": sim_t >= target - 1e-9, "load_before": before, "load_after": _load()})
    base = rows[0]["sim_s_per_cpu_s"] if rows and rows[0]["sim_s_per_cpu_s"] else None
    print(f"window {args.window} (from T+{rows[0]['from_flight_time_s']:.1f} s), line.per_wavelength "
          f"{args.per_wavelength:g}, rtol {args.rtol:g}; load average at the start {load0}")
    print(f"{'variant':>22} {'h (m)':>6} {'beads':>5} {'ins.':>4} {'sim s':>7} {'wall s':>7} {'cpu s':>7} "
          f"{'sim/cpu':>9} {'sim/wall':>9} {'ratio':>7} complete  load before -> after")
    for r in rows:
        rc = "-" if r["sim_s_per_cpu_s"] is None else f"{r['sim_s_per_cpu_s']:.3g}"
        rw = "-" if r["sim_s_per_wall_s"] is None else f"{r['sim_s_per_wall_s']:.3g}"
        ratio = "-" if not (base and r["sim_s_per_cpu_s"]) else f"{r['sim_s_per_cpu_s'] / base:.3g}"
        print(f"{r['variant']:>22} {r['segment_length_m']:6.3f} {r['beads']:5d} {r['insertions']:4d} "
              f"{r['simulated_s']:7.3f} {r['wall_s']:7.1f} {r['cpu_s']:7.1f} {rc:>9} {rw:>9} {ratio:>7} "
              f"{r['complete']!s:>8}  {r['load_before']} -> {r['load_after']}")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(rows, f, indent=2)


if __name__ == "__main__":
    main()
