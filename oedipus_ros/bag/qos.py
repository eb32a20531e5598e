"""rosbag2 QoS profiles (metadata version 9) from a small dataclass, no rclpy.

rosbag2 (Jazzy) stores the publishers' offered QoS as a YAML list, policies as
lower-case names (``rmw_qos_*_policy_to_str``), durations as ``{sec, nsec}``
(infinite = ``RMW_DURATION_INFINITE`` = 9223372036 s 854775807 ns). The MCAP
channel metadata ``offered_qos_profiles`` holds that list as YAML text (emitted
with PyYAML); ``metadata.yaml`` embeds the same list.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable

import yaml

INFINITE_NS = 2**63 - 1  # RMW_DURATION_INFINITE
_CHOICES = {
    "reliability": ("reliable", "best_effort", "system_default", "best_available", "unknown"),
    "durability": ("volatile", "transient_local", "system_default", "best_available", "unknown"),
    "history": ("keep_last", "keep_all", "system_default", "unknown"),
    "liveliness": ("automatic", "manual_by_topic", "system_default", "best_available", "unknown"),
}


@dataclass(frozen=True, kw_only=True)
class QosProfileInfo:
    """What the recorder knows of a publisher's QoS (rosbag2 policy names, lower case).

    Durations in ns; ``None`` = infinite (what rosbag2 records for a publisher that set none).
    """

    reliability: str = "reliable"
    durability: str = "volatile"
    history: str = "keep_last"
    depth: int = 10
    deadline_ns: int | None = None
    lifespan_ns: int | None = None
    liveliness: str = "automatic"
    liveliness_lease_duration_ns: int | None = None
    avoid_ros_namespace_conventions: bool = False

    def __post_init__(self) -> None:
        for key, allowed in _CHOICES.items():
            value = getattr(self, key)
            if value not in allowed:
                raise ValueError(f"QosProfileInfo.{key}: expected one of {', '.join(allowed)}, got {value!r}")
        if isinstance(self.depth, bool) or not isinstance(self.depth, int) or self.depth < 0:
            raise ValueError(f"QosProfileInfo.depth: expected an integer >= 0, got {self.depth!r}")
        for key in ("deadline_ns", "lifespan_ns", "liveliness_lease_duration_ns"):
            v = getattr(self, key)
            if v is not None and (isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= INFINITE_NS):
                raise ValueError(f"QosProfileInfo.{key}: expected None or an integer in [0, 2^63-1] ns, got {v!r}")

    @classmethod
    def from_profile(cls, profile: Any) -> "QosProfileInfo":
        """From an ``rclpy.qos.QoSProfile`` (duck-typed: policy enums with ``.name``, Durations with
        ``.nanoseconds``); a zero duration (unspecified) is recorded as infinite, as rosbag2 sees it."""

        def dur(d: Any) -> int | None:
            ns = getattr(d, "nanoseconds", None)
            return None if not ns or ns >= INFINITE_NS else int(ns)

        def name(p: Any) -> str:
            n = str(getattr(p, "name", p)).lower()
            return "unknown" if n.startswith("unknown") else n

        return cls(reliability=name(profile.reliability), durability=name(profile.durability),
                   history=name(profile.history), depth=int(profile.depth),
                   deadline_ns=dur(getattr(profile, "deadline", None)),
                   lifespan_ns=dur(getattr(profile, "lifespan", None)),
                   liveliness=name(getattr(profile, "liveliness", "automatic")),
                   liveliness_lease_duration_ns=dur(getattr(profile, "liveliness_lease_duration", None)),
                   avoid_ros_namespace_conventions=bool(getattr(profile, "avoid_ros_namespace_conventions", False)))


def _time(ns: int | None) -> dict[str, int]:
    sec, nsec = divmod(INFINITE_NS if ns is None else ns, 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def profile_dict(p: QosProfileInfo) -> dict[str, Any]:
    """One profile as rosbag2 v9 encodes it (keys in rosbag2's order)."""
    return {
        "history": p.history,
        "depth": p.depth,
        "reliability": p.reliability,
        "durability": p.durability,
        "deadline": _time(p.deadline_ns),
        "lifespan": _time(p.lifespan_ns),
        "liveliness": p.liveliness,
        "liveliness_lease_duration": _time(p.liveliness_lease_duration_ns),
        "avoid_ros_namespace_conventions": p.avoid_ros_namespace_conventions,
    }


def as_list(qos: QosProfileInfo | Iterable[QosProfileInfo]) -> list[QosProfileInfo]:
    items = [qos] if isinstance(qos, QosProfileInfo) else list(qos)
    for q in items:
        if not isinstance(q, QosProfileInfo):
            raise TypeError(f"qos: expected QosProfileInfo or a list of them, got {type(q).__name__}")
    return items


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper without anchors/aliases (rosbag2's files have none)."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(value: Any) -> str:
    """Block-style YAML of ``value`` (keys in insertion order), as PyYAML emits it, with a final newline."""
    return yaml.dump(value, Dumper=_Dumper, sort_keys=False, default_flow_style=False, allow_unicode=True,
                     width=2**16)


def qos_yaml(qos: QosProfileInfo | Iterable[QosProfileInfo]) -> str:
    """The ``offered_qos_profiles`` channel metadata text: the list of profiles as a YAML block
    sequence (``[]`` when empty), without a final newline as yaml-cpp's ``Dump`` writes it."""
    return dump_yaml([profile_dict(p) for p in as_list(qos)]).rstrip("\n")


#: rosbag2 before Iron wrote the policies as rmw enum integers: value -> name
_ENUM_NAMES = {
    "reliability": {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown", 4: "best_available"},
    "durability": {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown", 4: "best_available"},
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
    "liveliness": {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown", 5: "best_available"},
}


def _duration_ns(value: Any, key: str) -> int | None:
    if value is None:
        return None
    if not isinstance(value, dict) or not {"sec", "nsec"} <= set(value):
        raise ValueError(f"{key}: expected {{sec, nsec}}, got {value!r}")
    ns = int(value["sec"]) * 1_000_000_000 + int(value["nsec"])
    return None if ns >= INFINITE_NS else ns


def parse_qos_yaml(text: str) -> list[QosProfileInfo]:
    """The profiles of an ``offered_qos_profiles`` text (what :func:`qos_yaml` writes, and rosbag2's
    own: policy names, or the rmw enum integers of older rosbag2). Raises ValueError naming the field."""
    if not text or not text.strip():
        return []
    data = yaml.safe_load(text)  # a list of flat mappings: a few hundred bytes per publisher
    if not isinstance(data, list):
        raise ValueError(f"offered_qos_profiles: expected a list of profiles, got {type(data).__name__}")
    out = []
    for i, item in enumerate(data):
        if not isinstance(item, dict):
            raise ValueError(f"offered_qos_profiles[{i}]: expected a mapping, got {item!r}")
        fields: dict[str, Any] = {}
        for key, names in _ENUM_NAMES.items():
            if key in item:
                v = item[key]
                fields[key] = names.get(v, "unknown") if isinstance(v, int) else str(v).lower()
        if "depth" in item:
            fields["depth"] = int(item["depth"])
        for key in ("deadline", "lifespan", "liveliness_lease_duration"):
            if key in item:
                fields[f"{key}_ns"] = _duration_ns(item[key], f"offered_qos_profiles[{i}].{key}")
        if "avoid_ros_namespace_conventions" in item:
            fields["avoid_ros_namespace_conventions"] = bool(item["avoid_ros_namespace_conventions"])
        out.append(QosProfileInfo(**fields))
    return out
