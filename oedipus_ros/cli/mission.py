"""``oedipus-mission``: the whole node graph in one process, recorded, summarised and plotted.

    oedipus-mission SCENARIO [--rate 0|FACTOR] [--set key=value ...] [--executor events|single|multi]
                    [--hold-at T]

Runs the scenario through :func:`oedipus_ros.graph.mission.run_mission`, shows
progress (a tqdm bar over the flight time, with the real-time factor, on a terminal;
elsewhere a plain ``oedipus-mission: T+  230.0 s of T+800.0 s, 22x real time`` line
every :data:`PLAIN_PROGRESS_S` of wall time), prints the
coning summary and writes the bag's plot and JSON summary beside it.

``--hold-at T``: once the flight has passed T+T s, print ``oedipus-mission: holding at
T+  200.3 s (SIGINT or SIGTERM ends the run)`` and hold the graph there until one of those
signals ends the run as usual (bag closed): to stop a run at a known flight time, or look at
the live graph there, whatever the machine's speed.

Exit status (cli/_entry.py): 0 ok; 2 bad input (the message names the key or
file); 3 the run failed; 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..analysis.metrics import non_finite_series
from ..errors import LocatedError
from ..graph_names import EXIT_FAILED, EXIT_OK
from ..graph import EXECUTORS
from ..ros.stop import Terminated
from ._entry import command

if TYPE_CHECKING:
    from rclpy.node import Node

PROG = "oedipus-mission"
#: wall time (s) between two plain progress lines when stderr is not a terminal
PLAIN_PROGRESS_S = 5.0


@command(PROG, newline=True)
def main(argv: list[str] | None = None) -> int:
    # start-up: the scenario is ~1.5 s of imports (load 11) that --help skips
    from tqdm import tqdm

    from ..scenario import load_scenario, parse_set_args, scenario_names

    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", help=f"name ({', '.join(scenario_names())}) or path")
    p.add_argument("--rate", type=float, default=None, help="real-time factor (0 = as fast as possible)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    p.add_argument("--executor", choices=EXECUTORS, default="events")
    p.add_argument("--overwrite", action="store_true", help="replace an existing bag at record.path")
    p.add_argument("--hold-at", type=float, metavar="T", default=None,
                   help="hold the graph once the flight passes T+T s (a line says so) until SIGINT or SIGTERM")
    args = p.parse_args(argv)
    overrides = parse_set_args(args.set or [])
    if args.rate is not None:
        overrides["graph.rate"] = str(args.rate)
    if args.overwrite:
        overrides["record.overwrite"] = "true"
    scenario = load_scenario(args.scenario, overrides=overrides)
    t0, t1 = scenario.flight.separation_start, scenario.flight.end
    if args.hold_at is not None and not t0 <= args.hold_at < t1:  # at the end there is nothing to hold
        raise LocatedError(f"{args.hold_at:g} is outside the flight; expected a flight time in "
                          f"[{t0:g}, {t1:g}) s", key="--hold-at")
    # start-up: rclpy and the node classes add ~1.8 s of imports to the scenario's ~1.2 s
    # (python -X importtime, load 7); a bad scenario or option is refused before them
    from ..graph.mission import run_mission

    bar = tqdm(total=round(t1 - t0, 3), initial=0, unit="s", desc=f"T+{t0:.1f} s", file=sys.stderr,
               bar_format="{desc} {bar} {percentage:3.0f}% [{elapsed}<{remaining}{postfix}]",
               disable=not _is_tty(sys.stderr))

    plain = {"next": time.monotonic() + PLAIN_PROGRESS_S} if bar.disable else None

    def show(T: float, rtf: float) -> None:
        if plain is not None:  # not a terminal (a log, a pipe): a plain line now and then
            if time.monotonic() >= plain["next"]:
                plain["next"] = time.monotonic() + PLAIN_PROGRESS_S
                print(f"{PROG}: T+{T:7.1f} s of T+{t1:.1f} s, {rtf:.0f}x real time", file=sys.stderr, flush=True)
            return
        bar.set_description_str(f"T+{T:7.1f} s", refresh=False)
        bar.set_postfix_str(f"{rtf:.0f}x real time", refresh=False)
        bar.update(round(min(T, t1) - t0, 3) - bar.n)

    def hold(T: float) -> None:
        lead = "" if bar.disable else "\n"  # below the progress bar on a terminal
        print(f"{lead}{PROG}: holding at T+{T:7.1f} s (SIGINT or SIGTERM ends the run)", file=sys.stderr, flush=True)

    collectors: list = []

    coupled_ns = ("aft", "forward") if scenario.coupled.enabled else ()

    def collect(ctx: Any, params: list[Any], ns: str) -> list["Node"]:
        # start-up: as in _print_summary (the collector needs rclpy)
        from ..ros.collector import ConingCollector

        if coupled_ns:  # a coupled run: both payloads' coning
            collectors.extend(ConingCollector(n, context=ctx, namespace="/" + n) for n in coupled_ns)
        else:
            collectors.append(ConingCollector(ns, context=ctx))
        return collectors

    try:
        res = run_mission(scenario, executor=args.executor, progress=show, extra_nodes=collect,
                          record=scenario.record.enabled, hold_at=args.hold_at, on_hold=hold)
    except Terminated as exc:  # SIGTERM: the nodes are torn down and the bag finished
        bar.close()
        print(f"{PROG}: stopped by {exc} (nodes shut down, bag closed)", file=sys.stderr)
        return 128 + exc.signum
    finally:
        bar.close()
    if res.failure is not None:
        print(f"{PROG}: error: {res.failure}", file=sys.stderr)
        if res.bag:
            print(f"bag (incomplete run): {res.bag}", file=sys.stderr)
        return EXIT_FAILED
    print(f"{res.scenario}: {res.simulated_s:.0f} s of flight in {res.wall_time_s:.2f} s wall "
          f"({res.real_time_factor:.0f}x real time), {res.steps} clock steps, {'ok' if res.ok else 'FAILED'}")
    if coupled_ns:
        # start-up: the coupled summary (analysis) only for a coupled mission
        from ..analysis.coupled_summary import flight_line, flight_timeline
        from ..scenario.coupled_build import coupled_config

        print(flight_line(flight_timeline(coupled_config(scenario), scenario.flight.separation_start)))
    for k, col in enumerate(collectors):
        bad = non_finite_series({"true coning measures": col.arrays("true")[1]})
        if bad:  # the summary and plot would be NaN: a failed run, not a result
            print(f"{PROG}: error: the run's {bad[0]} went non-finite (NaN or inf); no summary written", file=sys.stderr)
            if res.bag:
                print(f"bag (incomplete run): {res.bag}", file=sys.stderr)
            return EXIT_FAILED
    for k, col in enumerate(collectors):
        if coupled_ns:
            print(f"/{coupled_ns[k]}:")
        _print_summary(col)
    if res.bag:
        for n in coupled_ns or (None,):
            _write_analysis(Path(res.bag), namespace=n)
    return EXIT_OK if res.ok else EXIT_FAILED


def _is_tty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def _write_analysis(bag: Path, namespace: str | None = None) -> None:
    """The recorded bag's paper-style plot and JSON summary beside it (msgs_json/analysis.json);
    for a coupled run one pair per payload namespace (``<bag>.<ns>.png``, ``<bag>.<ns>.summary.json``)."""
    import json

    from ..analysis.bagdata import load_run
    from ..analysis.summary import summarize
    from ..reports.figures import plot_runs  # deferred: matplotlib adds ~0.5 s to start-up (-X importtime)

    from ..viz.from_bag import analysis_topic_names

    topics = analysis_topic_names(bag)  # all but the marker arrays
    run = load_run(bag, topics=topics) if namespace is None else load_run(bag, topics=topics, namespace=namespace)
    base = bag.with_suffix("") if bag.suffix == ".mcap" else bag
    tag = f".{namespace}" if namespace else ""
    plot = base.parent / f"{base.name}{tag}.png"
    summary = base.parent / f"{base.name}{tag}.summary.json"
    plot_runs([run], plot)
    summary.write_text(json.dumps(summarize(run).to_dict(), indent=2) + "\n")
    print(f"bag: {bag}\nplot: {plot}\nsummary: {summary}")


def _print_summary(col: Any) -> None:
    """Coning at T+450 / T+800 and maxima, true and magnetometer-only (degrees)."""
    # start-up: the summary's metrics and the collector (rclpy) are ~0.3 s that a bad scenario skips
    import numpy as np

    from ..analysis.metrics import coning_metrics

    t, v = col.arrays("true")
    tm, vm = col.arrays("measured")
    if t.size == 0:
        return
    true = coning_metrics(t, v[:, 0], v[:, 1], v[:, 2]).to_dict()
    meas = coning_metrics(tm, vm[:, 0], np.nan_to_num(vm[:, 1]), np.nan_to_num(vm[:, 2])).to_dict()
    keys = ("deviation_deg", "coning_deg", "momentum_offset_deg")
    print(f"{'(deg)':10s}{'true (attitude, H)':>30s} |{'magnetometer only':>30s}")
    print(f"{'':10s}" + "".join(f"{h:>10s}" for h in ("deviation", "coning", "H offset")) + " |"
          + "".join(f"{h:>10s}" for h in ("deviation", "coning", "H offset")))
    for when in true["at"]:
        a, b = true["at"][when], meas["at"][when]
        print(f"{when:10s}" + "".join(f"{a[k]:>10.3f}" for k in keys) + " |" + "".join(f"{b[k]:>10.3f}" for k in keys))
    print(f"{'max':10s}" + "".join(f"{true['max'][k]['value']:>10.3f}" for k in keys) + " |"
          + "".join(f"{meas['max'][k]['value']:>10.3f}" for k in keys))


if __name__ == "__main__":
    sys.exit(main())
