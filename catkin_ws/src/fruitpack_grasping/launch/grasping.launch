<launch>
  <!-- Grasping: collision scoring (rt machine, C++) and the grasp detector (gpu machine).
       generator: network | geometric (empty: grasping.generator of fruitpack.yaml);
       show_grasp:=true writes a PNG preview per request. -->
  <arg name="generator" default=""/>
  <arg name="show_grasp" default="false"/>
  <arg name="preview_dir" default="" doc="where show_grasp writes its PNGs (empty: results/grasp_previews)"/>
  <arg name="max_previews" default="0" doc="show_grasp writes at most this many PNGs (0: one per request)"/>
  <arg name="scorer" default="true" doc="start the collision scoring node (rt machine)"/>
  <arg name="detector" default="true" doc="start the grasp detector (gpu machine)"/>
  <arg name="modified_score" default="" doc="true/false: the thesis's modified score (empty: true)"/>
  <arg name="collision_check" default="" doc="true/false: drop grasps whose hand hits scene points (empty: fruitpack.yaml)"/>
  <node if="$(arg scorer)" pkg="fruitpack_grasping" type="collision_scoring_node" name="collision_scoring" output="screen" respawn="true" respawn_delay="1">
    <rosparam command="load" file="$(find fruitpack_description)/config/gripper.yaml" ns="gripper"/>
  </node>
  <node if="$(arg detector)" pkg="fruitpack_grasping" type="grasp_detector" name="grasp_detector" output="screen" respawn="true" respawn_delay="1">
    <param if="$(eval generator != '')" name="generator" value="$(arg generator)"/>
    <param name="show_grasp" value="$(arg show_grasp)"/>
    <param name="max_previews" value="$(arg max_previews)"/>
    <param if="$(eval modified_score != '')" name="modified_score" value="$(arg modified_score)"/>
    <param if="$(eval collision_check != '')" name="remove_body_collisions" value="$(arg collision_check)"/>
    <param if="$(eval preview_dir != '')" name="preview_dir" value="$(arg preview_dir)"/>
  </node>
</launch>
