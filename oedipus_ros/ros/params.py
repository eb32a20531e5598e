"""Scenario keys as ROS 2 parameters, declared with descriptors and ranges.

Every scenario key (see :func:`oedipus_ros.scenario.describe_keys`) becomes a
parameter with the same dotted name, its type, description and allowed range,
so ``--ros-args --params-file config/aft_tether.yaml`` configures any node.

Honest parameters: a scenario key configures the node when it is built, so each
is declared ``read_only`` (``ros2 param set`` answers that it is read-only)
except the live ones (:data:`LIVE_KEYS`: the pacing ``graph.rate``, on the
flight-sequence node, which applies it at once). Types are static: a number key
is a DOUBLE (array). An integer written for one (``-p tether.tension:=2``,
``tension: 1`` in a file) is converted, as the commands convert it: a node process
reads its ``--ros-args`` with the scenario loader (:func:`check_ros_arguments`)
and builds its node with the resulting typed values as explicit overrides
(:func:`node_overrides`), which take precedence over rcl's untyped reading of the
same arguments. ``use_sim_time`` is held true (the graph runs on the flight
clock): ``use_sim_time:=false`` is refused with one line, and so is a later change.

Nodes read parameters exactly like the commands: before ``rclpy.init`` each
node's ``main`` calls :func:`check_ros_arguments`, which validates the
``--ros-args`` (``-p key:=value``, ``--params-file FILE``) with the scenario
loader's own rules and messages (unknown keys with "did you mean", duplicate
keys, ranges, malformed / missing / non-mapping files) and turns a problem into
one line on stderr and exit status 2, not an RCLError traceback.
"""

from __future__ import annotations

from collections.abc import Sequence
import sys
from typing import Any, TYPE_CHECKING

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from ..errors import ParameterError, one_line
from ..scenario import describe_keys, from_ros_parameters, scenario_from_ros_arguments, ScenarioError
from ..yamlload import load_scalar

if TYPE_CHECKING:
    from rclpy.node import Node

    from ..scenario import Scenario

_TYPES = {
    "str": Parameter.Type.STRING,
    "float": Parameter.Type.DOUBLE,
    "int": Parameter.Type.INTEGER,
    "bool": Parameter.Type.BOOL,
    "float[3]": Parameter.Type.DOUBLE_ARRAY,
}


#: Scenario keys that may change while the node runs (on the flight-sequence node: the pacing).
LIVE_KEYS = ("graph.rate",)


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


def declare_scenario_parameters(node: "Node", *, live: Sequence[str] = (), sim_time: bool = True) -> list[str]:
    """Declare every scenario key on ``node`` (read-only but those in ``live``); returns the names declared.

    ``use_sim_time`` is set to ``sim_time`` (true: the graph's nodes run on the flight clock; false for the
    flight-sequence node, which makes that clock from the wall clock) and any change is refused.
    """
    node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, sim_time)])
    node.add_on_set_parameters_callback(lambda params: _keep_sim_time(params, sim_time))
    names = []
    for info in describe_keys():
        ptype = _TYPES[info.type]
        desc = _descriptor(info, live=info.key in live)
        try:
            if isinstance(info.default, dict) or info.key == "scenario.name":
                node.declare_parameter(info.key, ptype, desc)  # no value: set only by the file / preset
            else:
                default = list(info.default) if isinstance(info.default, tuple) else info.default
                node.declare_parameter(info.key, default, desc)
        except Exception as exc:  # rclpy raises several types for bad overrides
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


def node_overrides(args: Sequence[str] | None, *, own: Sequence[str] = ()) -> list[Parameter]:
    """The scenario that a node's ``--ros-args`` configure, as typed parameter overrides (every key).

    Given to the node's constructor (``parameter_overrides``), they take precedence over rcl's own
    reading of the same arguments, in which an integer written for a float key is an INTEGER:
    here it is the key's DOUBLE. Call after :func:`check_ros_arguments` accepted ``args``.
    """
    argv = sys.argv if args is None else list(args)
    files, rules = parse_ros_arguments(argv)
    overrides = [(key, load_scalar(text), text) for target, key, text in rules if target == ""]
    scenario = scenario_from_ros_arguments(files, overrides, ignore=own)
    out = []
    for key, value in scenario.to_flat().items():
        if isinstance(value, tuple):
            value = [float(x) for x in value]
        out.append(Parameter(key, value=value))
    return out


def scenario_from_node(node: "Node", *, extra: dict[str, Any] | None = None) -> "Scenario":
    """Read the declared scenario parameters back into a validated :class:`Scenario`."""
    values: dict[str, Any] = {}
    for info in describe_keys():
        try:
            p = node.get_parameter(info.key)
        except ParameterUninitializedException:
            continue
        if p.type_ == Parameter.Type.NOT_SET:
            continue
        v = p.value
        values[info.key] = list(v) if info.type == "float[3]" else v
    if "scenario.name" not in values:
        values["scenario.name"] = "ros"
    values.update(extra or {})
    try:
        return from_ros_parameters(values, source=f"node {node.get_fully_qualified_name()} parameters")
    except ScenarioError as exc:
        raise ParameterError(str(exc)) from None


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
_ROS_OPTIONS_WITH_ARGUMENT = ("-r", "--remap", "--log-level", "--log-file-name", "--log-config-file", "-e", "--enclave")


def parse_ros_arguments(argv: Sequence[str]) -> tuple[list[str], list[tuple[str, str, str]]]:
    """The parameter arguments of a command line: (``--params-file`` paths, ``(node, name, value text)`` of each
    ``-p [node:]name:=value``), in order, from every ``--ros-args`` ... [``--``] block.

    Raises :class:`ScenarioError` for an option without its argument or a ``-p`` rule without ``:=``.
    """
    files: list[str] = []
    params: list[tuple[str, str, str]] = []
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
            name, sep, value = (rule or "").partition(":=")
            if rule is None or not sep or not name:
                raise ScenarioError(f"{arg} {rule or ''}: expected NAME:=VALUE, e.g. -p tether.tension:=2.0".replace(
                    f"{arg} : ", f"{arg}: "))
            node, _, key = name.rpartition(":")
            params.append((node, key, value))
        elif arg == "--params-file":
            path = next(items, None)
            if path is None:
                raise ScenarioError("--params-file: expected a file name after it")
            files.append(path)
        elif arg in _ROS_OPTIONS_WITH_ARGUMENT:
            next(items, None)
    return files, params


def check_ros_arguments(args: Sequence[str] | None, *, node: str, own: Sequence[str] = (), sim_time: bool = True) -> int:
    """Validate a node's ``--ros-args`` like the commands validate a scenario; 0 if valid, else 2 (one line printed).

    ``args``: what the node's ``main`` got (``None``: ``sys.argv``, as ``rclpy.init`` reads it). ``node``:
    the node's name (``-p other_node:key:=v`` rules for other nodes are skipped). ``own``: the node's
    parameters that are not scenario keys (``participants``): allowed, and validated by :func:`declare`.
    Call it in ``main`` before ``rclpy.init``, which would otherwise raise RCLError for a bad file.
    """
    argv = sys.argv if args is None else list(args)
    try:
        files, rules = parse_ros_arguments(argv)
        overrides = []
        for target, key, text in rules:
            if target not in ("", node, f"/{node}"):
                continue
            if key == "use_sim_time" and load_scalar(text) is not sim_time:
                raise ScenarioError(f"-p use_sim_time:={text}: {sim_time_reason(sim_time)}")
            try:
                overrides.append((key, load_scalar(text), text))
            except Exception as exc:  # yaml.YAMLError: the value as rcl would fail to read it
                problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
                raise ScenarioError(f"cannot parse the value {text!r}: {problem} (in override -p {key}:={text})",
                                    key=key) from None
        scenario_from_ros_arguments(files, overrides, ignore=own)
    except ScenarioError as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return 2
    return 0
