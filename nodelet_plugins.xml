<library path="lib/libomni_topo_slam_nodelet">
  <class name="omni_topo_slam/TopoSlamNodelet" type="omni_topo_slam_ros::TopoSlamNodelet"
         base_class_type="nodelet::Nodelet">
    <description>Online topological SLAM on a panorama stream (same class as topo_slam_node).</description>
  </class>
</library>
