"""One payload graph: tether, payload, magnetometer, coning and flight-sequence nodes (+ recorder, viz).

    ros2 launch oedipus_ros oedipus.launch.py scenario:=aft_tether flight_end:=200 record:=true

Launch arguments: ``scenario`` (a name from share/oedipus_ros/config or a path to a parameter
file), ``flight_end`` (flight time T at which the run ends, s; empty: the scenario's),
``namespace`` (the payload's namespace; empty: its preset, ``aft`` or ``forward``), ``record``
(add the MCAP recorder; ``bag`` names its file, else ``bags/<scenario>_<UTC>.mcap``) and ``viz``
(add the visualization node's markers). Every node exits by itself when the flight ends; Ctrl-C
ends every node cleanly (the recorder closes its bag). The layout: oedipus_ros.graph.launch_layout.
"""

from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node, PushRosNamespace

from oedipus_ros.graph.launch_layout import (COMMON_ARGUMENTS, PACKAGE, parse_flag, scenario_file, single_graph,
                                             STOP_TIMEOUT_S)

ARGUMENTS = {
    "scenario": ("aft_tether", "scenario name (share/oedipus_ros/config/<name>.yaml) or a parameter file path"),
    "namespace": ("", "the payload's namespace (empty: its payload.preset, aft or forward)"),
    **COMMON_ARGUMENTS,
}


def _graph(context):
    value = {name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS}
    config = Path(get_package_share_directory(PACKAGE)) / "config"
    specs = single_graph(scenario_file(value["scenario"], config), namespace=value["namespace"],
                         flight_end=value["flight_end"], record=parse_flag("record", value["record"]),
                         viz=parse_flag("viz", value["viz"]), bag=value["bag"])
    # The namespace is pushed relative (not given per node, not absolute), so this graph composes under
    # an outer one: included under PushRosNamespace('sim1') its nodes and topics are /sim1/aft/...
    nodes = [Node(package=PACKAGE, executable=s.executable, name=s.name, parameters=list(s.parameters),
                  output="screen", sigterm_timeout=STOP_TIMEOUT_S) for s in specs]
    return [GroupAction([PushRosNamespace(specs[0].namespace), *nodes])]


def generate_launch_description():
    return LaunchDescription([
        *(DeclareLaunchArgument(name, default_value=default, description=text)
          for name, (default, text) in ARGUMENTS.items()),
        OpaqueFunction(function=_graph),
    ])
