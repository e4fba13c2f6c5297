# fruitpack's method parameters (thesis Table 4.6 and section 3; ../shared/SPEC.md).
# One file: launch files load it, dynamic_reconfigure servers take their defaults from it,
# and the Python package reads it with fruitpack.config.
perception:
  initial_view: top
  min_information_gain: 0.05
  iou_threshold: 0.4
  segmentation_threshold: 0.05
  voxel_size: 0.005            # m
  outlier_removal: radius      # radius | statistical
  outlier_neighbours: 25
  outlier_radius: 0.015        # m
grasping:
  generator: network           # network (models/grasp_net.pt) | geometric (the antipodal baseline)
  target_candidates: 6         # with no target id given, the most exposed fruit considered
  target_policy: best          # best: the one whose best grasp scores highest; first: the most exposed with a grasp
  score_weight_a: 0.25         # finger collisions
  score_weight_b: 5.0          # collateral grasps
  remove_body_collisions: true
  remove_workcell_collisions: true  # hand or fingers in the known crate, table or tray
  under_table_filter: true     # roll and pitch from the straight-down grasp within [-pi/2, pi/2]
  grasp_force: 10.0            # N per pad (franka_gripper grasp force)
  grasp_speed: 0.05            # m/s, closing
motion:
  dt: 0.05                     # s between plan knots
  grasp_horizon: [40, 65]      # knots: pre-grasp, grasp
  dispose_horizon: [45, 100, 200]
  feasibility_threshold: 0.001 # m, final end-effector position error
  z_offset: 0.10               # m, pre-grasp and pre-dispose back along the gripper z
  clearance_above_rim: 0.04    # m, via points keep the TCP this high above the crate rim
  velocity_scaling: 1.0        # (0, 1], stretches the reference in time
