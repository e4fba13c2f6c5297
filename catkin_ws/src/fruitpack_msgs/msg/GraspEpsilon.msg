# Tolerances of a grasp, as franka_gripper/GraspEpsilon: the grasp succeeds when the
# measured width d satisfies width - inner < d < width + outer.
float64 inner  # [m]
float64 outer  # [m]
