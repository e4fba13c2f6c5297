# fruitpack_sim node parameters (private, ~name).
fruit: apple
count: 15
seed: 0
command_timeout: 0.02     # s of sim time; 0 keeps the last command forever (plain JointGroupVelocityController)
camera_rate: 5.0          # Hz of sim time, and at most this many frames per second of wall time
clock_rate: 50.0          # Hz of sim time, /clock (joint states stay at 1 kHz); 1000: every step
decimated_state_rate: 50.0   # Hz of sim time, /sim/joint_states_decimated (TF and the planner read it)
                          # Both go to every Python node several times a wall second more at 2.5x
                          # real time: at 100 Hz, the loop's own threads fell behind (false outages)
lockstep: true            # wait for the controller's stamped command after each state
lockstep_timeout: 0.003   # s of wall time, then step on with the last command and count a miss
realtime: false           # pace the simulation to wall time
max_real_time_factor: 2.5 # otherwise at most this fast while the arm or the fingers move (0: no limit)
idle_real_time_factor: 1.0  # and this fast while they stand still: a sim racing while the arm waits
                          # for perception takes the CPU perception needs
ideal_depth: false        # true: rendered depth without the sensor model
gripper_rate: 30.0        # Hz, /franka_gripper/joint_states
franka_state_rate: 250.0  # Hz of sim time, /franka_state_controller/franka_states and F_ext: the controller's
                          # contact guard reads F_ext, so its period adds to the guard's delay (hw.launch
                          # runs franka_state_controller at 1 kHz; its own default is 30 Hz)
collision_reflex: ""      # the Panda's reflex at fruitpack_control/config/franka_control.yaml's thresholds:
                          # true, false, or empty: as the realism profile has it (on in field, off in
                          # nominal, the world as it was before the reflex existed)
ground_truth_rate: 10.0   # Hz, /sim/fruit
gui: false                # the MuJoCo viewer, where a display exists
true_mount_offset: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # true camera mount = nominal mount * this (x y z m, r p y rad);
                          # the nominal is fruitpack_description's hand_eye_calibration.yaml, whatever
                          # calibration the launch publishes
calibration_board: false  # the hand-eye calibration board (workcell.yaml) on the table
