"""``oedipus-sweep``: run a parameter sweep on the dynamics core, one table row per case.

    oedipus-sweep SWEEP.yaml [--engine process|dask] [--scheduler ADDRESS] [--workers N]
                             [--output PATH] [--retry-failed] [--dry-run] [--no-progress] [--json]

SWEEP.yaml names a base scenario and a grid or seeded random sampling over
scenario keys (see config/sweeps/example_tether.yaml and
oedipus_ros.sweep.spec). Every case is validated before any runs. Results go
to a CSV or Parquet table as each case finishes: interrupting (Ctrl-C,
SIGTERM, even kill -9) loses no finished case, and running the same command
again runs only the missing ones.

Exit status: 0 every case ok; 2 bad input (the message names the file and
key); 3 some case failed to integrate (its row says why) or a worker died;
130 interrupted (finished cases kept; rerun to complete).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
from typing import Any

from .. import __version__
from ..errors import LocatedError
from ..graph_names import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_OK
from ._entry import command
PROG = "oedipus-sweep"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])
    p.add_argument("--version", action="version", version=__version__)
    p.add_argument("sweep", help="sweep file (YAML)")
    p.add_argument("--engine", choices=("process", "dask"), default="process",
                   help="process: a process pool on this machine (default); dask: a Dask distributed cluster")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="Dask scheduler address (tcp://host:8786); without it --engine dask starts a local cluster")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes (process pool, or local Dask cluster); default: CPU count")
    p.add_argument("--output", metavar="PATH", help="results table, .csv or .parquet (overrides the sweep file)")
    p.add_argument("--retry-failed", action="store_true", help="run again the cases whose row says failed")
    p.add_argument("--dry-run", action="store_true", help="validate and list the cases; run nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the run summary as JSON")
    return p


def _summary(res: Any) -> dict[str, Any]:
    return {"output": str(res.output), "cases": res.total, "skipped": res.skipped, "ran": res.ran,
            "failed": res.failed, "failed_total": res.failed_total, "interrupted": res.interrupted,
            "complete": res.complete, "engine": res.engine, "workers": res.workers,
            "wall_time_s": res.wall_time_s, "cases_per_minute": res.cases_per_minute if res.ran else None,
            "failures": res.failures[:20]}


def _sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from ..graph import sweep_runner  # noqa: F401 - registers runner "graph" (no rclpy import until a case runs)
    from ..sweep import load_sweep, prepare, run_sweep

    spec = load_sweep(args.sweep, output=args.output)
    if spec.n > 200 and not args.no_progress:
        print(f"{PROG}: checking {spec.n} cases...", file=sys.stderr, flush=True)
    plan = prepare(spec)
    if args.workers is not None and args.workers < 1:
        raise LocatedError(f"must be >= 1, got {args.workers}", key="--workers")
    if args.scheduler and args.engine != "dask":
        raise LocatedError("needs --engine dask", key="--scheduler")
    if args.dry_run:
        cases = [{"case_index": c.index, "case_id": c.case_id, **c.params} for c in plan.cases]
        if args.json:
            json.dump({"output": str(spec.output), "cases": cases}, sys.stdout, indent=2)
            print()
        else:
            print(f"{len(plan.cases)} case(s) on {spec.scenario_source} -> {spec.output}")
            for c in plan.cases:
                print(f"  {c.index:5d}  {c.case_id}  {c.label()}")
        return EXIT_OK

    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, _sigterm)
    try:
        res = run_sweep(plan, engine=args.engine, workers=args.workers, scheduler=args.scheduler,
                        progress=not args.no_progress, retry_failed=args.retry_failed)
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)

    if args.json:
        json.dump(_summary(res), sys.stdout, indent=2)
        print()
    else:
        rate = f", {res.cases_per_minute:.1f} cases/min with {res.workers} {res.engine} worker(s)" if res.ran else ""
        print(f"{res.output}: {res.skipped + res.ran} of {res.total} cases done ({res.skipped} already there, "
              f"{res.ran} run now in {res.wall_time_s:.1f} s{rate})")
        for f in res.failures[:10]:
            print(f"  failed: {f}")
        if len(res.failures) > 10:
            print(f"  ... and {len(res.failures) - 10} more (column 'error')")
    if res.interrupted:
        print(f"{PROG}: interrupted: {res.skipped + res.ran} of {res.total} cases kept in {res.output}; run the same "
              "command again to finish the rest", file=sys.stderr)
        return EXIT_INTERRUPTED
    if res.failed_total:
        print(f"{PROG}: {res.failed_total} of {res.total} case(s) failed (status 'failed', reason in column "
              "'error'; --retry-failed runs them again)", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
