"""``oedipus-mission``: the whole node graph in one process, recorded, summarised and plotted.

    oedipus-mission SCENARIO [--rate 0|FACTOR] [--set key=value ...] [--executor events|single|multi]

Runs the scenario through :func:`oedipus_ros.ros.mission.run_mission`, shows
progress (simulated flight time, real-time factor), prints the coning summary
and writes the bag's plot and JSON summary beside it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..ros.mission import EXECUTORS, run_mission

if TYPE_CHECKING:
    from rclpy.node import Node


def main(argv: list[str] | None = None) -> int:
    from .sim import EXIT_INPUT
    from ..ros.errors import NodeConfigError
    from ..scenario import ScenarioError, load_scenario, parse_set_args, scenario_names

    p = argparse.ArgumentParser(prog="oedipus-mission", description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", help=f"name ({', '.join(scenario_names())}) or path")
    p.add_argument("--rate", type=float, default=None, help="real-time factor (0 = as fast as possible)")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    p.add_argument("--executor", choices=EXECUTORS, default="events")
    args = p.parse_args(argv)
    overrides = parse_set_args(args.set or [])
    if args.rate is not None:
        overrides["graph.rate"] = str(args.rate)
    try:
        scenario = load_scenario(args.scenario, overrides=overrides)
    except ScenarioError as exc:
        print(f"oedipus-mission: error: {exc}", file=sys.stderr)
        return EXIT_INPUT

    def show(T: float, rtf: float) -> None:
        print(f"\rT+{T:7.1f} s  ({rtf:6.0f}x real time)", end="", file=sys.stderr, flush=True)

    collectors: list = []

    def collect(ctx: Any, params: list[Any], ns: str) -> list["Node"]:
        from ..ros.collector import ConingCollector

        collectors.append(ConingCollector(ns, context=ctx))
        return collectors

    try:
        res = run_mission(scenario, executor=args.executor, progress=show, extra_nodes=collect,
                          record=scenario.record.enabled)
    except NodeConfigError as exc:
        print(f"\noedipus-mission: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    print(file=sys.stderr)
    print(f"{res.scenario}: {res.simulated_s:.0f} s of flight in {res.wall_time_s:.2f} s wall "
          f"({res.real_time_factor:.0f}x real time), {res.steps} clock steps, {'ok' if res.ok else 'FAILED'}")
    _print_summary(collectors[0])
    if res.bag:
        _write_analysis(Path(res.bag))
    return 0 if res.ok else 3


def _write_analysis(bag: Path) -> None:
    """The recorded bag's paper-style plot and JSON summary beside it (msgs_json/analysis.json)."""
    import json

    from ..analysis.bagdata import load_run
    from ..analysis.plots import plot_runs
    from ..analysis.summary import summarize

    from ..viz.from_bag import analysis_topic_names

    run = load_run(bag, topics=analysis_topic_names(bag))  # all but the marker arrays
    base = bag.with_suffix("") if bag.suffix == ".mcap" else bag
    plot = base.parent / f"{base.name}.png"
    summary = base.parent / f"{base.name}.summary.json"
    plot_runs([run], plot)
    summary.write_text(json.dumps(summarize(run).to_dict(), indent=2) + "\n")
    print(f"bag: {bag}\nplot: {plot}\nsummary: {summary}")


def _print_summary(col: Any) -> None:
    """Coning at T+450 / T+800 and maxima, true and magnetometer-only (degrees)."""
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
