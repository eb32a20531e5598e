"""Scenario keys as ROS 2 parameters, declared with descriptors and ranges.

Every scenario key (see :func:`oedipus_ros.scenario.describe_keys`) becomes a
parameter with the same dotted name, its type, description and allowed range,
so ``--ros-args --params-file config/aft_tether.yaml`` configures any node.
Keys whose default depends on ``payload.preset`` are declared *without* a value:
only what the file or the command line sets reaches the scenario loader, and the
preset fills in the rest.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import ParameterUninitializedException
from rclpy.parameter import Parameter

from ..scenario import ScenarioError, describe_keys, from_ros_parameters
from .errors import NodeConfigError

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


def _descriptor(info: Any) -> ParameterDescriptor:
    d = ParameterDescriptor(description=f"{info.description} [{info.unit}] allowed: {info.range}".replace(" []", ""))
    # ROS ranges are closed; open bounds stay with the scenario validator, which names them.
    if info.type == "float" and info.lo is not None and info.hi is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(info.lo), to_value=float(info.hi), step=0.0)]
    elif info.type == "int" and info.lo is not None and info.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(info.lo), to_value=int(info.hi), step=1)]
    if info.choices:
        d.additional_constraints = "one of: " + ", ".join(info.choices)
    return d


def declare_scenario_parameters(node: "Node") -> list[str]:
    """Declare every scenario key on ``node``; returns the names declared."""
    names = []
    for info in describe_keys():
        ptype = _TYPES[info.type]
        desc = _descriptor(info)
        try:
            if isinstance(info.default, dict) or info.key == "scenario.name":
                node.declare_parameter(info.key, ptype, desc)  # no value: set only by the file / preset
            else:
                default = list(info.default) if isinstance(info.default, tuple) else info.default
                node.declare_parameter(info.key, default, desc)
        except Exception as exc:  # rclpy raises several types for bad overrides
            raise NodeConfigError(f"parameter {info.key}: {exc}") from None
        names.append(info.key)
    return names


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
        raise NodeConfigError(str(exc)) from None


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
        raise NodeConfigError(f"parameter {name}: {exc} (allowed: [{lo}, {hi}])") from None
    if lo is not None and hi is not None and isinstance(value, (int, float)) and not isinstance(value, bool):
        if not (lo <= value <= hi):
            raise NodeConfigError(f"parameter {name} = {value} is out of range; allowed [{lo}, {hi}]")
    return value
