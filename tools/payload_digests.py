"""SHA-256 of every recorded topic's message payloads, for a refactor's byte-identity check.

    python tools/payload_digests.py [--end T] [--out FILE] [SCENARIO ...]

Runs each scenario through the in-process mission (``run_mission``, recorder on, its fixed
magnetometer seed, the flight ending at ``--end``), reads the bag back with ``mcap``'s reader and
hashes, per topic, the concatenation of the CDR payloads in log-time order. Two trees that give the
same digest for a topic published the same bytes on it. The JSON written is the tree's record, not a
reference of physics: comparing two of them is a regression test.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path

DEFAULT = ("aft_tether", "forward_tether", "coupled_flight")


def digests(name: str, end: float) -> dict[str, dict[str, object]]:
    from mcap.reader import make_reader

    try:
        from oedipus_ros.graph.mission import run_mission
    except ImportError:  # a tree from before the graph runners moved out of ros/ (to compare with it)
        from oedipus_ros.ros.mission import run_mission  # type: ignore[no-redef]
    from oedipus_ros.scenario import load_scenario

    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / f"{name}.mcap"
        scenario = load_scenario(name, overrides={"flight.end": str(end), "record.path": str(bag),
                                                  "viz.enabled": "false"})
        result = run_mission(scenario, record=True, domain_id=-1)
        if not result.ok:
            raise SystemExit(f"{name}: the run failed: {result.failure}")
        per: dict[str, tuple[hashlib._Hash, int]] = {}
        with open(bag, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
                h, n = per.get(channel.topic, (hashlib.sha256(), 0))
                h.update(message.data)
                per[channel.topic] = (h, n + 1)
    return {topic: {"sha256": h.hexdigest(), "messages": n} for topic, (h, n) in sorted(per.items())}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenarios", nargs="*", default=list(DEFAULT))
    p.add_argument("--end", type=float, default=260.0, help="flight end, s after launch")
    p.add_argument("--out", type=Path, default=None, help="write the JSON here (default: stdout)")
    args = p.parse_args(argv)
    out = {"end": args.end, "scenarios": {name: digests(name, args.end) for name in args.scenarios}}
    text = json.dumps(out, indent=1, sort_keys=True) + "\n"
    if args.out:
        args.out.write_text(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
