# Franka Emika Panda (FER): kinematics and limits, the single source from which the URDF is
# generated (`fruitpack gen-urdf`). Figures from Franka's published control parameters
# (frankaemika/docs control_parameters.rst, dh-parameters.csv,
# control-parameters-joint-panda.csv); see ../shared/reference/facts.md sections 1.1, 1.2, 1.4.
arm_id: panda

# Modified DH (Craig): T_i = RotX(alpha) TransX(a) RotZ(q_i) TransZ(d). Metres, radians.
dh_modified:
  - {a: 0.0,     d: 0.333, alpha: 0.0}
  - {a: 0.0,     d: 0.0,   alpha: -1.5707963267948966}
  - {a: 0.0,     d: 0.316, alpha: 1.5707963267948966}
  - {a: 0.0825,  d: 0.0,   alpha: 1.5707963267948966}
  - {a: -0.0825, d: 0.384, alpha: -1.5707963267948966}
  - {a: 0.0,     d: 0.0,   alpha: 1.5707963267948966}
  - {a: 0.088,   d: 0.0,   alpha: 1.5707963267948966}
# Flange (panda_link8), fixed on link 7.
flange: {a: 0.0, d: 0.107, alpha: 0.0}
# panda_hand is mounted on the flange turned about z by this angle (franka_hand.xacro).
hand_yaw_on_flange: -0.7853981633974483

# Joint limits ("Panda" table of Franka's docs). Units rad, rad/s, rad/s^2, rad/s^3, Nm.
joint_names: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7]
position_min: [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
position_max: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
velocity_max: [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]
acceleration_max: [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]
jerk_max: [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0]
effort_max: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]

# franka_control's start pose: [0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4].
ready_pose: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]

# Link masses in kg (franka_description inertial.yaml, rounded); inertias are filled in by
# the generator as solid cylinders of the collision envelope, which is enough for a
# velocity-controlled simulation.
link_mass: [2.92, 2.74, 2.74, 2.38, 2.43, 3.50, 1.47, 0.45]

# Collision envelope: capsules (segment end points p0, p1 in the link frame, radius), an
# approximation of each link's housing that encloses it. Planner collision checks and the
# URDF's <collision> elements (cylinder + two spheres per capsule) come from this list.
collision_capsules:
  panda_link0:
    - {p0: [-0.04, 0.0, 0.05], p1: [0.0, 0.0, 0.18], radius: 0.08}
  panda_link1:
    - {p0: [0.0, 0.0, -0.20], p1: [0.0, 0.0, -0.03], radius: 0.065}
  panda_link2:
    - {p0: [0.0, 0.0, -0.05], p1: [0.0, -0.15, 0.0], radius: 0.065}
  panda_link3:
    - {p0: [0.0, 0.0, -0.16], p1: [0.0, 0.0, -0.02], radius: 0.06}
    - {p0: [0.0, 0.0, 0.0], p1: [0.0825, 0.0, 0.0], radius: 0.055}
  panda_link4:
    - {p0: [0.0, 0.0, -0.05], p1: [0.0, 0.0, 0.05], radius: 0.06}
    - {p0: [0.0, 0.0, 0.0], p1: [-0.0825, 0.09, 0.0], radius: 0.055}
  panda_link5:
    - {p0: [0.0, 0.0, -0.27], p1: [0.0, 0.0, -0.12], radius: 0.06}
    - {p0: [0.0, 0.07, -0.14], p1: [0.0, 0.07, -0.03], radius: 0.035}
  panda_link6:
    - {p0: [0.0, 0.0, -0.03], p1: [0.088, 0.0, 0.0], radius: 0.055}
  panda_link7:
    - {p0: [0.0, 0.0, -0.01], p1: [0.0, 0.0, 0.08], radius: 0.05}
