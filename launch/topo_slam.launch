<!-- The online topological SLAM node on a live image topic.
     roslaunch omni_topo_slam topo_slam.launch image:=/camera/image_raw            (map in $ROS_HOME/omni_topo_slam/map.db)
     roslaunch omni_topo_slam topo_slam.launch image:=/camera/image_raw new_map:=true   (the old map set aside)
     roslaunch omni_topo_slam topo_slam.launch image:=/camera/image image_transport:=compressed   (reads /camera/image/compressed)
     roslaunch omni_topo_slam topo_slam.launch image:=/camera/image_raw mode:=localization   (where am I, frame after frame) -->
<launch>
  <arg name="image" default="/camera/image_raw"
       doc="input topic: sensor_msgs/Image (mono8/bgr8/rgb8/bgra8/rgba8/mono16); with image_transport compressed, its '/compressed' sub-topic (sensor_msgs/CompressedImage, JPEG or PNG) is read"/>
  <arg name="image_transport" default=""
       doc="raw or compressed (image/compressed, decoded by the node); empty keeps the config's value (raw)"/>
  <arg name="config" default="$(find omni_topo_slam)/config/default.yaml"
       doc="parameter file (every key of config/default.yaml) loaded into the node's private namespace"/>
  <arg name="database" default=""
       doc="SQLite map file: continued if it exists, created otherwise; empty keeps the config's value (by default $ROS_HOME/omni_topo_slam/map.db)"/>
  <arg name="mode" default=""
       doc="mapping or localization (recognise each frame on the database's map, add nothing); empty keeps the config's value (mapping)"/>
  <arg name="new_map" default="false"
       doc="true: start a new map; the old database is renamed to map-UTC-TIME.db beside it (nothing is deleted)"/>
  <arg name="map_folder" default=""
       doc="folder ~save_map and ~load_map use (file names are taken in it); empty keeps the config's value ($ROS_HOME/omni_topo_slam)"/>
  <arg name="map_frame" default=""
       doc="tf frame of place poses (with base_frame); empty keeps the config's value (by default: no tf)"/>
  <arg name="base_frame" default=""
       doc="robot frame looked up in map_frame at each image stamp; empty keeps the config's value"/>
  <arg name="node_name" default="topo_slam" doc="name of the node: topics and services are under /node_name/"/>
  <arg name="output" default="screen" doc="where the node's console output goes: screen or log"/>

  <node pkg="omni_topo_slam" type="topo_slam_node" name="$(arg node_name)" output="$(arg output)">
    <remap from="image" to="$(arg image)"/>
    <rosparam command="load" file="$(arg config)"/>
    <param name="image_transport" type="str" value="$(arg image_transport)" unless="$(eval arg('image_transport') == '')"/>
    <param name="database" type="str" value="$(arg database)" unless="$(eval arg('database') == '')"/>
    <param name="mode" type="str" value="$(arg mode)" unless="$(eval arg('mode') == '')"/>
    <param name="new_map" value="$(arg new_map)"/>
    <param name="map_folder" type="str" value="$(arg map_folder)" unless="$(eval arg('map_folder') == '')"/>
    <param name="map_frame" type="str" value="$(arg map_frame)" unless="$(eval arg('map_frame') == '')"/>
    <param name="base_frame" type="str" value="$(arg base_frame)" unless="$(eval arg('base_frame') == '')"/>
  </node>
</launch>
