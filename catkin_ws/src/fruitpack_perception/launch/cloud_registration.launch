<launch>
  <!-- Depth -> filtered cloud (rt machine). Defaults: fruitpack.yaml's perception values;
       live in dynamic_reconfigure (rqt_reconfigure, `rosrun dynamic_reconfigure dynparam`). -->
  <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
  <node pkg="fruitpack_perception" type="cloud_registration_node" name="cloud_registration" output="screen" respawn="true" respawn_delay="1"/>
  <!-- The views of one pick merged in world, for the grasp detector once a second view is taken. -->
  <node pkg="fruitpack_perception" type="cloud_fusion_node" name="cloud_fusion" output="screen" respawn="true" respawn_delay="1"/>
</launch>
