"""``oedipus-reconstruct``: the flight reconstruction, one joint study of every uncertain input.

    oedipus-reconstruct [STUDY.yaml] [--quick] [--workers N] [--scheduler ADDRESS] [--cases N]
                        [--output-dir DIR] [--doc PATH] [--report-only] [--screening-only]
                        [--retry-failed] [--no-progress]

STUDY.yaml (default config/studies/reconstruction.yaml; with --quick and no file,
config/studies/quick.yaml) names the base scenario, the design and every uncertain input with its
range and reasoning (oedipus_ros.reconstruct.study). The command runs the screening cases (each
calibrated, flown, scored against the flight facts F0..F7), re-runs the best ones on the converged
line, and writes docs/RECONSTRUCTION.md and its figures from the two results tables. The cases run
on the process pool (--workers), or on a Dask cluster when --scheduler is given. Interrupting
(Ctrl-C, SIGTERM, kill -9) loses no finished case: the same command again runs only the rest.
--quick: the study's first 2 cases and 1 converged re-run, into DIR (default build/reconstruction_quick).
--report-only: the report from the existing tables, nothing run.

Exit status: 0 done (failed cases are part of the results: their rows say why); 2 bad input (the
message names the file and key); 3 a worker died or the Dask cluster was lost (finished cases
kept); 130 interrupted (finished cases kept; rerun to complete).
"""

from __future__ import annotations

import argparse
import importlib.util
import signal
import socket
import sys
import threading
from pathlib import Path
from typing import Any
from urllib.parse import urlparse

from .. import __version__
from ..graph_names import EXIT_INTERRUPTED, EXIT_OK
from ._entry import command
from ..errors import InputError, LocatedError

PROG = "oedipus-reconstruct"
DEFAULT_STUDY = Path("config/studies/reconstruction.yaml")
QUICK_STUDY = Path("config/studies/quick.yaml")
QUICK_DIR = Path("build/reconstruction_quick")
QUICK_CASES, QUICK_BEST = 2, 1
SCHEDULER_CONNECT_TIMEOUT_S = 3.0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])
    p.add_argument("--version", action="version", version=__version__)
    p.add_argument("study", nargs="?", help="study file (YAML); default config/studies/reconstruction.yaml")
    p.add_argument("--quick", action="store_true", help=f"the first {QUICK_CASES} cases and {QUICK_BEST} converged re-run")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes (default: CPU count)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:8786)")
    p.add_argument("--cases", type=int, metavar="N", help="run only the first N screening cases (a cost estimate)")
    p.add_argument("--output-dir", metavar="DIR", help="put both results tables (and the report) in DIR")
    p.add_argument("--doc", metavar="PATH", help="the report's path (default docs/RECONSTRUCTION.md, or DIR's)")
    p.add_argument("--report-only", action="store_true", help="rebuild the report from the existing tables")
    p.add_argument("--screening-only", action="store_true", help="skip the converged re-runs")
    p.add_argument("--retry-failed", action="store_true", help="run again the cases whose row says failed")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def _check_scheduler(address: str) -> None:
    """Fail at once, with one line, when nothing listens at the scheduler's address."""
    u = urlparse(address if "://" in address else f"tcp://{address}")
    if u.scheme not in ("tcp", "tls") or not u.hostname or not u.port:
        raise LocatedError(f"expected tcp://host:port, got {address!r}", key="--scheduler")
    try:
        with socket.create_connection((u.hostname, u.port), timeout=SCHEDULER_CONNECT_TIMEOUT_S):
            pass
    except OSError as exc:
        raise LocatedError(f"cannot reach the Dask scheduler at {address}: {exc.strerror or exc}", key="--scheduler") \
            from None


def _sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def _run(plan: Any, args: argparse.Namespace, label: str) -> Any:
    # start-up: the sweep engines (and Dask) only when cases run
    from ..sweep import run_sweep

    if not args.no_progress:
        print(f"{PROG}: {label}: {len(plan.cases)} case(s) -> {plan.spec.output}", file=sys.stderr, flush=True)
    return run_sweep(plan, engine="dask" if args.scheduler else "process", workers=args.workers,
                     scheduler=args.scheduler, progress=not args.no_progress, retry_failed=args.retry_failed)


@command(PROG, newline=True)
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    # start-up: --help and bad options answer before the study's imports
    from ..reconstruct.results import analyse, read_rows
    from ..reconstruct.study import converged_plan, table_columns, load_study, screening_plan
    from ..reports.reconstruction import update_reproduction, write_report

    if importlib.util.find_spec("SALib") is None:  # checked first: a study runs for hours before its report
        raise InputError("oedipus-reconstruct needs the optional SALib for its sensitivity indices: "
                         "pip install 'oedipus_ros[study]'")
    if args.workers is not None and args.workers < 1:
        raise LocatedError(f"must be >= 1, got {args.workers}", key="--workers")
    if args.cases is not None and args.cases < 1:
        raise LocatedError(f"must be >= 1 (zero cases: nothing to run), got {args.cases}", key="--cases")
    path = Path(args.study) if args.study else (QUICK_STUDY if args.quick else DEFAULT_STUDY)
    study = load_study(path)
    out_dir = Path(args.output_dir) if args.output_dir else (QUICK_DIR if args.quick else None)
    if args.quick:
        study = study.with_cases(min(study.cases, QUICK_CASES))
        study = type(study)(**{**study.__dict__, "best": min(study.best, QUICK_BEST)})
    if args.cases is not None:
        study = study.with_cases(args.cases)
    if out_dir is not None:
        study = study.with_outputs(out_dir)
    doc = Path(args.doc) if args.doc else (out_dir / "RECONSTRUCTION.md" if out_dir else Path("docs/RECONSTRUCTION.md"))
    if args.scheduler:
        _check_scheduler(args.scheduler)
    screening = screening_plan(study)  # every case validated before anything runs
    cols = table_columns(study)
    if not args.report_only:
        old = signal.signal(signal.SIGTERM, _sigterm) if threading.current_thread() is threading.main_thread() else None
        try:
            res = _run(screening, args, "screening")
            if res.interrupted:
                print(f"{PROG}: interrupted: {res.skipped + res.ran} of {res.total} screening cases kept in "
                      f"{res.output}; run the same command again to finish the rest", file=sys.stderr)
                return EXIT_INTERRUPTED
            if not args.screening_only and study.best > 0:
                rows = read_rows(study.output, cols)
                chosen = _best_cases(screening, rows, study.best)
                if chosen:
                    res = _run(converged_plan(study, chosen), args, "converged re-runs")
                    if res.interrupted:
                        print(f"{PROG}: interrupted: converged re-runs kept in {res.output}; run the same command "
                              "again to finish them", file=sys.stderr)
                        return EXIT_INTERRUPTED
        finally:
            if old is not None:
                signal.signal(signal.SIGTERM, old)
    rows = read_rows(study.output, cols)
    if not rows:
        raise LocatedError(f"no results in {study.output}: run the study first (without --report-only)",
                          key="--report-only")
    results = analyse(study, rows, read_rows(study.converged_output, cols))
    doc.parent.mkdir(parents=True, exist_ok=True)
    write_report(results, doc, command=f"{PROG} {path}" + (" --quick" if args.quick else ""))
    if out_dir is None and args.doc is None:  # the repository's own report: its verdicts in REPRODUCTION.md too
        update_reproduction(doc.parent / "REPRODUCTION.md", results)
    print(f"{doc}: {results.n_ran} screening case(s) ({results.n_accepted} calibrations accepted, {results.n_failed} "
          f"failed), {len(results.pass_all)} meet every fact; {len(results.verdicts)} converged re-run(s)")
    return EXIT_OK


def _best_cases(plan: Any, rows: list[dict[str, Any]], n: int) -> list[Any]:
    """The ``n`` best screening cases by score (calibration accepted, status ok), as the plan's cases."""
    # only for the ordering of the chosen cases
    import math

    by_id = {c.case_id: c for c in plan.cases}
    good = [r for r in rows if r.get("status") == "ok" and r.get("calibration_accepted")
            and isinstance(r.get("score"), float) and math.isfinite(r["score"]) and r["case_id"] in by_id]
    good.sort(key=lambda r: (r["score"], r["case_index"]))
    return [by_id[r["case_id"]] for r in good[:n]]


if __name__ == "__main__":
    sys.exit(main())
