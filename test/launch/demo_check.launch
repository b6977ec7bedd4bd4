<!-- For roslaunch_add_file_check only (CMakeLists.txt): launch/demo.launch with its required
     `bag` argument set and rviz on, so that the check resolves every include and node in it. -->
<launch>
  <include file="$(find omni_topo_slam)/launch/demo.launch">
    <arg name="bag" value="checked.bag"/>
    <arg name="rviz" value="true"/>
  </include>
</launch>
