<launch>
  <!-- The real drivers on the lab's two machines (docs/hardware.md): on rt_host franka_control
       (FCI at robot_ip) with franka_gripper and the velocity controller named
       joint_velocity_controller; on gpu_host realsense2_camera with depth aligned to colour.
       rt.launch robot:=franka includes it. This package declares the drivers it needs (package.xml);
       `fruitpack check-hw-launch` names the missing ones before roslaunch's own check runs, and
       setup/install-drivers-debian12.sh builds them on Debian 12. -->
  <arg name="robot_ip" doc="the Panda's FCI address (the control box's, e.g. 172.16.0.2)"/>
  <arg name="rt_host" default="localhost" doc="the real-time machine (franka_control, fruitpack's controller, the master)"/>
  <arg name="gpu_host" default="localhost" doc="the machine the camera's USB cable is plugged into"/>
  <arg name="user" default="$(optenv USER)" doc="ssh user on the machines (a local machine ignores it when it is you)"/>
  <arg name="env_loader" default="$(find fruitpack_bringup)/env_loader.sh" doc="sources the repository's env.sh on each machine"/>
  <arg name="controller" default="guarded"
       doc="guarded: fruitpack_control/GuardedVelocityController (brakes when commands stop); plain: JointGroupVelocityController (keeps the last command: supervised tests only)"/>
  <arg name="load_gripper" default="true" doc="franka_gripper (move/grasp actions, finger joint states)"/>
  <arg name="hand_eye_calibration" default="$(find fruitpack_description)/config/hand_eye_calibration.yaml"
       doc="panda_link8 -> camera_link: fruitpack calibrate-handeye's YAML once calibrated"/>
  <arg name="camera_serial" default="" doc="realsense serial_no (empty: the first camera found)"/>
  <arg name="camera_fps" default="30" doc="colour and depth frame rate"/>

  <group>
    <machine name="rt" address="$(arg rt_host)" user="$(arg user)" env-loader="$(arg env_loader)" default="true"/>
    <include file="$(find franka_control)/launch/franka_control.launch">
      <arg name="robot_ip" value="$(arg robot_ip)"/>
      <arg name="load_gripper" value="$(arg load_gripper)"/>
    </include>
    <!-- fruitpack's URDF (the soft fingers and the camera housing) replaces franka_description's,
         and the calibrated camera mount goes on TF. -->
    <param name="robot_description" textfile="$(find fruitpack_description)/urdf/panda.urdf"/>
    <node pkg="fruitpack_description" type="hand_eye_publisher" name="hand_eye_publisher">
      <rosparam command="load" file="$(arg hand_eye_calibration)"/>
    </node>
    <!-- fruitpack's controller reads the arm at 1 kHz (SPEC): franka_state_controller publishes
         at that rate instead of its 30 Hz default. -->
    <param name="franka_state_controller/publish_rate" value="1000"/>
    <rosparam command="load" file="$(find fruitpack_control)/config/$(arg controller)_velocity_controller.yaml"/>
    <node pkg="controller_manager" type="spawner" name="velocity_controller_spawner" output="screen"
          args="joint_velocity_controller"/>
  </group>
  <group>
    <machine name="gpu" address="$(arg gpu_host)" user="$(arg user)" env-loader="$(arg env_loader)" default="true"/>
    <include file="$(find realsense2_camera)/launch/rs_camera.launch">
      <arg name="align_depth" value="true"/>
      <arg name="serial_no" value="$(arg camera_serial)"/>
      <arg name="color_width" value="640"/>
      <arg name="color_height" value="480"/>
      <arg name="color_fps" value="$(arg camera_fps)"/>
      <arg name="depth_fps" value="$(arg camera_fps)"/>
    </include>
  </group>
</launch>
