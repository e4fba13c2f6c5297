<launch>
  <!-- The rt machine's half (SPEC "ROS graph"): the robot (the MuJoCo sim, or the real Panda
       and camera), cloud registration, collision scoring, the iLQR planner, the 1 kHz
       controller and the picking loop. The ROS master runs here. -->
  <arg name="robot" default="sim" doc="sim: the MuJoCo sim node stands in for robot, gripper and camera; franka: real drivers"/>
  <arg name="robot_ip" default="" doc="robot=franka: the Panda's address"/>
  <arg name="fruit" default="apple" doc="the fruit kind in the crate (sim scene, and the loop's grip)"/>
  <arg name="count" default="15" doc="robot=sim: fruit in the crate"/>
  <arg name="seed" default="0" doc="robot=sim: scene seed (below 1,000,000)"/>
  <arg name="layout" default="random" doc="robot=sim: random, or walls (every fruit against a crate wall)"/>
  <arg name="viewer" default="false" doc="robot=sim: the MuJoCo viewer"/>
  <arg name="loop" default="true" doc="start the picking loop"/>
  <arg name="record" default="false" doc="a rosbag of the camera, joint states, TF and the loop's decisions (record.launch)"/>
  <arg name="bag_dir" default="" doc="with record: where the bags go (empty: ROS_HOME)"/>
  <arg name="attempts_path" default="" doc="the loop's attempts.jsonl (appended; a run resumes from it); empty: results/loop/attempts.jsonl"/>
  <arg name="max_placed" default="18"/>
  <arg name="continuous" default="" doc="true: a shift, the loop waits for a new tray and for a refill instead of ending (max_placed then counts per tray); empty: fruitpack.yaml"/>
  <arg name="start_tray" default="" doc="a resumed shift: the loop's first tray (its attempts.jsonl cut at that tray's start); empty: go on from the attempts"/>
  <arg name="sim_state_dir" default="" doc="robot=sim: where the sim keeps a shift's restart points"/>
  <arg name="sim_start_state" default="" doc="robot=sim: the restart point a resumed shift starts from"/>
  <arg name="sim_start_swap_tray" default="false" doc="robot=sim: with sim_start_state, the next tray swapped in first"/>
  <arg name="max_consecutive_failures" default="" doc="> 0: the loop stops after this many failed attempts in a row (2: VGN's protocol; empty: fruitpack.yaml)"/>
  <arg name="max_nudges" default="" doc="nudges a cycle may make when no view gives a grasp (0: none; empty: fruitpack.yaml)"/>
  <arg name="grading" default="" doc="true/false: each held fruit inspected and graded, rejects to the reject bin (empty: fruitpack.yaml's loop.grading)"/>
  <arg name="nbv" default="" doc="true/false: the loop asks next_best_view when a view gives nothing to pick (empty: fruitpack.yaml's loop.next_best_view)"/>
  <arg name="exit_when_done" default="false" doc="end the launch when the loop ends"/>
  <arg name="hand_eye_calibration" default="$(find fruitpack_description)/config/hand_eye_calibration.yaml"
       doc="the camera mount TF publishes: fruitpack calibrate-handeye's YAML once calibrated"/>
  <arg name="true_mount_offset" default="[0, 0, 0, 0, 0, 0]" doc="robot=sim: the camera's true mount = nominal * this"/>
  <arg name="calibration_board" default="false" doc="robot=sim: the hand-eye calibration board on the table"/>
  <arg name="realism" default="nominal" doc="robot=sim: nominal, or field (the true cell drawn per scene)"/>
  <arg name="rt_host" default="localhost" doc="robot=franka: this machine, for hw.launch's machine tags"/>
  <arg name="camera_host" default="localhost" doc="robot=franka: the machine the camera is plugged into (the gpu machine)"/>
  <arg name="user" default="$(optenv USER)" doc="robot=franka: ssh user on camera_host"/>
  <arg name="env_loader" default="$(find fruitpack_bringup)/env_loader.sh" doc="robot=franka: env-loader on camera_host"/>
  <arg name="step_mode" default="" doc="true: every motion of the loop waits for rosservice call fruitpack/loop/step, at loop.step_velocity_scaling (a first pick); empty: fruitpack.yaml"/>
  <arg name="velocity_scaling" default="" doc="(0, 1]: the loop's motions stretched in time (a first run on the Panda: 0.25); empty: fruitpack.yaml's motion.velocity_scaling"/>
  <arg name="controller" default="guarded" doc="robot=franka: guarded (fruitpack_control, brakes without commands) or plain"/>
  <!-- The controller's wall-clock watchdog: 10 ms on the real robot. The lockstep simulation
       pauses sim time with its joint states when the machine is busy, so it gets 100 ms. -->
  <arg name="ns" default="/" doc="the cell's namespace: every node, topic, service and parameter of the cell under it (TF and /use_sim_time stay global)"/>
  <arg name="stale_timeout" default="$(eval 0.1 if robot == 'sim' else 0.010)"/>

  <group ns="$(arg ns)">
    <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
    <group if="$(eval robot == 'sim')">
      <include file="$(find fruitpack_sim)/launch/sim_robot.launch">
        <arg name="fruit" value="$(arg fruit)"/>
        <arg name="count" value="$(arg count)"/>
        <arg name="seed" value="$(arg seed)"/>
        <arg name="layout" value="$(arg layout)"/>
        <arg name="gui" value="$(arg viewer)"/>
        <arg name="hand_eye_calibration" value="$(arg hand_eye_calibration)"/>
        <arg name="true_mount_offset" value="$(arg true_mount_offset)"/>
        <arg name="calibration_board" value="$(arg calibration_board)"/>
        <arg name="realism" value="$(arg realism)"/>
        <arg name="state_dir" value="$(arg sim_state_dir)"/>
        <arg name="start_state" value="$(arg sim_start_state)"/>
        <arg name="start_swap_tray" value="$(arg sim_start_swap_tray)"/>
      </include>
    </group>
    <group if="$(eval robot == 'franka')">
      <!-- franka_ros, fruitpack_control and realsense2_camera: fruitpack_hardware's hw.launch (docs/hardware.md). -->
      <include file="$(find fruitpack_hardware)/launch/hw.launch">
        <arg name="robot_ip" value="$(arg robot_ip)"/>
        <arg name="rt_host" value="$(arg rt_host)"/>
        <arg name="gpu_host" value="$(arg camera_host)"/>
        <arg name="user" value="$(arg user)"/>
        <arg name="env_loader" value="$(arg env_loader)"/>
        <arg name="controller" value="$(arg controller)"/>
        <arg name="hand_eye_calibration" value="$(arg hand_eye_calibration)"/>
      </include>
    </group>

    <include file="$(find fruitpack_motion)/launch/motion.launch">
      <arg name="stale_timeout" value="$(arg stale_timeout)"/>
      <arg name="joint_states" value="$(eval 'franka_state_controller/joint_states' if robot == 'franka' else 'joint_states')"/>
      <arg name="planner_joint_states" value="$(eval 'joint_states' if robot == 'franka' else 'sim/joint_states_decimated')"/>
    </include>
    <include file="$(find fruitpack_perception)/launch/cloud_registration.launch"/>
    <include file="$(find fruitpack_grasping)/launch/grasping.launch">
      <arg name="scorer" value="true"/>
      <arg name="detector" value="false"/>
    </include>
    <!-- rviz's workcell (table, crate, tray) from the workcell.yaml the pipeline uses -->
    <node pkg="fruitpack_bringup" type="workcell_markers" name="workcell_markers" output="log"/>
    <include if="$(arg record)" file="$(find fruitpack_bringup)/launch/record.launch">
      <arg name="bag_dir" value="$(arg bag_dir)"/>
    </include>
    <!-- Every node's /diagnostics aggregated on /diagnostics_agg (rosdiagnostic, rqt_robot_monitor
         read it): a node silent for 1.5 s is STALE; the nodes expected, gpu.launch adding its own. -->
    <node pkg="fruitpack_bringup" type="diagnostics_aggregator" name="diagnostics_aggregator" output="screen"
          respawn="true" respawn_delay="1">
      <rosparam param="expected/rt">[planner, controller, cloud_registration, cloud_fusion, collision_scoring, workcell_markers]</rosparam>
      <rosparam if="$(eval robot == 'sim')" param="expected/sim">[fruitpack_sim]</rosparam>
      <rosparam if="$(arg loop)" param="expected/loop">[picking_loop]</rosparam>
    </node>
    <node if="$(arg loop)" pkg="fruitpack_bringup" type="picking_loop" name="picking_loop" output="screen"
          required="$(arg exit_when_done)">
      <param name="fruit" value="$(arg fruit)"/>
      <param if="$(eval attempts_path != '')" name="attempts_path" value="$(arg attempts_path)"/>
      <param name="max_placed" value="$(arg max_placed)"/>
      <param if="$(eval nbv != '')" name="next_best_view" value="$(arg nbv)"/>
      <param if="$(eval grading != '')" name="grading" value="$(arg grading)"/>
      <param if="$(eval max_consecutive_failures != '')" name="max_consecutive_failures" value="$(arg max_consecutive_failures)"/>
      <param if="$(eval max_nudges != '')" name="max_nudges" value="$(arg max_nudges)"/>
      <param if="$(eval continuous != '')" name="continuous" value="$(arg continuous)"/>
      <param if="$(eval start_tray != '')" name="start_tray" value="$(arg start_tray)"/>
      <param name="fruit_present" value="$(arg count)"/>
      <param name="exit_when_done" value="$(arg exit_when_done)"/>
      <param if="$(eval velocity_scaling != '')" name="velocity_scaling" value="$(arg velocity_scaling)"/>
      <param if="$(eval step_mode != '')" name="step_mode" value="$(arg step_mode)"/>
    </node>
  </group>
</launch>
