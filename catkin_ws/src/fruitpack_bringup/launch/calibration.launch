<launch>
  <!-- Hand-eye calibration: the rt half without the picking loop (planner and controller move
       the arm), the ArUco board, and hand_eye_calibrator. `fruitpack calibrate-handeye` drives
       it (move_to_next / take_sample at each pose, then compute and save); with a real arm an
       operator may move it by hand instead (fruitpack calibrate-handeye with its manual option). -->
  <arg name="robot" default="sim" doc="sim: the MuJoCo sim with the board on the table; franka: real drivers"/>
  <arg name="robot_ip" default="" doc="robot=franka: the Panda's address"/>
  <arg name="method" default="tsai" doc="tsai, park, horaud, andreff or daniilidis (OpenCV calibrateHandEye)"/>
  <arg name="seed" default="0" doc="the generated board views' seed"/>
  <arg name="output" default="" doc="the calibration YAML written by save (empty: results/calibration/hand_eye_calibration.yaml)"/>
  <arg name="hand_eye_calibration" default="$(find fruitpack_description)/config/hand_eye_calibration.yaml"
       doc="the mount published while calibrating (the views are planned with it)"/>
  <arg name="true_mount_offset" default="[0.006, -0.004, 0.005, 0.025, -0.02, 0.03]"
       doc="robot=sim: the camera's true mount = the nominal one * this (8.8 mm and 2.5 deg off by default)"/>
  <arg name="ns" default="/" doc="the cell's namespace: every node, topic, service and parameter of the cell under it (TF and /use_sim_time stay global)"/>
  <include file="$(find fruitpack_bringup)/launch/rt.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="robot" value="$(arg robot)"/>
    <arg name="robot_ip" value="$(arg robot_ip)"/>
    <arg name="count" value="0"/>
    <arg name="loop" value="false"/>
    <arg name="hand_eye_calibration" value="$(arg hand_eye_calibration)"/>
    <arg name="true_mount_offset" value="$(arg true_mount_offset)"/>
    <arg name="calibration_board" value="true"/>
  </include>
  <group ns="$(arg ns)">
    <node pkg="fruitpack_bringup" type="hand_eye_calibrator" name="hand_eye_calibrator" output="screen">
      <param name="method" value="$(arg method)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="output" value="$(arg output)"/>
    </node>
  </group>
</launch>
