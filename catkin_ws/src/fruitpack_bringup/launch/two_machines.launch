<launch>
  <!-- The lab's two machines from one roslaunch on the rt machine (where the master runs):
       SPEC's rt group (robot drivers, cloud registration, collision scoring, planner,
       controller, picking loop) on rt_host and its gpu group (segmentation, grasp detector,
       grid, next-best-view) on gpu_host. Each machine needs this repository at the same path, set up, and
       env_loader (fruitpack_bringup/env_loader.sh: sources env.sh, then runs the node). -->
  <arg name="rt_host" default="localhost"/>
  <arg name="gpu_host" default="localhost"/>
  <arg name="user" default="$(optenv USER)" doc="ssh user on the machines (a local machine ignores it when it is you)"/>
  <arg name="env_loader" default="$(find fruitpack_bringup)/env_loader.sh"/>
  <arg name="robot" default="sim"/>
  <arg name="robot_ip" default=""/>
  <arg name="fruit" default="apple"/>
  <arg name="count" default="15"/>
  <arg name="seed" default="0"/>
  <arg name="generator" default=""/>
  <arg name="ns" default="/" doc="the cell's namespace: every node, topic, service and parameter of the cell under it (TF and /use_sim_time stay global)"/>

  <group>
    <machine name="rt" address="$(arg rt_host)" user="$(arg user)" env-loader="$(arg env_loader)" default="true"/>
    <include file="$(find fruitpack_bringup)/launch/rt.launch">
      <arg name="ns" value="$(arg ns)"/>
      <arg name="robot" value="$(arg robot)"/>
      <arg name="robot_ip" value="$(arg robot_ip)"/>
      <arg name="fruit" value="$(arg fruit)"/>
      <arg name="count" value="$(arg count)"/>
      <arg name="seed" value="$(arg seed)"/>
      <arg name="rt_host" value="$(arg rt_host)"/>
      <arg name="camera_host" value="$(arg gpu_host)"/>
      <arg name="user" value="$(arg user)"/>
      <arg name="env_loader" value="$(arg env_loader)"/>
    </include>
  </group>
  <group>
    <machine name="gpu" address="$(arg gpu_host)" user="$(arg user)" env-loader="$(arg env_loader)" default="true"/>
    <include file="$(find fruitpack_bringup)/launch/gpu.launch">
      <arg name="ns" value="$(arg ns)"/>
      <arg name="generator" value="$(arg generator)"/>
    </include>
  </group>
</launch>
