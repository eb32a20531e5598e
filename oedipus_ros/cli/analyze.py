"""``oedipus-analyze``: summarise recorded runs (MCAP bags) and draw the paper-style figure.

    oedipus-analyze BAG [BAG ...] [--plot OUT.png] [--json] [--topics TOPIC ...]
                    [--growth-span T0 T1] [--period-span T0 T1] [--min-period S] [--stop-ratio R]
                    [--markers OUT.mcap] [--tf OUT.mcap] [--animate OUT.gif] [--viz-rate HZ]
                    [--magnification M]

BAG is an .mcap file or a rosbag2 bag directory. For each run: tip-off coning, the deviation
from the field, coning half-angle and momentum offset at T+450 / T+800 s and their maxima (true
and magnetometer only), the growth time constant of the coning (exponential fit), the dominant
period of the deviation over the separation phase, and the precession of the angular momentum
about the field (does it stop after separation?). Definitions: oedipus_ros.analysis.summary.
Angles in degrees, times in s of flight time T. ``--json`` output follows msgs_json/analysis.json.

With one BAG: ``--markers OUT.mcap`` writes a copy of the bag with the 3-D markers
(<ns>/markers, as the visualization node draws them) added, so older bags open in Foxglove
with the scene; ``--tf OUT.mcap`` writes a copy with /tf and /tf_static (tf2_msgs/TFMessage:
inertial -> <ns>/body at every attitude sample, <ns>/body -> <ns>/magnetometer and the boom
roots; oedipus_ros.viz.tf), so RViz, Foxglove and tf2 place the frames; ``--animate OUT.gif`` draws the payload over the flight as a GIF (progress bar
on stderr). ``--viz-rate`` (Hz of flight time; default: the run's viz.rate_hz for markers,
0.25 for the animation) and ``--magnification`` (default: the run's viz.magnification) apply
to both. See docs/VISUALIZATION.md.

Exit status (cli/_entry.py): 0 success (a partially readable bag is reported, its warnings on
stderr); 2 bad input (a missing or unreadable bag, a bag of which no topic could be loaded -- not
ROS 2, undecodable CDR, none of the requested topics --, a bad option; the message names the file
and says why); 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
import sys
from typing import Any, Sequence

from .. import __version__
from ..errors import LocatedError
from ..graph_names import EXIT_OK
from ._entry import command

PROG = "oedipus-analyze"
DEFAULT_TOPICS = ("coning_true", "coning_measured", "coning_window", "angular_momentum", "/flight/phase", "/clock")


def _span(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return v


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0].split(": ", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 2)[2])
    p.add_argument("bags", nargs="+", metavar="BAG", help=".mcap file or bag directory")
    p.add_argument("--plot", metavar="OUT", help="write the figure (format from the suffix: .png, .pdf, .svg)")
    p.add_argument("--json", action="store_true", help="print the summaries as JSON (msgs_json/analysis.json)")
    p.add_argument("--topics", nargs="+", metavar="TOPIC",
                   help="topics to load (full names, coning/true, or short keys such as coning_true; "
                        "comma-separated works too); default: the coning series, H, /flight/phase, /clock")
    p.add_argument("--growth-span", nargs=2, type=_span, metavar=("T0", "T1"),
                   help="flight-time span of the coning growth fit (default: whole run)")
    p.add_argument("--period-span", nargs=2, type=_span, metavar=("T0", "T1"),
                   help="flight-time span of the deviation period (default: separation phase)")
    p.add_argument("--min-period", type=_span, default=30.0, metavar="S",
                   help="shortest period searched for the deviation cycle, s (default 30; 0 = no limit)")
    p.add_argument("--stop-ratio", type=_span, default=0.05, metavar="R",
                   help="H 'stops' after separation if its path rate falls below R x the rate during (default 0.05)")
    p.add_argument("--markers", metavar="OUT.mcap", help="write a copy of the (one) bag with <ns>/markers added")
    p.add_argument("--tf", metavar="OUT.mcap", help="write a copy of the (one) bag with /tf and /tf_static added")
    p.add_argument("--animate", metavar="OUT.gif", help="write a GIF of the payload over the flight")
    p.add_argument("--viz-rate", type=_span, metavar="HZ",
                   help="frames / marker arrays per second of flight time (default: run's viz.rate_hz; GIF 0.25)")
    p.add_argument("--magnification", type=_span, metavar="M", help="boom deflection magnification, [1, 10000]")
    p.add_argument("--version", action="version", version=__version__)
    return p


def _check(p: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    for name in ("growth_span", "period_span"):
        span = getattr(args, name)
        if span is not None and not span[1] > span[0]:
            p.error(f"--{name.replace('_', '-')}: T1 ({span[1]:g}) must be greater than T0 ({span[0]:g})")
    if args.min_period < 0:
        p.error("--min-period: must be >= 0")
    if not args.stop_ratio > 0:
        p.error("--stop-ratio: must be > 0")
    if (args.markers or args.animate or args.tf) and len(args.bags) != 1:
        p.error("--markers / --tf / --animate take exactly one BAG")
    if args.viz_rate is not None and not 0 < args.viz_rate <= 1000:
        p.error("--viz-rate: must be in (0, 1000] Hz")
    if args.magnification is not None and not 1 <= args.magnification <= 10000:
        p.error("--magnification: must be in [1, 10000]")


def _fmt(v: Any, spec: str = ".3f", width: int = 0) -> str:
    s = "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)
    return s.rjust(width) if width else s


def _print_run(d: dict[str, Any], out: Any) -> None:
    w = out.write
    tl = d["timeline"]
    w(f"{d['label']}  ({d['file']})  namespace {d['namespace'] or '-'}\n")
    src = sorted(set(tl["sources"].values()))
    w(f"  separation T+{_fmt(tl['separation_start_s'], '.1f')} .. T+{_fmt(tl['separation_end_s'], '.1f')} s, "
      f"end T+{_fmt(tl['end_s'], '.1f')} s (from {', '.join(src)})\n")
    series = [(k, d[k]) for k in ("true", "magnetometer") if d[k] is not None]
    if not series:
        w("  no coning series in the loaded topics\n")
    else:
        tip = ", ".join(f"{_fmt(s['tipoff_coning_deg'])} deg {k} (T+{_fmt(s['tipoff_flight_time_s'], '.1f')})"
                        for k, s in series)
        w(f"  tip-off coning: {tip}\n")
        cols = ("deviation_deg", "coning_deg", "momentum_offset_deg")
        w(f"  {'':7s}{'':14s}{'deviation':>11s}{'coning':>11s}{'H offset':>11s}   (deg)\n")
        keys = list(series[0][1]["at"])
        for key in keys + ["max"]:
            for j, (k, s) in enumerate(series):
                row = s["at"].get(key) if key != "max" else {c: s["max"][c]["value"] for c in cols}
                row = row or {}
                w(f"  {key if j == 0 else '':7s}{k:14s}" + "".join(_fmt(row.get(c), ".3f", 11) for c in cols) + "\n")
        w("  coning growth, exp. fit of the half-angle (tau, s):\n")
        for k, s in series:
            g, gp = s["growth"], s["growth_phases"]
            if g is None:
                w(f"    {k:13s}-\n")
                continue
            w(f"    {k:13s}{_fmt(g['time_constant_s'], '.4g')} over T+{g['t_start_s']:.0f}..T+{g['t_end_s']:.0f} "
              f"(x{_fmt(g['growth_factor'], '.2f')}, r2 {_fmt(g['r_squared'], '.3f')}); "
              f"separation {_fmt((gp['separation'] or {}).get('time_constant_s'), '.4g')}, "
              f"after {_fmt((gp['after_separation'] or {}).get('time_constant_s'), '.4g')}\n")
        w("  deviation period:\n")
        for k, s in series:
            p = s["deviation_period"]
            if p is None:
                w(f"    {k:13s}-\n")
                continue
            w(f"    {k:13s}{_fmt(p['period_s'], '.1f')} s over T+{p['t_start_s']:.0f}..T+{p['t_end_s']:.0f} "
              f"(periodogram {_fmt(p['periodogram_period_s'], '.1f')}, zero crossings "
              f"{_fmt(p['zero_crossing_period_s'], '.1f')}; amplitude {_fmt(p['amplitude_deg'], '.2f')} deg, "
              f"{_fmt(p['n_cycles'], '.1f')} cycles; strongest overall {_fmt(p['strongest_period_s'], '.1f')} s)\n")
    pr = d["precession"]
    if pr is None:
        w("  momentum precession: - (no angular momentum topic loaded)\n")
    else:
        stops = {True: "stops", False: "does NOT stop", None: "-"}[pr["stops_after_separation"]]
        w(f"  momentum precession about the field: swept {_fmt(pr['swept_deg'], '.1f')} deg during separation "
          f"({_fmt(pr['azimuth_rate_during_deg_s'], '.4f')} deg/s), after: {_fmt(pr['azimuth_rate_after_deg_s'], '.4f')}"
          f" deg/s; path rate {_fmt(pr['path_rate_during_deg_s'], '.4f')} -> {_fmt(pr['path_rate_after_deg_s'], '.4f')}"
          f" deg/s: {stops} after separation\n")
        w(f"  momentum offset from the field: {_fmt(pr['offset_at_start_deg'], '.2f')} deg at separation start, "
          f"{_fmt(pr['offset_at_separation_end_deg'], '.2f')} at its end, {_fmt(pr['offset_at_end_deg'], '.2f')} at the end\n")


@command(PROG)
def main(argv: Sequence[str] | None = None) -> int:
    p = _parser()
    args = p.parse_args(argv)
    _check(p, args)

    # start-up: bag reading, scipy.signal/stats and viz are ~4.8 s of imports (load 11) that --help and bad options skip
    from ..analysis.bagdata import load_run, nothing_loaded_reason
    from ..errors import BagError
    from ..analysis.summary import summarize

    topics = list(args.topics) if args.topics else list(DEFAULT_TOPICS)
    runs, summaries = [], []
    for bag in args.bags:
        run = load_run(bag, topics=topics)
        for msg in run.warnings:
            print(f"{PROG}: warning: {msg}", file=sys.stderr)
        if args.topics:
            for name in run.missing:
                print(f"{PROG}: warning: {bag}: topic {name} is not in the bag", file=sys.stderr)
        why = nothing_loaded_reason(run)
        if why is not None:
            raise BagError(why, path=bag)
        runs.append(run)
        summaries.append(summarize(run, growth_span=tuple(args.growth_span) if args.growth_span else None,
                                   period_span=tuple(args.period_span) if args.period_span else None,
                                   min_period_s=args.min_period or None, stop_ratio=args.stop_ratio))

    doc = {"tool": PROG, "version": __version__, "runs": [s.to_dict() for s in summaries]}
    if args.markers or args.animate or args.tf:
        rc = _visualize(args)
        if rc:
            return rc
    if args.plot:
        # Deferred for start-up: matplotlib adds 0.46-0.77 s to a summary without --plot (python -X importtime,
        # oedipus_ros.reports.figures on top of oedipus_ros.analysis.summary).
        from ..reports.figures import figure_path, plot_runs

        plot_path = figure_path(args.plot)  # the file matplotlib writes (NAME -> NAME.png)
        try:
            plot_runs(runs, plot_path)
        except (OSError, ValueError) as exc:
            raise LocatedError(f"{args.plot}: cannot write the plot: {getattr(exc, 'strerror', None) or exc}",
                              key="--plot") from None
    if args.json:
        json.dump(doc, sys.stdout, indent=2, allow_nan=False)
        print()
    else:
        for i, d in enumerate(doc["runs"]):
            if i:
                print()
            _print_run(d, sys.stdout)
        if args.plot:
            print(f"\nplot: {plot_path}")
    sys.stdout.flush()  # a closed pipe (| head) ends quietly: cli/_entry.py
    return EXIT_OK


def _visualize(args: argparse.Namespace) -> int:
    """--markers, --tf and --animate (oedipus_ros.viz); messages on stderr, 2 on bad input."""
    # start-up: as in main(): only --markers / --tf / --animate need viz
    from ..errors import BagError
    from ..graph_names import EXIT_INPUT
    from ..viz import GeometryOptions
    from ..errors import ParameterError

    try:
        if args.markers:
            # start-up: only --markers writes a marker bag
            from ..viz.export import write_marker_bag

            out, n, warns = write_marker_bag(args.bags[0], args.markers, rate_hz=args.viz_rate,
                                             magnification=args.magnification)
            for w in warns:
                print(f"{PROG}: warning: {w}", file=sys.stderr)
            print(f"markers: {out} ({n} marker arrays)", file=sys.stderr)
        if args.tf:
            from ..viz.tf import write_tf_bag  # deferred like write_marker_bag: only with --tf

            out, n, warns = write_tf_bag(args.bags[0], args.tf)
            for w in warns:
                print(f"{PROG}: warning: {w}", file=sys.stderr)
            print(f"tf: {out} ({n} /tf messages, /tf_static)", file=sys.stderr)
        if args.animate:
            from ..reports.animation import animate  # deferred for start-up, as reports.figures above
            from ..viz.from_bag import geometries, load_states

            opts = None if args.magnification is None else GeometryOptions(magnification=args.magnification)
            states = load_states(args.bags[0], options=opts)
            out = animate(list(geometries(states, args.viz_rate or 0.25)), args.animate)
            print(f"animation: {out}", file=sys.stderr)
    except (ParameterError, BagError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as exc:
        print(f"{PROG}: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
