"""tf for a recorded bag (ROS-free): a copy of the bag with /tf and /tf_static (tf2_msgs/msg/TFMessage).

Frames (REP 105 roles): ``inertial`` is the world-fixed, non-rotating frame of the flight (the
role of REP 105's ``map``/``odom``: nothing moves it; its axes are the scenario's inertial axes,
not ENU); ``<ns>/body`` is the payload's body frame (its ``base_link``), at the mass centre;
``<ns>/magnetometer`` is the sensor's frame, and ``<ns>/<boom>_root`` each boom's root (``aft/boom_plus_x_root``).

* /tf: at every attitude sample, ``inertial -> <ns>/body``: rotation = the recorded attitude
  (body -> inertial, :mod:`msgs_json` attitude), translation 0 (the graph has no trajectory of a
  single payload's mass centre), stamped and logged at the attitude's stamp.
* /tf_static (latched, one message at the first log time): ``<ns>/body -> <ns>/magnetometer``
  with the rotation ``magnetometer.mount`` (v_B = R(mount) v_S) and translation 0 (the model
  has no sensor position), and ``<ns>/body -> <ns>/<boom>_root`` with translation = the boom's
  root in the body frame (m) and rotation identity.

No package registry has a tf2_msgs wheel, and the project's setup does not build the message
package (it builds with the registry's rosidl and ament_cmake wheels, CMake and a C compiler): the
bag carries the type through its definition (``oedipus_ros/bag/interfaces``), and RViz, Foxglove and
tf2 read it from there. Live, ``tf_node`` publishes the same transforms where tf2_msgs exists (a
ROS 2 installation) and refuses with one line where it does not. The bytes are
those rclpy serializes for the same message, up to the padding bytes (zero here).
``inertial -> <ns>/magnetometer`` composes to attitude * mount (tested to 1e-12, decoded with the
bag's own schema).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

from ..bag import BagReader, BagWriter, QosProfileInfo
from ..bag.definitions import default_share_dirs
from ..bag.qos import parse_qos_yaml
from ..cdr import encode_tf_message, unpack_stamped
from ..errors import ParameterError
from ..graph_names import frames, ns_topics
from ..scenario import ScenarioError, build_magnetometer, build_payload, describe_keys, from_ros_parameters

if TYPE_CHECKING:
    from ..scenario import Scenario

TF, TF_STATIC = "/tf", "/tf_static"
TF_TYPE = "tf2_msgs/msg/TFMessage"
INTERFACES = Path(__file__).resolve().parents[1] / "bag" / "interfaces"


def frame_name(label: str) -> str:
    """A boom label as a tf frame name: letters, digits and ``_`` (``boom+x`` -> ``boom_plus_x``)."""
    text = label.replace("+", "_plus_").replace("-", "_minus_")
    return re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9_]", "_", text)).strip("_")


def static_transforms(params: dict, ns: str) -> list[tuple[str, str, tuple[float, ...], tuple[float, ...]]]:
    """:func:`scenario_static_transforms` from the run's scenario parameters (the bag's manifest)."""
    known = {k.key for k in describe_keys()}
    flat = {k: (tuple(v) if isinstance(v, list) else v) for k, v in params.items() if k in known}
    try:
        return scenario_static_transforms(from_ros_parameters(flat, source="bag manifest"), ns)
    except ScenarioError as exc:
        raise ParameterError(f"manifest scenario: {exc}") from None


def scenario_static_transforms(scenario: "Scenario", ns: str
                               ) -> list[tuple[str, str, tuple[float, ...], tuple[float, ...]]]:
    """``(parent, child, translation m, rotation [x, y, z, w])`` of the fixed frames of payload ``ns``
    (its frame prefix, ``aft``) in ``scenario``: the magnetometer's mount and each boom's root."""
    payload = build_payload(scenario)
    mount = tuple(float(x) for x in build_magnetometer(scenario).mount)
    body = frames(ns)["body"]
    prefix = body[: -len("body")]
    out = [(body, f"{prefix}magnetometer", (0.0, 0.0, 0.0), mount)]
    for boom in payload.booms:
        out.append((body, f"{prefix}{frame_name(boom.name)}_root", tuple(float(x) for x in boom.root),
                    (0.0, 0.0, 0.0, 1.0)))
    return out


def write_tf_bag(src: str | Path, dst: str | Path) -> tuple[Path, int, list[str]]:
    """Copy ``src`` to the new file ``dst`` with /tf and /tf_static added; returns (dst, /tf messages, warnings)."""
    src, dst = Path(src), Path(dst)
    if dst.exists():
        raise ParameterError(f"{dst}: exists; choose a new output file")
    with BagReader(src) as r:
        manifest = r.manifest() or {}
        params = manifest.get("parameters") if isinstance(manifest.get("parameters"), dict) else None
        if not params:
            raise ParameterError(f"{src}: the bag has no run manifest with the scenario parameters (needed for the frames)")
        infos = r.topics()
        for t in (TF, TF_STATIC):
            if t in infos:
                raise ParameterError(f"{src}: already has {t}")
        attitude = next((t for t in infos if t.endswith("/attitude")), None)
        if attitude is None:
            raise ParameterError(f"{src}: no <ns>/attitude topic to take the body frame from")
        ns = attitude.strip("/").rsplit("/", 1)[0]
        if attitude != ns_topics(ns)["attitude"]:
            raise ParameterError(f"{src}: {attitude}: not a payload attitude topic")
        f = frames(ns)
        statics = static_transforms(params, ns)
        with BagWriter(dst, manifest=manifest, share_dirs=[*default_share_dirs(), INTERFACES]) as w:
            for name, info in infos.items():
                try:
                    offered = parse_qos_yaml(info.qos_yaml) or [QosProfileInfo()]
                except ValueError:
                    offered = [QosProfileInfo()]
                w.add_topic(name, info.type_name, qos=offered)
            w.add_topic(TF, TF_TYPE, qos=QosProfileInfo(reliability="reliable", durability="volatile", depth=100))
            w.add_topic(TF_STATIC, TF_TYPE,
                        qos=QosProfileInfo(reliability="reliable", durability="transient_local", depth=1))
            n = 0
            first = True
            for m in r.messages():
                if first:
                    w.write(TF_STATIC, encode_tf_message((m.log_time_ns, p, c, tr, q) for p, c, tr, q in statics),
                            log_time_ns=m.log_time_ns, publish_time_ns=m.log_time_ns)
                    first = False
                w.write(m.topic, m.data, log_time_ns=m.log_time_ns, publish_time_ns=m.publish_time_ns)
                if m.topic == attitude:
                    t_ns, q = unpack_stamped(m.data, 4)
                    w.write(TF, encode_tf_message([(t_ns, f["inertial"], f["body"], (0.0, 0.0, 0.0), q)]),
                            log_time_ns=m.log_time_ns, publish_time_ns=t_ns)
                    n += 1
        warnings = [str(x) for x in (*r.warnings, *w.warnings)]
    return dst, n, warnings
