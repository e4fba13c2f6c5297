<launch>
  <!-- The robot's description and TF, with fruitpack's parameters on the server. The
       simulation, rt and gpu launch files build on this. -->
  <arg name="hand_eye_calibration" default="$(find fruitpack_description)/config/hand_eye_calibration.yaml"/>
  <arg name="ns" default="/" doc="the cell's namespace: every node, topic, service and parameter of the cell under it (TF and /use_sim_time stay global)"/>
  <group ns="$(arg ns)">
    <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
    <include file="$(find fruitpack_description)/launch/description.launch">
      <arg name="hand_eye_calibration" value="$(arg hand_eye_calibration)"/>
    </include>
  </group>
</launch>
