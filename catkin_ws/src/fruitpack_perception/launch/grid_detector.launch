<launch>
  <!-- The tray grid from the wrist camera (gpu machine). -->
  <node pkg="fruitpack_perception" type="grid_detector" name="grid_detector" output="screen" respawn="true" respawn_delay="1"/>
</launch>
