"""The recorded coning, deviation and tension of two trees' missions, side by side (a refactor's check).

    python tools/compare_flights.py record [--end T] --out FILE.npz [SCENARIO ...]
    python tools/compare_flights.py compare A.npz B.npz

``record`` runs each scenario through the in-process mission (``run_mission``, recorder on, the
flight ending at ``--end``, default T+800) in the tree it is run from and keeps, from the bag, every
payload namespace's ``coning/true`` (deviation, coning half-angle, momentum offset; rad) and the
coupled line's tension (``/tether/line`` x, N). ``compare`` prints, per scenario and topic, the
largest difference between two such records: angles in degrees; the tension as the largest
|T_a - T_b| over the largest |T| and as the largest pointwise relative difference where
|T| > 0.01 N (the braking tension is ~1 N, the residual one ~0.1 N). Comparing two trees' records is a regression test, not physics.
"""

from __future__ import annotations

import argparse
import struct
import sys
import tempfile
from pathlib import Path

import numpy as np

DEFAULT = ("aft_tether", "forward_tether", "coupled_flight")


def _vector3_stamped(data: bytes) -> tuple[int, tuple[float, float, float]]:
    """(stamp ns, (x, y, z)) of a CDR geometry_msgs/Vector3Stamped (little endian)."""
    sec, nsec, n = struct.unpack_from("<iII", data, 4)
    o = 4 + 12 + n
    o += (-(o - 4)) % 8
    return sec * 1_000_000_000 + nsec, struct.unpack_from("<3d", data, o)


def record(name: str, end: float) -> dict[str, np.ndarray]:
    from mcap.reader import make_reader

    try:
        from oedipus_ros.graph.mission import run_mission
    except ImportError:  # a tree from before the graph runners moved out of ros/ (to compare with it)
        from oedipus_ros.ros.mission import run_mission  # type: ignore[no-redef]
    from oedipus_ros.scenario import load_scenario

    series: dict[str, list] = {}
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / f"{name}.mcap"
        scenario = load_scenario(name, overrides={"flight.end": str(end), "record.path": str(bag),
                                                  "viz.enabled": "false"})
        result = run_mission(scenario, record=True, domain_id=-1)
        if not result.ok:
            raise SystemExit(f"{name}: the run failed: {result.failure}")
        with open(bag, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
                if channel.topic.endswith("/coning/true") or channel.topic == "/tether/line":
                    series.setdefault(channel.topic, []).append(_vector3_stamped(message.data))
    out = {}
    for topic, rows in series.items():
        out[f"{topic}:t"] = np.array([r[0] for r in rows], dtype=np.int64)
        out[f"{topic}:v"] = np.array([r[1] for r in rows], dtype=float)
    return out


def compare(a: dict, b: dict) -> list[str]:
    lines = []
    for key in sorted(k for k in a if k.endswith(":v")):
        topic = key[:-2]
        ta, tb = a[f"{topic}:t"], b[f"{topic}:t"]
        if ta.shape != tb.shape or np.any(ta != tb):
            lines.append(f"{topic}: different sample times ({ta.size} vs {tb.size} samples)")
            continue
        va, vb = a[key], b[key]
        if topic.endswith("/coning/true"):
            d = np.degrees(np.abs(va - vb).max(axis=0))
            lines.append(f"{topic}: {ta.size} samples, max |diff| deviation {d[0]:.2e} deg, coning {d[1]:.2e} deg, "
                         f"momentum offset {d[2]:.2e} deg")
        else:
            T_a, T_b = va[:, 0], vb[:, 0]
            big = np.abs(T_b) > 0.01
            rel = np.abs(T_a - T_b)[big] / np.abs(T_b)[big]
            lines.append(f"{topic} tension: {ta.size} samples (max |T| {np.abs(T_b).max():.3g} N), max |diff| / max |T| "
                         f"{np.abs(T_a - T_b).max() / np.abs(T_b).max():.2e}, pointwise relative where |T| > 0.01 N "
                         f"{rel.max():.2e} ({big.sum()} samples)")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("scenarios", nargs="*", default=list(DEFAULT))
    r.add_argument("--end", type=float, default=800.0, help="flight end, s after launch")
    r.add_argument("--out", type=Path, required=True)
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = p.parse_args(argv)
    if args.cmd == "record":
        out = {}
        for name in args.scenarios:
            out.update({f"{name}|{k}": v for k, v in record(name, args.end).items()})
        np.savez(args.out, **out)
        return 0
    a, b = dict(np.load(args.a)), dict(np.load(args.b))
    for name in sorted({k.split("|")[0] for k in a}):
        sa = {k.split("|", 1)[1]: v for k, v in a.items() if k.startswith(name + "|")}
        sb = {k.split("|", 1)[1]: v for k, v in b.items() if k.startswith(name + "|")}
        for line in compare(sa, sb):
            print(f"{name} {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
