# The gripper: Franka Hand with soft fingers (thesis 4.4), and the wrist camera housing.
# One source for the URDF fingers (`fruitpack gen-urdf`), the MuJoCo fingers and the
# collision scorer's boxes. All lengths in metres, in the panda_hand frame
# (z = approach, fingers close along y).
max_opening: 0.08          # finger-to-finger, fully open
finger_mount_z: 0.0584     # prismatic finger joints above panda_hand (franka_hand.xacro)
finger_speed_max: 0.1      # m/s, per gripper (franka_gripper default_speed)
finger_force_max: 70.0     # N, continuous

# Soft finger: a block that hangs from the mount, with a compliant pad on its inner face.
finger:
  length: 0.065            # along z, from the mount to the tip
  width: 0.022             # along x
  thickness: 0.010         # along y, rigid part
  pad_thickness: 0.008     # along y, compliant pad facing the other finger
  pad_length: 0.040        # along z, the pad covers the lowest part of the finger
  mass: 0.03

# The TCP (panda_hand_tcp) is derived, not stated: the centre of the pads' contact patch,
# finger_mount_z + finger.length - finger.pad_length / 2 along z (0.1034 m with these figures,
# Franka's own TCP offset for its standard fingers).

# Hand body (without fingers), as a box: centre and full size.
hand_box:
  center: [0.0, 0.0, 0.030]
  size: [0.064, 0.204, 0.060]
hand_mass: 0.73

# Wrist camera (an L515: 61 mm diameter, 26 mm deep) on the hand's +x side, looking along z.
camera_housing:
  center: [0.066, 0.0, 0.025]
  size: [0.061, 0.061, 0.030]
  mass: 0.1
