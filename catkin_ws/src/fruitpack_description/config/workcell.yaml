# The workcell around the robot: table, crate and tray. One source for the simulation, the
# planner's collision checks and the grid detector. Metres, in world (= panda_link0), z up.
# The robot stands on the table top (z = 0).
table:
  center: [0.35, 0.0, -0.02]     # box centre; its top face is z = 0
  size: [1.2, 1.4, 0.04]
floor_depth: 0.75                # the floor is this far below the table top
crate:
  center: [0.45, -0.26]          # x y of the inner floor's centre
  inner_size: [0.36, 0.27, 0.10] # x y z inside; 10 cm deep (as common fruit crates) so the hand reaches
                                 # the floor: tools/crate_reach_study.py (0.30 x 0.22 x 0.15 left 4-5 of 15 unreachable)
  wall_thickness: 0.008
  floor_thickness: 0.008
  placement_tolerance:           # a crate pushed into its fixture lies within this of the pose above
    position: 0.01               # m along x and along y
    yaw_deg: 1.0                 # about its centre. The pipeline keeps the robot this far (a wall,
                                 # 14 mm with the yaw at the corner) from where a wall may be;
                                 # the field profile draws the true crate within it.
  colour: [0.55, 0.38, 0.22]
tray:
  center: [0.45, 0.27]           # x y of the plate's centre
  yaw: 0.0                       # rotation about z; cell rows run along the tray's x
  rows: 4                        # along the tray's y
  cols: 5                        # along the tray's x
  cell_pitch: 0.085              # centre to centre
  plate_thickness: 0.01
  rim_height: 0.018              # ridges between cells hold fruit in place
  rim_width: 0.006
  colour: [0.93, 0.90, 0.84]
  markers:
    dictionary: DICT_4X4_50
    size: 0.04                   # black square side
    white_margin: 0.01           # white border around the black square
    # (cell row, cell column, marker id): two cells carry a marker instead of a fruit.
    cells:
      - [0, 0, 1]
      - [3, 4, 2]
reject_bin:
  # Where the inspection's rejects (and fruit it could not grade) are let go (issue 33, loop.grading):
  # an open box on the table beyond the tray, as a packing line's reject chute. Its floor and walls
  # are workcell boxes (the planner keeps the arm out of them); a fruit inside counts as rejected.
  center: [0.45, 0.60]           # x y of the inner floor's centre: clear of a hand turned over the far row
  inner_size: [0.26, 0.14, 0.08] # x y z inside
  wall_thickness: 0.008
  floor_thickness: 0.008
  colour: [0.62, 0.16, 0.12]
calibration_board:
  # ArUco grid board for hand-eye calibration, flat on the table between crate and tray. The
  # simulation adds it only when asked (calibrate-handeye --sim, sim.launch calibration_board:=true).
  dictionary: DICT_4X4_50
  markers: [4, 3]                # columns (along x), rows (along y)
  marker_size: 0.04              # black square side
  separation: 0.01               # between neighbouring markers
  margin: 0.01                   # white border around the grid
  first_id: 10                   # ids first_id.. row by row from the board's -x, +y corner
  center: [0.50, -0.01]          # x y of the board's centre on the table; its axes along world's
camera:
  # Wrist camera like an L515 at 640 x 480: colour with aligned depth.
  width: 640
  height: 480
  fovy_deg: 55.0                 # vertical field of view (square pixels)
  min_depth: 0.25                # no depth nearer than this
  max_depth: 9.0
  # Depth sensor model: sigma(z) = noise_base + noise_per_m * z (metres), dropout at depth
  # edges where the depth jumps more than edge_jump within one pixel, random dropout.
  noise_base: 0.0015
  noise_per_m: 0.002
  edge_jump: 0.02
  edge_dropout: 0.5
  random_dropout: 0.002
views:
  # Top view over the crate: position of the camera (camera_color_optical_frame origin) and
  # the point it looks at; the optical x axis is kept along world -y.
  top: {eye: [0.45, -0.26, 0.62], target: [0.45, -0.26, 0.0]}
  tray: {eye: [0.45, 0.27, 0.52], target: [0.45, 0.27, 0.0]}
  # Tilted views of the crate from the robot's side and from the far side, for fruit the top
  # view shows too little of (the picking loop's further views).
  crate_near: {eye: [0.30, -0.26, 0.55], target: [0.47, -0.26, 0.0]}
  crate_far: {eye: [0.56, -0.26, 0.50], target: [0.42, -0.26, 0.0]}
inspection:
  # A look at the held fruit's other sides before it goes into the tray (issue 33), as a packing
  # line's cameras under and beside the belt: the loop stops with the fruit's centre at
  # hold_point, between crate and tray, with the fingers closing along world y, and two fixed
  # colour cameras low on the table look up at it from -x and +x (the bottom and the sides the
  # fingers leave free; the top was seen from the crate). Each is the wrist camera's colour
  # sensor (camera: above) in a small housing on the table (housing: its box, x y z size).
  hold_point: [0.45, 0.0, 0.17]
  housing: [0.04, 0.04, 0.03]
  cameras:
    near: {eye: [0.28, 0.0, 0.035], target: [0.45, 0.0, 0.16]}
    far: {eye: [0.62, 0.0, 0.035], target: [0.45, 0.0, 0.16]}
