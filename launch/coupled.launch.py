"""The two-payload graph of a coupled scenario (coupled_flight): both payloads on one computed tether.

    ros2 launch oedipus_ros coupled.launch.py flight_end:=200 record:=true

Nodes: the coupled tether node (``tether_node``) under /tether; payload, magnetometer and coning
nodes under /aft and /forward; the flight-sequence node (and the recorder) under /flight. Launch
arguments: ``scenario`` (default coupled_flight; a name or a path), ``flight_end`` (s; empty: the
scenario's), ``record`` (+ ``bag``) and ``viz``, as in oedipus.launch.py. The namespaces are
relative siblings (aft, forward, tether, flight): included under an outer namespace (a
PushRosNamespace around this file) the whole graph moves there, each node finding the others'
topics in the namespaces beside its own.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from oedipus_ros.graph.launch_layout import COMMON_ARGUMENTS, PACKAGE, coupled_graph, parse_flag, scenario_file, STOP_TIMEOUT_S

ARGUMENTS = {
    "scenario": ("coupled_flight", "coupled scenario name (share/oedipus_ros/config) or a parameter file path"),
    **COMMON_ARGUMENTS,
}


def _graph(context):
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    config = Path(get_package_share_directory(PACKAGE)) / "config"
    specs = coupled_graph(scenario_file(value["scenario"], config), flight_end=value["flight_end"],
                          record=parse_flag("record", value["record"]), viz=parse_flag("viz", value["viz"]),
                          bag=value["bag"])
    return [Node(package=PACKAGE, executable=s.executable, name=s.name, namespace=s.namespace,
                 parameters=list(s.parameters), output="screen",
                 sigterm_timeout=STOP_TIMEOUT_S) for s in specs]


def generate_launch_description():
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (default, text) in ARGUMENTS.items()),
        OpaqueFunction(function=_graph),
    ])
