"""A node that gathers the coning topics of a run into arrays (for the runner's summary)."""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Vector3Stamped
from rclpy.node import Node

from . import cdr, qos, topics


class ConingCollector(Node):
    """Subscribes <ns>/coning/true and <ns>/coning/measured; ``arrays()`` returns them by stamp."""

    def __init__(self, ns: str, **kwargs) -> None:  # noqa: ANN003
        super().__init__("coning_collector", **kwargs)
        self.rows: dict[str, list[tuple[int, float, float, float]]] = {"true": [], "measured": []}
        t = topics.ns_topics(ns.strip("/"))
        for key, topic in (("true", t["coning_true"]), ("measured", t["coning_measured"])):
            self.create_subscription(Vector3Stamped, topic, lambda m, k=key: self._on(k, m), qos.DATA, raw=True)

    def _on(self, key: str, data: bytes) -> None:
        t_ns, v = cdr.unpack_stamped(data, 3)  # raw: no message objects per sample
        self.rows[key].append((t_ns, *v))

    def arrays(self, key: str) -> tuple[np.ndarray, np.ndarray]:
        """(flight time s (N,), values (N, 3) rad) sorted by stamp."""
        r = sorted(self.rows[key])
        if not r:
            return np.zeros(0), np.zeros((0, 3))
        a = np.array(r, dtype=float)
        return a[:, 0] / 1e9, a[:, 1:]
