"""``oedipus-fit``: fit scenario parameters to a reference deviation or coning history.

    oedipus-fit REFERENCE --scenario NAME --params key1,key2 [--set key=value ...]
                [--start key=value ...] [--quantity deviation|coning|momentum_offset]
                [--grid reference|model] [--max-evals N] [--json]

REFERENCE is a CSV with a header row: flight_time_s and one value column,
deviation_deg or coning_deg (also *_rad, and the columns `oedipus-sim run
--csv` writes). The model is the scenario (with --set) run on the dynamics
core; the fitted keys start at the scenario's values (or --start) and stay in
their schema ranges. Reported: estimates with 1-sigma uncertainties from the
Jacobian at the solution, the residual RMS (degrees) and the number of model
runs.

A bag that is truncated or damaged (what analyze and replay warn about) is
refused, its warnings printed with the byte offsets, unless --accept-partial
is given: then the fit uses what was read, after the same warnings.

Exit status: 0 converged; 2 bad input (the message names the key or file);
3 a model run failed to integrate; 4 the optimiser stopped without converging
(--max-evals reached).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from .. import __version__
from ..graph_names import EXIT_NOT_CONVERGED, EXIT_OK
from ._entry import command

PROG = "oedipus-fit"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])
    p.add_argument("--version", action="version", version=__version__)
    p.add_argument("reference", help="reference history (CSV: flight_time_s, deviation_deg or coning_deg)")
    p.add_argument("--scenario", required=True, help="base scenario: a name in config/ or a path")
    p.add_argument("--params", required=True, metavar="KEY[,KEY...]", help="scenario keys to fit (float keys)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    p.add_argument("--start", action="append", metavar="KEY=VALUE", help="starting value of a fitted key")
    p.add_argument("--quantity", choices=("deviation", "coning", "momentum_offset"),
                   help="which history the reference holds (needed only if it holds several)")
    p.add_argument("--grid", choices=("reference", "model"), default="reference",
                   help="residual at the reference's sample times (default) or at the model's")
    p.add_argument("--max-evals", type=int, default=200, metavar="N", help="optimiser evaluation cap (default 200)")
    p.add_argument("--accept-partial", action="store_true",
                   help="fit a truncated or damaged bag's readable part (it is refused otherwise)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    return p


def _fmt(v: float) -> str:
    return "inf" if math.isinf(v) else f"{v:.6g}"


def _print(res: Any) -> None:
    print(f"fit of {', '.join(res.params)} to {res.quantity} in {res.reference} "
          f"({res.n_points} points, residual on the {res.grid} grid)")
    w = max(len(k) for k in res.params) + 2
    print(f"  {'key':{w}s}{'start':>12s}{'estimate':>14s}{'1-sigma':>12s}   bounds")
    for k in res.params:
        lo, hi = res.bounds[k]
        flag = "  (at a bound)" if res.at_bound.get(k) else ""
        print(f"  {k:{w}s}{_fmt(res.start[k]):>12s}{_fmt(res.estimates[k]):>14s}{_fmt(res.sigmas[k]):>12s}"
              f"   [{_fmt(lo)}, {_fmt(hi)}]{flag}")
    if len(res.params) > 1:
        print("  correlation: " + "; ".join(
            f"{a}~{b} {res.correlation[i][j]:+.3f}" for i, a in enumerate(res.params)
            for j, b in enumerate(res.params) if j > i))
    print(f"residual RMS {res.residual_rms_deg:.4g} deg (start {res.start_rms_deg:.4g} deg); {res.n_eval} model runs "
          f"in {res.wall_time_s:.1f} s; {'converged' if res.success else 'NOT converged'}: {res.message}")
    if not res.identifiable:
        print("warning: the data do not determine every parameter (singular Jacobian; infinite sigma)")


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    # start-up: the fit and the scenario (scipy.optimize, numba) are ~4.4 s of imports (load 11) that --help skips
    from ..fit import calibrate, load_reference
    from ..errors import LocatedError
    from ..scenario import parse_set_args

    params = [k.strip() for k in args.params.split(",") if k.strip()]
    overrides = parse_set_args(args.set or [])
    start_raw = parse_set_args(args.start or [])
    start: dict[str, float] = {}
    for k, v in start_raw.items():
        try:
            start[k] = float(v)
        except ValueError:
            raise LocatedError(f"start value {v!r} is not a number", key=k) from None
    if args.max_evals < 1:
        raise LocatedError(f"must be >= 1, got {args.max_evals}", key="--max-evals")
    ref = load_reference(args.reference, args.quantity)
    damage = list(ref.meta.get("warnings") or ())
    for msg in damage:  # a partial bag: say where it is damaged (file and byte offset), as analyze does
        print(f"{PROG}: warning: {msg}", file=sys.stderr, flush=True)
    if damage and not args.accept_partial:
        raise LocatedError(f"the bag is truncated or damaged ({len(ref)} points read; see the warning above); "
                           "use --accept-partial to fit the part that was read", path=args.reference)
    res = calibrate(args.scenario, ref, params, overrides=overrides, start=start, grid=args.grid,
                    max_evals=args.max_evals)
    if args.json:
        json.dump(res.to_dict(), sys.stdout, indent=2)
        print()
    else:
        _print(res)
    return EXIT_OK if res.success else EXIT_NOT_CONVERGED


if __name__ == "__main__":
    sys.exit(main())
