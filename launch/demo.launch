<!-- The demo: the node on a bag with poses from the bag's tf, optionally with rviz.
     roslaunch omni_topo_slam demo.launch bag:=$PWD/campus.bag database:=$PWD/campus.db -->
<launch>
  <arg name="bag" doc="bag file to play (absolute path), e.g. one written by make_synthetic_bag"/>
  <arg name="rate" default="1" doc="playback speed factor"/>
  <arg name="image" default="/camera/image_raw" doc="image topic in the bag (for a sensor_msgs/CompressedImage topic T/compressed: T, with image_transport:=compressed)"/>
  <arg name="image_transport" default="" doc="raw or compressed (empty: the config's value, raw)"/>
  <arg name="database" default="" doc="SQLite map file (empty: the config's value, by default $ROS_HOME/omni_topo_slam/map.db)"/>
  <arg name="mode" default="" doc="mapping or localization (empty: the config's value, mapping)"/>
  <arg name="new_map" default="false" doc="true: start a new map, the old database set aside (renamed, not deleted)"/>
  <arg name="map_folder" default="" doc="folder of ~save_map and ~load_map (empty: the config's value, $ROS_HOME/omni_topo_slam)"/>
  <arg name="config" default="$(find omni_topo_slam)/config/default.yaml" doc="parameter file for the node"/>
  <arg name="map_frame" default="map" doc="tf frame of place poses (make_synthetic_bag: map; empty: no tf)"/>
  <arg name="base_frame" default="base_link" doc="robot frame (make_synthetic_bag: base_link)"/>
  <arg name="quit_at_end" default="false" doc="true: the launch ends when the bag has been played"/>
  <arg name="rviz" default="false" doc="true: also start rviz with rviz/topo_slam.rviz (markers and debug image)"/>
  <arg name="output" default="screen" doc="where the node's console output goes: screen or log"/>

  <include file="$(find omni_topo_slam)/launch/bag.launch">
    <arg name="bag" value="$(arg bag)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="image" value="$(arg image)"/>
    <arg name="image_transport" value="$(arg image_transport)"/>
    <arg name="database" value="$(arg database)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="new_map" value="$(arg new_map)"/>
    <arg name="map_folder" value="$(arg map_folder)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="quit_at_end" value="$(arg quit_at_end)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <include if="$(arg rviz)" file="$(find omni_topo_slam)/launch/rviz.launch">
    <arg name="fixed_frame" value="$(eval arg('map_frame') or 'map')"/>
  </include>
</launch>
