<launch>
  <!-- A rosbag of what a run saw and decided (rt.launch's record:=true): the camera's colour and
       aligned depth with their camera_info, joint states, TF, and the loop's states, attempts and
       chosen grasps; lz4-compressed, a new file every split_mb. fruitpack detect-grasps (its bag
       option) reads grasps back from it. Topics are the cell's (relative: the namespace's). -->
  <arg name="bag_dir" default="" doc="where the bags go (empty: ROS_HOME, ~/.ros by default)"/>
  <arg name="split_mb" default="1024" doc="MB a bag file grows to before the next one starts"/>
  <!-- the bags' name prefix: bag_dir/fruitpack (an eval must be an attribute's whole value) -->
  <arg name="prefix" value="$(eval (bag_dir.rstrip('/') + '/' if bag_dir else '') + 'fruitpack')"/>
  <node pkg="rosbag" type="record" name="recorder" output="log"
        args="--lz4 --split --size=$(arg split_mb) -o $(arg prefix)
              camera/color/image_raw camera/color/camera_info
              camera/aligned_depth_to_color/image_raw camera/aligned_depth_to_color/camera_info
              joint_states /tf /tf_static
              fruitpack/loop/state fruitpack/loop/attempt fruitpack/loop/chosen_grasp fruitpack/loop/summary"/>
</launch>
