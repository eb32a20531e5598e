"""Test/benchmark helper for the coupled graph: records every coupled topic raw, compares with the core.

A :class:`CoupledProbe` subscribes (raw) to every data topic of a coupled run (both payload
namespaces, the force profiles, the line state); :func:`compare_with_core` reads the tension,
the aft coning half-angle and the forward deviation from those records and compares them with
the monolithic core run (:func:`oedipus_ros.coupled.system.simulate_coupled`) at the same stamps.
"""

from __future__ import annotations

import struct
from collections import defaultdict

import numpy as np
from rclpy.node import Node
from rclpy.serialization import deserialize_message

from oedipus_ros.ros import qos, topics

NS = 1_000_000_000


def stamp_ns(raw: bytes) -> int:
    sec, nsec = struct.unpack_from("<iI", raw, 4)
    return sec * NS + nsec


class CoupledProbe(Node):
    """Records raw payloads of every coupled data topic (not a lock-step participant)."""

    def __init__(self, *, participant: bool = False, **kwargs) -> None:  # noqa: ANN003
        super().__init__("coupled_probe", **kwargs)
        from oedipus_ros.ros.lockstep import SyncPublisher

        self.raw: dict[str, list[bytes]] = defaultdict(list)
        self.types: dict[str, type] = {}
        self.dense = set(topics.coupled_dense_topics())
        self.last: dict[str, int] = {}
        #: as a lock-step participant ('flight/coupled_probe') the run cannot end before it has everything
        self.sync = SyncPublisher(self, topics.FLIGHT_NS, role="probe") if participant else None
        claims = None
        if participant:  # ready (announced, sync 0) once every dense topic has its publisher matched
            from oedipus_ros.ros.claims import InputClaims

            claims = InputClaims(self, on_complete=lambda: self.sync.ready(claims.as_dict()),
                                 on_fault=lambda reason: self.get_logger().error(reason))
        for topic, (_name, cls, profile) in topics.coupled_graph_topics().items():
            if "/sync/" in topic:
                continue
            self.types[topic] = cls
            watched = claims is not None and topic in self.dense
            kwargs = {"event_callbacks": claims.event_callbacks(topic)} if watched else {}
            sub = self.create_subscription(cls, topic, lambda m, t=topic: self._on(t, m), profile, raw=True, **kwargs)
            if watched:
                claims.watch(topic, sub)
        if claims is not None:
            claims.arm()

    def _on(self, topic: str, raw: bytes) -> None:
        self.raw[topic].append(raw)
        if self.sync is not None and topic in self.dense:
            self.last[topic] = stamp_ns(raw)
            if len(self.last) == len(self.dense):
                self.sync.done(min(self.last.values()))

    def messages(self, topic: str) -> list:
        return [deserialize_message(b, self.types[topic]) for b in self.raw[topic]]


def coupled_probe_factory(store: list):
    def make(ctx, params, ns):  # noqa: ANN001
        p = CoupledProbe(context=ctx)
        store.append(p)
        return [p]

    return make


def series(probe: CoupledProbe, topic: str, field: str = "vector") -> tuple[np.ndarray, np.ndarray]:
    """(stamps ns, values) of a Vector3Stamped topic: values (N, 3)."""
    msgs = probe.messages(topic)
    t = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in msgs], dtype=np.int64)
    v = np.array([[getattr(m, field).x, getattr(m, field).y, getattr(m, field).z] for m in msgs])
    return t, v


def core_reference(scenario, sample_dt: float):  # noqa: ANN001, ANN201
    """The monolithic core run of ``scenario`` sampled every ``sample_dt`` s (the graph's telemetry)."""
    from oedipus_ros.coupled.system import simulate_coupled
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation

    cs = build_coupled_simulation(scenario)
    s = cs.factory(cs.config)
    return cs, simulate_coupled(s.model, s.y0, s.mode0, t_end=cs.t_end, sample_dt=sample_dt, options=cs.options,
                                field=cs.field)


def compare_with_core(probe: CoupledProbe, scenario, ref=None) -> dict[str, float]:  # noqa: ANN001
    """Graph vs core: tension RMS difference (N), aft coning and forward deviation at the end (deg, both
    runs and the difference), max attitude difference of each payload over the run (rad, angle of
    q_graph^-1 q_core)."""
    from oedipus_ros.coning.measures import coning_half_angle, deviation

    if ref is None:
        _, ref = core_reference(scenario, 1.0 / scenario.graph.telemetry_rate_hz)
    off = scenario.flight.separation_start
    ref_ns = np.round((ref.t + off) * NS).astype(np.int64)
    t_line, line = series(probe, topics.tether_topics()["line"])
    idx = np.searchsorted(ref_ns, t_line)
    assert np.all(ref_ns[idx] == t_line), "graph and core sample stamps differ"
    dT = line[:, 0] - ref.tension[idx]
    out = {"tension_rms_diff_N": float(np.sqrt(np.mean(dT**2))), "tension_max_diff_N": float(np.abs(dT).max()),
           "tension_rms_N": float(np.sqrt(np.mean(ref.tension[idx] ** 2)))}
    for ns, tr in (("aft", ref.aft), ("forward", ref.forward)):
        msgs = probe.messages(topics.ns_topics(ns)["attitude"])
        ta = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in msgs], dtype=np.int64)
        qa = np.array([[m.quaternion.x, m.quaternion.y, m.quaternion.z, m.quaternion.w] for m in msgs])
        j = np.searchsorted(ref_ns, ta)
        qr = tr.quat[j] / np.linalg.norm(tr.quat[j], axis=1)[:, None]
        dot = np.abs(np.sum(qa * qr, axis=1))
        out[f"{ns}_attitude_max_diff_rad"] = float(np.max(2 * np.arccos(np.clip(dot, -1, 1))))
        _, true = series(probe, topics.ns_topics(ns)["coning_true"])
        end = -1
        if ns == "aft":
            g, c = true[end, 1], float(coning_half_angle(tr.h_body[j[end]][None, :])[0])
            key = "aft_coning_end_deg"
        else:
            g, c = true[end, 0], float(deviation(tr.quat[j[end]][None, :], ref.field)[0])
            key = "forward_deviation_end_deg"
        out[key + "_graph"] = float(np.degrees(g))
        out[key + "_core"] = float(np.degrees(c))
        out[key + "_diff"] = float(np.degrees(g - c))
    return out


def energy_series(probe: CoupledProbe) -> tuple[np.ndarray, list[str], np.ndarray, np.ndarray]:
    """(stamps ns, term names, values (n, terms) J, rates (n, terms) W) of /tether/energy_budget."""
    msgs = probe.messages(topics.energy_topic())
    t = np.array([m.header.stamp.sec * NS + m.header.stamp.nanosec for m in msgs], dtype=np.int64)
    return t, list(msgs[0].name), np.array([list(m.position) for m in msgs]), np.array([list(m.velocity) for m in msgs])


def core_energy(scenario, stamps_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # noqa: ANN001
    """The monolithic core's energy bookkeeping at ``stamps_ns`` (every stamp a multiple of graph.step from
    separation): (values (n, terms) J of :data:`energy_massless.TERMS`, the core's own total energy
    ``CoupledTrajectory.energy`` (n,)). The attachment work: the same Gauss-Legendre quadrature, over the
    core run's own dense output."""
    from oedipus_ros.coupled import energy_massless as em
    from oedipus_ros.coupled.exchange import LinePredictor
    from oedipus_ros.coupled.system import simulate_coupled
    from oedipus_ros.scenario.coupled_build import build_coupled_simulation

    cs = build_coupled_simulation(scenario)
    s = cs.factory(cs.config)
    m = s.model
    t = (np.asarray(stamps_ns) - round(scenario.flight.separation_start * NS)) / NS
    tr = simulate_coupled(m, s.y0, s.mode0, t_end=float(t[-1]), sample_dt=scenario.graph.step, options=cs.options,
                          field=cs.field, dense=True)
    assert np.allclose(tr.t, t, atol=1e-9), "core samples are not at the stamps"
    quad = LinePredictor(m, s.y0, s.mode0, options=cs.options, energy=True)
    work = np.zeros((t.size, 3))
    for i in range(1, t.size):
        segs = [(max(a, t[i - 1]), min(b, t[i]), sol, md) for a, b, sol, md in tr.segments if b > t[i - 1] and a < t[i]]
        work[i] = work[i - 1] + quad._work(segs)
    values = np.hstack([em.stored_energies(m, tr.t, tr.y, tr.modes), tr.y[:, 14:19], work])
    return values, tr.energy
