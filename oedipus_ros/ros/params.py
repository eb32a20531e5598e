"""Scenario keys as ROS 2 parameters: each node declares the keys it uses, typed, ranged, honest.

Which keys: a node class lists the scenario keys its part of the build and its callbacks read
(:class:`ScenarioKeys`, the class attribute ``SCENARIO_KEYS`` next to its ``ROLE``), and every
graph node also declares :data:`SHARED_KEYS`, the keys the nodes of one run must agree on (the
lock-step grid, the liveliness lease, the run's name and mode). ``ros2 param list
/aft/payload_node`` shows the payload's keys, not ``magnetometer.*``. The other keys still reach
the node's :class:`~oedipus_ros.scenario.Scenario` (:func:`started_scenario`: from what the node
was started with), so the scenario object is whole and validated as a whole, but they are not
parameters of that node.

Honest parameters: a scenario key configures the node when it is built, so each is declared
``read_only`` (``ros2 param set`` answers that it is read-only) except the node's live ones (the
flight-sequence node's pacing ``graph.rate``, applied at once). Types are static: a number key is a
DOUBLE (array), whatever rcl read from a file (``tension: 1`` is an INTEGER there): the node
declares each key with the value of its own scenario, ignoring rcl's untyped reading of the same
arguments. ``use_sim_time`` is held (true on the graph's nodes, which run on the flight clock;
false on the flight-sequence node, which makes that clock): ``use_sim_time:=false`` is refused with
one line, and so is a later change.

Where the values come from (:func:`started_scenario`): the ``parameter_overrides`` the node was
constructed with (the in-process mission gives every key), or, in a node process
(:func:`oedipus_ros.ros.lockstep.run_node`), its ``--ros-args`` read by rcl's rules for its fully
qualified name: every ``--params-file`` section that matches the node (``/**``, ``tether_node``,
``/aft/payload_node``, ``/**/payload_node``, ``/*/payload_node``) and every ``-p [node:]key:=v``, in
rcl's order (:func:`oedipus_ros.scenario.node_parameter_entries`), then the scenario loader's checks
(unknown keys with "did you mean", ranges) on the merged result, naming the file and section.
Before ``rclpy.init`` each node's ``main`` calls :func:`check_ros_arguments`, which does the same
for the name the node will have (``-r __node:=`` / ``-r __ns:=`` applied) and turns a problem into
one line on stderr and exit status 2, not an RCLError traceback.

A dump round-trips: :func:`read_parameters` reads a node's parameters through its parameter
services (list, then get: what ``ros2 param dump`` does) and :func:`dump_yaml` writes them in that
command's format, which ``--params-file`` loads back.
"""

from __future__ import annotations

import array
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
import sys
from typing import Any, TYPE_CHECKING

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
import yaml

from ..errors import ParameterError, one_line
from ..scenario import (all_keys, describe_keys, from_ros_parameters, is_key, node_parameter_entries, ParamArg,
                        ParamsFileArg, scenario_from_ros_arguments, ScenarioError)
from ..scenario.catalogue import section_keys
from ..scenario.sections import SECTIONS
from ..yamlload import load_scalar

if TYPE_CHECKING:
    from rclpy.executors import Executor
    from rclpy.node import Node

    from ..scenario import Scenario

_TYPES = {
    "str": Parameter.Type.STRING,
    "float": Parameter.Type.DOUBLE,
    "int": Parameter.Type.INTEGER,
    "bool": Parameter.Type.BOOL,
    "float[3]": Parameter.Type.DOUBLE_ARRAY,
}

#: Keys every graph node declares: what the nodes of one run must agree on. The lock-step grid
#: (``flight.separation_start`` + k x ``graph.step`` up to ``flight.end``), the liveliness lease
#: (``graph.participant_timeout_s``: a reader's lease must cover the writer's), the run's mode
#: (``coupled.enabled``), its name, and ``payload.preset`` (the namespace of a node started without one).
SHARED_KEYS = ("scenario.name", "payload.preset", "coupled.enabled", "flight.separation_start", "flight.end",
               "graph.step", "graph.participant_timeout_s")

#: What building the coupled model reads (:func:`oedipus_ros.scenario.coupled_build.build_coupled_simulation`):
#: both payloads, the line, spool, separation, thrust and gravity, the field, and the integrator of the
#: coupled run; the nodes that build it (the coupled tether node, a coupled payload) list it.
COUPLED_BUILD_KEYS = ("payload.inertia", "payload.mass", "booms", "damping", "spin", "initial", "coupled", "line",
                      "spool", "separation", "thrust", "gravity", "field.direction", "output.sample_dt")

#: Every scenario key (the recorder: its manifest holds the whole scenario).
EVERY_KEY = "*"


@dataclass(frozen=True)
class ScenarioKeys:
    """The scenario keys a node class reads, besides :data:`SHARED_KEYS`: whole sections (``"booms"``),
    dotted keys (``"tether.attachment"``) or :data:`EVERY_KEY`. ``single``: in a single-payload run;
    ``coupled``: in a coupled run (``coupled.enabled``; ``None``: the same)."""

    single: tuple[str, ...]
    coupled: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        for item in (*self.single, *(self.coupled or ())):
            if item != EVERY_KEY and item not in SECTIONS and not is_key(item):
                raise ValueError(f"ScenarioKeys: {item!r} is neither a scenario section nor a dotted key")

    def keys(self, *, coupled: bool) -> tuple[str, ...]:
        """The dotted keys, :data:`SHARED_KEYS` included, in the scenario's key order."""
        items = self.coupled if coupled and self.coupled is not None else self.single
        if EVERY_KEY in items:
            return all_keys()
        wanted = set(SHARED_KEYS)
        for item in items:
            wanted |= {f"{item}.{k}" for k in section_keys(item)} if item in SECTIONS else {item}
        return tuple(k for k in all_keys() if k in wanted)


def _descriptor(info: Any, *, live: bool = False) -> ParameterDescriptor:
    d = ParameterDescriptor(description=f"{info.description} [{info.unit}] allowed: {info.range}".replace(" []", ""),
                            read_only=not live)
    # ROS ranges are closed; open bounds stay with the scenario validator, which names them.
    if info.type == "float" and info.lo is not None and info.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(info.lo), to_value=float(info.hi), step=0.0)]
    elif info.type == "int" and info.lo is not None and info.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(info.lo), to_value=int(info.hi), step=1)]
    if info.choices:
        d.additional_constraints = "one of: " + ", ".join(info.choices)
    return d


def _parameter_value(value: Any) -> Any:
    """A scenario value as a ROS parameter value (a vector: a list of floats)."""
    return [float(x) for x in value] if isinstance(value, tuple) else value


def scenario_parameters(scenario: "Scenario", keys: Iterable[str] | None = None) -> list[Parameter]:
    """``scenario``'s keys (all, or ``keys``) as typed rclpy Parameters, with the keys' names."""
    flat = scenario.to_flat()
    return [Parameter(k, value=_parameter_value(flat[k])) for k in (flat if keys is None else keys)]


def declare_scenario_parameters(node: "Node", scenario: "Scenario", keys: Sequence[str], *,
                                live: Sequence[str] = (), sim_time: bool = True) -> list[str]:
    """Declare the scenario ``keys`` on ``node`` with ``scenario``'s values (read-only but those in
    ``live``); returns the names declared.

    rcl's own reading of the node's arguments is not used for them (``ignore_override``): it is untyped
    (``tension: 1`` is an INTEGER) and ``scenario`` already holds what those arguments set, checked.
    ``use_sim_time`` is set to ``sim_time`` and any change is refused.
    """
    node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, sim_time)])
    node.add_on_set_parameters_callback(lambda params: _keep_sim_time(params, sim_time))
    flat = scenario.to_flat()
    wanted = set(keys)
    names = []
    for info in describe_keys():
        if info.key not in wanted:
            continue
        try:
            node.declare_parameter(info.key, _parameter_value(flat[info.key]), _descriptor(info, live=info.key in live),
                                   ignore_override=True)
        except Exception as exc:  # rclpy raises several types for a value its descriptor refuses
            raise ParameterError(f"parameter {info.key}: {exc}") from None
        names.append(info.key)
    return names


def _keep_sim_time(params: list[Parameter], sim_time: bool):  # noqa: ANN202 - SetParametersResult
    for p in params:
        if p.name == "use_sim_time" and p.value is not sim_time:
            return SetParametersResult(successful=False, reason=sim_time_reason(sim_time))
    return SetParametersResult(successful=True)


def sim_time_reason(sim_time: bool = True) -> str:
    if sim_time:
        return ("use_sim_time: the graph's nodes run on the flight clock (/clock from flight_sequence_node); "
                "it stays true")
    return "use_sim_time: flight_sequence_node makes /clock from the wall clock; it stays false"


def started_scenario(node: "Node", given: Sequence[Parameter], ros_arguments: tuple[Sequence[str], Sequence[str]] | None
                     ) -> "Scenario":
    """The scenario ``node`` was started with, whole: from the scenario keys among ``given`` (the
    ``parameter_overrides`` it was constructed with), or else, in a node process, from its
    ``--ros-args`` (``ros_arguments``: the argv and the node's own non-scenario parameter names) by
    rcl's rules for its fully qualified name; keys set by neither take their defaults."""
    fqn = node.get_fully_qualified_name()
    values = {p.name: list(p.value) if isinstance(p.value, (array.array, list, tuple)) else p.value
              for p in given if is_key(p.name)}
    try:
        if not values and ros_arguments is not None:
            argv, own = ros_arguments
            rules, _ = parse_ros_arguments(argv)
            return scenario_from_ros_arguments(rules, node=fqn, ignore=own)
        values.setdefault("scenario.name", "ros")
        return from_ros_parameters(values, source=f"node {fqn} parameters")
    except ScenarioError as exc:
        raise ParameterError(str(exc)) from None


def scenario_from_node(node: "Node", started: "Scenario") -> "Scenario":
    """The node's scenario: its declared scenario parameters read back over ``started`` (the scenario it
    was started with, which holds the keys it does not declare), validated as a whole."""
    values = started.to_flat()
    for name in values:
        if node.has_parameter(name):
            p = node.get_parameter(name)
            values[name] = list(p.value) if isinstance(values[name], tuple) else p.value
    try:
        return from_ros_parameters(values, source=f"node {node.get_fully_qualified_name()} parameters")
    except ScenarioError as exc:
        raise ParameterError(str(exc)) from None


def node_overrides(args: Sequence[str], *, node: str, own: Sequence[str] = ()) -> list[Parameter]:
    """Every scenario key that the ``--ros-args`` in ``args`` give the node ``node`` (its fully
    qualified name), as typed parameter overrides: what a node built in this process with
    ``parameter_overrides`` needs to have the scenario of a node process started with ``args``."""
    rules, _ = parse_ros_arguments(args)
    return scenario_parameters(scenario_from_ros_arguments(rules, node=node, ignore=own))


def declare(node: "Node", name: str, default: Any, description: str, *, lo: float | None = None,
            hi: float | None = None) -> Any:
    """Declare one node-specific parameter with a described range; return its value (validated)."""
    d = ParameterDescriptor(description=description)
    if lo is not None and hi is not None:
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            pass
        elif isinstance(default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]
    try:
        value = node.declare_parameter(name, default, d).value
    except Exception as exc:
        raise ParameterError(f"parameter {name}: {exc} (allowed: [{lo}, {hi}])") from None
    if lo is not None and hi is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not (lo <= value <= hi):
            raise ParameterError(f"parameter {name} = {value} is out of range; allowed [{lo}, {hi}]")
    return value


# --------------------------------------------------------------------------- --ros-args, checked before rclpy.init

#: rcl options that take one argument (skipped when looking for parameters).
_ROS_OPTIONS_WITH_ARGUMENT = ("--log-level", "--log-file-name", "--log-config-file", "-e", "--enclave")


def parse_ros_arguments(argv: Sequence[str]) -> tuple[list[ParamsFileArg | ParamArg], list[str]]:
    """The parameter arguments of a command line, in order, from every ``--ros-args`` ... [``--``] block:
    (each ``--params-file`` and ``-p [node:]name:=value``, the text of each ``-r`` remap rule).

    Raises :class:`ScenarioError` for an option without its argument or a ``-p`` rule without ``:=``,
    or whose value is not YAML (as rcl would refuse it).
    """
    rules: list[ParamsFileArg | ParamArg] = []
    remaps: list[str] = []
    in_ros = False
    items = iter(argv)
    for arg in items:
        if arg == "--ros-args":
            in_ros = True
        elif not in_ros:
            continue
        elif arg == "--":
            in_ros = False
        elif arg in ("-p", "--param"):
            rule = next(items, None)
            name, sep, text = (rule or "").partition(":=")
            if rule is None or not sep or not name:
                raise ScenarioError(f"{arg} {rule or ''}: expected NAME:=VALUE, e.g. -p tether.tension:=2.0".replace(
                    f"{arg} : ", f"{arg}: "))
            target, _, key = name.rpartition(":")
            try:
                value = load_scalar(text)
            except Exception as exc:  # yaml.YAMLError: the value as rcl would fail to read it
                problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
                raise ScenarioError(f"cannot parse the value {text!r}: {problem} (in override {arg} {rule})",
                                    key=key) from None
            rules.append(ParamArg(target, key, value, text))
        elif arg == "--params-file":
            path = next(items, None)
            if path is None:
                raise ScenarioError("--params-file: expected a file name after it")
            rules.append(ParamsFileArg(path))
        elif arg in ("-r", "--remap"):
            rule = next(items, None)
            if rule is not None:
                remaps.append(rule)
        elif arg in _ROS_OPTIONS_WITH_ARGUMENT:
            next(items, None)
    return rules, remaps


def node_fqn(remaps: Sequence[str], name: str, namespace: str = "/") -> str:
    """The fully qualified name rcl gives the node ``name`` (in ``namespace``) under the ``-r`` rules
    ``remaps``: the first ``[node:]__node:=`` (or ``__name``) and ``[node:]__ns:=`` rule that applies
    to it (no prefix, or its name as the prefix) sets its name and namespace."""
    new_name = new_ns = None
    for rule in remaps:
        lhs, sep, rhs = rule.partition(":=")
        if not sep:
            continue
        prefix, _, what = lhs.rpartition(":")
        if prefix and prefix != name:
            continue
        if what in ("__node", "__name") and new_name is None:
            new_name = rhs
        elif what == "__ns" and new_ns is None:
            new_ns = rhs
    ns = (new_ns if new_ns is not None else namespace).rstrip("/")
    ns = ns if ns.startswith("/") or not ns else "/" + ns
    return f"{ns}/{new_name or name}"


def check_ros_arguments(args: Sequence[str] | None, *, node: str, own: Sequence[str] = (), sim_time: bool = True) -> int:
    """Validate a node's ``--ros-args`` like the commands validate a scenario; 0 if valid, else 2 (one line printed).

    ``args``: what the node's ``main`` got (``None``: ``sys.argv``, as ``rclpy.init`` reads it). ``node``:
    the node's name; the sections and ``-p node:key:=v`` rules that apply are those of the name it will
    have (:func:`node_fqn`). ``own``: the node's parameters that are not scenario keys (``participants``):
    allowed, and validated by :func:`declare`. A ``use_sim_time`` other than ``sim_time`` is refused.
    Call it in ``main`` before ``rclpy.init``, which would otherwise raise RCLError for a bad file.
    """
    argv = sys.argv if args is None else list(args)
    try:
        rules, remaps = parse_ros_arguments(argv)
        fqn = node_fqn(remaps, node)
        sim = node_parameter_entries(rules, fqn).get("use_sim_time")
        if sim is not None and sim.value is not sim_time:
            where = sim.override or f"{sim.path}:{sim.line}: section {sim.section}"
            raise ScenarioError(f"{where}: {sim_time_reason(sim_time)}")
        scenario_from_ros_arguments(rules, node=fqn, ignore=own)
    except ScenarioError as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return 2
    return 0


# --------------------------------------------------------------------------- a dump that loads back


def read_parameters(client: "Node", target: str, executor: "Executor", *, timeout_s: float = 30.0) -> dict[str, Any]:
    """Every parameter of the node ``target`` (fully qualified name) with a value, read through its
    parameter services as ``ros2 param dump`` reads them (list, then get), by name; ``client``: a node
    spun by ``executor``. A parameter without a value (NOT_SET) is left out: there is nothing to load
    back (``ros2 param dump`` writes ``null`` for it, which rcl reads as the string "null").

    Raises :class:`TimeoutError` if the services do not answer within ``timeout_s`` (each call)."""
    remote = AsyncParameterClient(client, target)
    if not remote.wait_for_services(timeout_sec=timeout_s):
        raise TimeoutError(f"no parameter services of {target} within {timeout_s:g} s")
    listed = remote.list_parameters()
    executor.spin_until_future_complete(listed, timeout_sec=timeout_s)
    if not listed.done():
        raise TimeoutError(f"{target} did not answer list_parameters within {timeout_s:g} s")
    names = sorted(listed.result().result.names)
    got = remote.get_parameters(names)
    executor.spin_until_future_complete(got, timeout_sec=timeout_s)
    if not got.done():
        raise TimeoutError(f"{target} did not answer get_parameters within {timeout_s:g} s")
    answered = got.result().values
    if len(answered) != len(names):  # the service answers nothing if one name cannot be read
        raise RuntimeError(f"{target} answered {len(answered)} of the {len(names)} parameters it lists")
    values = {n: parameter_value_to_python(v) for n, v in zip(names, answered)}
    return {n: v for n, v in values.items() if v is not None}


def dump_yaml(target: str, values: Mapping[str, Any]) -> str:
    """``values`` (parameter name -> value) of the node ``target`` as ``ros2 param dump`` prints them:
    ``{target: {ros__parameters: ...}}``, dotted names nested, keys sorted, block style."""
    tree: dict[str, Any] = {}
    for name in sorted(values):
        *parents, leaf = name.split(".")
        level = tree
        for part in parents:
            level = level.setdefault(part, {})
        level[leaf] = values[name]
    return yaml.dump({target: {"ros__parameters": tree}}, default_flow_style=False)
