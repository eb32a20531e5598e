"""The graph as the mission command runs it, with and without the recorder, beside rclpy's floor.

    python benchmarks/bench_graph_floor.py [--scenario aft_tether] [--repeats 3] [--command]

Prints, in one run (variants interleaved, ``--repeats`` rounds, medians):

- ``graph``: :func:`run_mission` as ``oedipus-mission`` calls it (the coning collector, a
  progress callback), recorder off, viz off;
- ``graph + recorder``: the same with the MCAP recorder (``record=True``, a temporary file),
  as shipped: it takes the messages from the publishers in the process (``record_tap``);
- ``graph + recorder, subscribed``: the recorder on DDS subscriptions (``record_tap=False``, as a
  recorder in its own process receives them; the same bag, tests/nodes/test_recorder_tap.py);
- ``floor``: the same messages through rclpy with nothing else: one EventsExecutor, one node
  per graph node publishing that node's messages of each lock-step (same topics, types,
  QoS, per-step counts, pre-serialized CDR of the same sizes) from its ``/clock`` callback,
  a sync per node per step, the same subscriptions as the graph (the consumers', the
  collector's and the recorder's raw ones, with callbacks that only keep the bytes) and a
  flight node that advances ``/clock`` when every sync arrived. It is what rclpy and the
  RMW cost for this traffic with no dynamics, no estimators and no bag writing.

Each variant: in-run wall time (the mission's own figure), process CPU time over the run
(``time.process_time``, robust to other load on the machine), sim s / wall s, and the ratio
to the floor. ``--command`` adds one whole ``oedipus-mission`` process (subprocess: wall and
its CPU from ``resource.getrusage(RUSAGE_CHILDREN)``), start-up, plot and summary included.
The machine's load (``os.getloadavg``) is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "42")

from oedipus_ros.graph.mission import run_mission  # noqa: E402
from oedipus_ros.scenario import load_scenario  # noqa: E402

BASE = {"viz.enabled": "false"}


def graph(scenario: str, over: dict[str, str], *, record: bool, tap: bool = True) -> tuple[float, float]:
    """(in-run wall s, process CPU s) of run_mission as the mission command calls it."""
    from oedipus_ros.ros.collector import ConingCollector

    with tempfile.TemporaryDirectory() as tmp:
        sc = load_scenario(scenario, overrides={**BASE, **over, "record.path": f"{tmp}/bench.mcap"})
        cols: list = []

        def collect(ctx, params, ns):  # noqa: ANN001, ANN202
            cols.append(ConingCollector(ns, context=ctx))
            return cols

        reports = []
        cpu = time.process_time()
        res = run_mission(sc, executor="events", extra_nodes=collect, record=record, record_tap=tap,
                          progress=lambda T, rtf: reports.append(T))
        cpu = time.process_time() - cpu
        if not res.ok:
            raise SystemExit(f"graph run failed: {res.failure}")
        return res.wall_time_s, cpu


def floor(scenario: str, over: dict[str, str], *, record: bool) -> tuple[float, float]:
    """(wall s, process CPU s) of the graph's traffic through rclpy alone (see the module doc)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental.events_executor import EventsExecutor
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions
    from rclpy.task import Future
    from std_msgs.msg import Header

    from oedipus_ros import cdr
    from oedipus_ros.ros import qos, topics
    from oedipus_ros.ros.domain import acquire_domain

    sc = load_scenario(scenario, overrides={**BASE, **over})
    g, f = sc.graph, sc.flight
    ns = sc.payload.preset
    t = topics.ns_topics(ns)
    fr = topics.frames(ns)
    reg = topics.graph_topics(ns)
    start_ns, end_ns, step_ns = (round(x * 1e9) for x in (f.separation_start, f.end, g.step))
    n_tel = round(g.step * g.telemetry_rate_hz)
    n_mag = round(g.step * g.magnetometer_rate_hz)
    win_ns = round((sc.coning.window_step_s or sc.coning.window_s) * 1e9)
    from oedipus_ros.scenario import build

    sim = build(sc)
    names = [lab.joint_name for lab in sim.model.coefficients.labels]
    m = len(names)
    att = cdr.StampedLayout(fr["inertial"], 4).pack(0, (0.0, 0.0, 0.0, 1.0))
    vb = cdr.StampedLayout(fr["body"], 3).pack(0, (0.0,) * 3)
    vi = cdr.StampedLayout(fr["inertial"], 3).pack(0, (0.0,) * 3)
    js = cdr.JointStateLayout(fr["body"], names, m, m).pack(0, (0.0,) * m, (0.0,) * m)
    mag = cdr.StampedLayout(fr["magnetometer"], 12).pack(0, (0.0,) * 12)
    clock_struct = struct.Struct("<4siI")
    # what each stand-in publishes per step: (topic, bytes, count), and what it subscribes to
    out = {
        "tether_node": [(t["tether_force"], vi, 1)],
        "payload_node": [(t["attitude"], att, n_tel), (t["angular_velocity"], vb, n_tel),
                         (t["angular_momentum"], vi, n_tel), (t["boom_modes"], js, n_tel), (t["energy"], vb, n_tel)],
        "magnetometer_node": [(t["magnetometer"], mag, n_mag)],
        "coning_node": [(t["coning_measured"], vb, n_mag), (t["coning_true"], vi, n_tel)],
    }
    subs = {"payload_node": [t["tether_force"]], "magnetometer_node": [t["attitude"]],
            "coning_node": [t["magnetometer"], t["attitude"], t["angular_momentum"]]}
    participants = list(out) + (["recorder_node"] if record else [])
    dense = [t[k] for k in topics.DENSE_KEYS]
    per_step_dense = sum(c for node in out.values() for topic, _, c in node if topic in dense)
    with acquire_domain(None) as lease:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=lease.domain_id, signal_handler_options=SignalHandlerOptions.NO)
        nodes = []
        sim_time = [Parameter("use_sim_time", Parameter.Type.BOOL, True)]
        try:
            flight = rclpy.create_node("flight_sequence_node", namespace=ns, context=ctx)
            nodes.append(flight)
            clock_pub = flight.create_publisher(reg[topics.CLOCK][1], topics.CLOCK, qos.CLOCK)
            done = Future()
            progress: dict[str, int] = {}
            state = {"now": start_ns, "t0": 0.0}

            def on_sync(name: str, data: bytes) -> None:
                progress[name] = cdr.stamp_ns(data)
                if len(progress) == len(participants) and min(progress.values()) >= state["now"]:
                    if state["now"] >= end_ns:
                        if not done.done():
                            done.set_result(True)
                        return
                    state["now"] = min(state["now"] + step_ns, end_ns)
                    clock_pub.publish(clock_struct.pack(b"\x00\x01\x00\x00", state["now"] // 10**9, state["now"] % 10**9))

            for name in participants:
                flight.create_subscription(Header, topics.sync_topic(ns, name),
                                           lambda d, n=name: on_sync(n, d), qos.LATCHED, raw=True)
            kept: list[bytes] = []
            for name, pubs in out.items():
                node = rclpy.create_node(name, namespace=ns, context=ctx, parameter_overrides=sim_time)
                nodes.append(node)
                sync = cdr.HeaderLayout(name)
                sync_pub = node.create_publisher(Header, topics.sync_topic(ns, name),
                                                 qos.LATCHED)
                made = [(node.create_publisher(reg[topic][1], topic, reg[topic][2]), data, c) for topic, data, c in pubs]

                def on_clock(data: bytes, made=made, sync=sync, sync_pub=sync_pub, name=name) -> None:  # noqa: ANN001
                    now = cdr.stamp_ns(data)
                    for pub, payload, c in made:
                        if pub.topic_name == t["tether_force"]:
                            c = 1 if now < end_ns else 0
                        elif now == start_ns:
                            c = 1  # the initial sample
                        for _ in range(c):
                            pub.publish(payload)
                    if name == "coning_node" and now > start_ns and (now - start_ns) % win_ns == 0:
                        win_pub.publish(vb)
                    sync_pub.publish(sync.pack(now))

                node.create_subscription(reg[topics.CLOCK][1], topics.CLOCK, on_clock, qos.CLOCK, raw=True)
                for topic in subs.get(name, []):
                    node.create_subscription(reg[topic][1], topic, kept.append, reg[topic][2], raw=True)
                if name == "coning_node":
                    win_pub = node.create_publisher(reg[t["coning_window"]][1], t["coning_window"], qos.DATA)
            col = rclpy.create_node("coning_collector", namespace=ns, context=ctx)
            nodes.append(col)
            for topic in (t["coning_true"], t["coning_measured"]):
                col.create_subscription(reg[topic][1], topic, kept.append, qos.DATA, raw=True)
            if record:
                rec = rclpy.create_node("recorder_node", namespace=ns, context=ctx, parameter_overrides=sim_time)
                nodes.append(rec)
                rec_sync = cdr.HeaderLayout("recorder_node")
                rec_pub = rec.create_publisher(Header,
                                               topics.sync_topic(ns, "recorder_node"), qos.LATCHED)
                seen = {"dense": 0}
                rec_pub.publish(rec_sync.pack(0))

                def on_rec(topic: str, data: bytes) -> None:
                    kept.append(data)
                    if topic in dense:
                        seen["dense"] += 1
                        steps = (seen["dense"] - len(dense)) // per_step_dense  # after the initial samples
                        if steps >= 0 and (seen["dense"] - len(dense)) % per_step_dense == 0:
                            rec_pub.publish(rec_sync.pack(start_ns + steps * step_ns))

                for topic, (_, cls, profile) in reg.items():
                    if topic != t["markers"]:
                        rec.create_subscription(cls, topic, lambda d, tp=topic: on_rec(tp, d), profile, raw=True)
            ex = EventsExecutor(context=ctx)
            for n in nodes:
                ex.add_node(n)
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and clock_pub.get_subscription_count() < len(out) + 1 + 4 + record:
                ex.spin_once(timeout_sec=0.05)  # discovery (the time sources subscribe /clock too)
            cpu = time.process_time()
            wall = time.perf_counter()
            clock_pub.publish(clock_struct.pack(b"\x00\x01\x00\x00", start_ns // 10**9, start_ns % 10**9))
            while not done.done():
                ex.spin_until_future_complete(done, timeout_sec=0.5)
            wall = time.perf_counter() - wall
            cpu = time.process_time() - cpu
            ex.shutdown()
            return wall, cpu
        finally:
            for n in nodes:
                n.destroy_node()
            rclpy.shutdown(context=ctx)


def command(scenario: str, over: dict[str, str]) -> tuple[float, float]:
    """(wall s, CPU s) of one whole ``oedipus-mission`` process (recorder as shipped, viz off)."""
    exe = Path(sys.executable).with_name("oedipus-mission")
    with tempfile.TemporaryDirectory() as tmp:
        sets = [a for k, v in {**BASE, **over, "record.path": f"{tmp}/cmd.mcap"}.items() for a in ("--set", f"{k}={v}")]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        wall = time.perf_counter()
        subprocess.run([str(exe), scenario, *sets], check=True, cwd=tmp, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL)
        wall = time.perf_counter() - wall
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="aft_tether")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--command", action="store_true", help="also time one whole oedipus-mission process")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override (repeatable)")
    args = ap.parse_args()
    over = dict(s.split("=", 1) for s in args.set)
    sc = load_scenario(args.scenario, overrides={**BASE, **over})
    span = sc.flight.end - sc.flight.separation_start
    load0 = os.getloadavg()
    graph(args.scenario, {**over, "flight.end": str(sc.flight.separation_start + 5)}, record=False)  # JIT warm
    variants = {
        "graph (mission path, recorder off)": lambda: graph(args.scenario, over, record=False),
        "graph + recorder (as oedipus-mission)": lambda: graph(args.scenario, over, record=True),
        "graph + recorder, subscribed": lambda: graph(args.scenario, over, record=True, tap=False),
        "floor: rclpy alone, same traffic": lambda: floor(args.scenario, over, record=False),
        "floor + recorder subscriptions": lambda: floor(args.scenario, over, record=True),
    }
    results: dict[str, list[tuple[float, float]]] = {k: [] for k in variants}
    for _ in range(args.repeats):  # interleaved rounds
        for name, fn in variants.items():
            results[name].append(fn())
    med = {k: (statistics.median(w for w, _ in v), statistics.median(c for _, c in v)) for k, v in results.items()}
    load1 = os.getloadavg()
    print(f"{args.scenario}: {span:.0f} s of flight, telemetry {sc.graph.telemetry_rate_hz:g} Hz, magnetometer "
          f"{sc.graph.magnetometer_rate_hz:g} Hz, lock-step {sc.graph.step:g} s; medians of {args.repeats} "
          f"interleaved runs; load average {load0[0]:.1f} before, {load1[0]:.1f} after")
    print(f"{'variant':40s} {'wall s':>7s} {'sim/wall':>9s} {'CPU s':>7s} {'sim/CPU':>8s} {'wall/floor':>11s} {'CPU/floor':>10s}")
    floors = {False: med["floor: rclpy alone, same traffic"], True: med["floor + recorder subscriptions"]}
    for name, (w, c) in med.items():  # the tapped recorder has no subscriptions: the plain floor
        fl = floors["subscri" in name]
        print(f"{name:40s} {w:7.2f} {span / w:8.0f}x {c:7.2f} {span / c:7.0f}x {w / fl[0]:10.2f}x {c / fl[1]:9.2f}x")
    g, gr = med["graph (mission path, recorder off)"], med["graph + recorder (as oedipus-mission)"]
    gs = med["graph + recorder, subscribed"]
    print(f"recording overhead: {100 * (gr[0] / g[0] - 1):.1f} % wall, {100 * (gr[1] / g[1] - 1):.1f} % CPU "
          f"(target <= 20 %); subscribed recorder: {100 * (gs[0] / g[0] - 1):.1f} % wall, "
          f"{100 * (gs[1] / g[1] - 1):.1f} % CPU")
    print("runs (wall s, CPU s): " + "; ".join(f"{k.split(' (')[0].split(':')[0]}: "
                                                + ", ".join(f"{w:.2f}/{c:.2f}" for w, c in v) for k, v in results.items()))
    if args.command:
        w, c = command(args.scenario, over)
        print(f"whole oedipus-mission {args.scenario} process (start-up, plot, summary): {w:.2f} s wall "
              f"({span / w:.0f}x), {c:.2f} s CPU")


if __name__ == "__main__":
    main()
