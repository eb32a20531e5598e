"""oedipus_ros: OEDIPUS-A tethered-payload mission replay (dynamics core + ROS 2 shell)."""

__version__ = "0.1.0"
