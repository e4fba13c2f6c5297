"""The picking loop (thesis 3.7, figure 3.11): ROS-free state machine and its bookkeeping."""
