<launch>
  <!-- Grasping: collision scoring (rt machine, C++) and the grasp detector (gpu machine).
       generator: network | geometric (empty: grasping.generator of fruitpack.yaml);
       show_grasp:=true writes a PNG preview per request. -->
  <arg name="generator" default=""/>
  <arg name="show_grasp" default="false"/>
  <node pkg="fruitpack_grasping" type="collision_scoring_node" name="collision_scoring" output="screen">
    <rosparam command="load" file="$(find fruitpack_description)/config/gripper.yaml" ns="gripper"/>
  </node>
  <node pkg="fruitpack_grasping" type="grasp_detector" name="grasp_detector" output="screen">
    <param if="$(eval generator != '')" name="generator" value="$(arg generator)"/>
    <param name="show_grasp" value="$(arg show_grasp)"/>
  </node>
</launch>
