"""Vision: ArUco markers and the tray grid, segmentation, cloud helpers (ROS-free)."""
