"""Cost of the coupled view: the coupled graph with the MCAP recorder, viz.enabled false and true.

    python benchmarks/bench_viz_coupled.py [--span 60] [--repeats 3]

Runs coupled_flight from separation for ``--span`` s of flight time through the in-process graph
with the recorder, the two variants interleaved ``--repeats`` times, and prints the CPU time of
this process per run (every node and the DDS threads run in it) and the medians. On a shared
machine the wall time swings with the other load; the CPU time is the steadier measure.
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

from oedipus_ros.graph.mission import run_mission  # noqa: E402
from oedipus_ros.scenario import load_scenario  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--span", type=float, default=60.0, help="s of flight after the start of separation")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    end = load_scenario("coupled_flight").flight.separation_start + a.span
    cpu: dict[str, list[float]] = {"false": [], "true": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.repeats):
            for v in cpu:
                sc = load_scenario("coupled_flight", overrides={
                    "flight.end": f"{end:g}", "viz.enabled": v, "record.overwrite": "true",
                    "record.path": str(Path(tmp) / f"viz_{v}.mcap")})
                c0, w0 = time.process_time(), time.perf_counter()
                res = run_mission(sc, record=True)
                cpu[v].append(time.process_time() - c0)
                print(f"viz {v:5s} ok={res.ok} cpu {cpu[v][-1]:.2f} s wall {time.perf_counter() - w0:.2f} s",
                      flush=True)
    off, on = statistics.median(cpu["false"]), statistics.median(cpu["true"])
    print(f"median CPU s: viz off {off:.2f}, viz on {on:.2f} ({100 * (on / off - 1):+.1f} %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
