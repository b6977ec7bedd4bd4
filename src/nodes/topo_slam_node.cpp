// topo_slam_node: online topological SLAM on `image` (see include/omni_topo_slam/ros/topo_slam_ros.h).
#include <csignal>
#include <iostream>

#include <ros/ros.h>

#include "omni_topo_slam/ros/topo_slam_ros.h"

int main(int argc, char** argv)
{
  ros::init(argc, argv, "topo_slam_node");
  // SIGTERM (roslaunch's second try, docker stop) shuts down as cleanly as SIGINT.
  std::signal(SIGTERM, [](int) { ros::requestShutdown(); });
  // A file size limit (ulimit -f) is then a failed write the node reports, like a full disk,
  // instead of a signal that kills it.
  std::signal(SIGXFSZ, SIG_IGN);
  try
  {
    omni_topo_slam_ros::TopoSlamRos node(ros::NodeHandle(), ros::NodeHandle("~"));
    ros::MultiThreadedSpinner(2).spin();  // services run beside the image callback
  }
  catch (const std::exception& e)
  {
    std::cerr << "topo_slam_node: " << e.what() << std::endl;
    return 1;
  }
  return 0;
}
