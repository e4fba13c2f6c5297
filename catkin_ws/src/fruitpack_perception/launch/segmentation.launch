<launch>
  <!-- Fruit instance segmentation of the wrist camera (gpu machine). backend: onnx (ONNX
       Runtime, models/fruit_seg.onnx) or ultralytics (a .pt file; model:=path). -->
  <arg name="backend" default="onnx"/>
  <arg name="model" default=""/>
  <arg name="subscribe" default="true"/>
  <node pkg="fruitpack_perception" type="segmentation_node" name="segmentation" output="screen" respawn="true" respawn_delay="1">
    <param name="backend" value="$(arg backend)"/>
    <param name="model" value="$(arg model)"/>
    <param name="subscribe" value="$(arg subscribe)"/>
  </node>
</launch>
