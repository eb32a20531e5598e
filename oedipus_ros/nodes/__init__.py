"""The ROS 2 node graph: one Node subclass per file, each a thin shell over a core module.

tether_node (tension profile) -> payload_node (dynamics) -> magnetometer_node
(sensor model) -> coning_node (estimators and truth); flight_sequence_node owns
/clock and the phases. See :mod:`oedipus_ros.ros.lockstep` for the step protocol.
"""
