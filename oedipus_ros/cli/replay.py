"""``oedipus-replay BAG [options]``: republish a bag like ``ros2 bag play`` (nodes/replay_node.py).

Options: ``--rate R``, ``--start T`` / ``--end T`` (flight times, s) or ``--start-offset S`` (s after
the bag's first message), ``--loop``, ``--topics ...``, ``--include-internal`` (the graph's
coordination topics too), ``--wait-for-subscribers N``, ``--clock-hz HZ``. While it plays: the
parameter ``rate`` of ``/replay_node`` is live, the ``std_srvs/SetBool`` service
``/replay_node/pause`` pauses (true) and resumes (false).

Exit status (cli/_entry.py): 0 done (a partial read of a damaged bag prints its
warnings), 2 bad input (the message names the option, file or topic; also a ROS domain that a
mission holds), 130 interrupted.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
import re
import sys

from ..errors import LocatedError, ParameterError
from ..graph_names import EXIT_OK
from ._entry import command

PROG = "oedipus-replay"
#: Replay speed (sim seconds per wall second) accepted.
RATE_RANGE = (0.0, 1e6)
#: Flight times (s) accepted for --start / --end: the bag's log times are non-negative int64 ns.
TIME_RANGE = (0.0, 9.0e9)
#: Matched subscriptions --wait-for-subscribers may ask for.
WAIT_RANGE = (0, 10000)
#: /clock rates (Hz of wall time) accepted for --clock-hz.
CLOCK_HZ_RANGE = (0.0, 1000.0)
_ROS_TYPE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/(msg|srv|action)/[A-Za-z][A-Za-z0-9_]*$")


def _check_options(args: argparse.Namespace) -> None:
    lo, hi = RATE_RANGE
    if not (math.isfinite(args.rate) and lo < args.rate <= hi):
        raise LocatedError(f"must be a finite number in ({lo:g}, {hi:g}] (sim seconds per wall second), "
                          f"got {args.rate!r}", key="--rate")
    lo, hi = TIME_RANGE
    for name in ("start", "end"):
        v = getattr(args, name)
        if v is not None and not (math.isfinite(v) and lo <= v <= hi):
            raise LocatedError(f"must be a flight time in [{lo:g}, {hi:g}] s, got {v!r}", key=f"--{name}")
    if args.start is not None and args.end is not None and not args.end > args.start:
        raise LocatedError(f"must be greater than --start ({args.start:g} s), got {args.end:g}", key="--end")
    if not (math.isfinite(args.start_offset) and lo <= args.start_offset <= hi):
        raise LocatedError(f"must be a time in [{lo:g}, {hi:g}] s after the bag's first message, got "
                          f"{args.start_offset!r}", key="--start-offset")
    if args.start is not None and args.start_offset:
        raise LocatedError("give --start (a flight time) or --start-offset (after the first message), not both",
                          key="--start-offset")
    if not 0 <= args.wait_for_subscribers <= WAIT_RANGE[1]:
        raise LocatedError(f"must be an integer in [0, {WAIT_RANGE[1]}] (matched subscriptions), got "
                          f"{args.wait_for_subscribers}", key="--wait-for-subscribers")
    lo, hi = CLOCK_HZ_RANGE
    if args.clock_hz is not None and not (math.isfinite(args.clock_hz) and lo <= args.clock_hz <= hi):
        raise LocatedError(f"must be a number in [{lo:g}, {hi:g}] Hz of wall time (0: a tick per message time "
                          f"only), got {args.clock_hz!r}", key="--clock-hz")


def _check_bag(bag: str) -> None:
    """Refuse, with one line, a bag whose topics are not ROS 2 messages (nothing to republish)."""
    # start-up: the bag reader and the replay node (rclpy) are ~1 s (load 11) that --help skips
    from ..bag import BagReader
    from ..errors import BagError

    with BagReader(bag) as r:
        info = r.topics()
    bad = {t: i.type_name for t, i in info.items()
           if not _ROS_TYPE.match(i.type_name or "") or (i.message_encoding and i.message_encoding != "cdr")}
    if bad:
        t, ty = next(iter(sorted(bad.items())))
        raise BagError(f"{bag}: not a ROS 2 bag: topic {t} has type {ty!r} "
                             f"(encoding {info[t].message_encoding or '?'}); only ROS 2 CDR messages can be replayed",
                             path=Path(bag))


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0])
    p.add_argument("bag", help=".mcap file or bag directory")
    p.add_argument("--rate", type=float, default=1.0, help="sim seconds per wall second (default 1)")
    p.add_argument("--start", type=float, default=None, help="flight time to start from, s")
    p.add_argument("--end", type=float, default=None, help="flight time to stop at, s")
    p.add_argument("--start-offset", type=float, default=0.0,
                   help="start this many s after the bag's first message (default 0)")
    p.add_argument("--loop", action="store_true", help="start over at the end, until interrupted")
    p.add_argument("--topics", nargs="+", default=None,
                   help="topics to replay (default every data topic; internal ones only when named)")
    p.add_argument("--include-internal", action="store_true",
                   help="also replay the graph's coordination topics (/flight/*, <ns>/sync/*, <ns>/alive/*)")
    p.add_argument("--wait-for-subscribers", type=int, default=0, metavar="N",
                   help="publish nothing until the replayed topics and /clock have N matched subscriptions between "
                        "them (default 0)")
    p.add_argument("--clock-hz", type=float, default=None, metavar="HZ",
                   help="/clock ticks per wall second between message ticks (default 40; 0: message ticks only)")
    args = p.parse_args(argv)
    _check_options(args)
    _check_bag(args.bag)
    # start-up: see _check_bag
    from ..nodes.replay_node import CLOCK_HZ, replay

    try:
        node = replay(args.bag, rate=args.rate, start=args.start, end=args.end, topics_filter=args.topics,
                      start_offset=args.start_offset, loop=args.loop, include_internal=args.include_internal,
                      wait_for_subscribers=args.wait_for_subscribers,
                      clock_hz=CLOCK_HZ if args.clock_hz is None else args.clock_hz)
    except ParameterError:
        raise
    except ValueError as exc:  # the replay node's own checks (unknown topic)
        raise LocatedError(str(exc)) from None
    for w in node.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    if node.left_out:
        print(f"{PROG}: left out the graph's internal topics {', '.join(node.left_out)} (--include-internal "
              f"replays them)", file=sys.stderr)
    print(f"replayed {node.published} messages from {args.bag}")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
