// The nodelet form of topo_slam_node: same class, same parameters, topics and services.
#include <memory>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include "omni_topo_slam/ros/topo_slam_ros.h"

namespace omni_topo_slam_ros
{
/** @brief Loads TopoSlamRos in a nodelet manager (callbacks on the manager's threads). */
class TopoSlamNodelet : public nodelet::Nodelet
{
private:
  void onInit() override
  {
    try
    {
      slam_ = std::make_unique<TopoSlamRos>(getMTNodeHandle(), getMTPrivateNodeHandle());
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL("%s", e.what());
      throw;  // the manager reports the failed load
    }
  }

  std::unique_ptr<TopoSlamRos> slam_;
};

}  // namespace omni_topo_slam_ros

PLUGINLIB_EXPORT_CLASS(omni_topo_slam_ros::TopoSlamNodelet, nodelet::Nodelet)
