<launch>
  <!-- Everything on one machine with the MuJoCo simulation: the rt and gpu halves, the
       picking loop on a crate of (fruit, count, seed). gui:=true adds rviz and the MuJoCo
       viewer. `make demo` runs this headless until the loop ends. -->
  <arg name="fruit" default="apple"/>
  <arg name="count" default="15"/>
  <arg name="seed" default="0"/>
  <arg name="layout" default="random"/>
  <arg name="gui" default="false"/>
  <arg name="loop" default="true"/>
  <arg name="generator" default=""/>
  <arg name="attempts_path" default=""/>
  <arg name="max_placed" default="18"/>
  <arg name="shift_trays" default="0" doc="> 0: a shift of this many trays, the loop continuous and shift_operator (the packer) swapping trays and refilling the crate"/>
  <arg name="shift_journal" default="" doc="with shift_trays: the shift's journal (JSON lines)"/>
  <arg name="shift_states" default="" doc="with shift_trays: where the sim keeps the restart point of each tray's start"/>
  <arg name="shift_resume" default="" doc="a resumed shift: the restart point the sim starts from"/>
  <arg name="shift_resume_swap" default="false" doc="with shift_resume: the next tray swapped in first (the shift was killed between a tray's end and the next one's start)"/>
  <arg name="shift_tray" default="" doc="a resumed shift: the tray the loop starts on"/>
  <arg name="nbv" default="" doc="true/false: next-best-view in the loop (empty: fruitpack.yaml)"/>
  <arg name="grading" default="" doc="true/false: the inspection and grading in the loop (empty: fruitpack.yaml)"/>
  <arg name="max_consecutive_failures" default="" doc="> 0: stop after this many failed attempts in a row (empty: fruitpack.yaml)"/>
  <arg name="max_nudges" default="" doc="nudges a cycle may make when no view gives a grasp (0: none; empty: fruitpack.yaml)"/>
  <arg name="exit_when_done" default="false"/>
  <arg name="record_dir" default="" doc="set: the episode recorder writes the sim's truth and images there, and the launch ends when the loop has"/>
  <arg name="show_grasp" default="false"/>
  <arg name="preview_dir" default=""/>
  <arg name="max_previews" default="0" doc="show_grasp writes at most this many PNGs (0: one per request)"/>
  <arg name="modified_score" default="" doc="true/false: the thesis's modified grasp score (empty: true)"/>
  <arg name="collision_check" default="" doc="true/false: drop grasps whose hand hits scene points (empty: fruitpack.yaml)"/>
  <arg name="hand_eye_calibration" default="$(find fruitpack_description)/config/hand_eye_calibration.yaml"
       doc="the camera mount TF publishes: fruitpack calibrate-handeye's YAML once calibrated"/>
  <arg name="true_mount_offset" default="[0, 0, 0, 0, 0, 0]" doc="the simulated camera's true mount = nominal * this (x y z m, r p y rad)"/>
  <arg name="calibration_board" default="false" doc="the hand-eye calibration board on the table"/>
  <arg name="realism" default="nominal" doc="nominal, or field: the sim draws each scene's true cell (fruitpack_sim/config/realism.yaml)"/>
  <arg name="record" default="false" doc="a rosbag of the camera, joint states, TF and the loop's decisions (record.launch)"/>
  <arg name="bag_dir" default="" doc="with record: where the bags go (empty: ROS_HOME)"/>
  <arg name="ns" default="/" doc="the cell's namespace: every node, topic, service and parameter of the cell under it (TF and /use_sim_time stay global)"/>
  <include file="$(find fruitpack_bringup)/launch/rt.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="robot" value="sim"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag_dir" value="$(arg bag_dir)"/>
    <arg name="fruit" value="$(arg fruit)"/>
    <arg name="count" value="$(arg count)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="layout" value="$(arg layout)"/>
    <arg name="viewer" value="$(arg gui)"/>
    <arg name="loop" value="$(arg loop)"/>
    <arg name="attempts_path" value="$(arg attempts_path)"/>
    <arg name="max_placed" value="$(arg max_placed)"/>
    <arg name="continuous" value="$(eval 'true' if int(shift_trays) > 0 else '')"/>
    <arg name="start_tray" value="$(arg shift_tray)"/>
    <arg name="sim_state_dir" value="$(arg shift_states)"/>
    <arg name="sim_start_state" value="$(arg shift_resume)"/>
    <arg name="sim_start_swap_tray" value="$(arg shift_resume_swap)"/>
    <arg name="nbv" value="$(arg nbv)"/>
    <arg name="grading" value="$(arg grading)"/>
    <arg name="max_consecutive_failures" value="$(arg max_consecutive_failures)"/>
    <arg name="max_nudges" value="$(arg max_nudges)"/>
    <arg name="exit_when_done" value="$(arg exit_when_done)"/>
    <arg name="hand_eye_calibration" value="$(arg hand_eye_calibration)"/>
    <arg name="true_mount_offset" value="$(arg true_mount_offset)"/>
    <arg name="calibration_board" value="$(arg calibration_board)"/>
    <arg name="realism" value="$(arg realism)"/>
  </include>
  <include file="$(find fruitpack_bringup)/launch/gpu.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="generator" value="$(arg generator)"/>
    <arg name="show_grasp" value="$(arg show_grasp)"/>
    <arg name="preview_dir" value="$(arg preview_dir)"/>
    <arg name="max_previews" value="$(arg max_previews)"/>
    <arg name="modified_score" value="$(arg modified_score)"/>
    <arg name="collision_check" value="$(arg collision_check)"/>
  </include>
  <group ns="$(arg ns)">
    <node if="$(eval record_dir != '')" pkg="fruitpack_bringup" type="episode_recorder" name="episode_recorder"
          output="screen" required="true">
      <param name="out_dir" value="$(arg record_dir)"/>
    </node>
    <node if="$(eval int(shift_trays) > 0)" pkg="fruitpack_bringup" type="shift_operator" name="shift_operator"
          output="screen" required="true">
      <param name="journal" value="$(arg shift_journal)"/>
      <param name="attempts_path" value="$(arg attempts_path)"/>
      <param name="trays" value="$(arg shift_trays)"/>
      <param name="fruit" value="$(arg fruit)"/>
      <param name="count" value="$(arg count)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="realism" value="$(arg realism)"/>
    </node>
    <node if="$(arg gui)" pkg="rviz" type="rviz" name="rviz" args="-d $(find fruitpack_bringup)/rviz/fruitpack.rviz"/>
  </group>
</launch>
