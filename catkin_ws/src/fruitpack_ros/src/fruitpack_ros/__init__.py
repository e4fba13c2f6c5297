"""fruitpack's ROS-touching Python outside the nodes (probes, the sim's arm, calibration through
ROS). The library it serves, ``fruitpack``, stays free of rospy."""
