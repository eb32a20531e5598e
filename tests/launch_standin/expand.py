"""Walk a stand-in LaunchDescription as ``launch`` executes one: the nodes it would start.

Launch semantics kept: a declared argument's default applies unless the caller set it; an
OpaqueFunction's returned actions run in place; a scoped GroupAction restores the pushed namespace
after it; PushRosNamespace prefixes a relative namespace (launch_ros ``prefix_namespace``).
"""

from __future__ import annotations

from dataclasses import dataclass

from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
from launch_ros.actions import Node, PushRosNamespace


@dataclass
class Launched:
    package: str
    executable: str
    name: str
    namespace: str  # absolute, as the node's -r __ns:= would be
    parameters: list
    node: Node


def _join(base: str, ns: str | None) -> str:
    if not ns:
        return base or "/"
    if ns.startswith("/"):
        return ns
    return (base.rstrip("/") + "/" + ns) if base else "/" + ns


def expand(description: LaunchDescription, arguments: dict[str, str] | None = None):
    """(declared arguments by name, the nodes started) for ``ros2 launch ... name:=value``."""
    context = LaunchContext(arguments)
    declared: dict[str, DeclareLaunchArgument] = {}
    nodes: list[Launched] = []

    def visit(entities, ns: str) -> str:
        for e in entities:
            if isinstance(e, DeclareLaunchArgument):
                declared[e.name] = e
                if e.name not in context.launch_configurations:
                    context.launch_configurations[e.name] = e.default_value
                if e.choices and context.launch_configurations[e.name] not in e.choices:
                    raise ValueError(f"argument {e.name}: {context.launch_configurations[e.name]!r} not in {e.choices}")
            elif isinstance(e, OpaqueFunction):
                ns = visit(e.function(context, *e.args, **e.kwargs) or [], ns)
            elif isinstance(e, GroupAction):
                inner = visit(e.actions, ns)
                ns = ns if e.scoped else inner
            elif isinstance(e, PushRosNamespace):
                ns = _join(ns, e.namespace)
            elif isinstance(e, Node):
                nodes.append(Launched(e.package, e.executable, e.name, _join(ns, e.namespace), e.parameters, e))
            else:
                raise TypeError(f"the stand-in does not model {type(e).__name__}")
        return ns

    visit(description.entities, "")
    return declared, nodes
