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
  grid_max_rate: 1.0           # Hz of camera stamps the grid detector processes at most (0: every frame);
                               # the loop reads the grid once a run, and each frame costs ArUco on the whole image
nbv:
  # Next-best-view (fruitpack.nbv, thesis 3.5). The minimum gain is perception.min_information_gain
  # and a point's footprint in the gain images is perception.voxel_size.
  policy: gain                 # top: the initial view only | list: the predefined order | random | gain: the
                               # best gain from perception.min_information_gain up (fruitpack.nbv.policy)
  gain: shape_prior            # shape_prior: the hidden side of a sphere (a capsule for elongated fruit) fitted
                               # to the target, as far as the view shows it | empty_pixels: empty pixels of the
                               # target's box (thesis eq. 3.6) | rear_side: pixels where the space just behind
                               # the target's seen surface shows | unknown_voxels: occlusion-aware unknown
                               # voxels seen (Isler et al., active_grasp) | rear_voxels: unknown voxels behind
                               # a seen surface (Isler et al.). On field dev scenes (eval-nbv, one view, over
                               # the box) shape_prior added the most of the target's surface for apples
                               # (+0.129; empty_pixels +0.122, list order +0.064), oranges (+0.129) and
                               # bananas (+0.089; rear_voxels +0.082, empty_pixels +0.052)
  normalisation: box           # box: over the target box's area (pixel gains) or the rays into the target's
                               # region (voxel gains) | image: over w * h (thesis eq. 3.6). Over w * h the
                               # thesis's gain is at most the target box's share of the image, 1.7 % on
                               # average in the crate (2.6 % at most, 30 field dev scenes): under the 0.05
                               # minimum always, so the list's order decided. Over the box, 29 of 30 choices
                               # were by gain and one view added +0.122 of the target's surface (list +0.064)
  z_buffer: false              # empty_pixels: true = points behind the target do not count as seen
  rear_depth: 0.02             # m: rear_side looks this far behind the seen surface
  image_scale: 0.25            # gain images at this share of the camera's resolution
  region_margin: 0.03          # m: voxel gains: the grid pads the target's points by this
  ray_stride: 2                # voxel gains: a ray through every this-th pixel of the gain image
  random_seed: 0               # policy random's generator
  candidates:                  # after perception.initial_view: a half-sphere looking at the crate's centre at its rim
    radius: 0.40               # m
    polar_deg: [30, 45, 60]    # from the vertical, one ring of views each
    azimuths: 8                # views per ring, the first on the robot's side
  fusion_history: 4            # clouds kept in the fused cloud (it is cleared after each pick)
  fusion_outlier_neighbours: 5 # cloud_fusion: a merged point needs this many others within
                               # perception.outlier_radius (isolated specks; 0: off)
grasping:
  generator: network           # network (models/grasp_net.pt) | geometric (the antipodal baseline)
  target_candidates: 6         # with no target id given, the most exposed fruit considered
  target_policy: best          # best: the one whose best grasp scores highest; first: the most exposed with a grasp
  score_weight_a: 0.25         # finger collisions
  score_weight_b: 5.0          # collateral grasps
  remove_body_collisions: true
  max_finger_points: 10        # with remove_body_collisions: a grasp with more scene points inside its fingers
                               # is removed too (it would come down on a fruit; -1: only scored, the thesis)
  remove_workcell_collisions: true  # hand or fingers in the known crate, table or tray
  workcell_back_off: 0.01      # m: a candidate reaching into the workcell moves back along its approach, 5 mm
                               # at a time up to this, to its first pose clear of it (0: removed as it is)
  max_deepen: 0.015            # m: a candidate clear of the cloud goes deeper along its approach, 5 mm at a
                               # time up to this, while its hand stays clear, its fingers hold at most
                               # max_finger_points and the workcell is clear: a grasp set on the contacts
                               # seen from above squeezes a fruit above its widest section, which pushes
                               # the fingers up (through the wrench estimate, to the Panda's reflex); 0: off
  max_pad_rise: 0.003          # m: a grasp whose pads' lower edges end further above the target's widest
                               # section (half its width below its top) is removed: squeezed on its upper
                               # half, a fruit pushes the fingers up to the reflex (field dev seed 502:
                               # pads 2-8 mm above it reflexed, placed ones reached to 2 mm); null: off
  under_table_filter: true     # roll and pitch from the straight-down grasp within [-pi/2, pi/2]
  grip:                        # per fruit kind (soft fingers): franka_gripper grasp force [N], closing speed [m/s]
    apple: {force: 10.0, speed: 0.05}
    orange: {force: 10.0, speed: 0.05}
    lemon: {force: 8.0, speed: 0.05}
    peach: {force: 6.0, speed: 0.03}     # soft: 44 N held for a minute bruises (fruit.yaml's study)
    banana: {force: 6.0, speed: 0.03}
motion:
  dt: 0.05                     # s between plan knots
  grasp_horizon: [40, 100]     # knots: pre-grasp, grasp. The thesis's 65 ran the guarded approach at up to
                               # 12 cm/s: stopped at 10 N on a fruit, the hand went on to 26 N (past the
                               # reflex); 3 s for the 0.1 m approach meet fruit at under 5 cm/s
  dispose_horizon: [45, 100, 200]
  return_horizon: [30, 70]     # knots: retreat above the cell, the view (not the thesis's; 1.5 s + 2 s)
  push_horizon: [40, 60, 100]  # knots: above a nudge's start, down to it, along the push (loop.nudge)
  viewpoint_horizon: 60        # knots to a view from anywhere else
  feasibility_threshold: 0.001 # m, final end-effector position error
  z_offset: 0.10               # m, pre-grasp and pre-dispose back along the gripper z
  clearance_above_rim: 0.04    # m, via points keep the TCP this high above the crate rim
  escape_knots: 10             # a plan that starts in collision (an aborted motion left the fingers
                               # against the crate) must be collision-free within these knots
  velocity_scaling: 1.0        # (0, 1], stretches the reference in time
  straight_segments: true      # approach, lift, descent into the cell and retreat follow straight lines
  line_tolerance: 0.003        # m: a plan leaving one of those lines by more is infeasible
  carried_radius: 0.045        # m: the held fruit as a sphere about the TCP in dispose plans (the
                               # lift rises this much more; checked against the workcell after the lift)
  smoothness_weight: 0.5       # iLQR cost on the change of joint velocities between knots: plans the
                               # controller follows within a few mm (0: the thesis's cost, jumps at via points)
  retime: false                # true: every feasible plan is retimed on its path (TOPP-RA, the C++ core's
                               # retimePath) to the shortest time within the limits below
  limit_fraction: 0.6          # of the description's joint velocity, acceleration and jerk limits: the
                               # controller keeps the rest to track and to stop (velocity_scaling apart,
                               # the operator's)
  retime_dt: 0.02              # s between a retimed plan's knots (the controller holds a knot's velocity)
  retime_tcp_speed: 1.0        # m/s, the TCP's peak speed in a retimed plan (Franka's limit is 1.7)
  approach_speed: 0.05         # m/s on a grasp's approach and a push's lines, where the hand meets fruit
                               # (the guarded approach stops at 10 N within a few mm at this speed)
loop:
  # The picking loop (fruitpack.loop, thesis 3.7). Wall-clock timeouts and retries per state
  # are in fruitpack.loop.steps.DEFAULT_LIMITS, overridden here by state name.
  fruit: apple                 # the kind in the crate: picks the grip (grasping.grip)
  views: [crate_near, crate_far]  # after perception.initial_view, tried in order while a view gives no graspable fruit
  grid_view: tray              # where the tray grid is detected, once a run (placements are tracked)
  final_view: tray             # where the arm goes when the loop ends (the operator sees the tray); empty: stay
  recovery_view: tray          # where the arm goes when none of the views can be reached from where it
                               # is (plans from a far tray cell can all fail); then the views once more; empty: end
  max_placed: 18               # stop after this many (the tray has 18 fruit cells)
  max_consecutive_failures: 0  # > 0: stop after this many attempts in a row placed nothing (2: VGN's clutter removal)
  continuous: false            # a shift: a full tray waits for a new one (its grid detected again) and a crate
                               # with nothing to pick waits for a refill, instead of ending the loop
  wait_poll_s: 2.0             # s (robot clock) between the looks of such a wait (the grid, the crate)
  check_full_tray: true        # the tray seen again from the grid view before it is called full: a filled cell
                               # showing no fruit (it rolled or fell out) is filled again, once a tray
  grading: false               # each held fruit carried to the inspection (workcell.yaml inspection) and graded
                               # (the grading section below): a reject, or one it cannot grade, goes to the
                               # reject area; a sound one into its cell, its best side turned up
  max_candidates: 5            # planner calls per view before the next view
  next_best_view: true         # a view with nothing to pick asks next_best_view where to look next
  max_nbv_views: 2             # views a cycle takes from next_best_view before only loop.views are left
  fuse_views: true             # from a cycle's second view on, the grasp detector sees the cycle's views merged
                               # (cloud_fusion), the target's points labelled from each view
  step_mode: false             # a first pick on a new cell: every motion waits for the operator's go
                               # (rosservice call /fruitpack/loop/step), at step_velocity_scaling
  step_velocity_scaling: 0.25  # (0, 1]: the motions' speed in step mode (the smaller of it and velocity_scaling)
  max_nudges: 3                # no view gives a grasp: up to this many nudges a cycle (a fruit against a crate
                               # wall rolled off it by the closed fingers, fruitpack.loop.nudge) before the loop ends
  approach_retries: 2          # approaches that ended in a reflex or were blocked at one spot (within 2 cm)
                               # before its grasps are left out (the same grasp would fail again)
  min_grasp_score: 0.3         # a view whose best grasp scores less: the other views first, then back to the best
  held_min_width: 0.012        # m: fingers stopped at least this far apart = a fruit held
  max_approach_error: 0.015    # m: an approach ending further from the grasp was blocked (fingers on
                               # a neighbour): the gripper is not closed, the attempt fails as blocked
  stop_force: 10.0             # N: the grasp approach (from its pre-grasp) and the descent into a cell
                               # (from the pre-dispose) stop once the estimated external force at the hand
                               # passes this, half the Panda's 20 N reflex (franka_control.yaml): a finger
                               # on a fruit ends the approach, which closes there if within
                               # max_approach_error, and a fruit set down early is let go there; 0: unguarded
  contact_back_off: 0.003      # m: an approach stopped on contact goes back this far along its path before
                               # the fingers close: closing on a fruit still pressed adds the squeeze's
                               # push to the force the stop left, past the reflex
  slip_watch: true             # a dispose is watched for the held fruit slipping (fruitpack.loop.slip): the
                               # arm stops, and a fruit still held is carried back over the crate and let go
  slip_width_drop: 0.005       # m: the fingers closing this far past the grip's width is a slip
  slip_load_share: 0.5         # the hand's load (F_ext's downward force) under this share of the lifted one is one
  slip_min_load: 1.5           # N: a lighter fruit is within F_ext's error: only the width tells
  slip_hold_s: 0.05            # s (robot clock): each sign held this long, so a bump is no slip
  release_gap: 0.005           # m: the held fruit's lowest point above the cell's plate where the
                               # gripper opens (placed, not dropped: fruitpack.sim.damage counts blows)
  release_fingertip_clearance: 0.005  # m: but the fingertips at least this far above the rims
  best_side_max_tilt_deg: 45.0  # grading: a sound fruit's best side turned up at release by turning the hand
                               # at most this about the fingertips' axis (the fingers stay over the cell);
                               # a side the fingers cover, or one further round, stays where it is
  release_opening: 0.08        # m
  open_speed: 0.1              # m/s
  view_position_tolerance: 0.005  # m: a camera this close to a view (and within the angle) is there: no
  view_angle_tolerance: 2.0    # deg  motion (the return ends at the first view; the capture's pose is measured)
  sensor_timeout: 5.0          # s (wall) waiting for an image and cloud newer than the last motion
  call_timeout: 20.0           # s (wall) for any service or action of another node
  limits: {}                   # e.g. {execute_dispose: {timeout_s: 60, retries: 0}}
grading:
  # The inspection's grading (fruitpack.grading, issue 33): the defect detector's classes per view
  # voted onto the skin map, defects from its connected cells, grades from grading.yaml.
  skin_cells: 1500             # cells of the skin map (5.2 deg, 3.3 mm apart on a 72 mm apple)
  min_defect_cells: 3          # fewer connected cells of a kind (about 6 mm across) are taken as the
                               # detector's speckle, not a defect: chosen on development seeds (eval-grading
                               # --seed 0), where 1-2-cell rot spots on sound fruit were most false rejects
  prior_correction: true       # the detector learned on crates with boosted defect shares (train-defects
                               # --boost) and a loss weighted per class (models/defect_net_training.json):
                               # its logits are lowered by log(weight), the defects' also by log(boost),
                               # Bayes' rule for the field's own priors
