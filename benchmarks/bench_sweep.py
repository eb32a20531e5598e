"""Sweep throughput (cases per minute) with 1 and 2 process-pool workers, same case list, one run.

    python benchmarks/bench_sweep.py [--cases 8] [--end 800] [--modes 3] [--workers 1,2] [--json PATH]

The case list is a tension grid on aft_tether (flight T+121 .. T+END s, MODES
boom modes per direction): identical work for every worker count. Each worker
count runs the whole list into its own fresh table, so the wall time includes
everything a user waits for: starting the pool (fork server, one ~1 s JIT
cache load per worker), validation, the cases, and writing the table. One
warm-up run in this process first makes sure the compiled right-hand side is
in numba's on-disk cache (so no worker compiles). Reported: wall time,
cases/minute, the sum of per-case core times, and the scaling ratio
(throughput with N workers / with 1) with its parallel efficiency
(ratio / N). On a 2-core machine the ideal ratio for 2 workers is 2. The
per-case core time should stay flat as workers are added; if it grows, other
load is competing for the CPUs (the 1-minute load average before and after
each pass is printed to make that visible) and the ratio understates the
pool's scaling.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from oedipus_ros.scenario import build, load_scenario
from oedipus_ros.sweep import load_sweep, prepare, read_table, run_sweep


def _sweep_file(directory: Path, n: int, end: float, modes: int) -> Path:
    tensions = [round(float(x), 6) for x in np.linspace(0.5, 1.5, n)]
    p = directory / "bench.yaml"
    p.write_text(f"scenario: aft_tether\nset:\n  flight.end: {end}\n  booms.n_modes: {modes}\n"
                 f"grid:\n  tether.tension: {tensions}\noutput: {directory / 'unused.csv'}\n")
    return p


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--end", type=float, default=800.0, help="flight.end, s (T+); default the whole flight")
    ap.add_argument("--modes", type=int, default=3, help="booms.n_modes (default 3, the scenario default)")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts (default 1,2)")
    ap.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = ap.parse_args()
    counts = [int(w) for w in args.workers.split(",")]

    t0 = time.perf_counter()
    build(load_scenario("aft_tether", overrides={"flight.end": "125", "booms.n_modes": str(args.modes)})).run()
    print(f"warm-up (JIT cache) {time.perf_counter() - t0:.2f} s; {os.cpu_count()} CPUs; {args.cases} cases of "
          f"aft_tether T+121..T+{args.end:g} s, {args.modes} mode(s)")

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        spec = load_sweep(_sweep_file(d, args.cases, args.end, args.modes))
        for w in counts:
            plan = prepare(spec.with_output(d / f"workers{w}.csv"))
            load_before = os.getloadavg()[0]
            res = run_sweep(plan, workers=w, progress=False)
            assert res.complete and res.failed == 0, res.failures
            table = read_table(res.output)
            core = sum(float(r["wall_time_s"]) for r in table)
            rows.append({"workers": w, "cases": res.ran, "wall_s": res.wall_time_s,
                         "cases_per_min": res.cases_per_minute, "core_s_sum": core,
                         "core_s_per_case": core / res.ran, "load_before": load_before,
                         "load_after": os.getloadavg()[0]})
    base = rows[0]["cases_per_min"]
    print(f"{'workers':>8s}{'wall s':>9s}{'cases/min':>11s}{'core s/case':>13s}{'scaling':>9s}{'efficiency':>12s}"
          f"{'load avg':>14s}")
    for r in rows:
        r["scaling"] = r["cases_per_min"] / base
        r["efficiency"] = r["scaling"] / (r["workers"] / rows[0]["workers"])
        print(f"{r['workers']:8d}{r['wall_s']:9.2f}{r['cases_per_min']:11.1f}{r['core_s_per_case']:13.2f}"
              f"{r['scaling']:9.2f}{r['efficiency']:12.2f}{r['load_before']:7.2f}->{r['load_after']:.2f}")
    if len(rows) > 1:
        print(f"scaling ratio {rows[-1]['workers']} vs {rows[0]['workers']} worker(s): {rows[-1]['scaling']:.2f} "
              f"(ideal {rows[-1]['workers'] / rows[0]['workers']:.0f})")
    if args.json:
        Path(args.json).write_text(json.dumps({"cpus": os.cpu_count(), "end": args.end, "modes": args.modes,
                                               "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
