"""Topic names (one payload namespace per run: /aft or /forward). Documented in msgs_json/."""

from __future__ import annotations

CLOCK = "/clock"
PHASE = "/flight/phase"


def ns_topics(ns: str) -> dict[str, str]:
    n = "/" + ns.strip("/")
    return {
        "tether_force": f"{n}/tether/force",
        "attitude": f"{n}/attitude",
        "angular_velocity": f"{n}/angular_velocity",
        "angular_momentum": f"{n}/angular_momentum",
        "boom_modes": f"{n}/boom_modes",
        "energy": f"{n}/energy",
        "magnetometer": f"{n}/magnetometer",
        "coning_measured": f"{n}/coning/measured",
        "coning_window": f"{n}/coning/window",
        "coning_true": f"{n}/coning/true",
    }


def sync_topic(ns: str, node: str) -> str:
    """Lock-step acknowledgement of ``node``: std_msgs/Header, stamp = sim time it has completed."""
    return f"/{ns.strip('/')}/sync/{node}"


def frames(ns: str) -> dict[str, str]:
    n = ns.strip("/")
    return {"inertial": "inertial", "body": f"{n}/body", "magnetometer": f"{n}/magnetometer"}
