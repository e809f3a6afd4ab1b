"""ROS nodes of bioloid_gait: each wires parameters and topics to a pure core."""
