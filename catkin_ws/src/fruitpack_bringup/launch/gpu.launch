<launch>
  <!-- The gpu machine's half (SPEC "ROS graph"): segmentation (YOLOv8-seg through ONNX
       Runtime), the grasp detector (grasp network or the geometric baseline), the tray grid,
       next-best-view and grading. It needs the rt machine's master, camera topics and TF. -->
  <arg name="backend" default="onnx" doc="segmentation: onnx (models/fruit_seg.onnx) or ultralytics (model:=a .pt file)"/>
  <arg name="model" default=""/>
  <arg name="generator" default="" doc="grasps: network | geometric (empty: fruitpack.yaml)"/>
  <arg name="show_grasp" default="false" doc="a PNG of each detection's candidates in preview_dir"/>
  <arg name="preview_dir" default=""/>
  <arg name="max_previews" default="0" doc="show_grasp writes at most this many PNGs (0: one per request)"/>
  <arg name="modified_score" default="" doc="true/false (empty: true)"/>
  <arg name="collision_check" default="" doc="true/false: drop grasps whose hand hits scene points (empty: fruitpack.yaml)"/>
  <arg name="ns" default="/" doc="the cell's namespace: every node, topic, service and parameter of the cell under it (TF and /use_sim_time stay global)"/>
  <group ns="$(arg ns)">
    <rosparam command="load" file="$(find fruitpack_description)/config/fruitpack.yaml" ns="fruitpack"/>
    <!-- the same file rt.launch loads (motion.launch): the grid detector's tray, the grasp detector's crate -->
    <rosparam command="load" file="$(find fruitpack_description)/config/workcell.yaml" ns="fruitpack/workcell"/>
    <include file="$(find fruitpack_perception)/launch/segmentation.launch">
      <arg name="backend" value="$(arg backend)"/>
      <arg name="model" value="$(arg model)"/>
      <arg name="subscribe" value="false"/>
    </include>
    <!-- the gpu machine's nodes, for rt.launch's diagnostics aggregator -->
    <rosparam param="diagnostics_aggregator/expected/gpu">[segmentation, grid_detector, next_best_view, grasp_detector, grading]</rosparam>
    <include file="$(find fruitpack_perception)/launch/grid_detector.launch"/>
    <include file="$(find fruitpack_perception)/launch/next_best_view.launch"/>
    <include file="$(find fruitpack_perception)/launch/grading.launch"/>
    <include file="$(find fruitpack_grasping)/launch/grasping.launch">
      <arg name="scorer" value="false"/>
      <arg name="detector" value="true"/>
      <arg name="generator" value="$(arg generator)"/>
      <arg name="show_grasp" value="$(arg show_grasp)"/>
      <arg name="preview_dir" value="$(arg preview_dir)"/>
      <arg name="max_previews" value="$(arg max_previews)"/>
      <arg name="modified_score" value="$(arg modified_score)"/>
      <arg name="collision_check" value="$(arg collision_check)"/>
    </include>
  </group>
</launch>
