# Hand-eye calibration: pose of camera_link in panda_link8 (the flange), published as a
# static transform by fruitpack_description's launch. This is the nominal mount from the
# gripper geometry (camera_housing in gripper.yaml: camera_link at the centre of the
# housing's front face, its x axis along the approach, its z axis towards the hand);
# `fruitpack calibrate-handeye` overwrites it with a measured one.
parent_frame: panda_link8
child_frame: camera_link
translation: [0.0466690475583121, -0.0466690475583121, 0.040]     # x y z, metres
rotation: [-0.2705980500730985, -0.6532814824381882, -0.2705980500730985, 0.6532814824381883]  # x y z w
method: nominal
