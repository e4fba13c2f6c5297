# fruitpack_sim node parameters (private, ~name).
fruit: apple
count: 15
seed: 0
command_timeout: 0.02     # s of sim time; 0 keeps the last command forever (plain JointGroupVelocityController)
camera_rate: 5.0          # Hz of sim time, and at most this many frames per second of wall time
clock_rate: 100.0         # Hz of sim time, /clock (joint states stay at 1 kHz); 1000: every step
decimated_state_rate: 100.0  # Hz of sim time, /sim/joint_states_decimated (TF and the planner read it)
lockstep: true            # wait for the controller's stamped command after each state
lockstep_timeout: 0.003   # s of wall time, then step on with the last command and count a miss
realtime: false           # pace the simulation to wall time
max_real_time_factor: 2.5 # otherwise at most this fast (0: no limit): a sim racing while the arm stands
                          # still takes the CPU perception needs; motions run at about 2-2.5x anyway
ideal_depth: false        # true: rendered depth without the sensor model
gripper_rate: 30.0        # Hz, /franka_gripper/joint_states
ground_truth_rate: 10.0   # Hz, /sim/fruit
gui: false                # the MuJoCo viewer, where a display exists
true_mount_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # true camera mount = nominal mount * this (x y z m, r p y rad);
                          # the nominal is fruitpack_description's hand_eye_calibration.yaml, whatever
                          # calibration the launch publishes
calibration_board: false  # the hand-eye calibration board (workcell.yaml) on the table
