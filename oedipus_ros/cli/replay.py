"""``oedipus-replay BAG [--rate R] [--start T] [--end T] [--topics ...]``: republish a bag like ``ros2 bag play``.

Exit status (cli/_entry.py): 0 done (a partial read of a damaged bag prints its
warnings), 2 bad input (the message names the option, file or topic), 130
interrupted.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
import re
import sys

from ..errors import LocatedError
from ..graph_names import EXIT_OK
from ._entry import command

PROG = "oedipus-replay"
#: Replay speed (sim seconds per wall second) accepted.
RATE_RANGE = (0.0, 1e6)
#: Flight times (s) accepted for --start / --end: the bag's log times are non-negative int64 ns.
TIME_RANGE = (0.0, 9.0e9)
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
    p.add_argument("--topics", nargs="+", default=None, help="topics to replay (default all)")
    args = p.parse_args(argv)
    _check_options(args)
    _check_bag(args.bag)
    # start-up: see _check_bag
    from ..nodes.replay_node import replay

    try:
        node = replay(args.bag, rate=args.rate, start=args.start, end=args.end, topics_filter=args.topics)
    except ValueError as exc:  # the replay node's own checks (unknown topic)
        raise LocatedError(str(exc)) from None
    for w in node.warnings:
        print(f"{PROG}: warning: {w}", file=sys.stderr)
    print(f"replayed {node.published} messages from {args.bag}")
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
