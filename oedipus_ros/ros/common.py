"""Setup shared by the graph's nodes: scenario parameters, namespace, sync, end of run."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rclpy.task import Future

from ..scenario import ScenarioError, build
from .errors import NodeConfigError
from .lockstep import SyncPublisher, watch_end
from .params import declare_scenario_parameters, scenario_from_node

if TYPE_CHECKING:
    from rclpy.node import Node

    from ..scenario import Scenario, Simulation


class GraphMember:
    """Mixin state for a node of the graph (call :meth:`_setup_member` in ``__init__``)."""

    scenario: "Scenario"
    sim: "Simulation"
    ns: str
    finished: Future
    sync: SyncPublisher

    def _setup_member(self: "Node") -> None:  # type: ignore[misc]
        declare_scenario_parameters(self)
        self.scenario = scenario_from_node(self)
        try:
            self.sim = build(self.scenario)  # e.g. an unreadable tether.history_csv
        except ScenarioError as exc:
            raise NodeConfigError(str(exc)) from None
        ns = self.get_namespace().strip("/")
        self.ns = ns or self.scenario.payload.preset
        self.finished = Future()
        watch_end(self, self.finished)
        self.sync = SyncPublisher(self, self.ns)
