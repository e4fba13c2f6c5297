<launch>
  <!-- The tray grid from the wrist camera (gpu machine). It reads the tray and its rate from
       the fruitpack parameters, loaded here too so that this launch runs on its own. -->
  <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
  <rosparam command="load" file="$(find fruitpack_description)/config/workcell.yaml" ns="fruitpack/workcell"/>
  <node pkg="fruitpack_perception" type="grid_detector" name="grid_detector" output="screen" respawn="true" respawn_delay="1"/>
</launch>
