<launch>
  <!-- The simulated robot on its own: the MuJoCo sim node (robot driver, gripper, camera)
       with the robot description and TF, on sim time. -->
  <arg name="fruit" default="apple"/>
  <arg name="count" default="15"/>
  <arg name="seed" default="0"/>
  <arg name="layout" default="random" doc="random, or walls: every fruit dropped against a crate wall"/>
  <arg name="command_timeout" default="0.02" doc="s; 0 keeps the last command (plain JointGroupVelocityController)"/>
  <arg name="realtime" default="false" doc="pace the simulation to wall time"/>
  <arg name="max_real_time_factor" default="" doc="otherwise at most this many times real time (0: no limit); empty: sim.yaml's"/>
  <arg name="camera_rate" default="5.0"/>
  <arg name="ideal_depth" default="false"/>
  <arg name="lockstep_timeout" default="0.003" doc="s of wall time the sim waits for the stamped command"/>
  <arg name="gui" default="false" doc="open the MuJoCo viewer where a display exists"/>
  <arg name="true_mount_offset" default="[0, 0, 0, 0, 0, 0]"
       doc="the simulated camera's true mount = the nominal one * this (x y z m, roll pitch yaw rad)"/>
  <arg name="calibration_board" default="false" doc="the hand-eye calibration board on the table"/>
  <arg name="collision_reflex" default="" doc="the Panda's collision reflex (true/false); empty: sim.yaml's"/>
  <arg name="realism" default="nominal" doc="nominal, or field: each scene's true cell drawn (config/realism.yaml)"/>
  <arg name="state_dir" default="" doc="a shift's restart points go here (sim/save_state); empty: none kept"/>
  <arg name="start_state" default="" doc="start from this restart point (a resumed shift) instead of the seed's scene"/>
  <arg name="start_swap_tray" default="false" doc="with start_state: the next tray swapped in before the clock starts"/>
  <arg name="hand_eye_calibration" default="$(find fruitpack_description)/config/hand_eye_calibration.yaml"
       doc="the calibration TF publishes (panda_link8 -> camera_link)"/>

  <param name="/use_sim_time" value="true"/>
  <node pkg="fruitpack_sim" type="sim_node" name="fruitpack_sim" output="screen" required="true">
    <!-- software GL renders on one core, leaving the other to physics -->
    <env name="LP_NUM_THREADS" value="1"/>
    <rosparam command="load" file="$(find fruitpack_sim)/config/sim.yaml"/>
    <param name="fruit" value="$(arg fruit)"/>
    <param name="count" value="$(arg count)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="layout" value="$(arg layout)"/>
    <param name="command_timeout" value="$(arg command_timeout)"/>
    <param name="realtime" value="$(arg realtime)"/>
    <param if="$(eval arg('max_real_time_factor') != '')" name="max_real_time_factor" value="$(arg max_real_time_factor)"/>
    <param name="camera_rate" value="$(arg camera_rate)"/>
    <param name="ideal_depth" value="$(arg ideal_depth)"/>
    <param name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
    <param name="gui" value="$(arg gui)"/>
    <rosparam param="true_mount_offset" subst_value="true">$(arg true_mount_offset)</rosparam>
    <param name="calibration_board" value="$(arg calibration_board)"/>
    <param if="$(eval arg('collision_reflex') != '')" name="collision_reflex" value="$(arg collision_reflex)"/>
    <param name="realism" value="$(arg realism)"/>
    <param name="state_dir" value="$(arg state_dir)"/>
    <param name="start_state" value="$(arg start_state)"/>
    <param name="start_swap_tray" value="$(arg start_swap_tray)"/>
  </node>
  <include file="$(find fruitpack_description)/launch/description.launch">
    <arg name="hand_eye_calibration" value="$(arg hand_eye_calibration)"/>
    <arg name="joint_states" value="sim/joint_states_decimated"/>
  </include>
</launch>
