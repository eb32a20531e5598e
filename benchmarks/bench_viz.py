"""Visualization cost and the numbers behind its defaults.

    python benchmarks/bench_viz.py [--scenario aft_tether_damped] [--repeats 2] [--rates 2]

Prints:
1. the boom tip deflection over the core run of the scenario (max and RMS, in
   and out of the spin plane, first mode alone), which sets viz.magnification;
2. the cost of one marker array (geometry, descriptions, CDR encoding; and,
   for comparison, building and serializing the rclpy messages instead);
3. the full flight through the graph with the MCAP recorder, viz.enabled false
   and true (at each of ``--rates``), interleaved ``--repeats`` times: wall
   time and CPU time of this process (every node and the DDS threads run in
   it), and the overhead of the visualization node against the median of the
   runs without it (target: within 10 %). On a shared machine the wall time
   swings with the other load; the CPU time is the steadier measure.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "42")

import numpy as np  # noqa: E402

from oedipus_ros.dynamics.beam_modes import clamped_free_shapes  # noqa: E402
from oedipus_ros.scenario import build, load_scenario  # noqa: E402


def measure_tip_deflection(sim, tr) -> dict[str, float]:  # noqa: ANN001
    """Tip deflection u(1) = l sum_n phi_n(1) q_n of every boom over ``tr``, m (max over booms)."""
    labs = sim.model.coefficients.labels
    out = {"inplane_max": 0.0, "inplane_rms": 0.0, "outplane_max": 0.0, "outplane_rms": 0.0,
           "mode1_outplane_max": 0.0}
    for b in sim.model.payload.booms:
        if b.n_modes == 0:
            continue
        ph1 = clamped_free_shapes([1.0], b.n_modes)[:, 0]
        for a, key in ((1, "inplane"), (2, "outplane")):
            idx = [i for i, lab in enumerate(labs) if lab.boom == b.name and lab.direction == a]
            u = b.length * tr.q[:, idx] @ ph1
            out[f"{key}_max"] = max(out[f"{key}_max"], float(np.abs(u).max()))
            out[f"{key}_rms"] = max(out[f"{key}_rms"], float(np.sqrt(np.mean(u ** 2))))
        i1 = next(i for i, lab in enumerate(labs) if lab.boom == b.name and lab.direction == 2 and lab.mode == 1)
        out["mode1_outplane_max"] = max(out["mode1_outplane_max"], float(np.abs(b.length * ph1[0] * tr.q[:, i1]).max()))
    return out


def marker_cost(sim, tr, n: int = 300) -> dict[str, float]:  # noqa: ANN001
    from rclpy.serialization import serialize_message

    from oedipus_ros.viz import PayloadSampler, describe, payload_geometry
    from oedipus_ros.cdr import encode_marker_array
    from oedipus_ros.ros.markers import marker_array

    m = sim.model
    s = PayloadSampler(m.payload, m.coefficients.labels, tether_attachment=m.tether_attachment, field=sim.field)
    ks = np.linspace(0, len(tr.t) - 1, n).astype(int)
    t0 = time.perf_counter()
    gs = [payload_geometry(s, t=float(tr.t[k]), quat=tr.quat[k], q=tr.q[k], momentum=tr.h_inertial[k],
                           tether_force=(0.0, 0.0, 1.0)) for k in ks]
    t1 = time.perf_counter()
    ds = [describe(g) for g in gs]
    t2 = time.perf_counter()
    bs = [encode_marker_array(d) for d in ds]
    t3 = time.perf_counter()
    ms = [serialize_message(marker_array(d)) for d in ds]
    t4 = time.perf_counter()
    return {"geometry_us": (t1 - t0) / n * 1e6, "describe_us": (t2 - t1) / n * 1e6, "cdr_us": (t3 - t2) / n * 1e6,
            "rclpy_msg_us": (t4 - t3) / n * 1e6, "bytes": float(len(bs[0])), "rclpy_bytes": float(len(ms[0]))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="aft_tether_damped")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--rates", default="2")
    ap.add_argument("--skip-graph", action="store_true")
    args = ap.parse_args()
    sc = load_scenario(args.scenario)
    sim = build(sc)
    sim.run()  # JIT warm-up
    tr = sim.run()
    d = measure_tip_deflection(sim, tr)
    print(f"{args.scenario}: boom tip deflection (m): out of the spin plane max {d['outplane_max']:.4g} "
          f"RMS {d['outplane_rms']:.4g} (mode 1 alone max {d['mode1_outplane_max']:.4g}); in the plane max "
          f"{d['inplane_max']:.4g} RMS {d['inplane_rms']:.4g}")
    c = marker_cost(sim, tr)
    print(f"one marker array: geometry {c['geometry_us']:.0f} us + descriptions {c['describe_us']:.0f} us + CDR "
          f"{c['cdr_us']:.0f} us ({c['bytes']:.0f} B); rclpy messages + serialize_message instead "
          f"{c['rclpy_msg_us']:.0f} us")
    if args.skip_graph:
        return
    from oedipus_ros.graph.mission import run_mission

    walls: dict[str, list[float]] = {}
    cpus: dict[str, list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        variants = [("off", {"viz.enabled": "false"})] + [
            (f"on {r} Hz", {"viz.enabled": "true", "viz.rate_hz": r}) for r in args.rates.split(",")]
        k = 0
        for _ in range(args.repeats):
            for name, ov in variants:
                k += 1
                run_sc = load_scenario(args.scenario, overrides={**ov, "record.path": f"{tmp}/b{k}.mcap"})
                c0 = time.process_time()
                res = run_mission(run_sc, executor="events", record=True)
                cpu = time.process_time() - c0
                assert res.ok
                walls.setdefault(name, []).append(res.wall_time_s)
                cpus.setdefault(name, []).append(cpu)
                Path(res.bag).unlink()
    span = sc.flight.end - sc.flight.separation_start
    print(f"{span:.0f} s of flight, graph + MCAP recorder, EventsExecutor, {args.repeats} interleaved runs each")
    for label, table in (("wall s", walls), ("CPU s", cpus)):
        base = statistics.median(table["off"])
        print(f"{'variant':14s} {label + ' (each run)':>34s} {'median':>8s} {'sim/' + label[:-2]:>9s} {'vs off':>8s}")
        for name, w in table.items():
            med = statistics.median(w)
            print(f"{'viz ' + name:14s} {' '.join(f'{x:.2f}' for x in w):>34s} {med:8.2f} {span / med:8.0f}x "
                  f"{100 * (med / base - 1):+7.1f} %")


if __name__ == "__main__":
    main()
