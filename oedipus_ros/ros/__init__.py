"""ROS 2 shell helpers: parameters, QoS, topic names, message conversion (rclpy imported here)."""
