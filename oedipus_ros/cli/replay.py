"""``oedipus-replay BAG [--rate R] [--start T] [--end T] [--topics ...]``: republish a bag like ``ros2 bag play``.

Exit status: 0 done (a partial read of a damaged bag prints its warnings), 2 bad
input (the message names the file or topic).
"""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="oedipus-replay", description=__doc__.split("\n\n")[0])
    p.add_argument("bag", help=".mcap file or bag directory")
    p.add_argument("--rate", type=float, default=1.0, help="sim seconds per wall second (default 1)")
    p.add_argument("--start", type=float, default=None, help="flight time to start from, s")
    p.add_argument("--end", type=float, default=None, help="flight time to stop at, s")
    p.add_argument("--topics", nargs="+", default=None, help="topics to replay (default all)")
    args = p.parse_args(argv)
    from ..bag import BagError
    from ..nodes.replay_node import replay

    try:
        node = replay(args.bag, rate=args.rate, start=args.start, end=args.end, topics_filter=args.topics)
    except (BagError, ValueError) as exc:
        print(f"oedipus-replay: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 0
    for w in node.warnings:
        print(f"oedipus-replay: warning: {w}", file=sys.stderr)
    print(f"replayed {node.published} messages from {args.bag}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
