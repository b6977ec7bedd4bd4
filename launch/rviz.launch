<!-- rviz with rviz/topo_slam.rviz: the map markers of a running node, top-down, and its debug image.
     roslaunch omni_topo_slam rviz.launch                      (beside topo_slam.launch or bag.launch)
     roslaunch omni_topo_slam rviz.launch node_name:=my_slam   (a node started with node_name:=my_slam) -->
<launch>
  <arg name="node_name" default="topo_slam"
       doc="name of the node to show: the config reads /topo_slam/markers and /topo_slam/debug_image, remapped to /node_name/..."/>
  <arg name="config" default="$(find omni_topo_slam)/rviz/topo_slam.rviz" doc="rviz configuration file"/>
  <arg name="fixed_frame" default="map"
       doc="rviz fixed frame: the node's ~map_frame (markers without tf are drawn in 'map' too)"/>

  <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg config) -f $(arg fixed_frame)">
    <remap from="/topo_slam/markers" to="/$(arg node_name)/markers"/>
    <remap from="/topo_slam/debug_image" to="/$(arg node_name)/debug_image"/>
  </node>
</launch>
