"""The node graph as the launch files start it: executables, namespaces, names and parameters.

``launch/oedipus.launch.py`` (one payload) and ``launch/coupled.launch.py`` (both payloads) turn
each :class:`NodeSpec` of :func:`single_graph` / :func:`coupled_graph` into a ``launch_ros``
``Node``; this module is plain data (no launch, no rclpy), so the layout is written once and
tested without a launch installation. The layout is the one ``oedipus-mission`` composes in one
process (``ros.mission``): the flight-sequence node's ``participants`` list grows by the
recorder and the visualization nodes when they run, so a launch user never repeats node names.

Parameters per node, in order (a later one wins, as in rcl): the scenario's parameter file, then
the launch file's overrides (``flight.end``, ``record.path``, ``viz.enabled``) and, for the
flight-sequence node, its ``participants``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..graph_names import COUPLED_NAMESPACES, COUPLED_PARTICIPANTS, FLIGHT_NS, SYNC_NODES, TETHER_NS
from ..scenario import load_scenario

__all__ = ["COMMON_ARGUMENTS", "NodeSpec", "PACKAGE", "STOP_TIMEOUT_S", "coupled_graph", "parse_flag",
           "scenario_file", "single_graph"]

PACKAGE = "oedipus_ros"
#: The launch arguments both launch files declare, name -> (default, description); each file adds
#: its ``scenario`` (and the one-payload file its ``namespace``) in front.
COMMON_ARGUMENTS = {
    "flight_end": ("", "flight time T at which the run ends, s (empty: the scenario's flight.end)"),
    "record": ("false", "record the run to MCAP (recorder_node joins the lock-step)"),
    "viz": ("false", "publish the 3-D markers (visualization_node joins the lock-step)"),
    "bag": ("", "with record:=true, the bag file (empty: bags/<scenario>_<UTC>.mcap)"),
}
#: s a node may take to stop after Ctrl-C before launch escalates to SIGTERM (launch's default: 5).
#: From SIGINT mid-flight to exit 0, the six processes of record:=true took 3.4 - 4.8 s on a
#: loaded 2-core machine (their teardown: rclpy and DDS entities, the bag closed), too close to
#: 5 s; a SIGTERM during a teardown kills the process (its handler is gone by then).
STOP_TIMEOUT_S = "20"
#: Lock-step participants of a one-payload graph without recorder and visualization.
_CORE_PARTICIPANTS = tuple(n for n in SYNC_NODES if n != "visualization_node")
_TRUE, _FALSE = ("true", "1", "yes", "on"), ("false", "0", "no", "off", "")


@dataclass(frozen=True)
class NodeSpec:
    """One node process: ``ros2 run oedipus_ros <executable> --ros-args -r __node:=<name>
    -r __ns:=/<namespace> --params-file ...`` (``parameters``: file paths and dicts, in order).

    ``namespace`` is relative (``aft``, ``tether``): launch puts it under the namespace pushed
    around the launch file (``PushRosNamespace``), so the graph composes under an outer one; the
    nodes take their topic names relative to their namespace (the coupled graph's namespaces are
    siblings: :func:`oedipus_ros.graph_names.sibling_namespace`)."""

    executable: str
    name: str
    namespace: str
    parameters: tuple[Any, ...] = field(default=())


def parse_flag(name: str, text: str) -> bool:
    """A launch argument's boolean text (``true``/``false``, ``1``/``0``, ...) -> bool; ValueError names it."""
    t = str(text).strip().lower()
    if t in _TRUE:
        return True
    if t in _FALSE:
        return False
    raise ValueError(f"launch argument {name}:={text!r}: expected true or false")


def scenario_file(scenario: str, config_dir: Path) -> Path:
    """The parameter file of ``scenario``: a name from ``config_dir`` (the package's share/config,
    ``aft_tether``) or a path to a ``.yaml`` file. FileNotFoundError names the known scenarios."""
    text = str(scenario).strip()
    if text.endswith((".yaml", ".yml")) or "/" in text:
        path = Path(text).expanduser().resolve()
    else:
        path = Path(config_dir) / f"{text}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in Path(config_dir).glob("*.yaml")))
        raise FileNotFoundError(f"launch argument scenario:={text!r}: no such parameter file {path} "
                                f"(known scenarios: {known}; or give a path to a .yaml file)")
    return path


def _overrides(flight_end: str, bag: str, viz: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if str(flight_end).strip():
        try:
            out["flight.end"] = float(flight_end)
        except ValueError:
            raise ValueError(f"launch argument flight_end:={flight_end!r}: expected a flight time in s") from None
    if str(bag).strip():
        out["record.path"] = str(Path(bag).expanduser().resolve())
    if viz:
        out["viz.enabled"] = True
    return out


def _check(params_file: Path, overrides: dict[str, Any]) -> Any:
    """The scenario the nodes will read, validated now: a bad value is one line before any node starts."""
    return load_scenario(str(params_file), overrides={k: str(v).lower() if isinstance(v, bool) else str(v)
                                                      for k, v in overrides.items()})


def single_graph(params_file: Path, *, namespace: str = "", flight_end: str = "", record: bool = False,
                 viz: bool = False, bag: str = "") -> list[NodeSpec]:
    """The one-payload graph of ``params_file`` in the namespace ``<namespace>`` (relative; empty: the
    payload preset, ``aft`` or ``forward``, the graph's default names): tether, payload, magnetometer, coning and flight-sequence nodes, plus the
    recorder (``record``) and the visualization node (``viz``)."""
    overrides = _overrides(flight_end, bag, viz)
    sc = _check(params_file, overrides)
    if sc.coupled.enabled:
        raise ValueError(f"{params_file}: a coupled scenario (coupled.enabled); launch it with coupled.launch.py")
    ns = namespace.strip("/") or sc.payload.preset
    names = [*_CORE_PARTICIPANTS, *(["visualization_node"] if viz else [])]
    participants = [*names, *(["recorder_node"] if record else [])]
    base = (str(params_file), overrides) if overrides else (str(params_file),)
    specs = [NodeSpec(n, n, ns, base) for n in names]
    if record:
        specs.append(NodeSpec("recorder_node", "recorder_node", ns, base))
    specs.append(NodeSpec("flight_sequence_node", "flight_sequence_node", ns,
                          (*base, {"participants": participants})))
    return specs


def coupled_graph(params_file: Path, *, flight_end: str = "", record: bool = False, viz: bool = False,
                  bag: str = "") -> list[NodeSpec]:
    """The two-payload graph of a coupled scenario: the coupled tether node (``tether_node``) under
    ``/tether``; payload, magnetometer and coning nodes (and with ``viz`` a visualization node) under
    ``/aft`` and ``/forward``; the flight-sequence node (and with ``record`` the recorder) under ``/flight``."""
    overrides = _overrides(flight_end, bag, viz)
    sc = _check(params_file, overrides)
    if not sc.coupled.enabled:
        raise ValueError(f"{params_file}: not a coupled scenario (coupled.enabled is false); "
                         f"launch it with oedipus.launch.py")
    base = (str(params_file), overrides) if overrides else (str(params_file),)
    specs = [NodeSpec("coupled_tether_node", "tether_node", TETHER_NS, base)]
    participants = list(COUPLED_PARTICIPANTS)
    for ns in COUPLED_NAMESPACES:
        specs += [NodeSpec(n, n, ns, base) for n in ("payload_node", "magnetometer_node", "coning_node")]
        if viz:
            specs.append(NodeSpec("visualization_node", "visualization_node", ns, base))
            participants.append(f"{ns}/visualization_node")
    if record:
        specs.append(NodeSpec("recorder_node", "recorder_node", FLIGHT_NS, base))
        participants.append(f"{FLIGHT_NS}/recorder_node")
    specs.append(NodeSpec("flight_sequence_node", "flight_sequence_node", FLIGHT_NS,
                          (*base, {"participants": participants})))
    return specs
