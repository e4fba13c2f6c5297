<launch>
  <!-- The robot description on the parameter server, TF of the arm and hand from
       robot_state_publisher, and the hand-eye calibration as a static transform. -->
  <arg name="hand_eye_calibration" default="$(find fruitpack_description)/config/hand_eye_calibration.yaml"
       doc="YAML with the pose of camera_link in panda_link8"/>
  <arg name="publish_frequency" default="100" doc="robot_state_publisher rate [Hz]"/>
  <arg name="joint_states" default="joint_states"
       doc="the joint states robot_state_publisher reads (the sim: its decimated copy of the 1 kHz topic, 50 Hz)"/>

  <param name="robot_description" textfile="$(find fruitpack_description)/urdf/panda.urdf"/>

  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
    <param name="publish_frequency" value="$(arg publish_frequency)"/>
    <remap from="joint_states" to="$(arg joint_states)"/>
  </node>

  <node pkg="fruitpack_description" type="hand_eye_publisher" name="hand_eye_publisher">
    <rosparam command="load" file="$(arg hand_eye_calibration)"/>
  </node>
</launch>
