<launch>
  <!-- All perception nodes: cloud registration (rt), tray grid, segmentation and
       next-best-view (gpu);
       gui:=true opens rviz with this package's rviz/perception.rviz. The camera and TF come from the sim
       (fruitpack_sim sim_robot.launch) or the real drivers. -->
  <arg name="gui" default="false"/>
  <arg name="backend" default="onnx"/>
  <arg name="model" default=""/>
  <!-- what rt.launch and gpu.launch load: the nodes read the tray, the crate and their rates there -->
  <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
  <rosparam command="load" file="$(find fruitpack_description)/config/workcell.yaml" ns="fruitpack/workcell"/>
  <include file="$(find fruitpack_perception)/launch/cloud_registration.launch"/>
  <include file="$(find fruitpack_perception)/launch/grid_detector.launch"/>
  <include file="$(find fruitpack_perception)/launch/segmentation.launch">
    <arg name="backend" value="$(arg backend)"/>
    <arg name="model" value="$(arg model)"/>
  </include>
  <include file="$(find fruitpack_perception)/launch/next_best_view.launch"/>
  <node if="$(arg gui)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find fruitpack_perception)/rviz/perception.rviz"/>
</launch>
