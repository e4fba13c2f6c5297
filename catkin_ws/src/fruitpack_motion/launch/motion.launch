<launch>
  <!-- The rt machine's motion nodes: the iLQR planner service and the 1 kHz controller.
       Needs /robot_description and TF (fruitpack_description/launch/description.launch). -->
  <arg name="loop" default="" doc="lockstep (simulation: one cycle per joint state) or realtime; empty: by /use_sim_time"/>
  <arg name="stale_timeout" default="0.010" doc="s without joint states before the controller stops (wall time; sim time in lockstep)"/>
  <arg name="joint_states" default="joint_states"
       doc="the 1 kHz arm state the controller reads (on the Panda: /franka_state_controller/joint_states; /joint_states is merged at 30 Hz there)"/>
  <arg name="planner_joint_states" default="joint_states"
       doc="the joint states the planner starts plans from when a request gives none (any rate; the sim: its 100 Hz copy)"/>
  <rosparam command="load" file="$(find fruitpack_description)/config/workcell.yaml" ns="fruitpack/workcell"/>
  <rosparam command="load" file="$(find fruitpack_description)/config/panda_kinematics.yaml" ns="fruitpack/robot"/>
  <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
  <node pkg="fruitpack_motion" type="planner_node" name="planner" output="screen" respawn="true" respawn_delay="1">
    <remap from="joint_states" to="$(arg planner_joint_states)"/>
  </node>
  <node pkg="fruitpack_motion" type="controller_node" name="controller" output="screen" required="true">
    <param name="loop" value="$(arg loop)" if="$(eval arg('loop') != '')"/>
    <param name="stale_timeout" value="$(arg stale_timeout)"/>
    <remap from="joint_states" to="$(arg joint_states)"/>
  </node>
</launch>
