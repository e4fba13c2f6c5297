<launch>
  <!-- Grading (gpu machine, issue 33): /fruitpack/grade_fruit, the held fruit's grade from its
       crate view and the inspection cameras' frames (models/defect_net.onnx). The loop asks it
       with loop.grading. -->
  <node pkg="fruitpack_perception" type="grading_node" name="grading" output="screen" respawn="true" respawn_delay="1"/>
</launch>
