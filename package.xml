<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!--
  ament_python manifest: `colcon build` installs the executables to lib/oedipus_ros/ so that
  `ros2 run oedipus_ros payload_node` (with a parameter file from share/oedipus_ros/config/) works,
  and the launch files to share/oedipus_ros/launch/ (`ros2 launch oedipus_ros oedipus.launch.py`).
  Keep <version> equal to [project].version in pyproject.toml (tests/test_packaging.py checks it).
  Every runtime dependency of pyproject.toml that has a rosdep key is declared (keys of
  ros/rosdistro rosdep/python.yaml: python3-*, and the pip key mcap-ros2-support, which brings
  mcap); tests/graph/test_launch_files.py holds the table. Without a key: zstandard and lz4 (the
  recorder's chunk codecs) and the ros-jazzy-* wheels' own packaging, so `rosdep install` is not
  the whole story: `pip install .` from this directory installs every pin of pyproject.toml
  (Debian's python3-numba is older than the pinned numba 0.68, pip replaces it in a venv).
-->
<package format="3">
  <name>oedipus_ros</name>
  <version>0.1.0</version>
  <description>OEDIPUS-A tethered sounding-rocket payload mission replay: flexible spinning-body dynamics core and ROS 2 node graph (tether, payload, magnetometer, coning, flight sequence).</description>
  <maintainer email="maintainers@users.noreply.oedipusros.example">oedipus_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <!-- tf_node only (live /tf); no package registry has it, a ROS 2 installation does -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
