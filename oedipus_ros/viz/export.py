"""Markers for a recorded bag, afterwards (ROS-free): a copy of the bag with <ns>/markers added.

``write_marker_bag(src, dst)`` copies every readable message of ``src`` (same
topics, types, QoS, log and publish times, bytes) into a new MCAP ``dst`` with
the manifest, and adds <ns>/markers (visualization_msgs/MarkerArray, frame
``inertial``) computed from the recorded state exactly as the visualization
node draws it (:mod:`.from_bag`), logged at their stamps. A bag that already has
a marker topic keeps it, and the new arrays replace nothing: the copy refuses
(the markers are already there).
"""

from __future__ import annotations

from pathlib import Path

import yaml

from ..bag import BagReader, BagWriter
from ..bag.qos import QosProfileInfo
from ..cdr import encode_marker_array
from ..errors import ParameterError
from ..graph_names import ns_topics
from .from_bag import geometries, load_states
from .geometry import GeometryOptions
from .markers import describe

_NS = 1_000_000_000


def _qos(text: str) -> list:
    def dur(d) -> int | None:  # noqa: ANN001
        if not isinstance(d, dict):
            return None
        ns = int(d.get("sec", 0)) * _NS + int(d.get("nsec", 0))
        return None if ns >= 2**63 - 1 else ns

    out = []
    try:
        items = yaml.safe_load(text) or []
        for p in items:
            out.append(QosProfileInfo(
                reliability=p.get("reliability", "reliable"), durability=p.get("durability", "volatile"),
                history=p.get("history", "keep_last"), depth=int(p.get("depth", 10)),
                deadline_ns=dur(p.get("deadline")), lifespan_ns=dur(p.get("lifespan")),
                liveliness=p.get("liveliness", "automatic"),
                liveliness_lease_duration_ns=dur(p.get("liveliness_lease_duration")),
                avoid_ros_namespace_conventions=bool(p.get("avoid_ros_namespace_conventions", False))))
    except (yaml.YAMLError, ValueError, TypeError, AttributeError):
        return [QosProfileInfo()]
    return out or [QosProfileInfo()]


def write_marker_bag(src: str | Path, dst: str | Path, *, rate_hz: float | None = None,
                     magnification: float | None = None) -> tuple[Path, int, list[str]]:
    """Copy ``src`` to the new file ``dst`` with <ns>/markers added; returns (dst, marker arrays, warnings).

    rate_hz: marker rate in flight time (default: the run's viz.rate_hz);
    magnification: default the run's viz.magnification.
    """
    src, dst = Path(src), Path(dst)
    if dst.exists():
        raise ParameterError(f"{dst}: exists; choose a new output file")
    opts = None if magnification is None else GeometryOptions(magnification=magnification)
    states = load_states(src, options=opts)
    params = {}
    with BagReader(src) as r:
        manifest = r.manifest()
        params = (manifest or {}).get("parameters") or {}
        rate = float(rate_hz if rate_hz is not None else params.get("viz.rate_hz", 1.0))
        marker_topic = ns_topics(states.namespace)["markers"]
        infos = r.topics()
        if marker_topic in infos and infos[marker_topic].message_count:
            raise ParameterError(f"{src}: already has {infos[marker_topic].message_count} messages on {marker_topic}")
        frames = list(geometries(states, rate))
        with BagWriter(dst, manifest=manifest) as w:
            for name, info in infos.items():
                if name != marker_topic:
                    w.add_topic(name, info.type_name, qos=_qos(info.qos_yaml))

            w.add_topic(marker_topic, "visualization_msgs/msg/MarkerArray",
                        qos=QosProfileInfo(reliability="reliable", durability="transient_local", history="keep_last",
                                           depth=1000))
            k = 0
            for m in r.messages():
                while k < len(frames) and int(round(frames[k].t * _NS)) <= m.log_time_ns:
                    t_ns = int(round(frames[k].t * _NS))
                    w.write(marker_topic, encode_marker_array(describe(frames[k])), log_time_ns=t_ns,
                            publish_time_ns=t_ns)
                    k += 1
                if m.topic != marker_topic:
                    w.write(m.topic, m.data, log_time_ns=m.log_time_ns, publish_time_ns=m.publish_time_ns)
            for f in frames[k:]:
                t_ns = int(round(f.t * _NS))
                w.write(marker_topic, encode_marker_array(describe(f)), log_time_ns=t_ns, publish_time_ns=t_ns)
        warnings = list(states.warnings) + list(r.warnings) + list(w.warnings)
    return dst, len(frames), [str(x) for x in warnings]
