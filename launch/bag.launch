<!-- The node on a recorded bag, played with its clock (use_sim_time).
     roslaunch omni_topo_slam bag.launch bag:=$PWD/campus.bag rate:=1 database:=$PWD/campus.db -->
<launch>
  <arg name="bag" doc="bag file to play (absolute path), e.g. one written by make_synthetic_bag"/>
  <arg name="rate" default="1" doc="playback speed factor (the node drops the oldest queued frames if it cannot keep up)"/>
  <arg name="start_delay" default="2" doc="seconds rosbag waits after advertising, so the node is subscribed before the first frame"/>
  <arg name="quit_at_end" default="false" doc="true: the whole launch ends when the bag has been played"/>
  <arg name="image" default="/camera/image_raw" doc="image topic in the bag (for a sensor_msgs/CompressedImage topic T/compressed: T, with image_transport:=compressed)"/>
  <arg name="image_transport" default="" doc="raw or compressed (empty: the config's value, raw)"/>
  <arg name="config" default="$(find omni_topo_slam)/config/default.yaml" doc="parameter file for the node"/>
  <arg name="database" default="" doc="SQLite map file (empty: the config's value, by default $ROS_HOME/omni_topo_slam/map.db)"/>
  <arg name="mode" default="" doc="mapping or localization (empty: the config's value, mapping)"/>
  <arg name="new_map" default="false" doc="true: start a new map, the old database set aside (renamed, not deleted)"/>
  <arg name="map_folder" default="" doc="folder of ~save_map and ~load_map (empty: the config's value, $ROS_HOME/omni_topo_slam)"/>
  <arg name="map_frame" default="" doc="tf frame of place poses, e.g. map for make_synthetic_bag bags (empty: the config's value)"/>
  <arg name="base_frame" default="" doc="robot frame, e.g. base_link for make_synthetic_bag bags (empty: the config's value)"/>
  <arg name="node_name" default="topo_slam" doc="name of the node"/>
  <arg name="output" default="screen" doc="where the node's console output goes: screen or log"/>

  <param name="use_sim_time" value="true"/>

  <include file="$(find omni_topo_slam)/launch/topo_slam.launch">
    <arg name="image" value="$(arg image)"/>
    <arg name="image_transport" value="$(arg image_transport)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="database" value="$(arg database)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="new_map" value="$(arg new_map)"/>
    <arg name="map_folder" value="$(arg map_folder)"/>
    <arg name="map_frame" value="$(arg map_frame)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="node_name" value="$(arg node_name)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <node pkg="rosbag" type="play" name="player" output="screen" required="$(arg quit_at_end)"
        args="--clock --rate=$(arg rate) --delay=$(arg start_delay) $(arg bag)"/>
</launch>
