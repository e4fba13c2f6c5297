<launch>
  <!-- Next-best-view (gpu machine): /fruitpack/next_best_view and /fruitpack/nbv_views.
       reachable_only: keep only the candidate views the planner reaches from the ready pose. -->
  <arg name="reachable_only" default="true"/>
  <node pkg="fruitpack_perception" type="next_best_view" name="next_best_view" output="screen" respawn="true" respawn_delay="1">
    <param name="reachable_only" value="$(arg reachable_only)"/>
  </node>
</launch>
