"""ROS nodes of agh_biped_control: each wires parameters and topics to a pure core."""
