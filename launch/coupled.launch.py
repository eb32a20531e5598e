"""The two-payload graph of a coupled scenario (coupled_flight): both payloads on one computed tether.

    ros2 launch oedipus_ros coupled.launch.py flight_end:=130 record:=true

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

from oedipus_ros.graph.launch_layout import PACKAGE, coupled_graph, parse_flag, scenario_file

ARGUMENTS = {
    "scenario": ("coupled_flight", "coupled scenario name (share/oedipus_ros/config) or a parameter file path"),
    "flight_end": ("", "flight time T at which the run ends, s (empty: the scenario's flight.end)"),
    "record": ("false", "record the run to MCAP (recorder_node joins the lock-step)"),
    "viz": ("false", "publish the 3-D markers of both payloads"),
    "bag": ("", "with record:=true, the bag file (empty: bags/<scenario>_<UTC>.mcap)"),
}


#: s a node may take to stop after Ctrl-C before launch escalates to SIGTERM (launch's default: 5).
#: From SIGINT mid-flight to exit 0, the six processes of record:=true took 3.4 - 4.8 s on a
#: loaded 2-core machine (their teardown: rclpy and DDS entities, the bag closed), too close to
#: 5 s; a SIGTERM during a teardown kills the process (its handler is gone by then).
STOP_TIMEOUT_S = "20"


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
