<launch>
  <!-- Depth -> filtered cloud (rt machine). Defaults: fruitpack.yaml's perception values;
       live in dynamic_reconfigure (rqt_reconfigure, `rosrun dynamic_reconfigure dynparam`). -->
  <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
  <node pkg="fruitpack_perception" type="cloud_registration_node" name="cloud_registration" output="screen" respawn="true" respawn_delay="1"/>
</launch>
