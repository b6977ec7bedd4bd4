// The nodelet (run by nodelet.test): omni_topo_slam/TopoSlamNodelet, loaded into a nodelet
// manager by pluginlib, subscribes to its remapped input, processes frames and serves its
// services from inside the manager's process.
#include <algorithm>

#include <gtest/gtest.h>
#include <ros/master.h>
#include <sensor_msgs/Image.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "omni_topo_slam/ros/conversions.h"
#include "omni_topo_slam/ros/messages.h"
#include "test_support.h"

using namespace omni_topo_slam_test;

namespace
{
constexpr const char* kImageTopic = "/nodelet_test/image";
constexpr const char* kNode = "/topo_slam";
constexpr const char* kManager = "/slam_manager";

/// The nodes publishing `topic`, from the master's system state.
std::vector<std::string> publishersOf(const std::string& topic)
{
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ros::this_node::getName();
  std::vector<std::string> nodes;
  if (!ros::master::execute("getSystemState", args, result, payload, true))
    return nodes;
  XmlRpc::XmlRpcValue& publishers = payload[0];
  for (int i = 0; i < publishers.size(); ++i)
  {
    if (static_cast<std::string>(publishers[i][0]) != topic)
      continue;
    for (int j = 0; j < publishers[i][1].size(); ++j)
      nodes.push_back(static_cast<std::string>(publishers[i][1][j]));
  }
  return nodes;
}
}  // namespace

TEST(Nodelet, LoadedInAManagerItProcessesFrames)
{
  ros::NodeHandle nh;
  ASSERT_TRUE(ros::service::waitForService(std::string(kNode) + "/get_map", ros::Duration(60)))
      << "the nodelet did not come up in " << kManager;
  ros::Publisher pub = nh.advertise<sensor_msgs::Image>(kImageTopic, 10);
  EventLog events(nh, std::string(kNode) + "/place");
  ASSERT_TRUE(
      spinUntil([&] { return pub.getNumSubscribers() > 0 && events.publishers() > 0; }, std::chrono::seconds(20)));

  // The topics are the nodelet's, published from the manager's process.
  const std::vector<std::string> publishers = publishersOf(std::string(kNode) + "/place");
  EXPECT_NE(std::find(publishers.begin(), publishers.end(), kManager), publishers.end())
      << "~place is not published by the manager";

  std_msgs::Header header;
  header.stamp = ros::Time(100.0);
  header.frame_id = "camera";
  for (int i = 0; i < 3; ++i)
  {
    header.stamp += ros::Duration(0.2);
    pub.publish(omni_topo_slam_ros::imageFromCv(texturedImage(512, 155, 10 + i), header));
    ASSERT_TRUE(events.waitFor(i, 60.0)) << "no event for frame " << i;
  }
  const auto* first = events.find(0);
  ASSERT_NE(first, nullptr);
  EXPECT_TRUE(first->new_place);
  EXPECT_GT(first->num_features, 0);
  EXPECT_EQ(first->header.stamp, ros::Time(100.2));

  omni_topo_slam::GetMap get_map;
  ASSERT_TRUE(call(std::string(kNode) + "/get_map", get_map));
  EXPECT_EQ(get_map.response.map.frames_processed, 3);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "nodelet_test");
  ros::NodeHandle keep_alive;
  return RUN_ALL_TESTS();
}
